"""The independent device-rig generator (calibration/independent_device.py): its physics
claims, checked cheaply, and the workflow scored on one of its recordings by the runner
(calibration/independent.py --rig device; the full matrix is run by hand, docs/calibration.md)."""

import numpy as np
import pytest
from hapticgym.calibration import independent as ind
from hapticgym.calibration import independent_device as gen
from hapticgym.envs.presets import load_preset

PRESET = load_preset(gen.PRESET)


def _case(hidden=(), seed=0, duration=8.0):
    rng = np.random.default_rng([seed, 11])
    v = gen.draw_truth(hidden, rng, PRESET)
    cols, tr = gen.simulate(v, duration, rng, trace=True)
    return v, cols, tr


def test_generator_imports_no_simulator_physics():
    imports = [ln for ln in open(gen.__file__).read().splitlines()
               if ln.startswith(("import ", "from "))]
    assert imports
    for ln in imports:
        for mod in ("hapticgym.envs.device", "hapticgym.envs.effects", "pymunk", "excitation"):
            assert mod not in ln, ln


def test_newtons_law_and_a_coulomb_brake_with_nothing_hidden():
    v, cols, tr = _case((), seed=1)
    w, F, cap, h = tr["w"], tr["F"], tr["cap"], tr["h"]
    # every fine step obeys J dw/dt = tau_ext + tau_motor - F (implicit Euler, new values)
    lhs = v["J"] * np.diff(w) / h
    rhs = tr["tau_ext"][1:] + tr["tau_motor"][1:] - F[1:]
    assert np.max(np.abs(lhs - rhs)) < 1e-9 * v["T"]
    # sliding: the friction opposes the motion at full capacity (the 10 urad bristle is
    # crossed within a fraction of a substep)
    # steady sliding: the current unchanged and the shaft moving one way at > 0.05 rad/s for
    # 1 ms on either side (a stopping shaft loads the bristle, LuGre's presliding)
    steady = np.zeros(len(cap), bool)
    m = w > 0.05
    p = w < -0.05
    run_m = np.convolve(m, np.ones(21), "same") == 21
    run_p = np.convolve(p, np.ones(21), "same") == 21
    steady[10:-10] = cap[20:] == cap[:-20]
    slide = (run_m | run_p) & (cap > 0.02 * v["T"]) & steady
    assert slide.mean() > 0.005  # ~400 fine steps of sliding at a steady current
    err = np.abs(F[slide] - np.sign(w[slide]) * cap[slide])
    assert np.percentile(err, 99) < 5e-3 * v["T"]  # below the drawn noise (0.3-1 %)
    # the shaft sticks where the brake can hold it, within the capacity
    stuck = (np.abs(w) < 1e-4) & (cap > 0.05 * v["T"])
    assert stuck.mean() > 0.01
    assert np.percentile(np.abs(F[stuck]) / cap[stuck], 99) < 1.0 + 1e-3


def test_the_recorded_torque_is_the_applied_one_within_the_noise():
    v, cols, tr = _case((), seed=2)
    r = cols["tau_ext"] - tr["tau_ext"][::gen.FINE]
    assert abs(np.mean(r)) < 0.1 * v["noise"]
    assert 0.8 * v["noise"] < np.std(r) < 1.3 * v["noise"]


def test_backlash_carries_no_torque_inside_the_band():
    v, cols, tr = _case(("backlash",), seed=3)
    th, F, band = tr["theta"], tr["F"], tr["in_band"]
    assert np.all(F[band] == 0.0) and band.mean() > 0.01
    # each stretch inside the band ends at its other edge or back at the same one: the shaft
    # travels at most the band across it
    d = np.diff(np.concatenate([[0], band.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    travel = [abs(th[e] - th[s]) for s, e in zip(starts, ends) if e > s]
    assert max(travel) <= v["gap"] * (1 + 1e-6) + 2 * np.max(np.abs(tr["w"])) * tr["h"]
    assert max(travel) > 0.9 * v["gap"]  # some reversals cross the whole band


def test_encoder_reads_the_delayed_angle_in_counts():
    v, cols, tr = _case(("encoder_delay",), seed=4)
    q, d = v["q"], v["encoder_delay"]
    t_fine = (np.arange(len(tr["theta"])) + 1) * tr["h"]
    t = np.arange(len(cols["t"])) / gen.RATE  # the samples are taken at t_k
    true_then = np.interp(t - d, t_fine, tr["theta"])
    err = cols["theta"] - true_then
    k = t > d + 0.01
    assert np.all(np.abs(err[k]) <= q + 1e-9)
    # and not the undelayed angle: the chirp makes the difference many counts
    now = np.interp(t, t_fine, tr["theta"])
    assert np.max(np.abs(cols["theta"] - now)) > 5 * q


@pytest.mark.slow
def test_workflow_names_an_independently_hidden_damping():
    """On a device-rig recording this project's simulator did not produce, the workflow
    names the hidden viscous damping (linear plus quadratic) and at least halves the held-out
    gap (one case of the matrix in docs/calibration.md, ~10 s)."""
    row = ind.run_case(("viscous_damping",), seed=0, duration=20.0, rig="device")
    assert row["named"] == "viscous_damping", row
    assert row["gap_after"] <= 0.5 * row["gap_before"], row
