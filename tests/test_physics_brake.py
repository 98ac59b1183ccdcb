"""Brake physics: Dahl loops, coil response, Karnopp stick-slip, and the energy bookkeeping."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.signal as sg
from hapticgym.envs.device.brake import Brake
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.errors import ConfigError
from hapticgym.envs.presets import load_preset
from physics_helpers import bare_device


def _rig_brake(effects, **kw) -> Brake:
    p = dataclasses.replace(load_preset("dills_particle").brake, effects=tuple(effects), **kw)
    return Brake(p, 1e-3)


def _settle_current(brake: Brake, torque: float, dt: float = 1e-4, seconds: float = 0.5) -> None:
    brake.command(torque)
    for _ in range(int(seconds / dt)):
        brake.update_electrical(dt)


def _loop(brake: Brake, amplitude: float, cycles: int = 3, n: int = 4000):
    """Prescribed theta = A sin(2 pi t) at constant current; returns theta, friction of the last
    cycle."""
    dt = 1.0 / n
    th = amplitude * np.sin(2 * np.pi * np.arange(cycles * n + 1) * dt)
    tau = np.array([brake.prescribed_torque(x, dt) for x in th])
    return th[-n - 1:], tau[-n - 1:]


def test_dahl_loop_shape_and_coulomb_limit():
    brake = _rig_brake(["dahl_hysteresis", "torque_saturation"])
    tau_c_cmd = 0.6
    _settle_current(brake, tau_c_cmd)
    tau_c = brake.capacity
    assert tau_c == pytest.approx(tau_c_cmd, rel=1e-6)  # no lag / hysteresis: exact inversion
    sigma = brake.p.dahl_stiffness
    # large amplitude: loop approaches Coulomb friction, dissipated energy -> 4 tau_c A
    A = 50 * tau_c / sigma
    th, tau = _loop(brake, A)
    work = np.sum(0.5 * (tau[1:] + tau[:-1]) * np.diff(th))
    assert work == pytest.approx(4 * tau_c * A, rel=0.05)
    assert np.max(np.abs(tau)) <= tau_c * (1 + 1e-9)
    assert np.max(tau) > 0.99 * tau_c
    # finite slope sigma right after reversal (top of the loop: theta decreasing from +A)
    i = int(np.argmax(th))
    d_tau = tau[i + 5] - tau[i]
    d_th = th[i + 5] - th[i]
    slope = d_tau / d_th
    # at reversal u = -1 so dtau/dtheta = sigma (1 + 1)^alpha = 2 sigma for alpha = 1
    assert slope == pytest.approx(sigma * 2 ** brake.p.dahl_alpha, rel=0.1)
    # small amplitude: nearly elastic, a thin loop (dissipation << Coulomb)
    brake2 = _rig_brake(["dahl_hysteresis", "torque_saturation"])
    _settle_current(brake2, tau_c_cmd)
    a_small = 0.05 * tau_c / sigma
    th, tau = _loop(brake2, a_small)
    work_small = np.sum(0.5 * (tau[1:] + tau[:-1]) * np.diff(th))
    assert 0 < work_small < 0.1 * 4 * tau_c * a_small
    fit = np.polyfit(th, tau, 1)[0]
    assert fit == pytest.approx(sigma, rel=0.15)  # spring-like, slope ~ sigma


@pytest.mark.parametrize("model", ["first_order", "pi_loop"])
def test_current_step_follows_electrical_model(model):
    base = load_preset("dills_particle").brake
    p = dataclasses.replace(base, effects=("electrical_lag",), coil_model=model,
                            qs_poly=(1.0, 0.0, 0.0), coil_time_constant=0.02,
                            amp_max_voltage=1e6)
    brake = Brake(p, 1e-3)
    dt = 1e-5
    n = 5000
    target = 0.5 * p.rated_torque
    brake.command(target)
    tau = np.empty(n)
    for k in range(n):
        brake.update_electrical(dt)
        tau[k] = brake.tau_c
    t = (np.arange(n) + 1) * dt
    if model == "first_order":
        expected = target * (1 - np.exp(-t / p.coil_time_constant))
    else:  # Dills et al. eq. 2
        num = [p.amp_kp, p.amp_ki]
        den = [p.coil_inductance, p.coil_resistance + p.amp_kp, p.amp_ki]
        _, y = sg.step((num, den), T=t)
        expected = target * y
    assert np.max(np.abs(tau - expected)) < 0.01 * target


@pytest.mark.parametrize("tau_eddy,tau_coil", [(0.01, 0.04), (0.04, 0.04), (0.02, 0.0)])
def test_eddy_flux_lag_is_the_exact_cascade_of_two_lags(tau_eddy, tau_coil):
    """Coil lag then eddy-current flux lag: the capacity's step response is the analytic one
    of two first-order lags, 1 - (t1 e^(-t/t1) - t2 e^(-t/t2)) / (t1 - t2), to round-off
    (the ZOH step is exact), also for equal lags and without a coil lag."""
    base = load_preset("dills_particle").brake
    p = dataclasses.replace(base, effects=("electrical_lag",), coil_model="first_order",
                            qs_poly=(1.0, 0.0, 0.0), coil_time_constant=tau_coil,
                            eddy_time_constant=tau_eddy)
    dt, n = 1e-3, 200
    brake = Brake(p, dt)
    brake.command_current(p.rated_current)
    x = np.empty(n)
    for k in range(n):
        brake.update_electrical(dt)
        x[k] = brake.tau_c / p.rated_torque
    t = (np.arange(n) + 1) * dt
    if tau_coil == 0.0:
        expected = 1 - np.exp(-t / tau_eddy)
    elif tau_coil == tau_eddy:
        expected = 1 - (1 + t / tau_eddy) * np.exp(-t / tau_eddy)
    else:
        expected = 1 - (tau_coil * np.exp(-t / tau_coil) - tau_eddy * np.exp(-t / tau_eddy)) \
            / (tau_coil - tau_eddy)
    assert np.max(np.abs(x - expected)) < 1e-12


def test_karnopp_hold_slip_and_no_self_acceleration():
    dev = bare_device(1000.0, 0.0, inertia=1e-4, substeps=4)
    brake_torque = 0.08
    for frac, should_slip in ((0.8, False), (1.2, True)):
        dev.reset(0.0, np.random.default_rng(0))
        dev.brake.command(brake_torque)
        for _ in range(2000):  # coil settles (first-order lag 0.2 s)
            dev.tick(brake_torque, 0.0)
        cap = dev.brake.capacity
        assert cap == pytest.approx(brake_torque, rel=1e-3)
        th0 = dev.theta
        for _ in range(500):
            dev.tick(brake_torque, 0.0, external=frac * cap)
        moved = dev.theta - th0
        if should_slip:
            # slips with the net torque (1.2 - 1) cap over 0.5 s: theta = a t^2 / 2
            a = (frac - 1.0) * cap / dev.mech.rotor.moment
            assert moved == pytest.approx(0.5 * a * 0.5 ** 2, rel=0.02)
        else:
            assert abs(moved) < 1e-12
    # a spinning rotor with only the brake on it decelerates, stops and stays stopped
    dev.reset(0.0, np.random.default_rng(0))
    for _ in range(2000):
        dev.tick(brake_torque, 0.0)
    dev.mech.rotor.angular_velocity = 5.0
    speeds = []
    for _ in range(300):
        dev.tick(brake_torque, 0.0)
        speeds.append(dev.omega)
    speeds = np.array(speeds)
    assert np.all(np.diff(speeds) <= 1e-12)  # never accelerated by the brake
    assert np.all(speeds >= -1e-12) and abs(speeds[-1]) < 1e-12  # stopped, never reversed
    assert dev.work_brake < 0.0


@pytest.mark.parametrize("speed", [0.33, 0.9, 2.3])  # edge reached mid-substep
def test_backlash_engagement_slides_with_friction(speed):
    """A rotor coasting across the dead band hits the edge and the brake stops it: it travels
    the free half-band plus the Coulomb stopping distance J w^2 / (2 cap), and the work the
    brake absorbs is its capacity times the distance the brake rotor slid. Contact is resolved
    to within one drift: the brake acts only while the shaft bears on an edge, from the half
    kick after the drift that reached it (engaging before the edge would let the brake act
    inside the band). Work is booked per half kick over half a drift, so slide and work / cap
    agree to within w h either way."""
    gap = 4e-3
    dev = bare_device(1000.0, 0.0, inertia=1e-4, substeps=4, backlash=gap)
    dev.reset(0.0, np.random.default_rng(0))
    for _ in range(2000):  # coil settles
        dev.tick(0.08, 0.0)
    cap = dev.brake.capacity
    tb0, th0 = dev.brake.theta_b, dev.theta
    assert abs(th0 - tb0) < 1e-12  # centred in the band, at rest
    dev.mech.rotor.angular_velocity = speed
    dev.work_brake = 0.0
    for _ in range(400):
        dev.tick(0.08, 0.0)
    assert abs(dev.omega) < 1e-12
    J, h = dev.mech.rotor.moment, dev.h
    assert dev.theta - th0 == pytest.approx(gap / 2 + J * speed ** 2 / (2 * cap), abs=speed * h)
    excess = (dev.brake.theta_b - tb0) + dev.work_brake / cap
    assert abs(excess) <= speed * h


@pytest.mark.parametrize("dahl", [False, True])
def test_energy_bookkeeping_closes(dahl):
    """Work in (external + motor) = kinetic + grip strain + dissipated (brake, damping) and the
    brake never returns more than its bounded Dahl strain energy."""
    effects = ["viscous_damping", "electrical_lag", "coulomb_drag"] + (["dahl_hysteresis"] if dahl else [])
    p = load_preset("dills_particle").with_effects(effects)
    from hapticgym.envs.device.device import HybridDevice
    from hapticgym.envs.users import HandParams

    hand = HandParams(inertia=8e-4, grip_stiffness=8.0, grip_damping=0.0, arm_damping=0.0,
                      arm_stiffness=0.0)
    dev = HybridDevice(p, hand)
    dev.reset(0.0, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    for k in range(20000):
        t = k * dev.dt
        ext = 0.4 * math.sin(2 * math.pi * 3.0 * t) + 0.1 * rng.standard_normal()
        brake_cmd = 0.5 * (1 + math.sin(2 * math.pi * 0.7 * t))
        dev.tick(brake_cmd, 0.05 * math.sin(2 * math.pi * 11 * t), external=ext)
        if dev.work_brake > dev.brake.strain_energy_bound() + 1e-6:
            raise AssertionError(f"brake returned {dev.work_brake} J > bound")
    # energy of the rotor + hand subsystem: inputs on the rotor = external, motor, brake,
    # damping; the grip spring is internal (its work on the rotor equals minus its work on the
    # hand); the hand is driven by nothing here.
    stored = dev.kinetic_energy() + dev.grip_energy()
    inputs = dev.work_external + dev.work_motor + dev.work_brake + dev.work_damping
    scale = dev.work_external if dev.work_external > 0 else abs(inputs)
    assert abs(inputs - stored) < 0.02 * max(abs(dev.work_brake), scale, 1e-9) + 1e-6
    assert dev.work_damping <= 0.0


@pytest.mark.parametrize("alpha", [0.6, 1.0, 1.7])
def test_dahl_behind_backlash_at_rest_on_the_edge_follows_a_falling_capacity(alpha):
    """A Dahl brake loaded by a shaft that came to rest on the edge of the dead band: when the
    coil current falls, the friction it transmits falls with the capacity (|friction| <=
    capacity at every instant, as without backlash); with no capacity left it transmits
    nothing. The band and angles are binary fractions, so the shaft sits exactly on the edge."""
    b = _rig_brake(["dahl_hysteresis", "backlash"], backlash=0.25, dahl_alpha=alpha,
                   dahl_stiffness=50.0)
    b.reset()
    b.set_angle(0.0)
    b.command_current(0.5 * b.p.rated_current)
    b.update_electrical(1e-3)
    for x in (0.25, 0.5):  # pushed 0.375 rad beyond the edge: loaded near capacity
        b.prescribed_torque(x, 1e-3)
    assert b.theta_b == 0.375 and b.friction > 0.9 * b.capacity
    for frac in (0.3, 0.1, 0.0):
        b.command_current(frac * b.p.rated_current)
        b.update_electrical(1e-3)
        f = b.prescribed_torque(0.5, 1e-3)  # the shaft rests on the edge
        assert 0.0 <= f <= b.capacity
        assert f == pytest.approx(b.capacity)  # fully loaded, the friction is the capacity
    assert b.capacity - b.drag == 0.0 and f == b.drag


@pytest.mark.parametrize("k", [0.5, 2.0, 6.0])
def test_coil_saturation_bends_the_quasi_static_curve_and_the_driver_inverts_it(k):
    """A saturating magnetic circuit: the steady torque at coil current i is the preset's curve
    at the flux fraction tanh(k x)/tanh(k), x = i/rated current (rated torque still at rated
    current, more torque below it: the curve is concave), the identity as k -> 0; the driver
    inverts the whole curve, so a steady command gets its torque."""
    b0 = _rig_brake(["coil_saturation"], coil_saturation=0.0)
    b = _rig_brake(["coil_saturation"], coil_saturation=k)
    tiny = _rig_brake(["coil_saturation"], coil_saturation=1e-6)
    rt, ic = b.p.rated_torque, b.p.rated_current
    for x in (0.1, 0.3, 0.6, 0.9):
        for br in (b0, b, tiny):
            br.command_current(x * ic)
            br.update_electrical(1e-3)
        assert b0.tau_c == pytest.approx(b0.static_torque(x))
        assert b.tau_c == pytest.approx(b0.static_torque(math.tanh(k * x) / math.tanh(k)))
        assert b.tau_c > b0.tau_c  # saturation: more torque at part current
        assert tiny.tau_c == pytest.approx(b0.tau_c, rel=1e-9)
    b.command_current(ic)
    b.update_electrical(1e-3)
    assert b.tau_c == pytest.approx(rt)
    for tau in (0.05 * rt, 0.4 * rt, 0.95 * rt):
        b.command(tau)
        b.update_electrical(1e-3)  # no lag in this brake: the current follows at once
        assert b.tau_c == pytest.approx(tau, rel=1e-9)


@pytest.mark.parametrize("ws", [0.2, 1.0])
def test_stribeck_drag_falls_from_breakaway_to_coulomb_with_speed(ws):
    """The Stribeck drag under prescribed motion at a constant speed w: the brake slips at
    tau_c + T_c + T_b exp(-(w/w_s)^2) (the Coulomb level T_c at speed, the breakaway level
    T_c + T_b at rest); at a breakaway of 0 it is the constant drag bit for bit, and a device
    refuses it (its free-rotor integrator has no speed-dependent capacity)."""
    from hapticgym.envs.device.device import HybridDevice
    from hapticgym.envs.validation import ConfigError

    eff = ("coulomb_drag", "drag_stribeck")
    T_c, T_b, dt = 0.004, 0.006, 1e-3
    b = _rig_brake(eff, drag_torque=T_c, drag_breakaway=T_b, drag_stribeck_speed=ws)
    b0 = _rig_brake(("coulomb_drag",), drag_torque=T_c)
    z = _rig_brake(eff, drag_torque=T_c, drag_breakaway=0.0, drag_stribeck_speed=ws)
    for w in (0.05, 0.3, 1.0, 3.0):
        for br in (b, b0, z):
            br.reset()
            br.set_angle(0.0)
        for k in range(1, 50):
            i = 0.1 * b.p.rated_current
            out = []
            for br in (b, b0, z):
                br.command_current(i)
                br.update_electrical(dt)
                out.append(br.prescribed_torque(-w * k * dt, dt))
        tau_c = b0.tau_c
        assert out[0] == pytest.approx(-(tau_c + T_c + T_b * math.exp(-(w / ws) ** 2)),
                                       rel=1e-12)
        assert out[1] == out[2] == -(tau_c + T_c)
        assert b.capacity == b0.capacity  # the capacity read by holds and metrics: Coulomb
    b.prescribed_torque(-w * k * dt, dt)  # at rest: holds within the breakaway level
    assert b.friction == pytest.approx(out[0])
    p = load_preset("dills_particle")
    p = dataclasses.replace(p, brake=dataclasses.replace(p.brake, effects=eff,
                                                         drag_breakaway=T_b))
    with pytest.raises(ConfigError, match="drag_stribeck"):
        HybridDevice(p)


# ------------------------------------------------------------------ series forms
def _series_inputs(n=3000, seed=0, smooth=False):
    """A recording-like motion (reversals of several sizes, rests) and a current command with
    steps, ramps and a fall to zero; ``smooth``: long monotone strokes at held currents."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    if smooth:
        th = 0.05 * np.sin(2 * np.pi * 0.7 * t) + 0.002 * np.sin(2 * np.pi * 9.0 * t)
        th[800:950] = th[800]
        th[2000:2004] = th[2000]
        i = np.where(t < 0.6, 0.25, np.where(t < 1.9, 0.1, 0.2))
        i[2400:2500] = np.linspace(0.2, 0.05, 100)
    else:
        th = 0.02 * np.sin(2 * np.pi * 1.3 * t) + 0.004 * np.sin(2 * np.pi * 7.1 * t + 1.0)
        th[800:950] = th[800]
        th[2000:2004] = th[2000]
        th = np.round(th / 2e-4) * 2e-4 + np.where(np.arange(n) % 3 == 0, 0.0, 1e-5)
        i = np.where(t < 0.7, 0.25, 0.1) + 0.05 * np.clip(np.sin(2 * np.pi * 0.9 * t), 0.0, 1.0)
        i[1500:1700] = 0.0
        i[2500:] = np.linspace(0.3, 0.0, n - 2500)
    stuck = np.zeros(n, bool)
    stuck[800:950] = True
    stuck[2000:2004] = True
    held = rng.uniform(-1.0, 1.0, n)
    arrived = np.sign(np.diff(th, prepend=th[0]))
    return th, i, stuck, held, arrived


SERIES_CASES = [
    ((), {}),
    (("torque_saturation", "coulomb_drag"), {"qs_poly": (0.3, 1.2, -0.5)}),
    (("electrical_lag", "coulomb_drag"), {"coil_time_constant": 0.02}),
    (("electrical_lag",), {"coil_time_constant": 0.02, "eddy_time_constant": 0.01}),
    (("electrical_lag",), {"coil_time_constant": 0.01, "eddy_time_constant": 0.01}),
    (("transport_delay", "torque_saturation"), {"transport_delay": 0.012}),
    (("magnetic_hysteresis", "torque_saturation"), {"magnetic_hysteresis_width": 0.08,
                                                    "magnetic_hysteresis_current_width": 0.1}),
    (("coil_saturation",), {"coil_saturation": 4.0}),
    (("dahl_hysteresis", "coulomb_drag"), {"dahl_stiffness": 40.0, "dahl_alpha": 1.0}),
    (("dahl_hysteresis", "electrical_lag"), {"dahl_stiffness": 40.0, "dahl_alpha": 1.4,
                                             "coil_time_constant": 0.03}),
    (("dahl_hysteresis",), {"dahl_stiffness": 15.0, "dahl_alpha": 0.7}),
    (("backlash", "coulomb_drag"), {"backlash": 0.003}),
    (("backlash", "dahl_hysteresis"), {"backlash": 0.003, "dahl_stiffness": 40.0}),
    (("backlash", "dahl_hysteresis"), {"backlash": 0.003, "dahl_stiffness": 40.0,
                                       "backlash_release": 0.0}),
    (("backlash", "dahl_hysteresis", "electrical_lag"), {"backlash": 0.003,
                                                         "dahl_stiffness": 40.0,
                                                         "dahl_alpha": 1.3,
                                                         "backlash_release": 0.4,
                                                         "coil_time_constant": 0.02}),
    (("dahl_hysteresis", "presliding_scaling", "electrical_lag"),
     {"dahl_stiffness": 40.0, "dahl_stiffness_exponent": 1.0, "coil_time_constant": 0.03}),
    (("dahl_hysteresis", "presliding_scaling", "backlash"),
     {"dahl_stiffness": 40.0, "dahl_stiffness_exponent": 0.5, "dahl_alpha": 0.8,
      "backlash": 0.003}),
    (("electrical_lag",), {"coil_model": "pi_loop"}),
    (("drag_stribeck", "coulomb_drag"), {"drag_breakaway": 0.01, "drag_stribeck_speed": 0.05}),
    (("drag_stribeck", "electrical_lag"), {"drag_breakaway": 0.01, "drag_stribeck_speed": 0.2,
                                           "coil_time_constant": 0.02}),
    (("drag_stribeck", "coulomb_drag", "dahl_hysteresis"), {"drag_breakaway": 0.01,
                                                            "drag_stribeck_speed": 0.05,
                                                            "dahl_stiffness": 40.0}),
    (("drag_stribeck", "coulomb_drag", "backlash"), {"drag_breakaway": 0.01,
                                                     "drag_stribeck_speed": 0.05,
                                                     "backlash": 0.003}),
]


@pytest.mark.parametrize("effects, kw", SERIES_CASES)
@pytest.mark.parametrize("with_holds", [False, True])
@pytest.mark.parametrize("smooth", [False, True])
def test_series_forms_replay_the_per_tick_brake(effects, kw, with_holds, smooth):
    """:meth:`Brake.capacity_series` and :meth:`Brake.prescribed_series` (a recording
    replayed, the calibration's rig models) are the per-tick laws: the capacity within
    rounding of the IIR filters, the friction given that capacity bit for bit (holds on a
    stuck shaft included), a Dahl brake's within rounding."""
    p = dataclasses.replace(load_preset("dills_particle").brake, effects=tuple(effects), **kw)
    dt = 1e-3
    th, i, stuck, held, arrived = _series_inputs(smooth=smooth)
    ref = Brake(p, dt)
    ref.reset()
    ref.set_angle(th[0])
    cap, fr = [], []
    for k in range(th.size):
        ref.command_current(float(i[k]))
        ref.update_electrical(dt)
        cap.append(ref.capacity)
        f = ref.prescribed_torque(float(th[k]), dt)
        if with_holds and stuck[k]:
            c = ref.capacity
            f = ref.hold(float(th[k]), min(max(float(held[k]), -c), c), 1e-4, float(arrived[k]))
        fr.append(f)
    b = Brake(p, dt)
    cs = b.capacity_series(i, dt)
    np.testing.assert_allclose(cs, cap, rtol=1e-12, atol=1e-15)
    h = np.minimum(np.maximum(held, -np.asarray(cap)), cap)
    fs = b.prescribed_series(th, np.asarray(cap), stuck if with_holds else None, h, 1e-4,
                             arrived, dt=dt)
    if "dahl_hysteresis" in effects:  # the presliding stiffness computed over arrays
        np.testing.assert_allclose(fs, fr, rtol=0.0, atol=1e-12 * max(cap))
    else:
        np.testing.assert_array_equal(fs, fr)


def test_dahl_kernel_runs_the_same_without_numba():
    """The Dahl replay is one function: compiled with numba where it is installed, the same
    code interpreted where it is not (``py_func``); both give the same friction."""
    from hapticgym.envs.device import dahl_kernel

    p = dataclasses.replace(load_preset("dills_particle").brake,
                            effects=("backlash", "dahl_hysteresis", "electrical_lag"),
                            backlash=0.003, dahl_stiffness=40.0, dahl_alpha=1.3,
                            backlash_release=0.4, coil_time_constant=0.02)
    th, i, stuck, held, arrived = _series_inputs(smooth=False)
    b = Brake(p, 1e-3)
    cap = b.capacity_series(i, 1e-3)
    h = np.minimum(np.maximum(held, -cap), cap)
    fs = b.prescribed_series(th, cap, stuck, h, 1e-4, arrived, dt=1e-3)
    interpreted = getattr(dahl_kernel.dahl_replay, "py_func", dahl_kernel.dahl_replay)
    sig = np.full(th.size, p.dahl_stiffness)
    fi = interpreted(th, cap, sig, stuck, h, arrived, p.dahl_alpha, 0.5 * p.backlash, True,
                     True, 1.0 - p.backlash_release, 1e-4)
    np.testing.assert_array_equal(fs, fi)
    assert np.any(fs != 0.0)


def test_capacity_kernels_are_the_per_tick_laws_compiled_or_not():
    """:mod:`.capacity_kernels`: the hysteresis branch state and the Stribeck excess replayed
    over a series equal the per-tick laws bit for bit, compiled with numba or interpreted
    (``py_func``)."""
    import math

    from hapticgym.envs.device import capacity_kernels as ck

    rng = np.random.default_rng(3)
    x = np.clip(np.cumsum(rng.normal(0.0, 0.02, 5000)), 0.0, 1.2)
    x[::9] = np.roll(x, 1)[::9]  # ticks without a step keep the branch
    lam, prev, ref = 1.0, 0.0, []
    for v in x.tolist():
        dx = v - prev
        if dx != 0.0:
            s = 1.0 if dx > 0 else -1.0
            lam = s + (lam - s) * math.exp(-abs(dx) / 0.1)
        ref.append(lam)
        prev = v
    np.testing.assert_array_equal(ck.branch_state(x, 0.1), ref)
    branch = getattr(ck._branch_state, "py_func", ck._branch_state)
    np.testing.assert_array_equal(branch(x.tolist(), 0.1, [0.0] * x.size), ref)
    b = Brake(dataclasses.replace(load_preset("dills_particle").brake,
                                  effects=("coulomb_drag", "drag_stribeck"), drag_torque=0.002,
                                  drag_breakaway=0.01, drag_stribeck_speed=0.05), 1e-3)
    w = rng.normal(0.0, 0.1, 5000)
    per_tick = [b.stribeck_excess(v) for v in w.tolist()]
    np.testing.assert_array_equal(ck.stribeck_excess(w, 0.01, 0.05), per_tick)
    stribeck = getattr(ck._stribeck, "py_func", ck._stribeck)
    np.testing.assert_array_equal(stribeck(w.tolist(), 0.01, 0.05, [0.0] * w.size), per_tick)
    assert np.ptp(ref) > 1.0 and max(per_tick) > 0.009


@pytest.mark.parametrize("r, delay, offset", [(0.0, 0, 0.0), (0.5, 0, 0.003), (2.0, 3, -0.01),
                                              (0.25, 1, 0.0)])
def test_brake_torque_series_is_the_per_tick_sensor(r, delay, offset):
    """:meth:`Sensors.brake_torque_series`: the torque sensor's low-pass (first or second
    order), latency and offset of :meth:`Sensors.measure`, within rounding."""
    from hapticgym.envs.device.sensors import Sensors

    sp = dataclasses.replace(load_preset("rossa_loadcell").sensors, torque_sensor="brake_torque",
                             torque_sensor_noise=0.0, torque_sensor_second_order=r,
                             torque_sensor_bandwidth=90.0, torque_sensor_delay=delay * 1e-3,
                             torque_sensor_offset=offset,
                             effects=("sensor_lowpass", "sensor_offset", "torque_sensor_delay"))
    u = np.random.default_rng(1).normal(size=2000).cumsum() * 1e-3
    s = Sensors(sp, 1e-3)
    s.reset(0.0, np.random.default_rng(0))
    ref = []
    for x in u:
        s.measure(0.0, float(x), 0.0)
        ref.append(s.brake_torque)
    np.testing.assert_allclose(Sensors(sp, 1e-3).brake_torque_series(u), ref, rtol=1e-10,
                               atol=1e-14)


def _slide(p, current: float, n: int = 3000, step: float = 2e-5):
    """Friction [N·m] of a brake at a held coil current, its shaft pushed from rest by
    ``step`` [rad] per tick (prescribed motion)."""
    b = Brake(p, 1e-3)
    b.reset()
    b.set_angle(0.0)
    out = []
    for k in range(n):
        b.command_current(current)
        b.update_electrical(1e-3)
        out.append(b.prescribed_torque((k + 1) * step, 1e-3))
    return np.asarray(out), b.capacity


@pytest.mark.parametrize("beta", [0.0, 1.0])
def test_presliding_scaling_sets_how_the_presliding_length_changes_with_the_current(beta):
    """presliding_scaling: sigma(tau_c) = dahl_stiffness (tau_c / rated)^beta. From zero
    strain the Dahl friction (alpha = 1) is tau_c (1 - exp(-sigma x / tau_c)), so it reaches
    1 - 1/e of the capacity after the presliding length tau_c / sigma: at beta = 1 the same
    length at any current, at beta = 0 (Dahl's constant sigma) a length proportional to the
    capacity."""
    base = load_preset("dills_particle").brake
    p = dataclasses.replace(base, effects=("dahl_hysteresis", "presliding_scaling"),
                            dahl_stiffness=40.0, dahl_alpha=1.0, qs_poly=(1.0, 0.0, 0.0),
                            dahl_stiffness_exponent=beta)
    lengths, caps = [], []
    for current in (0.3 * base.rated_current, 0.9 * base.rated_current):
        f, cap = _slide(p, current)
        k = int(np.argmax(f >= (1.0 - math.exp(-1.0)) * cap))
        lengths.append((k + 1) * 2e-5)
        caps.append(cap)
        expected = cap / (40.0 * (cap / base.rated_torque) ** beta)
        assert lengths[-1] == pytest.approx(expected, abs=2e-5)
    if beta == 1.0:
        assert lengths[0] == pytest.approx(lengths[1], abs=2e-5)
    else:
        assert lengths[1] / lengths[0] == pytest.approx(caps[1] / caps[0], rel=0.05)
    if beta != 0.0:  # the batched engine's Dahl has a constant sigma: it refuses the form
        from hapticgym.envs.batched.device import BatchedDevice
        with pytest.raises(ConfigError, match="presliding_scaling"):
            BatchedDevice(dataclasses.replace(load_preset("dills_particle"), brake=p), 2)


@pytest.mark.parametrize("release", [0.0, 0.5, 1.0])
def test_backlash_release_is_the_strain_a_free_rotor_keeps_inside_the_band(release):
    """A Dahl brake behind a dead band, its shaft pushed forward to full friction, then
    reversed across the band (prescribed motion): inside the band the friction falls to
    (1 - backlash_release) of its value and stays there until the shaft meets the other edge
    (release 1: torque-free, the massless rotor; 0: the torque held at its last value); past
    the edge the Dahl curve runs from there to the opposite capacity."""
    base = load_preset("dills_particle").brake
    band = 0.01
    p = dataclasses.replace(base, effects=("dahl_hysteresis", "backlash"), dahl_stiffness=200.0,
                            dahl_alpha=1.0, backlash=band, backlash_release=release)
    b = Brake(p, 1e-3)
    b.reset()
    b.set_angle(0.0)
    x, fr = 0.0, []
    path = [2e-4] * 300 + [-2e-4] * 300  # 60 mrad forward, then 60 mrad back
    for dx in path:
        b.command_current(base.rated_current)
        b.update_electrical(1e-3)
        x += dx
        fr.append(b.prescribed_torque(x, 1e-3))
    fr = np.asarray(fr)
    f0 = fr[299]
    assert f0 == pytest.approx(b.capacity, rel=1e-3)
    # back inside the band: from the unloading's end to the far edge (band - unloading)
    unload = b._dahl_unload_length(f0, b.capacity) - b._dahl_unload_length(
        (1.0 - release) * f0, b.capacity)
    inside = fr[300 + int(np.ceil(unload / 2e-4)) + 1:300 + int(band / 2e-4) - 1]
    assert inside.size > 10
    np.testing.assert_allclose(inside, (1.0 - release) * f0, rtol=1e-9, atol=1e-12)
    assert fr[-1] == pytest.approx(-b.capacity, rel=1e-2)  # past the far edge: the Dahl curve
    if release < 1.0:
        with pytest.raises(ConfigError, match="backlash_release"):
            HybridDevice(dataclasses.replace(load_preset("dills_particle"), brake=p))
