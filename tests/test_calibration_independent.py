"""The independent brake-rig generator (calibration/independent_models.py): its physics claims,
checked cheaply, and the workflow scored on its recordings by the runner
(calibration/independent.py; the full matrix behind HAPTICGYM_FULL)."""

import math

import numpy as np
import pytest
from fullrun import FULL
from hapticgym.calibration import independent as ind
from hapticgym.calibration import independent_models as gen

H = 1.0 / (gen.RATE * gen.FINE)


def _truth(hidden=(), seed=0):
    return gen.draw_truth(hidden, np.random.default_rng(seed))


def test_generator_imports_no_simulator_physics():
    src = open(gen.__file__).read()
    assert "hapticgym.envs.device" not in src and "hapticgym.envs.effects" not in src
    assert "from hapticgym.envs.presets import load_preset" in src  # start values only


def test_nothing_hidden_is_an_ideal_coulomb_brake_on_the_tanh_curve():
    v = _truth((), seed=1)
    cols, tr = gen.simulate(v, 20.0, np.random.default_rng(2), trace=True)
    w, tau, cap = tr["w"], tr["tau"], tr["cap"]
    # capacity is the tanh curve of the (undelayed, unlagged) command
    np.testing.assert_allclose(cap, v["T"] * gen.torque_level(tr["i_in"] / v["i_r"], v["c"]))
    assert abs(gen.torque_level(np.array([1.0]), v["c"])[0] - 1.0) < 1e-12
    # sliding (|w| > 0.05 rad/s): the torque opposes the motion at full capacity; the bristle
    # (10 urad) is crossed within a fraction of a substep at these speeds
    slide = (np.abs(w) > 0.05) & (cap > 0.02 * v["T"])
    assert slide.mean() > 0.5
    err = np.abs(tau[slide] - np.sign(w[slide]) * cap[slide])
    assert np.percentile(err, 99) < 1e-3 * v["T"]
    # the logged torque follows the curve within the noise where the current and the speed
    # sign have been steady for 30 ms (the 2nd-order sensor has settled)
    k = np.arange(len(cols["t"])) * gen.FINE
    s = np.sign(w[k])
    i = cols["brake_current_cmd"]
    steady = np.ones(len(k), bool)
    for lag in range(1, 31):
        steady[lag:] &= (i[lag:] == i[:-lag]) & (s[lag:] == s[:-lag])
    steady &= np.abs(w[k]) > 0.05
    pred = s * v["T"] * gen.torque_level(i / v["i_r"], v["c"])
    r = cols["tau_brake"][steady] - pred[steady]
    assert steady.sum() > 5000
    assert abs(np.mean(r)) < 0.2 * v["noise"]
    assert 0.8 * v["noise"] < np.std(r) < 1.3 * v["noise"]


def test_stiff_bristle_holds_its_torque_at_rest():
    v = _truth((), seed=3)
    n = 3000
    theta = np.concatenate([np.linspace(0.0, 0.01, 1000), np.full(n - 1000, 0.01)])
    cap = np.full(n, 0.5 * v["T"])
    cap[1500:2000] = 0.9 * v["T"]  # current up at rest: the stuck brake keeps its torque
    cap[2000:] = 0.3 * v["T"]      # current down: clipped to the new capacity
    F = gen.bristle_friction(theta, np.gradient(theta, H), cap, v)
    assert F[990] == pytest.approx(0.5 * v["T"])
    assert np.all(np.abs(F[1000:2000] - 0.5 * v["T"]) < 1e-12)
    assert np.all(np.abs(F[2000:] - 0.3 * v["T"]) < 1e-12)


def test_bouc_wen_presliding_is_gradual_and_unlike_dahl():
    v = _truth(("dahl_hysteresis",), seed=4)
    v["bw_tau1"] = 0.0  # the loop itself, without bristle damping
    d = v["bw_delta"]
    x = np.concatenate([np.linspace(0, 0.05, 5000), np.linspace(0.05, 0.05 - 10 * d, 20000)])
    cap = np.full(len(x), v["T"])
    F = gen.bristle_friction(x, np.gradient(x, H), cap, v)
    assert F[4999] == pytest.approx(v["T"], rel=1e-3)  # saturated after 0.05 rad
    back = 0.05 - x[5000:]
    Fb = F[5000:]
    # presliding: the torque needs a displacement of the order of delta to reverse
    zero_cross = back[np.flatnonzero(Fb < 0)[0]]
    assert 0.2 * d < zero_cross < 3 * d
    assert Fb[-1] == pytest.approx(-v["T"], rel=1e-2)
    # Dahl (alpha = 1, same initial slope sigma = T/delta, unloading from +T) crosses zero at
    # delta ln 2; Bouc-Wen with gamma > 0 unloads along a different curve
    assert abs(zero_cross - d * math.log(2)) > 0.02 * d


def test_backlash_gives_zero_torque_inside_the_dead_zone():
    v = _truth(("backlash",), seed=5)
    g = v["gap"]
    A = 5 * g
    n = 40000
    tt = np.arange(n) * H
    theta = A * (1 - np.cos(2 * np.pi * tt / (n * H)))  # one slow reversal at the top
    w = np.gradient(theta, H)
    cap = np.full(n, 0.6 * v["T"])
    F = gen.backlash_friction(theta, w, cap, lambda om: (0.0, 0.0), v)
    top = int(np.argmax(theta))
    back = theta[top] - theta[top:]
    Fb = F[top:]
    inside = (back > 0.1 * g) & (back < 0.9 * g)
    beyond = back > 1.1 * g
    assert F[top // 2] == pytest.approx(0.6 * v["T"], rel=1e-6)  # sliding forward
    assert inside.sum() > 50 and np.all(np.abs(Fb[inside]) < 1e-3 * v["T"])
    assert np.all(np.abs(Fb[beyond & (back < 2 * g)] + 0.6 * v["T"]) < 0.02 * v["T"])


def test_encoder_counts_and_the_exact_angle_diagnosis_share_every_draw():
    enc, v = gen.make_case(("sensor_offset",), 2, 6.0)
    ex, v2 = gen.make_case(("sensor_offset",), 2, 6.0, diagnose=("exact_angle",))
    assert v == v2
    for c in ("t", "brake_current_cmd", "tau_brake"):
        np.testing.assert_array_equal(enc[c], ex[c])
    q = v["q"]
    counts = enc["theta"] / q
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)  # whole counts
    assert np.max(np.abs(enc["theta"] - ex["theta"])) < 1.0001 * q  # floor: within a count
    assert np.ptp(ex["theta"]) > 100 * q


def test_base_model_swaps_change_only_the_torque_and_name_unknown_ones():
    base, v = gen.make_case((), 1, 6.0)
    for d in ("first_order_sensor", "stiff_bristle"):
        cols, v2 = gen.make_case((), 1, 6.0, diagnose=(d,))
        assert v == v2
        for c in ("t", "theta", "brake_current_cmd"):
            np.testing.assert_array_equal(base[c], cols[c])
        assert np.max(np.abs(cols["tau_brake"] - base["tau_brake"])) > 0.05 * v["T"]
    with pytest.raises(ValueError, match="unknown diagnosis"):
        gen.make_case((), 1, 6.0, diagnose=("second_order_brake",))


def test_fractional_delay_shifts_a_step_by_the_stated_delay():
    i_cmd = np.zeros(200)
    i_cmd[50:] = 0.2
    for d in (0.0123, 0.02571):
        y = gen.delayed_command(i_cmd, d)
        # the step's arrival time: t0 + d = integral of (1 - y/0.2) from 0
        t_arr = np.sum(1 - y / 0.2) * H
        assert t_arr == pytest.approx(0.050 + d, abs=1e-9)
        assert np.all(y[: int((0.050 + d) / H) - 1] == 0)
        assert np.all(y[int((0.050 + d) / H) + 2:] == pytest.approx(0.2))


def test_pi_coil_and_eddy_lag_track_a_step_with_a_lag():
    v = _truth(("electrical_lag",), seed=6)
    i_in = np.full(int(0.6 / H), 0.2)
    i = gen.coil_current(i_in, v)
    assert i[0] < 0.02                   # no instantaneous jump
    assert abs(i[-1] - 0.2) < 2e-3       # the PI integrator removes the steady error
    t63 = np.flatnonzero(i >= 0.632 * 0.2)[0] * H
    assert 0.003 < t63 < 0.1


def test_magnetic_hysteresis_branch_gap():
    v = _truth(("magnetic_hysteresis",), seed=7)
    x = np.concatenate([np.linspace(0, 1, 20000), np.linspace(1, 0, 20000)])
    m = gen.play_hysteresis(x, v["mh_rho"])
    lvl = v["T"] * (gen.torque_level(x, v["c"]) + v["mh_h"] * np.sin(np.pi * x) * m)
    rise = np.interp(0.5, x[:20000], lvl[:20000])
    fall = np.interp(0.5, x[20000:][::-1], lvl[20000:][::-1])
    gap = (fall - rise) / v["T"]
    assert 0.05 <= gap <= 0.10 + 1e-9
    assert lvl[0] == 0.0 and abs(lvl[-1]) < 1e-12  # branches meet at zero current


# default: an 8 s transport delay (~15 s); HAPTICGYM_FULL: every case of the runner on seed 0,
# 20 s each (the PI + eddy coil of electrical_lag alone takes ~100 s)
CASES = ([(h, 20.0) for h, _ in ind.cases(1)] if FULL else [(("transport_delay",), 8.0)])


@pytest.mark.slow
@pytest.mark.parametrize("hidden,duration", CASES, ids=lambda c: "+".join(c) or "none"
                         if isinstance(c, tuple) else f"{c:g}s")
def test_workflow_names_the_independently_hidden_effect(hidden, duration):
    """On data this project's simulator did not produce: the workflow names exactly the
    hidden set and, when something is hidden, at least halves the held-out gap."""
    row = ind.run_case(hidden, seed=0, duration=duration)
    assert row["named"] == ("+".join(hidden) or "none") or (
        set(row["named"].split("+")) == set(hidden)), row
    if hidden:
        assert row["gap_after"] <= 0.5 * row["gap_before"], row
