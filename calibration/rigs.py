"""Rig models built from the simulator's own parts (one definition of the physics, docs/design.md, named effects).

- :class:`BrakeRigModel` (prescribed motion, Dills et al. Fig. 3/12): the measured angle drives
  :meth:`Brake.prescribed_torque`, the measured current command is fed through
  :meth:`Brake.command_current` (so ``transport_delay`` applies) and
  :meth:`Brake.update_electrical`; the torque reaches the data through the simulator's
  :class:`Sensors` (``sensor_lowpass``, ``sensor_offset``), plus the rotor's viscous term
  ``b·omega`` of :class:`MechanicsParams` when ``viscous_damping`` is on (an in-line torque
  sensor between the drive and the brake sees the bearings too).
  A replay uses the parts' series forms (:meth:`Brake.capacity_series`,
  :meth:`Brake.prescribed_series`, :meth:`Sensors.brake_torque_series`,
  :meth:`DCMotor.torque_series`): the same per-tick laws over the whole recording, checked
  against the per-tick methods; :func:`simulate_brake_rig` is the per-tick replay (test
  recordings with physics substeps and noise).
- :class:`DeviceRigModel` (the device driven by a known external torque, Dills et al. Fig. 8):
  inverse dynamics on the measured motion with the same Brake, the simulator's DCMotor and the
  MechanicsParams (see the class docstring for why not an open-loop replay).

A model is a preset, a set of named effects and a dict of parameter values keyed
``"part.field"`` (``brake.drag_torque``, ``mechanics.viscous_damping``,
``sensors.torque_sensor_offset``, and the quasi-static curve ``brake.rated_torque``,
``brake.qs_a1``, ``brake.qs_a2`` with ``a3 = 1 - a1 - a2``; ``brake.eddy_ratio`` is the
eddy-current flux lag as a fraction of ``brake.coil_time_constant``).

ASSUMPTION (fitting model): the coil is modelled by the simulator's first-order lag
(``coil_model: first_order``) followed by its eddy-current flux lag, two time constants,
whatever the preset says: two real poles are identifiable from current steps, a PI loop (Dills
et al. eq. 2) is then approximated by its dominant poles. The rated current of the model is
raised to the largest commanded current so that the fitted quasi-static curve covers the data
(``rated_torque`` is then the torque at that current).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hapticgym.envs.device.brake import Brake
from hapticgym.envs.device.motor import DCMotor
from hapticgym.envs.device.sensors import Sensors, encoder_quantum
from hapticgym.envs.presets import DevicePreset
from hapticgym.envs.users import HandParams

from .data import Recording

PART_KEYS = ("brake", "mechanics", "sensors", "motor")


def smooth_velocity(theta: np.ndarray, dt: float, half: int = 5) -> np.ndarray:
    """Velocity [rad/s] of a (quantised) angle: central difference over +-half samples."""
    n = len(theta)
    k = np.arange(n)
    lo = np.clip(k - half, 0, n - 1)
    hi = np.clip(k + half, 0, n - 1)
    span = np.maximum(hi - lo, 1) * dt
    return (theta[hi] - theta[lo]) / span


def _decel_ratio(s: float) -> float:
    """Ratio of the last two count intervals before a stop at constant deceleration, the rest
    ``s`` counts past the last count transition."""
    r0, r1, r2 = math.sqrt(s), math.sqrt(s + 1.0), math.sqrt(s + 2.0)
    return (r1 - r0) / (r2 - r1)


_HALF_RATIO = _decel_ratio(0.5)              # 1.449
_HALF_STOP = math.sqrt(0.5) / (math.sqrt(1.5) - math.sqrt(0.5))  # 1.366 intervals


def stop_time(g_last: float, g_before: float) -> float:
    """Time [s] from a shaft's last count transition to its rest, from the last two count
    intervals before it (``g_before`` then ``g_last``); the same holds time-reversed for a
    start from rest.

    - At constant deceleration (the local kinematics of any smooth stop) the shaft rests ``s``
      counts past its last transition, ``s`` in (0, 1); the interval ratio
      ``rho = g_last / g_before`` is (sqrt(s+1) - sqrt s) / (sqrt(s+2) - sqrt(s+1)), 1.30 to
      2.41, and the rest comes sqrt(s) / (sqrt(s+1) - sqrt(s)) intervals after the last count.
      For ``rho`` of 1.45 or more that ``s`` (at most half a count) is solved for.
    - At constant speed up to an abrupt stop (``rho`` = 1) the rest is taken at the count's
      middle, half an interval after the last count.
    - In between, where the two cannot be told apart (one sample of timing changes ``rho`` by
      several per cent), the stop time is interpolated linearly in ``rho`` from half an
      interval to that of a rest at the count's middle, 1.37 intervals."""
    rho = g_last / g_before
    if rho <= 1.0:
        return 0.5 * g_last
    if rho < _HALF_RATIO:
        return g_last * (0.5 + (_HALF_STOP - 0.5) * (rho - 1.0) / (_HALF_RATIO - 1.0))
    lo, hi = 0.0, 0.5  # _decel_ratio falls with s: bisect for rho
    for _ in range(30):
        s = 0.5 * (lo + hi)
        lo, hi = (s, hi) if _decel_ratio(s) > rho else (lo, s)
    s = 0.5 * (lo + hi)
    return g_last * max(math.sqrt(s) / (math.sqrt(s + 1.0) - math.sqrt(s)), 0.25)


def dequantize(theta: np.ndarray, dt: float, rest_factor: float = 4.0,
               reversal_rest_factor: float = 8.0, kinematic: bool = True) -> np.ndarray:
    """Angle [rad] between encoder counts: piecewise-linear through the count transitions.

    An encoder sees a reversal only once the shaft has moved back by a count, at slow reversals
    many samples late, while the brake switches when the shaft reverses. Vertices are placed at
    every transition (half a sample before the new count, at the mid value of the two counts).

    - A plateau between transitions in opposite directions is a reversal. It is dated by the
      neighbouring count intervals ``g1`` (before) and ``g2`` (after): the turn lies at the
      fraction ``g1 / (g1 + g2)`` of the plateau (clipped to 0.2-0.8), exact for a turn at
      constant speeds (``s/v1`` against ``s/v2``) and for a parabolic turn at constant
      accelerations (``sqrt(2s/a1)`` against ``sqrt(2s/a2)``, the intervals scaling alike),
      whatever the unknown depth ``s`` of the turn into the count; the middle for a symmetric
      turn. The two intervals' difference is first shrunk by one sample (each transition is
      dated to within one), so on a fine encoder, whose counts near a turn last a few samples,
      sampling jitter is not read as an asymmetry.
    - A plateau ``rest_factor`` times longer than the shorter of its neighbouring count
      intervals is a rest, held flat between ramps (a shaft that stops for a few ms inside one
      count, at a backlash edge say, keeps its neighbours short on one side at least). Each ramp
      lasts :func:`stop_time` of the two count intervals beside it (their difference shrunk by
      one sample): a shaft braked to rest reaches it up to 1.4 count intervals after its last
      count, an abrupt stop half a one.
    - ``kinematic=False`` dates every turn at its plateau's middle, ramps half a neighbouring
      interval and ramps through a final plateau (the rules before the kinematic ones; the
      device rig keeps them, see :class:`DeviceRigModel`).
    - At a reversal the top count of a smooth (parabolic) turn lasts up to 2/(sqrt 2 - 1) = 4.8
      times the count before it, so a reversal plateau is taken for a stop only beyond
      ``reversal_rest_factor`` times the longer neighbour.

    Input preprocessing only, no physics."""
    th = np.asarray(theta, float)
    n = len(th)
    t = np.arange(n) * dt
    c = np.flatnonzero(np.diff(th) != 0) + 1  # first sample of a new count
    if c.size < 2:
        return th.copy()
    tv = [t[0]]
    vv = [th[0]]
    tc = t[c] - 0.5 * dt
    mid = 0.5 * (th[c - 1] + th[c])
    dirn = np.sign(th[c] - th[c - 1])
    gaps = np.diff(tc)
    ng = len(gaps)
    first_gap = tc[0] - t[0]

    def run(j0: int, step: int) -> tuple[float, float] | None:
        """The two count intervals of a run in one direction next to plateau ``j0``
        (``step`` -1: before it, +1: after it), nearest first, or None if they are not
        both plain moves in one direction."""
        i1, i2 = j0 + step, j0 + 2 * step
        if not (0 <= min(i1, i2) and max(i1, i2) < ng):
            return None
        # interval i lies between transitions i and i+1; a plain move has both alike
        d = dirn[i1] if step < 0 else dirn[i1 + 1]
        if any(dirn[i] != d or dirn[i + 1] != d for i in (i1, i2)):
            return None
        return gaps[i1], gaps[i2]

    def shrunk(diff: float) -> float:
        """A difference of two count intervals shrunk by one sample (each transition is dated
        to within one): no asymmetry or deceleration is read from sampling jitter."""
        return math.copysign(max(abs(diff) - dt, 0.0), diff)

    def stop(r: tuple[float, float] | None, nb: float) -> float:
        """stop_time of a run, its intervals' difference shrunk by one sample."""
        if r is None or not kinematic:
            return 0.5 * nb
        g_last, g_before = r
        return stop_time(g_before + shrunk(g_last - g_before), g_before)

    def ramp(j0: int, step: int, nb: float, D: float) -> float:
        return min(stop(run(j0, step), nb), 0.5 * D)

    if first_gap > 0 and ng:  # initial rest
        est = stop(run(-1, 1), gaps[0])
        tv.append(tc[0] - min(est, first_gap / 2))
        vv.append(th[c[0] - 1])
    for j in range(len(c)):
        tv.append(tc[j])
        vv.append(mid[j])
        if j + 1 >= len(c):
            break
        D = gaps[j]
        L = th[c[j]]
        nb_prev = gaps[j - 1] if j > 0 else D
        nb_next = gaps[j + 1] if j + 1 < ng else D
        turn = dirn[j] != dirn[j + 1]
        factor = reversal_rest_factor if turn else rest_factor
        long = D > factor * (max if turn else min)(nb_prev, nb_next) and D > 2 * dt
        if long:
            tv += [tc[j] + ramp(j, -1, nb_prev, D), tc[j + 1] - ramp(j, 1, nb_next, D)]
            vv += [L, L]
        elif turn:
            frac = 0.5
            before, after = run(j, -1), run(j, 1)
            if before is not None and after is not None and kinematic:
                total, diff = before[0] + after[0], shrunk(before[0] - after[0])
                frac = min(max(0.5 + 0.5 * diff / total, 0.2), 0.8)
            tv.append(tc[j] + frac * D)
            vv.append(L)
    if kinematic and tc[-1] < t[-1]:  # final rest: hold the last count after the ramp
        est = stop(run(len(c) - 1, -1) if len(c) >= 3 else None, gaps[-1])
        tv.append(tc[-1] + min(est, (t[-1] + dt - tc[-1]) / 2))
        vv.append(th[-1])
    tv.append(t[-1] + dt)
    vv.append(th[-1])
    tv = np.asarray(tv)
    vv = np.asarray(vv)
    keep = np.concatenate([[True], np.diff(tv) > 0])
    return np.interp(t, tv[keep], vv[keep])


def build_preset(preset: DevicePreset, effects, values: dict[str, float]) -> DevicePreset:
    """The preset with exactly ``effects`` on and the ``part.field`` values substituted."""
    p = preset.with_effects(effects)
    changes: dict[str, dict] = {k: {} for k in PART_KEYS}
    a1 = values.get("brake.qs_a1")
    a2 = values.get("brake.qs_a2")
    for key, v in values.items():
        part, field = key.split(".", 1)
        if field in ("qs_a1", "qs_a2", "eddy_ratio"):
            continue
        changes[part][field] = float(v)  # plain floats: faster and no numpy warnings
    if a1 is not None and a2 is not None:
        changes["brake"]["qs_poly"] = (float(a1), float(a2), 1.0 - float(a1) - float(a2))
    if "brake.eddy_ratio" in values:  # the flux lag as a fraction of the coil's
        tc = values.get("brake.coil_time_constant", p.brake.coil_time_constant)
        changes["brake"]["eddy_time_constant"] = float(values["brake.eddy_ratio"]) * float(tc)
    changes["brake"].setdefault("coil_model", "first_order")
    new = {k: dataclasses.replace(getattr(p, k), **c) for k, c in changes.items() if c}
    return dataclasses.replace(p, **new)


def preset_values(preset: DevicePreset) -> dict[str, float]:
    """Starting values of every fit parameter from a preset."""
    b, m, s = preset.brake, preset.mechanics, preset.sensors
    return {
        "brake.rated_torque": b.rated_torque, "brake.qs_a1": b.qs_poly[0],
        "brake.qs_a2": b.qs_poly[1], "brake.drag_torque": b.drag_torque,
        "brake.dahl_stiffness": b.dahl_stiffness, "brake.dahl_alpha": b.dahl_alpha,
        "brake.dahl_stiffness_exponent": b.dahl_stiffness_exponent,
        "brake.coil_time_constant":
        b.coil_time_constant if b.coil_model == "first_order" else
        b.coil_inductance / (b.coil_resistance + b.amp_kp),
        "brake.magnetic_hysteresis_width": b.magnetic_hysteresis_width,
        "brake.magnetic_hysteresis_current_width": b.magnetic_hysteresis_current_width,
        "brake.eddy_ratio": b.eddy_time_constant / b.coil_time_constant
        if b.coil_time_constant > 0 else 0.0,
        "brake.backlash": b.backlash, "brake.backlash_release": b.backlash_release,
        "brake.transport_delay": b.transport_delay,
        "brake.coil_saturation": b.coil_saturation,
        "brake.drag_breakaway": b.drag_breakaway,
        "brake.drag_stribeck_speed": b.drag_stribeck_speed,
        "mechanics.viscous_damping": m.viscous_damping, "mechanics.inertia": m.inertia,
        "sensors.torque_sensor_offset": s.torque_sensor_offset,
        "sensors.torque_sensor_bandwidth": s.torque_sensor_bandwidth,
        "sensors.torque_sensor_second_order": s.torque_sensor_second_order,
        "sensors.torque_sensor_delay": s.torque_sensor_delay,
        "sensors.encoder_delay": s.encoder_delay,
        "sensors.encoder_backlash": s.encoder_backlash,
        "sensors.user_torque_offset": s.user_torque_offset,
    }


def about_sample(x: np.ndarray) -> np.ndarray:
    """A sampled controller's command series as it acts about each sample instant: command
    ``k`` is applied from sample ``k`` to sample ``k + 1``, so at the instant the encoder and
    the transducer read, the actuator acts with the mean of commands ``k - 1`` and ``k`` (half
    a sample later than the command's own index; the first sample keeps its value)."""
    return np.concatenate([x[:1], 0.5 * (x[1:] + x[:-1])])


def shift(x: np.ndarray, ticks: int) -> np.ndarray:
    """``x`` delayed by ``ticks`` samples (negative: advanced), the end values held."""
    if ticks == 0:
        return x
    if ticks > 0:
        return np.concatenate([np.full(ticks, x[0]), x[:-ticks]])
    return np.concatenate([x[-ticks:], np.full(-ticks, x[-1])])


def shaft_from_encoder(theta_enc: np.ndarray, band: float) -> np.ndarray:
    """Shaft angle [rad] behind an encoder coupled through a dead band ``band``: the inverse
    of :func:`hapticgym.envs.device.sensors.play`. While the encoder moves, the shaft bears on
    the edge behind it (``theta_enc + sign(motion) band/2``); while it stands still, the shaft
    crosses the band, linearly in time from the edge it left to the edge it next drives (the
    encoder stops the moment the shaft turns)."""
    if band <= 0.0:
        return theta_enc
    d = np.diff(theta_enc)
    s = np.zeros(len(theta_enc))
    s[1:] = np.sign(d)
    s[:-1] = np.where(s[:-1] == 0, np.sign(d), s[:-1])
    moving = s != 0
    if not moving.any():
        return theta_enc
    idx = np.arange(len(theta_enc))
    th = theta_enc + 0.5 * band * s
    return np.interp(idx, idx[moving], th[moving])


class _RigModel:
    """What both rig models read off a recording: the de-quantized angle, its smoothed
    velocity and the coil current command."""

    KINEMATIC_ANGLE = True  # dequantize(kinematic=...)

    def __init__(self, preset: DevicePreset, rec: Recording):
        self.preset = preset
        self.rec = rec
        self.dt = rec.dt
        self.theta = dequantize(rec["theta"], rec.dt, kinematic=self.KINEMATIC_ANGLE)
        self.omega = smooth_velocity(self.theta, rec.dt)
        self.i_cmd = rec["brake_current_cmd"]


class BrakeRigModel(_RigModel):
    """Prescribed-motion brake rig; ``simulate(effects, values)`` -> predicted ``tau_brake``."""

    rig = "brake"
    output = "tau_brake"

    def __init__(self, preset: DevicePreset, rec: Recording):
        super().__init__(preset, rec)
        self.measured = rec["tau_brake"]
        self.rated_current = max(preset.brake.rated_current, float(np.max(self.i_cmd)))
        self._theta_l = self.theta.tolist()
        self._omega_l = self.omega.tolist()
        self._i_l = self.i_cmd.tolist()
        self._cache = ReplayCache()

    def model_preset(self, effects, values) -> DevicePreset:
        p = build_preset(self.preset, effects, values)
        b = dataclasses.replace(p.brake, rated_current=self.rated_current)
        s = dataclasses.replace(p.sensors, torque_sensor_noise=0.0,
                                torque_sensor="brake_torque")
        return dataclasses.replace(p, brake=b, sensors=s)

    def simulate(self, effects, values, noise: float = 0.0, rng=None) -> np.ndarray:
        p = self.model_preset(effects, values)
        if noise > 0:  # noise is drawn tick by tick: the per-tick replay
            p = dataclasses.replace(p, sensors=dataclasses.replace(
                p.sensors, torque_sensor_noise=noise))
            theta, omega = self._theta_l, self._omega_l
            th = encoder_to_shaft(self.theta, p.sensors, self.dt)
            if th is not None:
                theta, omega = th.tolist(), smooth_velocity(th, self.dt).tolist()
            return simulate_brake_rig(p, theta, omega, self._i_l, self.dt, rng)
        theta, omega = self.theta, self.omega
        th = encoder_to_shaft(self.theta, p.sensors, self.dt)
        if th is not None:
            theta, omega = th, smooth_velocity(th, self.dt)
        b = p.mechanics.viscous_damping if "viscous_damping" in p.mechanics.effects else 0.0
        ekey = encoder_key(p.sensors, self.dt)
        f = self._cache.get((p.brake, ekey), lambda: brake_friction(
            p.brake, theta, self.i_cmd, self.dt, cache=self._cache, key=ekey))
        # the rig's torque sensor reads the brake-torque channel: its latency is in Sensors
        return Sensors(p.sensors, self.dt).brake_torque_series(f + b * omega)


class ReplayCache:
    """The last few results of the expensive part of a replay (the brake's friction along the
    recorded motion), keyed by the parameters it depends on: a parameter that acts after it
    (the torque sensor, an offset, viscous damping, the inertia) is varied without replaying
    the brake again (finite-difference columns, 1-D searches)."""

    def __init__(self, size: int = 32):
        self.size = size
        self._d: dict = {}

    def get(self, key, make):
        d = self._d
        if key in d:
            d[key] = v = d.pop(key)  # the most recently used last
            return v
        v = make()
        if len(d) >= self.size:
            del d[next(iter(d))]
        d[key] = v
        return v


def encoder_key(sp, dt: float) -> tuple:
    """What :func:`encoder_to_shaft` depends on: the encoder latency [ticks] and dead band."""
    eff = set(sp.effects)
    return (int(round(sp.encoder_delay / dt)) if "encoder_delay" in eff else 0,
            sp.encoder_backlash if "encoder_backlash" in eff else 0.0)


def brake_friction(bp, theta: np.ndarray, i_cmd: np.ndarray, dt: float, stuck=None,
                   held=None, tol: float = 0.0, arrived=None, cache: ReplayCache | None = None,
                   key=None) -> np.ndarray:
    """The brake's friction [N·m] along a recorded motion ``theta`` [rad] under the current
    commands ``i_cmd`` [A], one tick of ``dt`` [s] per sample, through the brake's series forms
    (:meth:`Brake.capacity_series`, :meth:`Brake.prescribed_series`: the per-tick laws over
    the series). ``held`` (a function of the capacity series) gives the push on a stuck shaft
    where ``stuck`` (see :meth:`Brake.hold`). With a ``cache`` the dead band's pass of a
    Coulomb brake (:meth:`Brake.play_series`: it depends on the band, the motion ``key`` and
    the signs of the pushes, not on the torque) is kept across calls."""
    brake = Brake(bp, dt)
    cap = brake.capacity_series(i_cmd, dt)
    h = None if held is None else held(cap)
    play = None
    if cache is not None and brake.has_backlash and not brake.has_dahl:
        push = None if stuck is None else np.sign(h)
        pk = ("play", bp.backlash, key, None if push is None else push[stuck].tobytes())
        play = cache.get(pk, lambda: brake.play_series(theta, stuck, push, tol, arrived))
    return brake.prescribed_series(theta, cap, stuck, h, tol, arrived, play, dt)


def encoder_to_shaft(theta: np.ndarray, sp, dt: float) -> np.ndarray | None:
    """The shaft angle behind a measured (de-quantized) angle with the encoder effects of
    ``sp`` (:class:`SensorParams`) undone: the latency advanced, the dead band crossed; None
    when neither is on."""
    eff = set(sp.effects)
    ticks = int(round(sp.encoder_delay / dt)) if "encoder_delay" in eff else 0
    band = sp.encoder_backlash if "encoder_backlash" in eff else 0.0
    if not ticks and band <= 0.0:
        return None
    return shaft_from_encoder(shift(theta, -ticks), band)


def simulate_brake_rig(p: DevicePreset, theta, omega, i_cmd, dt: float, rng=None,
                       substeps: int = 1) -> np.ndarray:
    """Measured brake torque [N·m] of the prescribed-motion rig (see module docstring).

    ``theta``/``omega``/``i_cmd`` are per-sample lists; with ``substeps > 1`` the brake is
    advanced on a linearly interpolated angle (used to generate test data finer than the
    fitting model)."""
    brake = Brake(p.brake, dt)
    sens = Sensors(p.sensors, dt)
    b = p.mechanics.viscous_damping if "viscous_damping" in p.mechanics.effects else 0.0
    brake.reset()
    brake.set_angle(theta[0])
    sens.reset(theta[0], rng if rng is not None else np.random.default_rng(0))
    n = len(theta)
    out = [0.0] * n
    cmd = brake.command_current
    elec = brake.update_electrical
    presc = brake.prescribed_torque
    meas = sens.measure
    if substeps == 1:
        for k in range(n):
            cmd(i_cmd[k])
            elec(dt)
            th = theta[k]
            f = presc(th, dt)
            meas(th, f + b * omega[k], 0.0)
            out[k] = sens.brake_torque
    else:
        h = dt / substeps
        prev = theta[0]
        for k in range(n):
            cmd(i_cmd[k])
            th = theta[k]
            for j in range(1, substeps + 1):
                elec(h)
                f = presc(prev + (th - prev) * j / substeps, h)
            prev = th
            meas(th, f + b * omega[k], 0.0)
            out[k] = sens.brake_torque
    return np.asarray(out)


def stuck_mask(theta_raw: np.ndarray, dt: float, counts_per_rev: int,
               slow_half: int = 10) -> np.ndarray:
    """Samples where the shaft is at rest: a count plateau over 4 times longer than its
    neighbours (held flat by :func:`dequantize`, at reversals too: a brake that sticks at a
    reversal holds the shaft there), or the encoder shows less than one count per 20 ms over
    +-``slow_half`` samples. Data preprocessing, no physics."""
    theta = dequantize(theta_raw, dt, reversal_rest_factor=4.0, kinematic=False)
    flat = np.zeros(len(theta), bool)
    same = np.diff(theta) == 0.0
    flat[1:] |= same
    flat[:-1] |= same
    q = encoder_quantum(counts_per_rev) or 1e-4  # an ideal encoder: 0.1 mrad stands for a count
    if slow_half:
        flat |= np.abs(smooth_velocity(theta_raw, dt, half=slow_half)) <= q / 0.02
    return flat


RIG_HAND = HandParams(inertia=1e-9, grip_stiffness=0.0, grip_damping=0.0, arm_damping=0.0,
                      arm_stiffness=0.0)  # no hand on the rig: a decoupled, negligible body


class DeviceRigModel(_RigModel):
    """Device driven by a known external torque, identified by its inverse dynamics.

    Replaying ``tau_ext`` open loop through :class:`HybridDevice` is ill-conditioned on this
    rig: a brake that sticks and slips turns a 1 % torque error into an arbitrary angle error.
    The model therefore predicts the *external torque* the measured motion needs, Newton's law
    on the shaft ``tau_ext = J alpha + b omega + f_brake - tau_motor`` (both sides through
    the zero-phase kernel that smooths ``alpha``), with ``f_brake`` from
    :meth:`Brake.prescribed_torque` on the measured angle (as on the brake rig), ``tau_motor``
    from :class:`DCMotor` with the recorded command (its current loop, saturation, cogging),
    ``b`` from :class:`MechanicsParams` (``viscous_damping``) and ``J`` (``mechanics.inertia``,
    fitted). While the shaft is stuck (:func:`stuck_mask`) the brake transmits whatever
    balances the other torques, within its capacity (Karnopp): the model takes that balance from
    the measured ``tau_ext`` (:meth:`Brake.hold`, which with backlash also places the dead band
    at the edge the shaft bears on, to within an encoder count) and does not score those
    samples, so the smoothing kernel sees a physical torque across a stick and the samples
    right after a breakaway, where a backlash traversal shows, stay informative. Scoring starts
    at the first direction reversal (the initial position in a dead band is unknown). The
    recordings in the tests are generated forward by :class:`HybridDevice`.
    """

    rig = "device"
    output = "tau_ext"
    # the turns and stops of a driven shaft follow from its torques, which change inside the
    # counts next to a turn (the brake switching, Dahl presliding), so the kinematic dating of
    # dequantize does not hold there; measured on this project's device recordings it raised
    # the true model's residual (dahl_hysteresis seed 0: 3.45 -> 3.92 times the noise floor)
    KINEMATIC_ANGLE = False
    STOP_MARGIN = 0.010  # [s] samples excluded before a stuck phase
    BREAKAWAY_MARGIN = 0.003  # [s] samples excluded after a stuck phase

    def __init__(self, preset: DevicePreset, rec: Recording):
        super().__init__(preset, rec)
        self.alpha = smooth_velocity(self.omega, rec.dt, half=5)
        # alpha, two +-5-sample central differences, is (theta[k+10] - 2 theta[k] +
        # theta[k-10]) / (10 dt)^2: the one-sample second difference through the triangle
        # K = (1_10 * 1_10) / 100 (19 samples, zero-phase). The whole Newton balance is
        # compared through that same K; a kernel of another width (an 11 x 11 triangle) leaves
        # J alpha off by 0.9 % at 12 Hz and 1.4 % at 15 Hz, far above a 1 % noise floor on a
        # chirp whose torque is mostly inertial
        self.kernel = np.convolve(np.ones(10), np.ones(10)) / 100.0
        self.noise_gain = float(np.sqrt(np.sum(self.kernel ** 2)))
        self.raw_measured = rec["tau_ext"]
        self.measured = self.smooth(rec["tau_ext"])
        self.rated_current = max(preset.brake.rated_current, float(np.max(self.i_cmd)))
        # the recorded angle and external torque are read at the sample instants, and each
        # command (brake current, motor torque) acts from its sample to the next: the
        # actuators' torques are compared about the sample instants (about_sample), not half a
        # sample early
        self.motor_cmd = about_sample(rec["motor_cmd"])
        self.i_cmd = about_sample(self.i_cmd)
        cpr = preset.sensors.counts_per_rev
        # [rad] uncertainty of a resting angle: half a count measured, half a count in the
        # dead band's position tracked through earlier reversals
        self.angle_tolerance = preset.sensors.quantum
        self.stuck = stuck_mask(rec["theta"], rec.dt, cpr)
        # scored samples: not stuck, not within STOP_MARGIN before a stuck phase (the shaft
        # comes to rest between samples, at a dead-band edge within a fraction of one, so the
        # brake torque of the last samples is not resolved, and the smoothing kernel spreads
        # it over its half-width of 10 samples) nor within BREAKAWAY_MARGIN after one (the
        # +-5-sample velocity estimate straddles the stick)
        kb = round(self.STOP_MARGIN / rec.dt)
        ka = round(self.BREAKAWAY_MARGIN / rec.dt)
        c = np.concatenate([[0], np.cumsum(self.stuck)])
        idx = np.arange(rec.n)
        # any stuck sample in [k - ka, k + kb]
        near = c[np.minimum(idx + kb + 1, rec.n)] - c[np.maximum(idx - ka, 0)] > 0
        # the initial position inside a backlash dead band (and the initial Dahl or hysteresis
        # state) is unknown: score from the first direction reversal on
        sgn = np.sign(self.omega) * ~self.stuck
        moving = np.flatnonzero(sgn)
        if moving.size:
            rev = np.flatnonzero(sgn[moving] != sgn[moving[0]])
            if rev.size:
                near[:moving[rev[0]]] = True
        self.valid = ~near
        # sign of the last motion before each sample (see Brake.hold): forward-filled sign of
        # the velocity over the samples that are not stuck
        s = np.where(self.stuck, 0.0, np.sign(self.omega))
        last = np.maximum.accumulate(np.where(s != 0, idx, -1))
        self.arrived = np.where(last >= 0, s[np.maximum(last, 0)], 0.0)
        self._l = [a.tolist() for a in (self.theta, self.omega, self.alpha, self.i_cmd,
                                         self.motor_cmd, self.raw_measured, self.stuck,
                                         self.arrived)]
        self._cache = ReplayCache()

    def model_preset(self, effects, values) -> DevicePreset:
        p = build_preset(self.preset, effects, values)
        b = dataclasses.replace(p.brake, rated_current=self.rated_current)
        return dataclasses.replace(p, brake=b)

    def simulate(self, effects, values) -> np.ndarray:
        p = self.model_preset(effects, values)
        theta, omega, alpha = self.theta, self.omega, self.alpha
        sp = p.sensors
        eff = set(sp.effects)
        ekey = encoder_key(sp, self.dt)
        th_shaft = encoder_to_shaft(self.theta, sp, self.dt)
        if th_shaft is not None:
            omega = smooth_velocity(th_shaft, self.dt)
            alpha = smooth_velocity(omega, self.dt, half=5)
            theta = th_shaft
        # the external-torque transducer: its offset and latency
        off = sp.user_torque_offset if "external_torque_offset" in eff else 0.0
        lag = int(round(sp.torque_sensor_delay / self.dt)) if "torque_sensor_delay" in eff \
            else 0
        tau_meas = self.raw_measured
        if off or lag:
            tau_meas = shift(self.raw_measured, -lag) - off
        J = p.mechanics.inertia
        b = p.mechanics.viscous_damping if "viscous_damping" in p.mechanics.effects else 0.0
        # the motor's torque along the measured motion (its current loop, saturation, cogging)
        tm = self._cache.get(("motor", p.motor, p.substeps, ekey), lambda: np.asarray(
            DCMotor(p.motor).torque_series(self._l[4], omega.tolist(), theta.tolist(), self.dt,
                                           p.substeps)))
        bal = tau_meas + tm - b * omega

        def held(cap):  # Karnopp stick: the brake balances the rest, within its capacity
            return np.minimum(np.maximum(bal, -cap), cap)

        # a late encoder shows the shaft's stops late: the model's shaft stops and turns that
        # much earlier (the scored samples stay those of the recording)
        stuck, arrived = self.stuck, self.arrived
        if ekey[0]:
            stuck, arrived = shift(stuck, -ekey[0]), shift(arrived, -ekey[0])
        f = self._cache.get((p.brake, p.motor, p.substeps, ekey, b, off, lag), lambda: brake_friction(
            p.brake, theta, self.i_cmd, self.dt, stuck, held, self.angle_tolerance,
            arrived, self._cache, ekey))
        y = J * alpha + self.smooth(b * omega + f - tm)
        if lag:
            y = shift(y, lag)
        return y + self.smooth(np.full(len(y), off)) if off else y

    def smooth(self, x: np.ndarray) -> np.ndarray:
        return np.convolve(x, self.kernel, mode="same")

    def encoder_step(self) -> float:
        """The recording's encoder count [rad]: the typical smallest angle step in the data
        (the steps within 1.5x the smallest; 0 for an unquantised angle)."""
        d = np.abs(np.diff(self.rec["theta"]))
        d = d[d > 0]
        if not d.size:
            return 0.0
        small = d[d < 1.5 * d.min()]
        return float(np.median(small)) if small.size > 0.01 * d.size else 0.0

    def alpha_noise(self, mask: np.ndarray) -> float:
        """RMS [rad/s²] over ``mask`` of the error that the encoder's quantisation leaves in
        ``alpha`` after :func:`dequantize` and the two central differences: the smoothed angle
        re-quantised at three encoder phases (a quarter count apart) and put through the same
        path. It reaches the model's torque as ``J alpha``: at 8192 counts/rev and a few rad/s
        this is the largest noise on the device rig, several times the torque sensor's."""
        q = self.encoder_step()
        if q == 0.0:
            return 0.0
        dt = self.dt
        th = self.smooth(self.theta)
        ref = smooth_velocity(smooth_velocity(th, dt, half=5), dt, half=5)
        err = []
        for phase in (0.25, 0.5, 0.75):
            th_q = np.floor(th / q + phase) * q + (0.5 - phase) * q
            th_d = dequantize(th_q, dt, kinematic=self.KINEMATIC_ANGLE)
            a = smooth_velocity(smooth_velocity(th_d, dt, half=5), dt, half=5)
            err.append(np.mean((a - ref)[mask] ** 2))
        return float(math.sqrt(np.mean(err)))


def torque_scale(rec: Recording) -> float:
    """Typical brake torque level [N·m] of a brake-rig recording (95th percentile of |tau|)."""
    return float(np.percentile(np.abs(rec["tau_brake"]), 95)) or 1e-3
