"""Each baseline's equations on hand-made inputs (Dills et al., the load-cell paper, Rossa, Lozada & Micaelli), and the policy interface."""

import math

import numpy as np
import pytest
from hapticgym.baselines import BASELINES, make_baseline, supports
from hapticgym.baselines.dills_model_based import StiffnessLS
from hapticgym.baselines.loadcell_deltaF import DeltaFDetector
from hapticgym.envs.presets import load_preset
from hapticgym.envs.spaces import action_to_commands
from hapticgym.envs.validation import ConfigError

LC = load_preset("rossa_loadcell")
MR = load_preset("rossa_mr")
DILLS = load_preset("dills_particle")


def obs(**kw):
    base = {"theta": 0.0, "omega": 0.0, "tau_d": 0.0, "brake_torque": 0.0, "user_torque": 0.0,
            "brake_current": 0.0, "motor_current": 0.0, "last_brake": -1.0, "last_motor": 0.0}
    base.update(kw)
    return base


def test_motor_and_brake_only():
    m = make_baseline("motor_only", LC)
    assert m.partition(obs(tau_d=-0.03, omega=1.0)) == (0.0, -0.03)
    b = make_baseline("brake_only", LC)
    assert b.partition(obs(tau_d=-0.03, omega=-1.0)) == (0.03, 0.0)


def test_constant_ratio_splits_only_when_dissipating():
    c = make_baseline("constant_ratio", LC, c=0.6)
    # P = -tau_d * omega = 0.04 > 0: brake takes c |tau_d|, motor (1 - c) tau_d
    brake, motor = c.partition(obs(tau_d=-0.04, omega=1.0))
    assert brake == pytest.approx(0.024) and motor == pytest.approx(-0.016)
    # P < 0 (the handle moves with tau_d): motor only
    assert c.partition(obs(tau_d=-0.04, omega=-1.0)) == (0.0, -0.04)
    with pytest.raises(ConfigError):
        make_baseline("constant_ratio", LC, c=1.5)


def test_power_flow_picks_the_motor_when_power_is_negative():
    p = make_baseline("power_flow", MR)
    assert p.partition(obs(tau_d=-0.1, omega=-0.5)) == (0.0, -0.1)   # P < 0: motor
    assert p.partition(obs(tau_d=-0.1, omega=0.5)) == (0.1, 0.0)     # P > 0: brake
    assert p.partition(obs(tau_d=-0.1, omega=0.0)) == (0.0, 0.0)     # sgn(0) = 0 (eq. 3)


def test_power_flow_measurement_transfers_when_user_torque_falls_below_tau_d():
    p = make_baseline("power_flow_measurement", MR)
    # at rest against the wall (P = 0): the user pushes in (+) harder than |tau_d| -> brake
    assert p.partition(obs(tau_d=-0.1, user_torque=0.12)) == (0.1, 0.0)
    # the user's torque falls below |tau_d|: motor renders tau_d (Rossa, Lozada & Micaelli §3, Fig. 3)
    assert p.partition(obs(tau_d=-0.1, user_torque=0.08)) == (0.0, -0.1)


def test_power_flow_detection_waits_for_zero_user_torque():
    p = make_baseline("power_flow_detection", MR, threshold=0.005)
    # below |tau_d| but still detected: the brake stays (the inherent delay, Rossa, Lozada & Micaelli §4)
    assert p.partition(obs(tau_d=-0.1, user_torque=0.08)) == (0.1, 0.0)
    assert p.partition(obs(tau_d=-0.1, user_torque=0.002)) == (0.0, -0.1)


def test_deltaF_detector_step_peak_is_the_drop_times_the_window():
    dt, t0 = 1e-3, 0.03
    det = DeltaFDetector(dt, t0, delta=t0)
    F = [0.08] * 100 + [0.03] * 100  # a 50 mN·m drop of a positive reading
    out = [det.update(f) for f in F]
    assert max(out[:100]) == pytest.approx(0.0, abs=1e-15)
    assert max(out) == pytest.approx(0.05 * t0, rel=1e-9)   # dF = dF_drop * t0 (eq. 6-7)
    assert out[100 + 29] == pytest.approx(0.05 * t0, rel=1e-9)  # N0 = 30 samples
    assert out[100 + 59] == pytest.approx(0.0, abs=1e-12)   # back to zero after 2 t0
    # a rise in magnitude gives negative dF; the sign of F does not matter (eq. 7)
    det.reset()
    out = [det.update(f) for f in [-0.03] * 50 + [-0.08] * 50]
    assert min(out) == pytest.approx(-0.05 * t0, rel=1e-9)


def test_loadcell_deltaF_releases_the_brake_after_a_force_drop():
    p = make_baseline("loadcell_deltaF", LC, t0=0.03, beta=5.0, offset=0.0)
    tau_d = -0.06
    # hold against the wall at rest (P = 0), brake torque steady: the brake branch
    for _ in range(50):
        brake, motor = p.partition(obs(tau_d=tau_d, brake_torque=-0.06))
    assert brake == pytest.approx(0.06)
    # eq. 4-5: the motor covers the brake transient h(t) = exp(-beta t), t = 49 ms
    assert motor == pytest.approx(-0.06 * math.exp(-5.0 * 0.049), rel=1e-6)
    # the user reduces the force: the load cell reading drops by 30 mN·m
    released_at = None
    for i in range(60):
        brake, motor = p.partition(obs(tau_d=tau_d, brake_torque=-0.03))
        if brake == 0.0 and released_at is None:
            released_at = i
            assert motor == tau_d  # motor only (eq. 8)
    assert released_at is not None
    # alpha = 0.1 * 0.110 * 0.03 = 0.33 mN·m·s; the drop integrates 0.03 * (i + 1) ms
    assert released_at == math.ceil(p.alpha / (0.03 * p.dt)) - 1


def test_loadcell_deltaF_saturation_split():
    p = make_baseline("loadcell_deltaF", LC, beta=float("inf"), offset=0.0)
    brake, motor = p.partition(obs(tau_d=-0.15, omega=0.2))  # P > 0, |tau_d| > 110 mN·m
    assert brake == pytest.approx(0.110)                   # eq. 4: |tau_d| - tau_bs
    assert motor == pytest.approx(-0.04)                   # eq. 3: tau_bs = 40 mN·m
    assert p.partition(obs(tau_d=-0.05, omega=-0.2)) == (0.0, -0.05)  # P < 0


def test_stiffness_least_squares_recovers_a_wall_with_unknown_surface():
    est = StiffnessLS(window=25, min_spread=1e-6)
    K, surface = 300.0, 0.1234
    for i in range(40):
        th = surface + 1e-4 * i
        k = est.update(th, -K * (th - surface) - 1e-9)
    assert k == pytest.approx(K, rel=1e-6)
    assert est.update(0.0, 0.0) == 0.0  # out of contact


def test_dills_transition_feasibility_and_torque_feedback():
    p = make_baseline("dills_model_based", DILLS, stiffness=40.0)
    r2 = DILLS.moment_arm ** 2
    assert p.hybrid_weight(19.9e3 * r2) == 0.0
    assert p.hybrid_weight(20.5e3 * r2) == pytest.approx(0.5)
    assert p.hybrid_weight(21.1e3 * r2) == 1.0
    K = 40e3 * r2
    th = 0.1
    # pressing in (theta rises): the model's Dahl torque opposes the motion, i.e. has the sign
    # of tau_d < 0 -> feasible, the brake gets |tau_d|; the motor gets tau_d - measured brake
    for i in range(20):
        th += 2e-5
        tau_d = -K * (th - 0.1)
        brake, motor = p.partition(obs(theta=th, tau_d=tau_d, brake_torque=-0.05))
    assert p.feasible and brake == pytest.approx(abs(tau_d))
    assert motor == pytest.approx(tau_d + 0.05)
    # moving out by more than the Dahl pre-sliding range: the model torque flips sign (it now
    # resists outward motion, pushing in) -> infeasible, brake request 0
    for i in range(20):
        th -= 1e-4
        tau_d = -K * max(th - 0.1, 1e-4)
        brake, motor = p.partition(obs(theta=th, tau_d=tau_d, brake_torque=0.02))
    assert not p.feasible and brake == 0.0
    assert motor == pytest.approx(tau_d - 0.02)


def test_dills_low_stiffness_is_active_only():
    p = make_baseline("dills_model_based", DILLS, stiffness=5.0)  # below 20 N/mm
    th = 0.1
    for _ in range(20):
        th += 2e-5
        brake, motor = p.partition(obs(theta=th, tau_d=-1.0, brake_torque=-0.01))
    assert brake == 0.0 and motor == pytest.approx(-0.99)


def test_predict_interface_and_sensor_requirements():
    for name in BASELINES:
        for preset in (LC, MR, DILLS):
            if not supports(name, preset):
                with pytest.raises(ConfigError):
                    make_baseline(name, preset)
                continue
            pol = make_baseline(name, preset)
            n = len(pol.obs_fields)
            a, state = pol.predict(np.zeros(n, dtype=np.float32))
            assert a.shape == (2,) and a.dtype == np.float32 and state is None
            a2, _ = pol.predict(np.zeros((1, n)), episode_start=np.array([True]))
            assert a2.shape == (1, 2)
            assert np.all(np.abs(a) <= 1.0)
    assert not supports("loadcell_deltaF", MR)          # no load cell on the MR device
    assert not supports("power_flow_measurement", LC)   # no handle transducer on the load-cell paper's
    assert supports("dills_model_based", DILLS)
    # the action maps back to the partition's commands
    pol = make_baseline("constant_ratio", LC, c=0.5)
    i = {f: k for k, f in enumerate(pol.obs_fields)}
    o = np.zeros(len(pol.obs_fields))
    o[i["tau_d"]], o[i["omega"]] = -0.04, 1.0
    a, _ = pol.predict(o)
    brake, motor = action_to_commands(float(a[0]), float(a[1]), LC)
    assert brake == pytest.approx(0.02, abs=1e-6) and motor == pytest.approx(-0.02, abs=1e-6)
