"""Sensors of the device controller (DESIGN §3), each driven by a seeded RNG.

- encoder: quantization to ``counts_per_rev`` at the output (0 = ideal);
- velocity estimate: backward difference of the measured angle, optional first-order filter;
- brake-torque sensor: an ATI Nano43 on the brake (seed 000) or a load cell on the brake drum
  (seed 001: ~140 Hz bandwidth, noise, offset from pretension), measuring the torque the brake
  transmits to its housing; effects ``sensor_lowpass`` and ``sensor_offset``;
- user-torque transducer in series with the handle (seed 002), measuring the grip torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import param


@dataclass(frozen=True)
class SensorParams:
    counts_per_rev: int = param(8192, "counts/rev", 0, 10**9, "encoder at output (0 = ideal)")
    velocity_cutoff: float = param(0.0, "Hz", 0.0, 1e5, "velocity filter (0 = raw difference)")
    torque_sensor: str = param("none", choices=("none", "brake_torque", "drum_load_cell"))
    torque_sensor_bandwidth: float = param(140.0, "Hz", 0.0, 1e5, "first-order bandwidth",
                                           lo_open=True)
    torque_sensor_noise: float = param(0.0, "N·m", 0.0, 10.0, "noise standard deviation")
    torque_sensor_offset: float = param(0.0, "N·m", -10.0, 10.0, "offset / pretension")
    user_torque_sensor: bool = param(False, src="series torque transducer at the handle")
    user_torque_noise: float = param(0.0, "N·m", 0.0, 10.0, "noise standard deviation")
    effects: tuple[str, ...] = param((), src="named effects switched on")

    def check(self, where: str) -> None:
        from ..effects import check_effects
        check_effects(self.effects, f"{where}: effects")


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


class Sensors:
    """Per-tick measurements; ``reset(theta, rng)`` then ``measure(...)`` once per control tick."""

    def __init__(self, p: SensorParams, control_dt: float):
        self.p = p
        self.dt = control_dt
        self.quantum = 2 * math.pi / p.counts_per_rev if p.counts_per_rev > 0 else 0.0
        eff = set(p.effects)
        bw = p.torque_sensor_bandwidth if "sensor_lowpass" in eff else 0.0
        self.torque_alpha = 1.0 - math.exp(-2 * math.pi * bw * control_dt) if bw > 0 else 1.0
        self.offset = p.torque_sensor_offset if "sensor_offset" in eff else 0.0
        fv = p.velocity_cutoff
        self.vel_alpha = 1.0 - math.exp(-2 * math.pi * fv * control_dt) if fv > 0 else 1.0
        self.noise = Noise(np.random.default_rng(0))

    def quantize(self, theta: float) -> float:
        q = self.quantum
        return math.floor(theta / q + 0.5) * q if q > 0 else theta

    def reset(self, theta: float, rng: np.random.Generator) -> None:
        self.noise = Noise(rng)
        self.theta = self.quantize(theta)
        self.velocity = 0.0
        self.torque_state = 0.0
        self.brake_torque = self.offset
        self.user_torque = 0.0

    def measure(self, theta: float, brake_torque: float, grip_torque: float) -> None:
        """Update measured angle, velocity, brake torque on the rotor [N·m] and user torque."""
        th = self.quantize(theta)
        v_raw = (th - self.theta) / self.dt
        self.velocity += self.vel_alpha * (v_raw - self.velocity)
        self.theta = th
        p = self.p
        if p.torque_sensor != "none":
            self.torque_state += self.torque_alpha * (brake_torque - self.torque_state)
            n = p.torque_sensor_noise * self.noise() if p.torque_sensor_noise > 0 else 0.0
            self.brake_torque = self.torque_state + self.offset + n
        if p.user_torque_sensor:
            n = p.user_torque_noise * self.noise() if p.user_torque_noise > 0 else 0.0
            self.user_torque = grip_torque + n
