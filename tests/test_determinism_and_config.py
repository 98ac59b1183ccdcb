"""Determinism across processes and one-line errors for bad parameters."""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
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


@pytest.mark.parametrize("env_id", ["hapticgym/HybridWall-v0", "hapticgym/HybridSpring-v0"])
def test_sensor_noise_does_not_change_the_users(env_id):
    """Sensor noise has its own stream: with it on or off, the same seed gives the same users and
    stiffness in every episode (and the noise itself does differ from the noiseless run)."""
    import gymnasium as gym
    import hapticgym.envs  # noqa: F401

    runs = {}
    for noise in (True, False):
        env = gym.make(env_id, sensor_noise=noise, preset="rossa_mr")
        episodes = []
        _, info = env.reset(seed=3)
        for _ in range(3):
            u = env.unwrapped.interaction.user
            obs_sum = 0.0
            for _ in range(50):
                obs, *_ = env.step(np.array([0.0, 0.0], np.float32))
                obs_sum += float(obs[3])  # user torque: noisy on rossa_mr
            episodes.append((info["stiffness"], u.press, u.ramp, u.hand.inertia, obs_sum))
            _, info = env.reset()
        runs[noise] = episodes
    for on, off in zip(runs[True], runs[False]):
        assert on[:4] == off[:4]
        assert on[4] != off[4]


def test_hand_damping_ratio_and_natural_frequency_vary_independently():
    """Across users the grip's natural frequency sqrt(k/m) and damping ratio b/(2 sqrt(k m))
    spread over the literature's ranges (x0.62-1.6 and x0.57-1.75 of the preset's) and are
    uncorrelated (one common factor kept both fixed)."""
    import math

    from hapticgym.envs.users import User, UserParams

    hand = load_preset("rossa_loadcell").hand
    rng = np.random.default_rng(0)
    freq, zeta = [], []
    for _ in range(400):
        u = User(UserParams(), hand, rng).hand
        freq.append(math.sqrt(u.grip_stiffness / u.inertia))
        zeta.append(u.grip_damping / (2 * math.sqrt(u.grip_stiffness * u.inertia)))
    f0 = math.sqrt(hand.grip_stiffness / hand.inertia)
    z0 = hand.grip_damping / (2 * math.sqrt(hand.grip_stiffness * hand.inertia))
    f, z = np.array(freq) / f0, np.array(zeta) / z0
    assert 0.62 <= f.min() < 0.7 and 1.5 < f.max() <= 1.6
    assert 0.57 <= z.min() < 0.65 and 1.65 < z.max() <= 1.75
    assert abs(np.corrcoef(f, z)[0, 1]) < 0.15
