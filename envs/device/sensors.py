"""Sensors of the device controller (docs/design.md, device physics), each driven by a seeded RNG.

- encoder: quantization to ``counts_per_rev`` at the output (0 = ideal);
- velocity estimate: backward difference of the measured angle, optional first-order filter;
- brake-torque sensor: an ATI Nano43 on the brake (Dills et al.) or a load cell on the brake drum
  (Load-cell paper: ~140 Hz bandwidth, noise, offset from pretension); effects ``sensor_lowpass`` and
  ``sensor_offset``. Sign: the device reports the brake's torque *on the rotor* (N·m, positive
  towards +theta; negative while the brake resists positive rotation), i.e. the housing's
  reaction ``Brake.friction`` with its sign flipped, as the controllers use it. (A calibration
  brake-rig recording keeps the housing sign, see ``hapticgym.calibration.data``.);
- user-torque transducer in series with the handle (Rossa, Lozada & Micaelli), measuring the grip torque.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..validation import param

_floor = math.floor


def encoder_quantum(counts_per_rev: int) -> float:
    """One count [rad] of an encoder with ``counts_per_rev``; 0.0 for an ideal one (0 counts)."""
    return 2 * math.pi / counts_per_rev if counts_per_rev > 0 else 0.0


@dataclass(frozen=True)
class SensorParams:
    counts_per_rev: int = param(8192, "counts/rev", 0, 10**9, "encoder at output (0 = ideal)")
    velocity_cutoff: float = param(0.0, "Hz", 0.0, 1e5, "velocity filter (0 = raw difference)")
    torque_sensor: str = param("none", choices=("none", "brake_torque", "drum_load_cell"))
    torque_sensor_bandwidth: float = param(140.0, "Hz", 0.0, 1e5, "bandwidth 1/(2 pi tau)",
                                           lo_open=True)
    torque_sensor_second_order: float = param(
        0.0, "", 0.0, 10.0, "r in H(s) = 1/(1 + s tau + r (s tau)^2): 0 first order, 0.25 "
        "critically damped, 0.5 Butterworth (zeta 0.71), > 0.5 resonant (zeta = 1/(2 sqrt r))")
    torque_sensor_noise: float = param(0.0, "N·m", 0.0, 10.0, "noise standard deviation")
    torque_sensor_offset: float = param(0.0, "N·m", -10.0, 10.0, "offset / pretension")
    user_torque_sensor: bool = param(False, src="series torque transducer at the handle")
    user_torque_noise: float = param(0.0, "N·m", 0.0, 10.0, "noise standard deviation")
    user_torque_offset: float = param(0.0, "N·m", -10.0, 10.0,
                                      "offset of the external/user torque transducer")
    torque_sensor_delay: float = param(0.0, "s", 0.0, 1.0,
                                       "latency of the torque channels (sensor, DAQ)")
    encoder_delay: float = param(0.0, "s", 0.0, 1.0, "latency of the encoder reading")
    encoder_backlash: float = param(0.0, "rad", 0.0, 1.0,
                                    "dead band between the output shaft and the encoder")
    effects: tuple[str, ...] = param((), src="named effects switched on")

    @property
    def quantum(self) -> float:
        """One encoder count [rad]; 0.0 for an ideal encoder (``counts_per_rev`` = 0)."""
        return encoder_quantum(self.counts_per_rev)

    def check(self, where: str) -> None:
        from ..effects import check_effects
        check_effects(self.effects, f"{where}: effects")


def second_order_zoh(tau: float, r: float, dt: float) -> tuple[float, float, float, float]:
    """Exact zero-order-hold step of ``r tau^2 y'' + tau y' + y = u`` over ``dt`` [s]: the
    transition matrix ``exp(A dt)`` of the error state ``(y - u, y')`` as ``(a11, a12, a21,
    a22)`` (closed form of a 2x2 matrix exponential). With ``u`` held over the step, ``y - u``
    obeys the homogeneous equation, so no input matrix is needed."""
    a = -1.0 / (r * tau * tau)  # A = [[0, 1], [a, c]], eigenvalues m +- sqrt(m^2 + a)
    c = -1.0 / (r * tau)
    m = 0.5 * c
    disc = m * m + a
    if disc > 0:  # two real poles; the fast one computed first, the slow one as det / fast
        fast = m - math.sqrt(disc)
        slow = -a / fast
        ef, es = math.exp(fast * dt), math.exp(slow * dt)
        d = slow - fast
        p0, p1 = (slow * ef - fast * es) / d, (es - ef) / d  # exp(A dt) = p0 I + p1 A
        return (p0, p1, p1 * a, p0 + p1 * c)
    if disc < 0:
        s = math.sqrt(-disc)
        ch, sh = math.cos(s * dt), math.sin(s * dt) / s
    else:
        ch, sh = 1.0, dt
    g = math.exp(m * dt)
    # exp(A dt) = e^{m dt} [ch I + sh (A - m I)]
    return (g * (ch - m * sh), g * sh, g * sh * a, g * (ch + (c - m) * sh))


class Noise:
    """Standard-normal draws from a seeded generator, served from a block (fast scalar access)."""

    __slots__ = ("rng", "_buf", "_i")
    BLOCK = 4096

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self._buf: list[float] = []
        self._i = 0

    def __call__(self) -> float:
        if self._i >= len(self._buf):
            self._buf = self.rng.standard_normal(self.BLOCK).tolist()
            self._i = 0
        v = self._buf[self._i]
        self._i += 1
        return v


class DelayLine:
    """A delay of ``ticks`` control ticks (0: none); ``push(x)`` returns the value ``ticks``
    ticks old (the first value until the line has filled)."""

    __slots__ = ("ticks", "_q")

    def __init__(self, ticks: int):
        self.ticks = ticks
        self._q = None

    def reset(self, x: float) -> None:
        self._q = deque([x] * self.ticks) if self.ticks else None

    def push(self, x: float) -> float:
        if self._q is None:
            return x
        self._q.append(x)
        return self._q.popleft()


def play(theta: float, follower: float, band: float) -> float:
    """Play operator: a follower (an encoder coupled through a dead band ``band`` [rad]) stays
    where it is until the shaft at ``theta`` bears on an edge, then moves with it."""
    half = 0.5 * band
    if theta - follower > half:
        return theta - half
    if follower - theta > half:
        return theta + half
    return follower


class Sensors:
    """Per-tick measurements; ``reset(theta, rng)`` then ``measure(...)`` once per control tick.

    Placement of the sensor effects: ``encoder_backlash`` (a play between the shaft and the
    encoder) and ``encoder_delay`` act on the angle before it is quantised;
    ``torque_sensor_delay`` delays the torque channels (after the sensor's low-pass, before the
    offset and noise of the converter); ``external_torque_offset`` offsets the external/user
    torque transducer."""

    def __init__(self, p: SensorParams, control_dt: float):
        self.p = p
        self.dt = control_dt
        self.quantum = p.quantum
        eff = set(p.effects)
        bw = p.torque_sensor_bandwidth if "sensor_lowpass" in eff else 0.0
        self.torque_alpha = 1.0 - math.exp(-2 * math.pi * bw * control_dt) if bw > 0 else 1.0
        r = p.torque_sensor_second_order if bw > 0 else 0.0
        self.torque_zoh = second_order_zoh(1.0 / (2 * math.pi * bw), r, control_dt) \
            if r > 0 else None
        self.offset = p.torque_sensor_offset if "sensor_offset" in eff else 0.0
        self.user_offset = p.user_torque_offset if "external_torque_offset" in eff else 0.0
        self.enc_band = p.encoder_backlash if "encoder_backlash" in eff else 0.0
        self.enc_delay = DelayLine(int(round(p.encoder_delay / control_dt))
                                   if "encoder_delay" in eff else 0)
        tq = int(round(p.torque_sensor_delay / control_dt)) if "torque_sensor_delay" in eff \
            else 0
        self.torque_delay = DelayLine(tq)
        self.user_delay = DelayLine(tq)
        fv = p.velocity_cutoff
        self.vel_alpha = 1.0 - math.exp(-2 * math.pi * fv * control_dt) if fv > 0 else 1.0
        self.noise = Noise(np.random.default_rng(0))
        # what measure reads per tick, looked up once
        self.has_torque_sensor = p.torque_sensor != "none"
        self.has_user_sensor = bool(p.user_torque_sensor)
        self.torque_noise, self.user_noise = p.torque_sensor_noise, p.user_torque_noise

    def quantize(self, theta: float) -> float:
        q = self.quantum
        return math.floor(theta / q + 0.5) * q if q > 0 else theta

    def reset(self, theta: float, rng: np.random.Generator) -> None:
        self.noise = Noise(rng)
        self.encoder_shaft = theta  # the encoder's side of its dead band [rad]
        self.enc_delay.reset(theta)
        self.torque_delay.reset(0.0)
        self.user_delay.reset(0.0)
        self.theta = self.quantize(theta)
        self.velocity = 0.0
        self.torque_state = 0.0
        self.torque_rate = 0.0
        self.brake_torque = self.offset
        self.user_torque = 0.0

    def brake_torque_series(self, brake_torque) -> np.ndarray:
        """``brake_torque`` [N·m] after each tick's :meth:`measure` of the series
        ``brake_torque`` [N·m] (one per tick), from :meth:`reset`: the torque sensor's
        low-pass (its exact first- or second-order ZOH step, as an IIR filter from rest), the
        torque channel's latency (the delay line starts at zero) and the offset, for a replay
        of a recording (calibration). Noise-free: the draws come tick by tick from the
        generator, so a sensor with noise raises ValueError."""
        from scipy.signal import lfilter

        if self.torque_noise > 0:
            raise ValueError("brake_torque_series: a noisy sensor is measured tick by tick")
        u = np.asarray(brake_torque, dtype=np.float64)
        if not self.has_torque_sensor:
            return np.full(u.size, self.offset)
        if self.torque_zoh is None:
            a = self.torque_alpha  # x' = x + a (u - x), from x = 0
            y = u.copy() if a == 1.0 else lfilter([a], [1.0, a - 1.0], u)
        else:  # state (x, x'): x_k = a11 x + a12 v + (1 - a11) u, v_k = a21 x + a22 v - a21 u
            a11, a12, a21, a22 = self.torque_zoh
            y = lfilter([1.0 - a11, -a22 * (1.0 - a11) - a12 * a21],
                        [1.0, -(a11 + a22), a11 * a22 - a12 * a21], u)
        t = self.torque_delay.ticks
        if t:
            t = min(t, y.size)
            y = np.concatenate([np.zeros(t), y[:y.size - t]])
        return y + self.offset

    def measure(self, theta: float, brake_torque: float, grip_torque: float) -> None:
        """Update the measured angle, velocity, brake torque and user torque from the true angle
        [rad], the tick's mean brake torque [N·m] (on the rotor in the device) and the tick's
        mean grip torque [N·m]."""
        if self.enc_band > 0.0:
            theta = self.encoder_shaft = play(theta, self.encoder_shaft, self.enc_band)
        if self.enc_delay.ticks:
            theta = self.enc_delay.push(theta)
        q = self.quantum
        th = _floor(theta / q + 0.5) * q if q > 0 else theta  # :meth:`quantize`
        v_raw = (th - self.theta) / self.dt
        self.velocity += self.vel_alpha * (v_raw - self.velocity)
        self.theta = th
        delayed = self.torque_delay.ticks
        if self.has_torque_sensor:
            if self.torque_zoh is None:
                self.torque_state += self.torque_alpha * (brake_torque - self.torque_state)
            else:
                a11, a12, a21, a22 = self.torque_zoh
                e, v = self.torque_state - brake_torque, self.torque_rate
                self.torque_state = brake_torque + a11 * e + a12 * v
                self.torque_rate = a21 * e + a22 * v
            sd = self.torque_noise
            n = sd * self.noise() if sd > 0 else 0.0
            x = self.torque_delay.push(self.torque_state) if delayed else self.torque_state
            self.brake_torque = x + self.offset + n
        if self.has_user_sensor:
            sd = self.user_noise
            n = sd * self.noise() if sd > 0 else 0.0
            x = self.user_delay.push(grip_torque) if delayed else grip_torque
            self.user_torque = x + self.user_offset + n
