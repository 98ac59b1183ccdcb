"""Determinism across processes and one-line errors for bad parameters."""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hapticgym.envs.presets import PRESET_NAMES, load_preset
from hapticgym.envs.validation import ConfigError

SCRIPT = """
import hashlib, numpy as np
from hapticgym.envs.presets import load_preset
from hapticgym.envs.interaction import make_interaction
p = load_preset("rossa_loadcell")
it = make_interaction(p, {"kind": "wall", "stiffness": 0.6, "position": 0.1},
                      {"hand_scale": [0.7, 1.3]})
it.reset(np.random.default_rng(1234))
h = hashlib.sha256()
while not it.done:
    s = it.device.sensors
    brake = abs(it.tau_d) if it.tau_d * s.velocity < 0 else 0.0
    it.tick(brake, it.tau_d - (-brake if it.tau_d < 0 else brake) * 0.0)
    h.update(np.array([it.device.theta, it.device.tau_brake, s.brake_torque, it.tau_d]).tobytes())
print(h.hexdigest())
"""


def test_same_seed_same_trajectory_across_processes():
    outs = [subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                           check=True).stdout.strip() for _ in range(2)]
    assert outs[0] == outs[1] and len(outs[0]) == 64
    other = SCRIPT.replace("1234", "99")
    out3 = subprocess.run([sys.executable, "-c", other], capture_output=True, text=True,
                          check=True).stdout.strip()
    assert out3 != outs[0]  # the seed matters (sensor noise and the sampled user)


# A number cites its paper by the key of docs/references.md (plus section, equation or figure),
# the design notes (docs/design.md), SI identities, the simulation's valid range, or says ASSUMPTION.
TAGS = ("Dills et al.", "Load-cell paper", "Rossa, Lozada & Micaelli", "Ge et al.",
        "ASSUMPTION", "SI", "docs/design.md", "valid range", "numerical")


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_presets_load_and_cite_sources(name):
    """Every numeric parameter line of a preset cites a paper by its key or says it is an assumption."""
    p = load_preset(name)
    assert p.control_rate >= 1000.0
    text = (Path(__file__).parents[1] / "configs" / "devices" / f"{name}.yaml").read_text()
    section = None
    for line in text.splitlines():
        if re.match(r"^[a-z]", line):
            section = line.split(":")[0]
        m = re.match(r"^\s+([a-z_0-9]+): *([-0-9.\[].*)$", line)
        if not m or section == "published" or m.group(1) == "effects":
            continue
        comment = line.split("#", 1)[1] if "#" in line else ""
        assert any(t in comment for t in TAGS), f"{name}.yaml: {line.strip()}"


def _write(tmp_path, body: str) -> Path:
    src = (Path(__file__).parents[1] / "configs" / "devices" / "rossa_loadcell.yaml").read_text()
    path = tmp_path / "bad.yaml"
    path.write_text(src + body)
    return path


@pytest.mark.parametrize("patch, words", [
    ("mechanics:\n  inertia: -1.0\n", ["inertia", "(0, 10]", "kg·m²"]),
    ("mechanics:\n  inertia: .nan\n", ["inertia", "finite"]),
    ("mechanics:\n  inertia: 1.0e-4\n  wobble: 3\n", ["unknown key 'wobble'"]),
    ("mechanics:\n  inertia: fast\n", ["inertia", "expected a number"]),
    ("substeps: 2.5\n", ["substeps", "integer"]),
    ("brake:\n  effects: [dahl_hysteresis, warp_drive]\n", ["unknown effect 'warp_drive'"]),
])
def test_bad_parameters_fail_with_one_line(tmp_path, patch, words):
    path = _write(tmp_path, "\n" + patch)
    with pytest.raises(ConfigError) as exc:
        load_preset(path)
    msg = str(exc.value)
    assert "\n" not in msg and str(path) in msg
    for w in words:
        assert w in msg, msg


def test_cli_bad_input_exit_code_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "hapticgym.agents", "demo", "--preset", "nope",
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "unknown" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_demo_writes_trace(tmp_path):
    r = subprocess.run([sys.executable, "-m", "hapticgym.agents", "demo", "--out",
                        str(tmp_path)], capture_output=True, text=True, check=True)
    assert "rendering error" in r.stdout
    header = (tmp_path / "trace.csv").read_text().splitlines()[0].split(",")
    assert {"t", "theta", "tau_d", "tau_brake", "tau_motor"} <= set(header)
    assert (tmp_path / "trace.png").stat().st_size > 10_000
    digest = hashlib.sha256((tmp_path / "trace.csv").read_bytes()).hexdigest()
    assert len(digest) == 64
