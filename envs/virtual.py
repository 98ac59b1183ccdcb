"""Virtual environments rendered by the device controller (docs/design.md, device physics).

Each maps the controller's measured angle theta [rad] and velocity estimate omega [rad/s] to the
desired torque tau_d [N·m] on the output shaft (positive pushes towards +theta). Linear
parameters of the papers (N/mm at the finger) convert with the preset's moment arm r:
K_rot = K_lin r^2. The wall surface is at ``position``; the user presses towards +theta.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .validation import ConfigError, param


@dataclass(frozen=True)
class VirtualParams:
    kind: str = param("wall", choices=("wall", "spring", "damper", "button", "unknown_stiffness",
                                       "free"))
    stiffness: float = param(0.4, "N·m/rad", 0.0, 1e6, "K (wall, spring)")
    damping: float = param(0.0, "N·m·s/rad", -10.0, 10.0, "B (wall, spring, damper)")
    position: float = param(0.1, "rad", -10.0, 10.0, "wall surface / spring rest angle")
    # button, Dills et al. Fig. 10 (K1 = 2 N/mm, Fr = 0.1, K2 = 40 N/mm, m = 2 mm, n = 3 mm),
    # given here in linear units at the moment arm
    button_k1: float = param(2000.0, "N/m", 0.0, 1e7, "Dills et al. Fig. 10 K1")
    button_fr: float = param(0.1, "", 0.0, 1.0, "Dills et al. Fig. 10 Fr")
    button_k2: float = param(40000.0, "N/m", 0.0, 1e8, "Dills et al. Fig. 10 K2")
    button_m: float = param(0.002, "m", 0.0, 0.1, "Dills et al. Fig. 10 m", lo_open=True)
    button_n: float = param(0.003, "m", 0.0, 0.1, "Dills et al. Fig. 10 n", lo_open=True)
    moment_arm: float = param(0.0889, "m", 0.0, 10.0, "finger moment arm (3.5 in, Dills et al.)",
                              lo_open=True)
    stiffness_range: tuple[float, ...] = param((0.2, 2.0), "N·m/rad", 0.0, 1e6,
                                               "unknown_stiffness: log-uniform range")
    hardening: float = param(0.0, "1/rad^2", 0.0, 1e6, "unknown_stiffness: cubic hardening")
    clip_pull: bool = param(True, src="a unilateral wall never pulls the user in")

    def check(self, where: str) -> None:
        if self.button_n <= self.button_m:
            raise ConfigError(f"{where}: button_n: must exceed button_m ({self.button_m:g} m), "
                              f"got {self.button_n:g}")
        lo, hi = (self.stiffness_range + (0.0, 0.0))[:2]
        if len(self.stiffness_range) != 2 or not 0 < lo <= hi:
            raise ConfigError(f"{where}: stiffness_range: expected [lo, hi] with 0 < lo <= hi, "
                              f"got {list(self.stiffness_range)}")


class VirtualEnvironment:
    """Desired-torque law; ``reset(rng)`` draws the unknown stiffness."""

    def __init__(self, p: VirtualParams):
        self.p = p
        self.kind = p.kind
        self.stiffness = p.stiffness
        self.damping = p.damping

    def reset(self, rng) -> None:
        if self.kind == "unknown_stiffness":
            lo, hi = self.p.stiffness_range
            self.stiffness = math.exp(rng.uniform(math.log(lo), math.log(hi)))

    def button_force(self, x: float) -> float:
        """Button force [N] at depth x [m]: rise with K1 to the click at m, fall to Fr of the
        peak at n (the snap), bottom out with K2 beyond n (shape of Dills et al. Fig. 10; the
        breakpoints are the paper's, the piecewise-linear form is an assumption)."""
        p = self.p
        if x <= 0.0:
            return 0.0
        peak = p.button_k1 * p.button_m
        if x <= p.button_m:
            return p.button_k1 * x
        if x <= p.button_n:
            frac = (x - p.button_m) / (p.button_n - p.button_m)
            return peak * (1.0 - (1.0 - p.button_fr) * frac)
        return peak * p.button_fr + p.button_k2 * (x - p.button_n)

    def torque(self, theta: float, omega: float) -> float:
        """Desired torque tau_d [N·m] at measured angle theta and velocity estimate omega."""
        kind = self.kind
        x = theta - self.p.position
        if kind == "wall" or kind == "unknown_stiffness":
            if x <= 0.0:
                return 0.0
            k = self.stiffness
            if kind == "unknown_stiffness" and self.p.hardening > 0:
                k = k * (1.0 + self.p.hardening * x * x)
            tau = -k * x - self.damping * omega
            if self.p.clip_pull and tau > 0.0:
                tau = 0.0
            return tau
        if kind == "spring":
            return -self.stiffness * x - self.damping * omega
        if kind == "damper":
            return -self.damping * omega
        if kind == "button":
            r = self.p.moment_arm
            tau = -self.button_force(x * r) * r - self.damping * omega
            return tau if tau < 0.0 else 0.0
        return 0.0
