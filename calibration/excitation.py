"""Excitation for the calibration rigs, and simulated "measurements" made from it.

The brake-rig excitation makes every named effect identifiable (docs/design.md, named effects):

=========================  =====================================================  ==========================
segment                    what it is                                             separates
=========================  =====================================================  ==========================
reversals                  triangle motions of several amplitudes (~3 mrad .. 0.3    dahl_hysteresis, backlash
                           rad) at a constant current, and at zero current        vs coulomb_drag
current steps              a staircase up and down, at constant speed, both       electrical_lag vs
                           directions                                             transport_delay;
                                                                                   magnetic_hysteresis
current triangle           slow rise and fall of the current at constant speed    magnetic_hysteresis
speed sweep                speed ramps to ``max_speed`` and back, both            viscous_damping vs
                           directions, at a constant and at zero current          coulomb_drag
rest                       the shaft held still while the current steps           sensor_offset vs
                                                                                   coulomb_drag
=========================  =====================================================  ==========================

Numbers are ASSUMPTIONS chosen for a 0.1-1 N·m brake on a motor-driven rig: speeds up to
15 rad/s, reversal amplitudes 3 mrad-0.3 rad (several Dahl lengths sigma/tau_c of Dills et al.
Fig. 3a and several encoder counts), current levels 0-100 % of rated, 0.4 s per step (a few coil
time constants of the load-cell paper's beta = 5 1/s would need longer: the staircase also holds 1 s steps).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.device.sensors import DelayLine, Sensors
from hapticgym.envs.presets import DevicePreset

from .data import Recording, from_arrays
from .rigs import RIG_HAND, about_sample, build_preset, simulate_brake_rig


def brake_excitation(duration: float = 20.0, rate: float = 1000.0, rated_current: float = 0.3,
                     max_speed: float = 15.0, seed: int = 0):
    """Prescribed angle [rad] and coil current command [A] for the brake rig.

    Returns ``(t, theta, i_cmd)``; segments in the module docstring, scaled to ``duration``
    (at least 4 s); amplitudes, levels and speeds jittered by ``seed``."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate
    I = rated_current  # noqa: E741  (the current scale, as in the equations)

    def j(lo: float = 0.85, hi: float = 1.15) -> float:
        """A jitter factor drawn from the seeded generator."""
        return float(rng.uniform(lo, hi))

    w_parts: list[np.ndarray] = []  # angular velocity per sample
    i_parts: list[np.ndarray] = []
    scale = duration / 20.0

    def seg(T, w, i):
        n = max(1, round(T * scale / dt))
        w_parts.append(np.broadcast_to(w, n).astype(float) if np.ndim(w) == 0 else w)
        i_parts.append(np.broadcast_to(i, n).astype(float) if np.ndim(i) == 0 else i)

    def reversals(amps, i_level, T_total):
        """Triangle-wave motions (constant speed, crisp reversals: an encoder dates a crisp
        reversal to within q/v, a slow sine's peak only to within its flat top)."""
        per = T_total / len(amps)
        for A in amps:
            v = float(np.clip(8.0 * A, 0.3, 2.0))
            n = max(4, round(per * scale / dt))
            tt = np.arange(n) * dt
            ph = (tt * v / A + 1.0) % 4.0  # position along the triangle, in units of A
            w_parts.append(np.where(ph < 2.0, v, -v))
            i_parts.append(np.full(n, i_level))

    # rest at zero current (sensor offset), then reversals at several amplitudes
    seg(0.5, 0.0, 0.0)
    amps = [a * j() for a in (0.003, 0.01, 0.03, 0.1, 0.3)]
    reversals(amps, 0.6 * I * j(0.9, 1.1), 4.0)
    reversals([a * j() for a in (0.01, 0.1, 0.3)], 0.0, 1.5)
    # current staircase at constant speed, both directions
    levels = [0.25, 0.5, 1.0, 0.75, 0.35, 0.0, 0.6, 0.15, 0.9, 0.0]
    w1 = 1.0 * j()
    for k, lv in enumerate(levels):
        seg(0.35 if k % 3 else 0.6, w1 if k < 5 else -w1, lv * I * j(0.95, 1.05))
    # slow current triangle at constant speed
    n = round(2.5 * scale / dt)
    tri = np.concatenate([np.linspace(0, I, n // 2), np.linspace(I, 0, n - n // 2)])
    seg(2.5, np.full(n, -0.6 * j()), tri)
    # speed sweep at a constant and at zero current
    for lv, T in ((0.5 * I * j(0.9, 1.1), 3.0), (0.0, 1.5)):
        n = round(T * scale / dt)
        s = np.sin(np.linspace(0, 2 * np.pi, n))
        seg(T, max_speed * j(0.7, 1.0) * s, np.full(n, lv))
    # rest with current steps (stuck: the friction holds its value)
    seg(0.2, 0.0, 0.0)
    for lv in (0.8, 0.3, 0.0):
        seg(0.4, 0.0, lv * I)
    # reversals at high current
    reversals([a * j() for a in (0.005, 0.05)], 0.9 * I, 1.0)
    w = np.concatenate(w_parts)
    i_cmd = np.concatenate(i_parts)
    theta = np.concatenate([[0.0], np.cumsum(w[:-1]) * dt])
    t = np.arange(len(w)) * dt
    return t, theta, i_cmd


def quantize(x: np.ndarray, q: float) -> np.ndarray:
    return np.round(x / q) * q if q > 0 else x


ENCODER_EFFECTS = ("encoder_delay", "encoder_backlash")


def encoder_reading(preset: DevicePreset, theta: np.ndarray, dt: float) -> np.ndarray:
    """The angle the preset's encoder reports for the true angle ``theta`` [rad]: quantised,
    and through the simulator's :class:`Sensors` (its dead band and latency) when one of the
    encoder effects is on."""
    if not set(ENCODER_EFFECTS) & set(preset.sensors.effects):
        return quantize(theta, preset.sensors.quantum)
    sens = Sensors(preset.sensors, dt)
    sens.reset(float(theta[0]), np.random.default_rng(0))
    out = np.empty(len(theta))
    for k, th in enumerate(theta.tolist()):
        sens.measure(th, 0.0, 0.0)
        out[k] = sens.theta
    return out


def simulate_brake_measurement(preset: DevicePreset, effects, values: dict, duration=20.0,
                               seed: int = 0, noise: float | None = None,
                               torque_lsb: float | None = None, substeps: int = 4,
                               excitation=None) -> Recording:
    """A brake-rig recording produced by the simulator: the effects and values given, encoder
    quantisation of the preset, torque-sensor noise (default: the preset's, or 1 % of rated
    torque if it has none) and ADC quantisation (default rated/4000, ASSUMPTION: 12-bit over
    +-2 rated), the brake advanced on ``substeps`` per sample (finer than the fitting model)."""
    rate = preset.control_rate
    if excitation is None:
        excitation = brake_excitation(duration, rate, preset.brake.rated_current,
                                      seed=seed + 1000)
    t, theta, i_cmd = excitation
    p = build_preset(preset, effects, values)
    T = p.brake.rated_torque
    if noise is None:
        noise = preset.sensors.torque_sensor_noise or 0.01 * T
    if torque_lsb is None:
        torque_lsb = T / 4000.0
    s = dataclasses.replace(p.sensors, torque_sensor="brake_torque", torque_sensor_noise=noise)
    p = dataclasses.replace(p, sensors=s)
    dt = 1.0 / rate
    omega = np.gradient(theta, dt)
    tau = simulate_brake_rig(p, theta.tolist(), omega.tolist(), i_cmd.tolist(), dt,
                             np.random.default_rng(seed), substeps=substeps)
    theta_m = encoder_reading(p, theta, dt)
    return from_arrays("brake", "<simulated>", t=t, theta=theta_m, brake_current_cmd=i_cmd,
                       tau_brake=quantize(tau, torque_lsb))


def device_excitation(duration: float = 20.0, rate: float = 1000.0, rated_current: float = 0.3,
                      rated_torque: float = 0.1, seed: int = 0, drive_k: float | None = None):
    """Inputs for the device rig: a position-controlled drive (voice coil) of stiffness
    ``drive_k`` [N·m/rad] moves the handle. Returns ``(t, ref, ref_vel, i_cmd, motor_cmd)``; the
    drive's force ``tau_ext`` follows from the simulated motion (see
    :func:`simulate_device_measurement`).

    =====================  =====================================================  ==============
    segment (share)        what it is                                             separates
    =====================  =====================================================  ==============
    multisine (70 %)       four sines 0.3-2.9 Hz, 0.02-0.6 rad, while the brake   inertia,
                           current steps through ten levels and the motor plays   viscous vs
                           a small multisine                                      coulomb,
                                                                                  current effects
    slow reversals (30 %)  constant-speed triangles (0.08-0.25 rad/s) at low      backlash vs
                           brake current (10-35 % of rated)                       dahl_hysteresis
    =====================  =====================================================  ==============

    A stiff drive reverses the handle against a brake of capacity ``cap`` by first sticking it
    while its force swings from +cap to -cap: a backlash dead band is crossed in the middle of
    that swing, at the speed the reference has then. Fast reversals cross it within the 20 ms
    smoothing of the inverse dynamics, where the crossing (no torque for a short while) looks
    like a Dahl ramp; slow triangles cross it at their own speed (tens of ms per mrad) and show
    the torque-free traversal that Dahl does not have. Their peak-to-peak amplitude
    ``0.02 rad + 3 cap/drive_k`` makes every reversal end in sliding. ASSUMPTION: numbers for a
    0.1-1 N·m brake (default ``drive_k`` = 20 x ``rated_torque`` per rad)."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate
    n = round(duration / dt)
    t = np.arange(n) * dt
    k_drive = drive_k if drive_k is not None else 20.0 * rated_torque
    n1 = round(0.7 * n)  # multisine part
    # multisine velocity, tapered to rest over its last 0.3 s
    f = np.array([0.3, 0.7, 1.3, 2.9]) * rng.uniform(0.9, 1.1, 4)
    a = np.array([0.6, 0.2, 0.06, 0.02])
    ph = rng.uniform(0, 2 * np.pi, 4)
    w = 2 * np.pi * f[:, None] * a[:, None]
    vel = (w * np.cos(2 * np.pi * f[:, None] * t + ph[:, None])).sum(0)
    n_taper = min(round(0.3 / dt), n1)
    window = np.zeros(n)
    window[:n1] = 1.0
    if n_taper:
        window[n1 - n_taper:n1] = 0.5 * (1 + np.cos(np.linspace(0, np.pi, n_taper)))
    vel *= window
    levels = rng.permutation([0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 0.3, 0.7, 0.0, 0.5])
    step = max(1, n1 // len(levels))
    i_cmd = np.zeros(n)
    i_cmd[:n1] = np.repeat(levels, step)[:n1] * rated_current
    if n1 > len(levels) * step:
        i_cmd[len(levels) * step:n1] = levels[-1] * rated_current
    # slow reversals: constant-speed triangles at low current, three levels
    slow_levels = rng.permutation([0.1, 0.2, 0.35]) * rng.uniform(0.9, 1.1, 3)
    m = n - n1
    for j, x in enumerate(slow_levels):
        lo, hi = n1 + j * m // 3, n1 + (j + 1) * m // 3
        v = float(rng.uniform(0.08, 0.25))
        amp = 0.02 + 3.0 * x * rated_torque / k_drive  # peak to peak [rad]
        tt = np.arange(hi - lo) * dt
        phase = (tt * v / amp) % 2.0  # in half-periods
        vel[lo:hi] += np.where(phase < 1.0, v, -v)
        i_cmd[lo:hi] = x * rated_current
    ref = np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:] + vel[:-1])) * dt])
    mf = np.array([1.1, 3.7, 7.3]) * rng.uniform(0.9, 1.1, 3)
    motor_cmd = 0.15 * rated_torque * np.sin(2 * np.pi * mf[:, None] * t).sum(0) / 3
    return t, ref, vel, i_cmd, motor_cmd


def _device_recording(p: DevicePreset, t, tau_ext, motor_cmd, i_cmd, theta,
                      rng: np.random.Generator, theta0: float = 0.0) -> Recording:
    """A device-rig recording of a simulated run, sampled as a rig's DAQ samples it: tick ``k``
    holds ``tau_ext[k]``, ``motor_cmd[k]`` and ``i_cmd[k]`` and ends at angle ``theta[k]``;
    sample ``k`` is read at the tick's start (the angle ``theta[k - 1]``, ``theta0`` for the
    first, and the external torque about that instant, the mean of the torques held before and
    after it) with the commands that start there. The angle goes through the encoder, the
    external torque through its transducer (0.5 % of rated-torque noise, ASSUMPTION:
    force-sensor class; its latency and offset when the preset has them)."""
    dt = 1.0 / p.control_rate
    theta = np.concatenate([[theta0], np.asarray(theta)[:-1]])
    tau_ext = about_sample(np.asarray(tau_ext, dtype=float))
    theta_m = encoder_reading(p, theta, dt)
    tau_m = tau_ext + 0.005 * p.brake.rated_torque * rng.standard_normal(len(t))
    eff = set(p.sensors.effects)
    if "torque_sensor_delay" in eff:
        lag = DelayLine(int(round(p.sensors.torque_sensor_delay / dt)))
        lag.reset(float(tau_m[0]))
        tau_m = np.array([lag.push(x) for x in tau_m.tolist()])
    if "external_torque_offset" in eff:
        tau_m = tau_m + p.sensors.user_torque_offset
    return from_arrays("device", "<simulated>", t=t, tau_ext=tau_m, motor_cmd=motor_cmd,
                       brake_current_cmd=i_cmd, theta=theta_m)


def simulate_device_measurement(preset: DevicePreset, effects, values: dict, duration=20.0,
                                seed: int = 0, drive_k: float | None = None,
                                drive_b: float | None = None) -> Recording:
    """A device-rig recording from the simulator: a stiff PD drive (ASSUMPTION: stiffness
    ``drive_k`` = 20x rated brake torque per rad, limited to a natural frequency of 0.25/dt with
    the rotor inertia, damping ratio 0.7; the torque it applies is what a force sensor on the
    drive records) moves the handle; the measured angle is encoder-quantised, the recorded
    ``tau_ext`` carries 0.5 % of rated-torque noise (ASSUMPTION: force-sensor class)."""
    rate = preset.control_rate
    p = build_preset(preset, effects, values)
    p = dataclasses.replace(p, hand=RIG_HAND, computational_delay=False)
    T = p.brake.rated_torque
    J = p.mechanics.inertia
    dt = 1.0 / rate
    # stiff but stable under the 1-sample ZOH: natural frequency <= 0.25/dt, damping ratio 0.7
    k = drive_k if drive_k is not None else min(20.0 * T, (0.25 / dt) ** 2 * J)
    bd = drive_b if drive_b is not None else 1.4 * math.sqrt(k * J)
    t, ref, ref_vel, i_cmd, motor_cmd = device_excitation(
        duration, rate, preset.brake.rated_current, preset.brake.rated_torque, seed + 2000,
        drive_k=k)
    dev = HybridDevice(p, RIG_HAND)
    rng = np.random.default_rng(seed)
    dev.reset(0.0, rng)
    n = len(t)
    tau_ext = np.empty(n)
    theta = np.empty(n)
    rot = dev.mech.rotor
    brake = dev.brake
    rc = p.brake.rated_current
    for kk in range(n):
        u = k * (ref[kk] - rot.angle) + bd * (ref_vel[kk] - rot.angular_velocity)
        tau_ext[kk] = u
        x = min(i_cmd[kk] / rc, 1.0)
        dev.tick(brake.static_torque(x) if x > 0 else 0.0, motor_cmd[kk], external=u)
        theta[kk] = rot.angle
    return _device_recording(p, t, tau_ext, motor_cmd, i_cmd, theta, rng)


def torque_drive_excitation(duration: float = 20.0, rate: float = 1000.0,
                            rated_current: float = 0.3, rated_torque: float = 0.1,
                            seed: int = 0, chirp_f1: float = 15.0):
    """Inputs for a torque-driven device rig, the way users record one: a known external
    torque on the handle, no position control. Returns ``(t, tau_ext, i_cmd)``; the motor
    renders a spring from the measured angle (:func:`simulate_torque_driven_measurement`).

    =====================  ====================================================
    segment (share)        what it is
    =====================  ====================================================
    chirp (30 %)           0.15 x rated torque, 0.2 Hz to ``chirp_f1`` (log sweep), brake off
                           for its first half, at 20 % of rated current for the second
    pushes (30 %)          ramps to +-0.4 x rated torque over 0.4 s, held 0.4 s, back over
                           0.4 s, at 0, 30 and 60 % of rated current
    random steps (30 %)    a torque level in +-0.3 x rated every 0.1-0.4 s, the brake
                           current stepping through random levels of 0-80 % of rated
    free motion (10 %)     no external torque, brake off: the rendered spring rings out
    =====================  ====================================================

    None of the shipped excitation's segments (slow triangles, a zero-current multisine) is
    in it. ASSUMPTION: torque levels for a 0.1-1 N·m brake."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate
    n = round(duration / dt)
    t = np.arange(n) * dt
    T, rc = rated_torque, rated_current
    tau = np.zeros(n)
    i_cmd = np.zeros(n)
    a, b, c = round(0.3 * n), round(0.6 * n), round(0.9 * n)
    # chirp: phase of a log sweep from 0.2 Hz to chirp_f1
    tc = t[:a]
    dur = max(tc[-1], dt)
    k = math.log(chirp_f1 / 0.2) / dur
    phase = 2 * math.pi * 0.2 * (np.exp(k * tc) - 1.0) / k
    tau[:a] = 0.15 * T * np.sin(phase)
    i_cmd[a // 2:a] = 0.2 * rc
    # pushes with ramps at three currents
    seg = np.concatenate([np.linspace(0, 1, round(0.4 / dt)), np.ones(round(0.4 / dt)),
                          np.linspace(1, 0, round(0.4 / dt))])
    pushes, currents = [], []
    for level in rng.permutation([0.0, 0.3, 0.6]):
        for sign in (1.0, -1.0):
            pushes.append(sign * 0.4 * T * seg)
            currents.append(np.full(seg.size, level * rc))
    push, cur = np.concatenate(pushes), np.concatenate(currents)
    m = min(push.size, b - a)
    tau[a:a + m], i_cmd[a:a + m] = push[:m], cur[:m]
    # random steps of torque and current
    j = b
    while j < c:
        L = min(round(float(rng.uniform(0.1, 0.4)) / dt), c - j)
        tau[j:j + L] = float(rng.uniform(-0.3, 0.3)) * T
        i_cmd[j:j + L] = float(rng.choice([0.0, 0.2, 0.4, 0.6, 0.8])) * rc
        j += L
    return t, tau, i_cmd


def simulate_torque_driven_measurement(preset: DevicePreset, effects, values: dict,
                                       duration: float = 20.0, seed: int = 0,
                                       chirp_f1: float = 15.0,
                                       spring_hz: float = 4.0) -> Recording:
    """A device-rig recording of a torque-driven rig (:func:`torque_drive_excitation`): the
    external torque is applied open loop, the motor renders a spring of natural frequency
    ``spring_hz`` with the rotor inertia from the *measured* (encoder-quantised) angle of the
    tick before, with 20 % of critical damping from the measured angle's difference
    (ASSUMPTION: a user's spring rendering); the recorded ``tau_ext`` carries 0.5 % of
    rated-torque noise, as :func:`simulate_device_measurement`."""
    rate = preset.control_rate
    p = build_preset(preset, effects, values)
    p = dataclasses.replace(p, hand=RIG_HAND, computational_delay=False)
    J = p.mechanics.inertia
    dt = 1.0 / rate
    t, tau_ext, i_cmd = torque_drive_excitation(duration, rate, preset.brake.rated_current,
                                                preset.brake.rated_torque, seed + 3000,
                                                chirp_f1)
    ks = J * (2 * math.pi * spring_hz) ** 2
    bs = 0.4 * math.sqrt(ks * J)
    q = p.sensors.quantum
    dev = HybridDevice(p, RIG_HAND)
    rng = np.random.default_rng(seed)
    dev.reset(0.0, rng)
    n = len(t)
    theta = np.empty(n)
    motor_cmd = np.empty(n)
    rot = dev.mech.rotor
    brake = dev.brake
    rc = p.brake.rated_current
    meas_prev = meas = 0.0
    for kk in range(n):
        u = -ks * meas - bs * (meas - meas_prev) / dt
        motor_cmd[kk] = u
        x = min(i_cmd[kk] / rc, 1.0)
        dev.tick(brake.static_torque(x) if x > 0 else 0.0, u, external=float(tau_ext[kk]))
        theta[kk] = rot.angle
        meas_prev, meas = meas, (math.floor(rot.angle / q + 0.5) * q if q > 0 else rot.angle)
    return _device_recording(p, t, tau_ext, motor_cmd, i_cmd, theta, rng)


__all__ = ["brake_excitation", "device_excitation", "simulate_brake_measurement",
           "simulate_device_measurement", "simulate_torque_driven_measurement",
           "torque_drive_excitation"]
