"""Z-width protocol: bounds, the classification, determinism across processes, the CLI, and
the simulator against the sampled-data passivity bound (Colgate & Schenkel 1997)."""

import json
import math

import numpy as np
import pytest
from hapticgym.agents.cli import main
from hapticgym.baselines import make_baseline
from hapticgym.envs.presets import load_preset
from hapticgym.envs.zwidth import (
    colgate_bound,
    grid_jobs,
    max_stable_k,
    oscillation,
    quantization_bound,
    run_jobs,
    stability_map,
)

DILLS = load_preset("dills_particle")


def test_bounds_formulas():
    # b > K T / 2 + |B|: K_max = 2 (b - |B|) / T, b = 1e-3 N·m·s/rad, T = 0.2 ms
    assert colgate_bound(DILLS, 0.0) == pytest.approx(2 * 1e-3 * 5000)
    assert colgate_bound(DILLS, 4e-4) == pytest.approx(2 * 6e-4 * 5000)
    assert colgate_bound(DILLS, -2e-3) == 0.0
    # K <= 2 f_c / Delta, f_c = 0.02 N·m drag, Delta = 2 pi / 609485 rad
    assert quantization_bound(DILLS) == pytest.approx(2 * 0.02 * 609485 / (2 * math.pi))


def test_classification_helpers():
    x = np.linspace(0, 1, 500)
    assert oscillation(3.0 + 2.0 * x) == pytest.approx(0.0, abs=1e-12)
    assert oscillation(np.sin(2 * np.pi * 20 * x) * 1e-3) == pytest.approx(2e-3, rel=0.05)
    smap = {(1.0, 0.0): True, (2.0, 0.0): True, (4.0, 0.0): False, (8.0, 0.0): True}
    assert max_stable_k(smap) == 2.0  # contiguous from below: an isolated stable island is not
    assert stability_map([{"K": 1, "B": 0, "stable": True}, {"K": 1, "B": 0, "stable": False}]) \
        == {(1, 0): False}


@pytest.mark.slow
def test_active_device_against_the_passivity_bound():
    """Below the Colgate-Schenkel bound of the device alone the active device is passive, so it
    is stable with any passive hand; far above the bound computed with all of the hand's
    damping added it must oscillate."""
    hp = DILLS.hand
    b_dev = DILLS.mechanics.viscous_damping
    k_safe = 0.5 * colgate_bound(DILLS, 0.0)
    k_wild = 3.0 * 2.0 * (b_dev + hp.grip_damping + hp.arm_damping) / DILLS.dt
    jobs = grid_jobs("motor_only", "dills_particle", [k_safe, k_wild], [0.0],
                     factory=make_baseline, hold_time=0.35)
    res = run_jobs(jobs, max_workers=1)
    smap = stability_map(res)
    assert smap[(k_safe, 0.0)] is True
    assert smap[(k_wild, 0.0)] is False


@pytest.mark.slow
def test_jobs_are_deterministic_across_processes():
    r2 = DILLS.moment_arm ** 2
    jobs = grid_jobs("dills_model_based", "dills_particle", [30e3 * r2], [0.0],
                     factory=make_baseline, hold_time=0.25, seed=7)
    a = run_jobs(jobs, max_workers=1)
    b = run_jobs(jobs, max_workers=2)
    assert [r["amplitude"] for r in a] == [r["amplitude"] for r in b]
    assert [r["stable"] for r in a] == [r["stable"] for r in b]


@pytest.mark.slow
def test_zwidth_cli(tmp_path, capsys):
    out = tmp_path / "zw"
    rc = main(["zwidth", "--policy", "motor_only", "--preset", "rossa_loadcell", "--nk", "2",
               "--nb", "1", "--tests", "press_hold", "--hold", "0.25", "--workers", "1",
               "--out", str(out)])
    assert rc == 0
    rows = (out / "map.csv").read_text().splitlines()
    assert rows[0].startswith("K_N_m_per_rad") and len(rows) == 3
    assert (out / "map.png").stat().st_size > 1000
    s = json.loads((out / "summary.json").read_text())
    assert s["grid_points"] == 2
    assert "max stable K" in capsys.readouterr().out
    # resume: a rerun reuses the finished tests (nothing recomputed, same map)
    cached = (out / "tests.jsonl").read_text()
    assert len(cached.splitlines()) == 2
    assert main(["zwidth", "--policy", "motor_only", "--preset", "rossa_loadcell", "--nk", "2",
                 "--nb", "1", "--tests", "press_hold", "--hold", "0.25", "--workers", "1",
                 "--out", str(out)]) == 0
    assert (out / "tests.jsonl").read_text() == cached
    assert (out / "map.csv").read_text().splitlines() == rows
    # bad input: one line, exit code 2, nothing written
    assert main(["zwidth", "--policy", "loadcell_deltaF", "--preset", "rossa_mr",
                 "--out", str(tmp_path / "bad")]) == 2
    assert main(["zwidth", "--policy", "motor_only", "--tests", "wiggle",
                 "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()


def test_batched_zwidth_in_two_processes_gives_the_one_process_map(tmp_path):
    """--engine batched --workers 2 splits the grid into two vector envs: the same map, byte
    for byte, as one vector env."""
    args = ["zwidth", "--policy", "dills_model_based", "--preset", "dills_particle", "--nk", "3",
            "--nb", "3", "--hold", "0.25"]
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "one")]) == 0
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "two")]) == 0
    for f in ("map.csv", "summary.json"):
        assert (tmp_path / "one" / f).read_bytes() == (tmp_path / "two" / f).read_bytes(), f
