"""Human operator models and test-rig drivers (docs/design.md, device physics).

The hand is a rotary inertia at the output coupled to the handle by a damped spring (grip). A
user *protocol* decides, once per control tick, the intent acting on the hand body: a torque
``force`` plus a servo ``k (ref - theta_h) + b (ref_vel - omega_h)`` (arm impedance about a
reference motion; for force-intent protocols only the arm damping remains). Rigs may also apply
an external torque directly to the rotor (voice-coil chirp rig, Dills et al. Fig. 8).

Literature hand impedance: arm m 0.55-0.8 kg, b 5.5-6.5 N·s/m, k 30-135 N/m (van Beek et al.
2015, mass-damper-spring fits of the arm holding a haptic handle); fingertip masses of a few
grams. At a handle radius r they become m r^2, b r^2, k r^2. Each episode draws the hand's mass,
natural frequency and damping ratio independently (:func:`scaled_hand`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .validation import ConfigError, param

PHASES = ("approach", "press", "hold", "release", "exit", "free", "drive")


@dataclass(frozen=True)
class HandParams:
    """Equivalent rotary hand impedance at the output shaft."""

    inertia: float = param(2.5e-4, "kg·m²", 0.0, 10.0, "hand inertia m r^2", lo_open=True)
    grip_stiffness: float = param(0.5, "N·m/rad", 0.0, 1e5, "hand-handle coupling k")
    grip_damping: float = param(0.004, "N·m·s/rad", 0.0, 100.0, "hand-handle coupling b")
    arm_damping: float = param(0.01, "N·m·s/rad", 0.0, 100.0, "arm damping to ground")
    arm_stiffness: float = param(0.1, "N·m/rad", 0.0, 1e5, "arm stiffness about the reference "
                                 "motion (motion-intent protocols)")


@dataclass(frozen=True)
class UserParams:
    """A scripted user; ranges are [lo, hi] drawn uniformly per episode from the seeded RNG."""

    protocol: str = param("press_hold_release", choices=("press_hold_release", "free_space",
                                                          "chirp", "hold"))
    approach_torque: tuple[float, ...] = param((0.005, 0.012), "N·m", 0.0, 100.0)
    # press range spans the brake's rated torque (0.11 N·m) and the motor's peak (0.15 N·m) up to
    # 80 % of their sum: the hybrid case where the brake saturates and the motor adds (Load-cell paper
    # Fig. 6c; Dills et al. Table II: 10 N symmetric, > 20 N combined). Sized for rossa_loadcell;
    # the envs scale it to other presets' brakes.
    press_torque: tuple[float, ...] = param((0.06, 0.20), "N·m", 0.0, 100.0)
    pull_torque: tuple[float, ...] = param((0.01, 0.03), "N·m", 0.0, 100.0)
    ramp_time: tuple[float, ...] = param((0.1, 0.3), "s", 0.0, 100.0)
    hold_time: tuple[float, ...] = param((0.2, 0.5), "s", 0.0, 100.0)
    release_time: tuple[float, ...] = param((0.1, 0.4), "s", 0.0, 100.0)
    exit_time: tuple[float, ...] = param((0.3, 0.3), "s", 0.0, 100.0)
    approach_timeout: float = param(1.0, "s", 0.0, 100.0, "end approach without contact")
    # One hand's impedance varies in three independent ways (van Beek et al. 2015 fitted arm
    # M 0.55-0.8 kg, B 5.5-6.5 N·s/m, K 30-135 N/m): its mass (x0.83-1.2 about the middle), its
    # natural frequency sqrt(K/M) (0.97-2.5 Hz: x0.62-1.6) and its damping ratio B/(2 sqrt(KM))
    # (0.26-0.80: x0.57-1.75). Drawn per episode, applied to the grip and the arm alike.
    hand_scale: tuple[float, ...] = param((0.8, 1.25), "", 0.0, 100.0, "hand inertia factor")
    hand_frequency_scale: tuple[float, ...] = param((0.62, 1.6), "", 0.0, 100.0,
                                                    "hand natural-frequency factor")
    hand_damping_ratio_scale: tuple[float, ...] = param((0.57, 1.75), "", 0.0, 100.0,
                                                        "hand damping-ratio factor")
    amplitude: tuple[float, ...] = param((0.3, 0.6), "rad or N·m", 0.0, 100.0,
                                        "free-space motion [rad] / chirp torque [N·m]")
    frequency: tuple[float, ...] = param((0.5, 1.5), "Hz", 0.0, 1e4, "free-space motion")
    chirp_f0: float = param(0.1, "Hz", 0.0, 1e4, "chirp start (Dills et al. Fig. 8)", lo_open=True)
    chirp_f1: float = param(100.0, "Hz", 0.0, 1e5, "chirp end (Dills et al. Fig. 8)", lo_open=True)
    duration: float = param(2.0, "s", 0.0, 1e4, "free space / chirp / hold", lo_open=True)

    def check(self, where: str) -> None:
        for name in ("approach_torque", "press_torque", "pull_torque", "ramp_time", "hold_time",
                     "release_time", "exit_time", "hand_scale", "hand_frequency_scale",
                     "hand_damping_ratio_scale", "amplitude", "frequency"):
            v = getattr(self, name)
            if len(v) != 2 or v[0] > v[1]:
                raise ConfigError(f"{where}: {name}: expected [lo, hi] with lo <= hi, got {list(v)}")


def _draw(rng: np.random.Generator, lohi: tuple[float, float]) -> float:
    lo, hi = lohi
    return lo if lo == hi else float(rng.uniform(lo, hi))


def scaled_hand(hand: HandParams, mass: float, frequency: float, damping_ratio: float
                ) -> HandParams:
    """The hand with its inertia times ``mass``, the natural frequencies sqrt(k/m) of its grip and
    arm times ``frequency`` and their damping ratios b/(2 sqrt(k m)) times ``damping_ratio``:
    k scales by mass frequency^2, b by mass frequency damping_ratio."""
    k = mass * frequency * frequency
    b = mass * frequency * damping_ratio
    return replace(hand, inertia=hand.inertia * mass, grip_stiffness=hand.grip_stiffness * k,
                   grip_damping=hand.grip_damping * b, arm_damping=hand.arm_damping * b,
                   arm_stiffness=hand.arm_stiffness * k)


class User:
    """One sampled user: per-tick intent. ``phase`` names the protocol phase."""

    def __init__(self, p: UserParams, hand: HandParams, rng: np.random.Generator,
                 wall_position: float = 0.0):
        self.p = p
        self.hand = scaled_hand(hand, _draw(rng, p.hand_scale), _draw(rng, p.hand_frequency_scale),
                                _draw(rng, p.hand_damping_ratio_scale))
        self.approach = _draw(rng, p.approach_torque)
        self.press = _draw(rng, p.press_torque)
        self.pull = _draw(rng, p.pull_torque)
        self.ramp = max(_draw(rng, p.ramp_time), 1e-3)
        self.hold_t = _draw(rng, p.hold_time)
        self.release = max(_draw(rng, p.release_time), 1e-3)
        self.exit_t = _draw(rng, p.exit_time)
        self.amplitude = _draw(rng, p.amplitude)
        self.frequency = _draw(rng, p.frequency)
        self.wall = wall_position
        self.contact_time: float | None = None
        self.phase = "approach" if p.protocol == "press_hold_release" else (
            "free" if p.protocol == "free_space" else "drive" if p.protocol == "chirp" else "hold")
        self.done = False
        # per-tick outputs
        self.force = 0.0
        self.ref = 0.0
        self.ref_vel = 0.0
        self.k = 0.0
        self.b = self.hand.arm_damping
        self.external = 0.0

    @property
    def start_angle(self) -> float:
        """Initial handle angle [rad]: just outside the wall for press/hold protocols."""
        if self.p.protocol == "press_hold_release":
            return self.wall - 0.02
        if self.p.protocol == "hold":
            return self.wall
        return 0.0

    @property
    def max_duration(self) -> float:
        """Upper bound of the protocol's length [s]."""
        p = self.p
        if p.protocol == "press_hold_release":
            return (p.approach_timeout + self.ramp + self.hold_t + self.release + self.exit_t)
        return p.duration

    def update(self, t: float, theta: float) -> None:
        """Set this tick's intent from time t [s] and the true handle angle theta [rad]."""
        p = self.p
        if p.protocol == "press_hold_release":
            if self.contact_time is None:
                if theta > self.wall:
                    self.contact_time = t
                elif t >= p.approach_timeout:
                    self.contact_time = t
            if self.contact_time is None:
                self.phase, f = "approach", self.approach
            else:
                tc = t - self.contact_time
                t1, t2 = self.ramp, self.ramp + self.hold_t
                t3 = t2 + self.release
                if tc < t1:
                    self.phase = "press"
                    f = self.approach + (self.press - self.approach) * tc / t1
                elif tc < t2:
                    self.phase, f = "hold", self.press
                elif tc < t3:
                    self.phase = "release"
                    f = self.press - (self.press + self.pull) * (tc - t2) / self.release
                else:
                    self.phase, f = "exit", -self.pull
                    if tc >= t3 + self.exit_t:
                        self.done = True
            self.force = f
        elif p.protocol == "hold":
            self.force = self.press
            self.done = t >= p.duration
        elif p.protocol == "free_space":
            w = 2 * math.pi * self.frequency
            self.ref = self.amplitude * math.sin(w * t)
            self.ref_vel = self.amplitude * w * math.cos(w * t)
            self.k = self.hand.arm_stiffness
            self.done = t >= p.duration
        else:  # chirp: linear-frequency sweep of a torque source on the handle
            f0, f1, T = p.chirp_f0, p.chirp_f1, p.duration
            phase = 2 * math.pi * (f0 * t + 0.5 * (f1 - f0) / T * t * t)
            self.external = self.amplitude * math.sin(phase)
            self.done = t >= T
