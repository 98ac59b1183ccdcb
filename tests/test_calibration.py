"""Calibration workflow: data validation, the CLI, and the proof on simulated data with
hidden effects.

The proof (marked slow) runs short recordings (8 s, one seed) by default on a representative
subset: a current hysteresis and a dead band on the brake rig, nothing hidden, one two-effect
case (a coil lag and a sensor offset) and a friction on the device rig; the independent
generator's test adds a transport delay (viscous damping and Dahl hysteresis: full run only). With ``HAPTICGYM_FULL=1`` the
same tests run 20 s recordings over 10 seeds, every effect on both rigs, three pairs and the
four 20 s device-rig hard cases, and check the >= 90 % detection rates (the published matrix
comes from ``python -m hapticgym.calibration.confusion``).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from fullrun import FULL
from hapticgym.agents.cli import main as cli_main
from hapticgym.calibration.confusion import correct, run_case
from hapticgym.calibration.data import COLUMNS, from_arrays, load_csv, write_csv
from hapticgym.calibration.rigs import BrakeRigModel, dequantize
from hapticgym.calibration.workflow import LIBRARY, UNOBSERVABLE
from hapticgym.envs.device.brake import Brake, BrakeParams
from hapticgym.envs.presets import load_preset
from hapticgym.envs.validation import ConfigError

SHORT = 8.0  # s of recording in the default proof


# ------------------------------------------------------------------ data format
def _brake_csv(path, n=1000, **override):
    t = np.arange(n) * 1e-3
    cols = {"t": t, "theta": np.sin(t), "brake_current_cmd": np.full(n, 0.1),
            "tau_brake": np.full(n, 0.01)}
    cols.update(override)
    names = list(cols)
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        fh.writelines(",".join(repr(float(x)) for x in row) + "\n" for row in zip(*(cols[c] for c in names)))
    return path


def test_csv_round_trip(tmp_path):
    p = _brake_csv(tmp_path / "a.csv", extra=np.ones(1000))
    rec = load_csv(p, "brake")
    assert rec.n == 1000 and abs(rec.dt - 1e-3) < 1e-12
    write_csv(tmp_path / "b.csv", rec)
    back = load_csv(tmp_path / "b.csv", "brake")
    for c in COLUMNS["brake"]:
        np.testing.assert_allclose(back[c], rec[c], rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("case, needle", [
    ("missing", "missing column 'tau_brake'"),
    ("nan", "row 12: column 'theta' is NaN"),
    ("time", "row 7: time t does not increase"),
    ("few", "too few samples"),
    ("binary", "not a CSV"),
    ("text", "row 4: column 'tau_brake': not a number"),
])
def test_bad_data_exit_2_one_line_nothing_written(tmp_path, capsys, case, needle):
    p = tmp_path / "bad.csv"
    n = 1000
    if case == "missing":
        t = np.arange(n) * 1e-3
        p.write_text("t,theta,brake_current_cmd\n" + "".join(f"{x},0,0\n" for x in t))
    elif case == "nan":
        th = np.zeros(n)
        th[10] = np.nan
        _brake_csv(p, theta=th)
    elif case == "time":
        t = np.arange(n) * 1e-3
        t[5] = t[4]
        _brake_csv(p, t=t)
    elif case == "few":
        _brake_csv(p, n=50)
    elif case == "binary":
        p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00")
    elif case == "text":
        _brake_csv(p)
        lines = p.read_text().splitlines()
        lines[3] = ",".join(lines[3].split(",")[:3] + ["abc"])
        p.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    rc = cli_main(["calibrate", "--data", str(p), "--rig", "brake", "--preset",
                   "rossa_loadcell", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_unknown_effect_and_unobservable_candidate(tmp_path):
    rec = from_arrays("device", t=np.arange(1000) * 1e-3, tau_ext=np.zeros(1000),
                      motor_cmd=np.zeros(1000), brake_current_cmd=np.zeros(1000),
                      theta=np.zeros(1000))
    from hapticgym.calibration.workflow import Calibration
    p = load_preset("rossa_loadcell")
    with pytest.raises(ConfigError, match="unknown effect 'stickiness'"):
        Calibration(rec, p, base_effects=["stickiness"])
    with pytest.raises(ConfigError, match="does not show in device-rig data"):
        Calibration(rec, p, candidates=["sensor_offset"])


# ------------------------------------------------------------------ physics reuse
def test_command_current_is_the_delay_queue_of_command():
    """Brake.command(torque) == command_current(current_for_torque(torque)), delay included."""
    p = BrakeParams(transport_delay=0.003, effects=("transport_delay",))
    a, b = Brake(p, 1e-3), Brake(p, 1e-3)
    seq = [0.0, 0.05, 0.11, 0.02, 0.07, 0.0, 0.09]
    got_a, got_b = [], []
    for x in seq:
        a.command(x)
        b.command_current(b.current_for_torque(x))
        got_a.append(a.current_cmd)
        got_b.append(b.current_cmd)
    assert got_a == got_b
    # three ticks late: tick k carries the command of tick k - 3
    assert got_a[:4] == [0.0] * 4
    assert got_a[4] == pytest.approx(a.current_for_torque(seq[1]))


def test_ideal_coulomb_base_model_opposes_motion_and_holds_when_stuck():
    """No effect on: |tau| = quasi-static level of the current, sign opposing the motion, last
    value (clipped to capacity) held while the shaft is at rest."""
    n = 3000
    t = np.arange(n) * 1e-3
    w = np.where(t < 1.0, 1.0, np.where(t < 2.0, 0.0, -1.0))
    theta = np.concatenate([[0.0], np.cumsum(w[:-1]) * 1e-3])
    i = np.where((t > 1.3) & (t < 2.0), 0.1, 0.2)  # current lowered while stuck
    rec = from_arrays("brake", t=t, theta=theta, brake_current_cmd=i, tau_brake=np.zeros(n))
    p = load_preset("rossa_loadcell")
    m = BrakeRigModel(p, rec)
    y = m.simulate((), {"brake.rated_torque": 0.1, "brake.qs_a1": 1.0, "brake.qs_a2": 0.0})
    x = i / m.rated_current
    level = 0.1 * x
    assert np.allclose(y[100:950], level[100:950])          # sliding +: +level
    assert np.allclose(y[1050:1250], y[1000])               # stuck: held
    assert np.allclose(y[1400:1950], 0.1 * 0.1 / m.rated_current)  # clipped to the capacity
    assert np.allclose(y[2100:], -level[2100:])             # sliding -: -level


def test_hold_with_backlash_needs_the_edge_the_shaft_bears_on():
    """Brake.hold on a shaft at rest with a 10 mrad dead band: pushed towards the edge it
    arrived at, the brake holds (and the band is placed there); pushed back, or having last
    moved against the push, it transmits nothing, even where the angle tolerance would place
    the shaft at the resisting edge (it has left that edge: an edge only pushes outwards)."""
    p = BrakeParams(rated_torque=0.1, backlash=0.01, effects=("backlash",))
    b = Brake(p, 1e-3)
    b.reset()
    b.set_angle(0.0)
    b.prescribed_torque(0.006, 1e-3)   # moved +6 mrad: bears on the + edge, band at +1 mrad
    assert b.hold(0.006, 0.05, tol=0.0, arrived=1.0) == 0.05
    assert b.hold(0.006, -0.05, tol=0.0, arrived=1.0) == 0.0
    # 0.5 mrad back from the + edge, inside the band: a -0.5 mrad angle error would put it at
    # the - edge with a 1.5 mrad tolerance, but it last moved + (away from the - edge)
    b.theta_b = 0.0065 - 0.005
    assert b.hold(0.0055 - 0.0095, -0.05, tol=0.0015, arrived=0.0) == -0.05  # geometry alone
    b.theta_b = 0.0065 - 0.005
    assert b.hold(0.0055 - 0.0095, -0.05, tol=0.0015, arrived=1.0) == 0.0
    assert b.theta_b == pytest.approx(0.0015)  # the band was not moved


def test_dequantize_holds_a_short_stop_inside_one_count():
    """A shaft at 0.24 rad/s that stops for 14 ms at a dead-band edge and then creeps away at
    half the speed stays 18 ms inside one count: 4.5 times the interval before, 3 times the one
    after. The stop is held flat (a rest), not smeared into a slow ramp through the count."""
    dt, q = 1e-3, 2 * np.pi / 8192
    t = np.arange(200) * dt
    v = np.where(t < 0.1, 0.24, np.where(t < 0.114, 0.0, 0.12))
    true = 0.3 * q + np.concatenate([[0.0], np.cumsum(v[:-1]) * dt])
    meas = np.floor(true / q) * q + 0.5 * q
    est = dequantize(meas, dt)
    rest = est[102:110]
    assert np.ptp(rest) == 0.0                       # flat during the stop
    assert np.max(np.abs(est - true)) <= q


def test_dequantize_dates_a_crisp_reversal_within_a_count_period():
    dt, v, q = 1e-3, 0.3, 2 * np.pi / 8192
    t = np.arange(400) * dt
    true = v * np.minimum(t, 0.2) - v * np.maximum(t - 0.2, 0)
    meas = np.round(true / q) * q
    est = dequantize(meas, dt)
    k_true = 200
    k_est = int(np.argmax(est))
    assert abs(k_est - k_true) <= int(np.ceil(q / v / dt)) + 1
    assert np.max(np.abs(est - true)) <= q


def test_dequantize_keeps_a_smooth_turn_a_turn():
    """A parabolic turn whose peak lies just below the next count stays 4.4x longer in its top
    count than in the one before (the bound is 2/(sqrt 2 - 1) = 4.8): it is a reversal, dated
    at the plateau's middle, not a stop held flat until the shaft moves again."""
    dt, q, a = 1e-3, 2 * np.pi / 4096, 2.0  # s, rad, rad/s^2
    t = np.arange(600) * dt
    t0 = 0.3
    true = (0.9 * q) - 0.5 * a * (t - t0) ** 2  # peak 0.9 counts above the count at 0
    meas = np.floor(true / q) * q + 0.5 * q
    top = np.flatnonzero(meas == meas.max())
    below = np.flatnonzero(meas == meas.max() - q)
    before = below[below < top[0]]
    assert 4.0 < len(top) / (top[0] - before[0]) < 4.8  # the case the rule is for
    est = dequantize(meas, dt)
    k0 = round(t0 / dt)
    assert abs(int(np.argmax(est)) - k0) <= 1
    assert est[k0] > est[k0 - 15] and est[k0] > est[k0 + 15]  # a turn, not a flat rest


def test_dequantize_dates_an_asymmetric_turn_by_its_neighbouring_counts():
    """A turn that decelerates at 1 rad/s^2 and leaves at 4 rad/s^2 spends twice as long in its
    top count before the apex as after it; the neighbouring count intervals scale alike, so
    the apex is found within 3 ms (the plateau's middle would be 14 ms early)."""
    dt, q = 1e-3, 2 * np.pi / 2000
    t = np.arange(700) * dt
    t0, a1, a2 = 0.35, 1.0, 4.0
    peak = 10.5 * q  # the apex half a count into the top count
    true = peak - 0.5 * np.where(t < t0, a1, a2) * (t - t0) ** 2
    meas = np.floor(true / q) * q + 0.5 * q
    est = dequantize(meas, dt)
    top = np.flatnonzero(meas == meas.max())
    middle = 0.5 * (top[0] + top[-1]) * dt
    assert abs(middle - t0) > 0.010  # the case the rule is for
    assert abs(int(np.argmax(est)) * dt - t0) <= 0.003
    assert np.max(np.abs(est - true)) <= q


def test_dequantize_reads_no_asymmetry_from_sampling_jitter():
    """On a 65 536-count encoder a symmetric turn's neighbouring counts last a few samples and
    differ by one with the turn's phase in the sample; dated by their raw ratio, the reversal
    moved a sample early or late. With the difference shrunk by one sample the turn is dated at
    the plateau's middle for every phase (20 phases, 3 accelerations, 3 depths)."""
    dt, q = 1e-3, 2 * np.pi / 65536
    t = np.arange(400) * dt
    for a in (2.0, 5.0, 10.0):
        for depth in (0.1, 0.3, 0.5):
            for phase in np.linspace(0.0, 1.0, 20, endpoint=False):
                true = (20 + depth) * q - 0.5 * a * (t - 0.2 - phase * dt) ** 2
                meas = np.floor(true / q) * q + 0.5 * q
                est = dequantize(meas, dt)[150:250]
                middle = dequantize(meas, dt, kinematic=False)[150:250]
                assert np.max(np.abs(est - middle)) < 1e-9 * q, (a, depth, phase)


def test_dequantize_ends_a_braked_stop_when_the_kinematics_say():
    """A shaft braked at a constant 2 rad/s^2 comes to rest half a count past its last count,
    40 ms after it; the rest (held flat) starts within 5 ms of the true stop, and the start
    from rest that mirrors it within 5 ms of the true start (half an interval, the rule for an
    abrupt stop, would put both 25 ms off)."""
    dt, q, a = 1e-3, 2 * np.pi / 2000, 2.0
    t = np.arange(800) * dt
    t_stop, t_go = 0.3, 0.5
    x_stop = 20.5 * q
    true = np.where(t < t_stop, x_stop - 0.5 * a * (t - t_stop) ** 2,
                    np.where(t < t_go, x_stop, x_stop + 0.5 * a * (t - t_go) ** 2))
    meas = np.floor(true / q) * q + 0.5 * q
    est = dequantize(meas, dt)
    flat = np.flatnonzero(np.abs(np.diff(est)) < 1e-12)
    flat = flat[(flat > 200) & (flat < 600)]
    last_count = np.flatnonzero(np.diff(meas[:300]))[-1] * dt
    assert t_stop - last_count > 0.035  # the case the rule is for
    assert abs(flat[0] * dt - t_stop) <= 0.005
    assert abs((flat[-1] + 1) * dt - t_go) <= 0.005
    assert np.max(np.abs(est - true)) <= q


# ------------------------------------------------------------------ the proof
SEEDS = range(10) if FULL else range(1)
DURATION = 20.0 if FULL else SHORT
DEVICE_LIB = [e for e in LIBRARY if e not in UNOBSERVABLE["device"]]


def _proof(rig: str, hidden: tuple, seeds=SEEDS, duration: float = DURATION) -> None:
    """The workflow names exactly the hidden set in >= 90 % of the seeds; the held-out gap
    after is at most half the gap before and close to the floor (within 20 % of the true
    model's own held-out gap through the fitting path: noise plus what encoder quantisation
    leaves) in >= 90 % of them."""
    rows = [run_case(rig, hidden, s, duration) for s in seeds]
    ok = [correct(r) for r in rows]
    assert np.mean(ok) >= 0.9, [(r["seed"], r["named"]) for r in rows]
    good = []
    for r in rows:
        halved = not hidden or r["gap_after"] <= 0.5 * r["gap_before"]
        close = r["gap_after"] <= 1.2 * r["oracle_gap"] + 0.1 * r["noise_floor"]
        good.append(halved and close)
    assert np.mean(good) >= 0.9, rows


# default: a current hysteresis and a dead band (electrical_lag and sensor_offset are the pair
# below, coulomb_drag the device-rig case, transport_delay the independent generator's case);
# every effect under HAPTICGYM_FULL
BRAKE_EFFECTS = [
    e if e != "encoder_backlash" else pytest.param(e, marks=pytest.mark.xfail(
        strict=True, reason="named, but the gap stays above the floor: shaft motion inside an "
        "encoder dead band (the excitation's small reversals) does not show in the angle, and "
        "the fitted band comes out far too small (seed 0: 1.5 mrad for 12.3 mrad; gap after "
        "0.28 against the true model's 0.19)"))
    for e in LIBRARY if e not in UNOBSERVABLE["brake"]] if FULL else [
    "magnetic_hysteresis", "backlash"]


@pytest.mark.slow
@pytest.mark.parametrize("effect", BRAKE_EFFECTS)
def test_brake_rig_names_the_hidden_effect(effect):
    _proof("brake", (effect,))


@pytest.mark.slow
def test_brake_rig_nothing_hidden_reports_none():
    _proof("brake", (), seeds=range(10) if FULL else range(1, 2))


@pytest.mark.slow
@pytest.mark.parametrize("pair", [("electrical_lag", "sensor_offset")]
                         + ([("coulomb_drag", "dahl_hysteresis"), ("viscous_damping", "backlash")]
                            if FULL else []))
def test_brake_rig_two_hidden_effects_found_in_turn(pair):
    _proof("brake", pair)


@pytest.mark.slow
@pytest.mark.parametrize("effect", DEVICE_LIB if FULL else ["coulomb_drag"])
def test_device_rig_names_the_hidden_effect(effect):
    _proof("device", (effect,))


@pytest.mark.slow
@pytest.mark.skipif(not FULL, reason="20 s device-rig recordings, 2-3 min each: HAPTICGYM_FULL")
@pytest.mark.parametrize("hidden, seed", [
    (("backlash",), 1),
    (("magnetic_hysteresis", "transport_delay"), 3),
    (("magnetic_hysteresis", "transport_delay"), 2),
    (("magnetic_hysteresis", "transport_delay"), 1),
    (("viscous_damping", "backlash"), 3)])
def test_device_rig_hard_cases(hidden, seed):
    """Five 20 s device-rig cases of the published matrix (2-3 min each: under
    HAPTICGYM_FULL only). Backlash seed 1 (dills, 3.2 mrad)
    was named Dahl while every reversal of the excitation crossed the dead band fast, inside
    the inverse dynamics' 20 ms smoothing; the slow triangles at low current make the
    torque-free traversal visible. Hysteresis + delay seed 3 was named nothing: the Wald t of
    the hysteresis size, inflated by its correlated shape parameter, fell under 5; the size of
    an effect with a shape parameter is now tested by the likelihood ratio. Viscous + backlash
    seed 3 (dills, 2.0 mrad) was named Dahl in place of backlash: the backlash search, on a
    flat stretch of the training SSE, drifted to its upper end, where on held-out data holds
    at the dead-band edge already fail; ties now go to the smaller value. Hysteresis + delay
    seed 2 (5 ms) was named hysteresis + electrical_lag: the delay's trial fit stopped a tick
    short (4 ms, held-out gap 0.0048) and a coil with an eddy lag (0.0047) beat it; candidates
    that pass together are now compared at their converged fits (the delay: 0.0038).
    Hysteresis + delay seed 1 was named Dahl + delay: alone, Dahl fits better (it absorbs the
    delay too), and beside the delay hysteresis no longer passed as an addition; the swap of
    an early choice for a contender (:meth:`Calibration.swap`) now names it."""
    _proof("device", hidden, seeds=[seed], duration=20.0)


@pytest.mark.slow
@pytest.mark.parametrize("hidden, stand_in, expect_removed", [
    (("coulomb_drag",), "electrical_lag", ["electrical_lag"]),
    (("coulomb_drag", "dahl_hysteresis"), "dahl_hysteresis", []),
])
def test_backward_elimination_removes_a_stand_in_and_keeps_real_effects(hidden, stand_in,
                                                                       expect_removed):
    """:meth:`Calibration.prune`: an effect found first that the data do not need once the
    next one is in (here forced: a coil lag fitted before a drag that is really there) is
    removed; two real effects found in turn are both kept."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.fit import EFFECT_PARAMS
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", hidden, 0, SHORT)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    cur = cal.converge(cal.fit_base())
    found = []
    for e in (stand_in,) + tuple(h for h in hidden if h != stand_in):
        new = list(EFFECT_PARAMS[e])
        cur = cal.converge(cal.fitter.fit(set(cur.effects) | {e}, cur.values,
                                          list(cur.free) + new, new))
        found.append(e)
    pruned, removed = cal.prune(cur, found)
    assert [s["effect"] for s in removed] == expect_removed
    assert set(hidden) <= set(pruned.effects)
    assert not set(expect_removed) & set(pruned.effects)
    # dropping a stand-in costs (almost) nothing on held-out data
    assert cal.gap(pruned) <= 1.05 * cal.gap(cur)


@pytest.mark.slow
def test_swap_replaces_an_early_choice_that_absorbed_a_later_effect():
    """:meth:`Calibration.swap`: hysteresis behind a transport delay on the device rig (dills,
    seed 1). Alone, Dahl fits the recording better than magnetic hysteresis (its lag also
    absorbs the delay), so forward selection takes Dahl first and the delay second; with the
    delay in, hysteresis in Dahl's place fits to within 25 % of the true model's gap. On the
    true model itself no swap passes."""
    from hapticgym.calibration.confusion import make_case, oracle_gap
    from hapticgym.calibration.fit import EFFECT_PARAMS
    from hapticgym.calibration.workflow import Calibration

    hidden = ("magnetic_hysteresis", "transport_delay")
    rec, preset, base, vals, gen = make_case("device", hidden, 1, SHORT)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    base_fit = cal.converge(cal.fit_base())

    def fitted(effects):
        cur = base_fit
        for e in effects:
            new = list(EFFECT_PARAMS[e])
            cur = cal.converge(cal.fitter.fit(set(cur.effects) | {e}, cur.values,
                                              list(cur.free) + new, new))
        return cur

    floor = oracle_gap(cal, gen, tuple(base) + hidden, vals)
    stand_in = fitted(("dahl_hysteresis", "transport_delay"))
    assert cal.gap(stand_in) > 1.5 * floor
    sw = cal.swap(stand_in, ["dahl_hysteresis", "transport_delay"],
                  ["magnetic_hysteresis", "electrical_lag"], set())
    assert sw is not None
    swapped, step = sw
    assert (step["effect"], step["replaces"]) == ("magnetic_hysteresis", "dahl_hysteresis")
    assert set(hidden) <= set(swapped.effects) and "dahl_hysteresis" not in swapped.effects
    assert cal.gap(swapped) <= 1.25 * floor
    assert cal.swap(fitted(hidden), list(hidden), ["dahl_hysteresis", "electrical_lag"],
                    set()) is None


# ------------------------------------------------------------------ the command
@pytest.mark.slow  # a calibration run
def test_cli_excitation_then_calibrate_writes_the_report(tmp_path):
    csv_path = tmp_path / "rig.csv"
    r = subprocess.run([sys.executable, "-m", "hapticgym.agents", "excitation", "--duration",
                        "6", "--simulate", "--effects",
                        "torque_saturation,sensor_lowpass,sensor_offset",
                        "--out", str(csv_path), "--seed", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "cal"
    r = subprocess.run([sys.executable, "-m", "hapticgym.agents", "calibrate", "--data",
                        str(csv_path), "--rig", "brake", "--preset", "rossa_loadcell",
                        "--base-effects", "torque_saturation,sensor_lowpass", "--candidates",
                        "coulomb_drag,sensor_offset", "--out", str(out), "--workers", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "sensor_offset" in r.stdout
    rep = json.loads((out / "report.json").read_text())
    for key in ("missing_effects", "parameters", "gap_before", "gap_after", "regions"):
        assert key in rep
    assert rep["missing_effects"] == ["sensor_offset"]
    # the preset's pretension is 0.004 N·m (configs/devices/rossa_loadcell.yaml)
    assert abs(rep["parameters"]["sensors.torque_sensor_offset"] - 0.004) < 0.001
    assert rep["gap_after"] < 0.7 * rep["gap_before"]  # halving: the proof tests above
    assert (out / "report.md").read_text().startswith("# Calibration report")
    for png in ("fit_before_after.png", "residual.png"):
        assert (out / png).stat().st_size > 1000


# ------------------------------------------------------------------ nested refits
def test_dahl_behind_backlash_is_nested_at_zero_band_and_unloads_elastically():
    """A Dahl brake behind a dead band: a reversal first unloads the presliding strain along
    the Dahl curve (the massless rotor follows the shaft back), then crosses the band
    torque-free. At a vanishing band this is the Dahl brake without backlash (no jump of the
    torque to zero at every reversal, which made the backlash candidate lose to the model it
    extends)."""
    import dataclasses

    p0 = load_preset("rossa_loadcell").brake

    def run(bl, alpha):
        p = dataclasses.replace(p0, effects=("dahl_hysteresis", "backlash"), backlash=bl,
                                dahl_stiffness=5.0, dahl_alpha=alpha)
        b = Brake(p, 1e-3)
        b.reset()
        b.set_angle(0.0)
        b.command_current(0.5 * p.rated_current)
        b.update_electrical(1e-3)
        th = 0.05 * np.sin(np.linspace(0.0, 4 * np.pi, 2000))
        return np.array([b.prescribed_torque(x, 1e-3) for x in th]), b

    for alpha in (0.5, 1.0, 2.0):
        r0, _ = run(0.0, alpha)
        r1, _ = run(1e-7, alpha)
        assert np.max(np.abs(r1 - r0)) < 1e-4 * np.max(np.abs(r0))
    # a reversal from full load unloads gradually: no sample jumps to zero at the turn
    r, b = run(0.01, 1.0)
    assert np.max(np.abs(np.diff(r))) < 0.05 * np.max(np.abs(r))
    # and somewhere in the middle of the band the brake carries nothing
    assert np.any(r == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("rig", ["brake", "device"])
def test_every_candidate_fit_is_nested_and_never_loses(rig):
    """Every library candidate is fitted from the current model (its new parameter at the value
    that reproduces it) and ends with a training SSE no higher than that model's; switching an
    additive effect on at a tiny size changes the SSE by almost nothing (the candidate really
    contains the current model), so the guard is not what keeps the fit from losing."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.fit import EFFECT_PARAMS, null_value
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case(rig, ("dahl_hysteresis", "backlash"), 0, 4.0)
    base = tuple(base) + ("dahl_hysteresis",)  # backlash behind a Dahl brake: the hard case
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    cur = cal.fit_base()
    f = cal.fitter
    for c in cal.candidates:
        if c in cur.effects:
            continue
        eff = set(cur.effects) | {c}
        new = cal.effect_keys(c, eff)
        assert new[:len(EFFECT_PARAMS[c])] == list(EFFECT_PARAMS[c]), c
        at_null = {**cur.values, **{k: null_value(k, f.spec(k)) for k in new}}
        if new and all(null_value(k, f.spec(k)) == 0.0 for k in new[:1]):
            tiny = {**at_null, new[0]: 1e-9 * max(f.spec(new[0]).scale, 1e-3)}
            if f.spec(new[0]).ticks:
                tiny = at_null
            assert f.sse(eff, tiny) <= cur.sse_train * (1 + 1e-3), c
        fit = f.fit(eff, cur.values, list(cur.free) + new, new, ref=cur)
        assert fit.sse_train <= cur.sse_train * (1 + 1e-12), c
        if not fit.null:  # a fitted point: its SSE is what the simulation gives there
            assert f.sse(eff, fit.values) == pytest.approx(fit.sse_train, rel=1e-9), c


# ------------------------------------------------------------------ separability
def _segments_of(theta, i_cmd, dt=1e-3, cpr=8192):
    from hapticgym.calibration.separability import segments

    q = 2 * np.pi / cpr
    th = dequantize(np.round(theta / q) * q, dt)
    from hapticgym.calibration.rigs import smooth_velocity

    return segments(th, smooth_velocity(th, dt), i_cmd, dt, q)


def test_separability_verdicts_follow_the_segments_the_recording_has():
    """The shipped excitation has every separating segment; a one-sided constant-speed run at a
    constant current has none, and each pair says what to record; a recording with only
    current steps of one size, up, is told to record steps of several sizes up and down."""
    from hapticgym.calibration.excitation import brake_excitation
    from hapticgym.calibration.separability import not_separable, verdict_table, verdicts
    from hapticgym.calibration.workflow import HARD_PAIRS

    t, th, i = brake_excitation(20.0)
    good = verdicts(_segments_of(th, i), HARD_PAIRS, "brake")
    assert all(v["separable"] for v in good), [v["verdict"] for v in good]
    t = np.arange(8000) * 1e-3
    poor = verdicts(_segments_of(0.5 * t, np.full(len(t), 0.2)), HARD_PAIRS, "brake")
    assert not any(v["separable"] for v in poor)
    assert all(v["verdict"].startswith("not separable: record ") for v in poor)
    steps = np.where(t % 2.0 < 1.0, 0.1, 0.1)
    steps[t > 4.0] = 0.2  # a single step up
    v = {tuple(x["pair"]): x for x in verdicts(_segments_of(0.5 * t, steps), HARD_PAIRS, "brake")}
    assert not v[("electrical_lag", "transport_delay")]["separable"]
    assert "several sizes" in v[("electrical_lag", "transport_delay")]["verdict"]
    # the shipped excitation on a fine encoder (dills_particle's 609 485 counts/rev): its
    # reversals of a few mrad are small, within a dead band's size, though thousands of counts
    fine = verdicts(_segments_of(th, i, cpr=609485), HARD_PAIRS, "brake")
    assert all(v["separable"] for v in fine), [v["verdict"] for v in fine]
    # current levels held 1.2 s, two reached from below and two from above, tell magnetic
    # hysteresis (its branch stays) from a coil lag (settled): with only rising steps they do not
    lv = np.repeat([0.1, 0.5, 0.3, 0.4, 0.2, 0.45], 1200)
    key = ("magnetic_hysteresis", "electrical_lag")
    both = {tuple(x["pair"]): x for x in verdicts(_segments_of(0.5 * t[:lv.size], lv),
                                                    HARD_PAIRS, "brake")}
    rising = np.repeat([0.1, 0.2, 0.3, 0.4, 0.45, 0.5], 1200)
    up = {tuple(x["pair"]): x for x in verdicts(_segments_of(0.5 * t[:lv.size], rising),
                                                  HARD_PAIRS, "brake")}
    assert both[key]["separable"] and not up[key]["separable"]
    # a matrix counts, per pair, the recordings that separate it and says what the others lack
    rows = [{"not_separable": not_separable(good)}, {"not_separable": not_separable(poor)}]
    assert rows[0]["not_separable"] == ""
    table = verdict_table(rows, HARD_PAIRS, "brake").splitlines()
    assert len(table) == 2 + len(HARD_PAIRS)
    assert all("| 1/2 | " in line and "—" not in line for line in table[2:])
    assert "| magnetic_hysteresis vs electrical_lag | 1/2 | a slow current triangle" in table[7]


# ------------------------------------------------------------------ calibrated preset
@pytest.mark.slow  # a calibration run
def test_written_preset_replays_the_recording_to_the_reported_gap(tmp_path):
    """The calibrated preset (``--write-preset``) loads by path, in ``gym.make`` too, and the
    recording's inputs replayed through the simulator's own parts on it reproduce the report's
    held-out gap within 10 %."""
    import gymnasium as gym
    import hapticgym.envs  # noqa: F401  (registers the env ids)
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.preset_out import write_preset
    from hapticgym.calibration.rigs import simulate_brake_rig
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", ("coulomb_drag",), 0, 6.0)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    rep = cal.run()
    assert rep["missing_effects"] == ["coulomb_drag"]
    path = write_preset(tmp_path / "cal.yaml", cal, rep)
    text = path.read_text()
    assert "fitted (calibrated on" in text
    p = load_preset(path)
    assert "coulomb_drag" in p.effects
    assert p.brake.drag_torque == pytest.approx(rep["parameters"]["brake.drag_torque"],
                                                rel=1e-5)
    import dataclasses

    rig = dataclasses.replace(p, sensors=dataclasses.replace(
        p.sensors, torque_sensor="brake_torque", torque_sensor_noise=0.0))
    m = cal.model
    y = simulate_brake_rig(rig, m.theta.tolist(), m.omega.tolist(), m.i_cmd.tolist(), m.dt)
    r = (y - m.measured)[cal.ho]
    gap = float(np.sqrt(np.mean(r * r)) / cal.norm_ho)
    assert abs(gap - rep["gap_after"]) <= 0.1 * rep["gap_after"], (gap, rep["gap_after"])
    env = gym.make("hapticgym/HybridWall-v0", preset=str(path))
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


# ------------------------------------------------------------------ sensor placements
def _sensors(**kw):
    import dataclasses

    from hapticgym.envs.device.sensors import Sensors

    p = load_preset("rossa_loadcell")
    eff = [e for e, k in (("encoder_delay", "encoder_delay"),
                          ("encoder_backlash", "encoder_backlash"),
                          ("torque_sensor_delay", "torque_sensor_delay"),
                          ("external_torque_offset", "user_torque_offset")) if k in kw]
    sp = dataclasses.replace(p.sensors, counts_per_rev=0, torque_sensor="brake_torque",
                             torque_sensor_noise=0.0, user_torque_sensor=True,
                             effects=tuple(eff), **kw)
    s = Sensors(sp, 1e-3)
    s.reset(0.0, np.random.default_rng(0))
    return s


def test_sensor_placements_delay_play_and_offset_the_readings():
    """``encoder_delay`` delays the angle, ``encoder_backlash`` is a play between the shaft and
    the encoder, ``torque_sensor_delay`` delays the torque channels (not the angle) and
    ``external_torque_offset`` offsets the external-torque transducer."""
    th = 0.01 * np.sin(np.linspace(0, 6 * np.pi, 600))
    s = _sensors(encoder_delay=0.005)
    out = []
    for x in th:
        s.measure(x, 0.0, 0.0)
        out.append(s.theta)
    np.testing.assert_allclose(out[5:], th[:-5])
    s = _sensors(encoder_backlash=0.004)
    out = []
    for x in th:
        s.measure(x, 0.0, 0.0)
        out.append(s.theta)
    out = np.array(out)
    assert np.max(np.abs(out - th)) <= 0.002 + 1e-12
    assert np.ptp(out) == pytest.approx(np.ptp(th) - 0.004, abs=1e-9)
    k = int(np.argmax(th[:150]))  # at the first turn the encoder stands still a while
    assert np.all(out[k:k + 5] == out[k])
    s = _sensors(torque_sensor_delay=0.003, user_torque_offset=0.01)
    bt, ut, ang = [], [], []
    for i in range(20):
        s.measure(0.001 * i, 1.0 if i >= 10 else 0.0, 2.0 if i >= 10 else 0.0)
        bt.append(s.brake_torque), ut.append(s.user_torque), ang.append(s.theta)
    assert bt[12] == 0.0 and bt[13] > 0.5
    assert ut[12] == pytest.approx(0.01) and ut[13] == pytest.approx(2.01)
    np.testing.assert_allclose(ang, 0.001 * np.arange(20))


def test_shaft_from_encoder_undoes_the_play():
    from hapticgym.calibration.rigs import shaft_from_encoder
    from hapticgym.envs.device.sensors import play

    t = np.arange(4000) * 1e-3
    th = 0.03 * np.sin(2 * np.pi * 0.5 * t) + 0.01 * np.sin(2 * np.pi * 1.7 * t)
    enc, f = [], 0.0
    for x in th:
        f = play(x, f, 0.006)
        enc.append(f)
    rec = shaft_from_encoder(np.array(enc), 0.006)
    err = np.abs(rec - th)[200:]
    assert np.median(err) < 1e-6  # exact while the encoder moves
    assert np.max(err) < 0.006  # within the band while it stands still


# ------------------------------------------------------------------ structural misfit
def test_structural_misfit_names_bounds_hit_and_is_said_first():
    """A fit with a shape parameter on its bound (here Dahl alpha at its lower bound) is
    reported as a misfit with that bound; a size at zero is not a bound hit (the effect is
    absent); the summary starts with the statement."""
    from hapticgym.calibration import report
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.fit import Fit, param_spec
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", (), 0, 4.0)
    cal = Calibration(rec, preset, base_effects=("dahl_hysteresis", "coulomb_drag"), workers=1,
                      progress=False)
    lo = param_spec("brake.dahl_alpha", cal.scales).lo
    fit = Fit(("coulomb_drag", "dahl_hysteresis"),
              {"brake.dahl_alpha": lo, "brake.drag_torque": 0.0, "brake.dahl_stiffness": 5.0},
              ("brake.dahl_alpha", "brake.drag_torque", "brake.dahl_stiffness"),
              np.zeros(rec.n), 0.0, 1)
    hits = cal.bounds_hit(fit)
    assert [h["parameter"] for h in hits] == ["brake.dahl_alpha"]
    assert hits[0]["bound"] == "lower"
    rep = {"structural": {"misfit": True, "gap_over_floor": 5.2, "ratio_limit": 2.0,
                          "regimes": [{"regime": "reversal", "excess": 3.1}],
                          "bounds_hit": hits, "bounds_hit_base": []},
           "missing_effects": [], "rig": "brake", "preset": "p", "samples": 1, "gap_before": 0.1,
           "gap_after": 0.1, "noise_floor": 0.02, "regions": {"blamed": "reversal"}, "steps": []}
    text = report.summary(rep)
    assert text.startswith("STRUCTURAL MISFIT: the final model stays at 5.2x the noise floor")
    assert "reversal (excess 3.1)" in text and "brake.dahl_alpha" in text
    rep["structural"]["misfit"] = False
    assert not report.summary(rep).startswith("STRUCTURAL")


# ------------------------------------------------------------------ generalised base forms
def test_coil_saturation_candidate_is_nested_in_the_base_model():
    """The generalised quasi-static form (a saturating flux, tanh(k x)/tanh(k)) contains the
    model it extends: at k = 0 the rig model's prediction is the base model's bit for bit, and
    at a tiny k it moves by a negligible amount."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.rigs import preset_values

    rec, preset, base, _, _ = make_case("brake", (), 0, 2.0)
    m = BrakeRigModel(preset, rec)
    v = preset_values(preset)
    y0 = m.simulate(base, v)
    eff = tuple(base) + ("coil_saturation",)
    assert np.array_equal(m.simulate(eff, {**v, "brake.coil_saturation": 0.0}), y0)
    y1 = m.simulate(eff, {**v, "brake.coil_saturation": 1e-6})
    assert np.max(np.abs(y1 - y0)) < 1e-9 * np.max(np.abs(y0))


def test_drag_stribeck_candidate_is_nested_in_the_base_model():
    """The generalised drag (a Stribeck breakaway T_b exp(-(w/w_s)^2) above the Coulomb drag)
    contains the model it extends: at T_b = 0 the rig model's prediction is the base model's
    bit for bit at any Stribeck speed, at a tiny T_b it moves by a negligible amount; its
    fit starts at T_b = 0; it is a brake-rig candidate only."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.fit import Scales, null_value, param_spec
    from hapticgym.calibration.rigs import preset_values
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", ("coulomb_drag",), 0, 2.0)
    m = BrakeRigModel(preset, rec)
    v = {**preset_values(preset), "brake.drag_torque": 0.005}
    y0 = m.simulate(tuple(base) + ("coulomb_drag",), v)
    eff = tuple(base) + ("coulomb_drag", "drag_stribeck")
    for ws in (0.1, 1.0):
        y = m.simulate(eff, {**v, "brake.drag_breakaway": 0.0, "brake.drag_stribeck_speed": ws})
        assert np.array_equal(y, y0)
    y1 = m.simulate(eff, {**v, "brake.drag_breakaway": 1e-9, "brake.drag_stribeck_speed": 1.0})
    assert np.max(np.abs(y1 - y0)) < 1e-6 * np.max(np.abs(y0))
    sp = param_spec("brake.drag_breakaway", Scales.from_model(m, 0.1))
    assert null_value("brake.drag_breakaway", sp) == 0.0 and sp.lo == 0.0
    drec, dpreset, dbase, _, _ = make_case("device", (), 0, 2.0)
    assert "drag_stribeck" not in Calibration(drec, dpreset, base_effects=dbase,
                                              progress=False).generalized
    with pytest.raises(ConfigError, match="brake rig only"):
        Calibration(drec, dpreset, base_effects=dbase, candidates=["drag_stribeck"],
                    progress=False)


@pytest.mark.slow  # a calibration run (~1-3 min)
def test_a_saturating_brake_is_fitted_by_the_generalised_form_not_bent():
    """A brake whose flux saturates from a third of its rated current on (k ~ 7) has a base
    form the fitting cubic cannot follow: the library search ends bent (the cubic's
    coefficients on their bounds), the workflow then tries the generalised base forms, names
    coil_saturation and reaches the noise floor, and the fitted quasi-static curve is the true
    one at the currents the recording holds (the cubic and k trade off, so k alone is not
    identifiable: the curve is the physics; below the excitation's lowest held current, ~6 %
    of the largest, only a ramp passes and the curve is loosely pinned)."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.rigs import build_preset
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, vals, gen = make_case("brake", ("coil_saturation",), 0, SHORT)
    cal = Calibration(rec, preset, base_effects=base, workers=2, progress=False)
    rep = cal.run()
    assert rep["missing_effects"] == ["coil_saturation"], rep["missing_effects"]
    g = rep["generalized"]
    assert g["tried"] and g["gap_over_floor"] > 2.0
    assert rep["structural"]["bounds_hit_base"]  # the base fit was bent
    assert not rep["structural"]["misfit"]  # the final one is not
    assert rep["gap_after"] < 1.5 * rep["noise_floor"] < 0.25 * rep["gap_before"]
    fitted = build_preset(cal.model.model_preset((), {}), rep["missing_effects"] + list(base),
                          rep["parameters"])
    true = build_preset(gen, ("coil_saturation",) + tuple(base), vals)
    bent = build_preset(cal.model.model_preset((), {}), list(base), rep["parameters_base"])
    i = rec["brake_current_cmd"]
    i = i[i > 0.0]

    def curve(p):
        b = Brake(p.brake, 1e-3)
        return np.array([b.static_torque(v / p.brake.rated_current) for v in i])

    tt, tf, tb = curve(true), curve(fitted), curve(bent)
    held = i >= np.percentile(i, 5)
    err = {k: (float(np.max(np.abs(c - tt)[held]) / tt.max()),
               float(np.sqrt(np.mean((c - tt) ** 2)) / tt.max()))
           for k, c in (("fitted", tf), ("bent", tb))}
    assert err["fitted"][0] < 0.03, err  # measured: 2.3 % of the rated torque
    assert err["fitted"][1] < 0.015 and err["fitted"][1] < 0.5 * err["bent"][1], err


@pytest.mark.slow  # a calibration run (~40 s)
def test_a_stribeck_drag_is_fitted_by_the_generalised_form_not_bent():
    """A brake whose off-state drag has a breakaway 2.7 times its Coulomb level, decaying over
    0.42 rad/s (a Stribeck curve, within the excitation's constant speeds of 0.3-2 rad/s): the
    library names coulomb_drag and stays far above the noise floor (the constant drag averages
    the slow and the fast strokes), the workflow then tries the generalised base forms, names
    drag_stribeck and reaches the true model's own gap on this fitting path (the per-tick
    speed of the dequantised angle keeps that above the noise floor), with the Coulomb level,
    the breakaway and the Stribeck speed recovered."""
    from hapticgym.calibration.confusion import make_case, oracle_gap
    from hapticgym.calibration.workflow import Calibration

    hidden = ("coulomb_drag", "drag_stribeck")
    rec, preset, base, vals, gen = make_case("brake", hidden, 0, SHORT)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    rep = cal.run()
    assert rep["missing_effects"] == list(hidden), rep["missing_effects"]
    g = rep["generalized"]
    assert g["tried"] and g["gap_over_floor"] > 4.0  # measured: 8.2x the floor
    assert not rep["structural"]["misfit"]
    oracle = oracle_gap(cal, gen, tuple(base) + hidden, vals)
    # measured: 1.58x the floor, 1.04x the true model's 1.52x
    assert rep["gap_after"] < 1.1 * oracle and rep["gap_after"] < 0.25 * rep["gap_before"]
    par = rep["parameters"]
    for k, tol in (("brake.drag_torque", 0.05), ("brake.drag_breakaway", 0.15),
                   ("brake.drag_stribeck_speed", 0.15)):  # measured: -1.8, -8.9, +4.6 %
        assert abs(par[k] / vals[k] - 1.0) < tol, (k, par[k], vals[k])


@pytest.mark.parametrize("seed", [0, 1, 2])  # rossa_loadcell (8192 counts/rev), dills_particle
def test_device_rig_noise_floor_is_what_the_true_model_reaches(seed):
    """The device rig's noise floor is the held-out gap of the *true* model on the recording
    (the oracle: the generator's own effects and values through the fitting path), within
    20 % (+10 % and -0.3 % on the two rossa_loadcell seeds, +2 % on dills_particle). On the
    8192-count encoder the quantisation error through ``J alpha`` is a part of it: the floor
    from the torque noise alone (the estimate before) falls short of the oracle, by 8 % and
    25 % on these recordings; on dills_particle's 609 485 counts it adds nothing."""
    from hapticgym.calibration.confusion import make_case, oracle_gap
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, vals, gen = make_case("device", (), seed, SHORT)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    oracle = oracle_gap(cal, gen, base, vals)
    fit = cal.fit_base()
    floor = cal.noise_floor(fit)
    assert 0.8 * oracle <= floor <= 1.2 * oracle, (floor, oracle)
    torque_only = cal.noise_floor()  # no fit known to it yet: the torque sensor's noise alone
    if preset.sensors.counts_per_rev < 1e5:
        assert torque_only < oracle and floor > torque_only, (floor, torque_only, oracle)
    else:
        assert torque_only == pytest.approx(floor, rel=0.02)


@pytest.mark.parametrize("seed", [2, 3])  # rossa_loadcell, dills_particle
def test_device_rig_true_model_with_an_encoder_delay_reaches_the_noise_floor(seed):
    """A late encoder shows the shaft's stops late; the fitting path must stop the model's
    shaft that much earlier too. With the stops left where the encoder shows them, the true
    model of a 14 ms encoder delay stayed at 8.7 (seed 2) and 4.8 (seed 3) times the noise
    floor on these 20 s recordings, and a Dahl brake with a coil lag was named in its place;
    now 1.35 and 0.93 times. (The 8 s recordings of the short proofs have too few slow stops
    to show it: 1.47 and 1.25 times before.)"""
    from hapticgym.calibration.confusion import make_case, oracle_gap
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, vals, gen = make_case("device", ("encoder_delay",), seed, 20.0)
    assert vals["sensors.encoder_delay"] == pytest.approx(14 * preset.dt)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    oracle = oracle_gap(cal, gen, tuple(base) + ("encoder_delay",), vals)
    floor = cal.noise_floor(cal.fit_base())
    assert oracle <= 1.5 * floor, (oracle, floor)


def test_presliding_scaling_and_backlash_release_are_nested_in_the_model_they_extend():
    """The generalised Dahl form (presliding stiffness ~ (capacity/rated)^beta) reproduces the
    Dahl brake at beta = 0 bit for bit and moves negligibly at a tiny beta; it is tried only
    on a model with Dahl. A backlash's strain form (backlash_release, the brake rig's second
    backlash parameter behind a Dahl brake) changes nothing at a zero band whatever its value,
    and at release 1 is the backlash of the model bit for bit."""
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.rigs import preset_values
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", ("dahl_hysteresis",), 0, 2.0)
    m = BrakeRigModel(preset, rec)
    v = {**preset_values(preset), "brake.dahl_stiffness": 30.0}
    dahl = tuple(base) + ("dahl_hysteresis",)
    y0 = m.simulate(dahl, v)
    eff = dahl + ("presliding_scaling",)
    assert np.array_equal(m.simulate(eff, {**v, "brake.dahl_stiffness_exponent": 0.0}), y0)
    y1 = m.simulate(eff, {**v, "brake.dahl_stiffness_exponent": 1e-9})
    assert np.max(np.abs(y1 - y0)) < 1e-6 * np.max(np.abs(y0))
    assert np.max(np.abs(m.simulate(eff, {**v, "brake.dahl_stiffness_exponent": 1.0}) - y0)) \
        > 1e-3 * np.max(np.abs(y0))  # the form does change the curve
    bl = dahl + ("backlash",)
    for r in (0.0, 0.5):
        y = m.simulate(bl, {**v, "brake.backlash": 0.0, "brake.backlash_release": r})
        assert np.array_equal(y, y0)
    vb = {**v, "brake.backlash": 0.004}
    yb = m.simulate(bl, {**vb, "brake.backlash_release": 1.0})
    assert np.array_equal(yb, m.simulate(bl, vb))  # the preset's default release is 1
    cal = Calibration(rec, preset, base_effects=base, progress=False)
    assert cal.effect_keys("backlash", set(bl)) == ["brake.backlash", "brake.backlash_release"]
    assert cal.effect_keys("backlash", set(base) - {"dahl_hysteresis"}) == ["brake.backlash"]
    trials = cal.try_candidates(cal.fit_base(), only=["presliding_scaling"])
    assert trials == [] or "dahl_hysteresis" in base  # not tried on a model without Dahl


@pytest.mark.slow
@pytest.mark.parametrize("hidden", [(), ("viscous_damping",), ("electrical_lag",)])
def test_device_rig_on_a_torque_driven_recording(hidden):
    """A device rig driven by a known external torque, as users record one (a chirp to 15 Hz,
    pushes with ramps, random torque steps, free motion; the motor renders a spring from the
    measured angle; none of the shipped excitation's segments): the inverse dynamics names the
    hidden effect (nothing when nothing is hidden) and ends within 20 % of the true model's
    own gap on this recording (12 s: at 8 s a hidden damping is named but fitted 1.3x the
    true model's gap)."""
    r = run_case("device", hidden, 0, 12.0, excitation="torque")
    assert r["named"] == ("+".join(hidden) or "none"), r
    assert r["gap_after"] <= 1.2 * r["oracle_gap"], r
    if hidden:
        assert r["gap_after"] < 0.5 * r["gap_before"], r


def test_a_calibrated_preset_names_the_brake_rig_only_forms_the_envs_refuse():
    """A preset with a rotor that keeps its strain inside the band (or a Stribeck drag) is
    one the device refuses: ``calibrate --write-preset`` says which form to reset."""
    import dataclasses

    from hapticgym.calibration.preset_out import rig_only_forms
    from hapticgym.envs.device.device import HybridDevice

    p = load_preset("dills_particle")
    assert rig_only_forms(p) == []
    b = dataclasses.replace(p.brake, effects=tuple(p.brake.effects) + ("backlash",),
                            backlash=0.01, backlash_release=0.0)
    q = dataclasses.replace(p, brake=b)
    assert rig_only_forms(q) == ["backlash_release 0"]
    with pytest.raises(ConfigError, match="backlash_release"):
        HybridDevice(q)
    HybridDevice(dataclasses.replace(q, brake=dataclasses.replace(b, backlash_release=1.0)))


def test_a_named_size_at_the_recordings_resolution_is_reported_as_such():
    """A one-sample latency or a dead band of two counts is the smallest size a recording
    resolves: the report says a named effect that small is at the resolution limit (it may
    stand for the sampling phase or the counts); three samples and six counts are not."""
    from types import SimpleNamespace

    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.report import markdown, resolution_lines, summary
    from hapticgym.calibration.workflow import Calibration

    rec, preset, base, _, _ = make_case("brake", (), 0, 4.0)
    cal = Calibration(rec, preset, base_effects=base, workers=1, progress=False)
    dt, q = rec.dt, cal.scales.q
    names = ["torque_sensor_delay", "encoder_backlash", "transport_delay", "backlash"]
    fit = SimpleNamespace(effects=tuple(base) + tuple(names), values={
        "sensors.torque_sensor_delay": dt, "sensors.encoder_backlash": 2 * q,
        "brake.transport_delay": 3 * dt, "brake.backlash": 6 * q})
    flagged = cal.at_resolution_limit(fit, names)
    assert [f["effect"] for f in flagged] == ["torque_sensor_delay", "encoder_backlash"]
    assert all(f["size"] < 2 * f["floor"] for f in flagged)
    lines = resolution_lines({"at_resolution_limit": flagged})
    assert len(lines) == 2 and lines[0].startswith("torque_sensor_delay (0.001 s) is at this "
                                                   "recording's resolution limit")
    rep = cal.run()  # a recording with nothing hidden: nothing named, nothing flagged
    assert rep["missing_effects"] == [] and rep["at_resolution_limit"] == []
    assert "resolution limit" not in summary(rep) + markdown(rep)
