"""Reference partitioners: motor only (the active device), brake only (the passive device), and
the constant-ratio split of Load-cell paper §I (its ref. [11]).

| name | brake request [N·m] | motor torque [N·m] |
|---|---|---|
| ``motor_only`` | 0 | tau_d |
| ``brake_only`` | abs(tau_d) | 0 |
| ``constant_ratio`` | c abs(tau_d) if P > 0 else 0 | (1 - c) tau_d if P > 0 else tau_d |

with P = -tau_d * omega (Load-cell paper eq. 2): P > 0 when the user moves against the desired torque
(the device must dissipate). Load-cell paper §I: "engage both actuators only when the desired torque
opposes the actuator's speed ... tau_b = c tau_d and tau_m = (1 - c) tau_d, 0 < c < 1".
"""

from __future__ import annotations

from hapticgym.envs.errors import ConfigError

from .base import Partitioner, power


class MotorOnly(Partitioner):
    """The active-only device: the motor renders tau_d, the brake stays off."""

    name = "motor_only"
    paper = "active-only reference (Dills et al. §III.A: 30 N/mm)"

    def partition(self, o):
        return 0.0, o["tau_d"]


class BrakeOnly(Partitioner):
    """The passive-only device: the brake is asked for abs(tau_d); the motor stays off."""

    name = "brake_only"
    paper = "passive-only reference"

    def partition(self, o):
        return abs(o["tau_d"]), 0.0


class ConstantRatio(Partitioner):
    """Brake takes c abs(tau_d) when P > 0, the motor the rest; only the motor when P <= 0."""

    name = "constant_ratio"
    paper = "Load-cell paper §I, ref. [11]"

    def __init__(self, preset, obs_fields=None, c: float = 0.7):
        if not 0.0 <= c <= 1.0:
            raise ConfigError(f"baseline constant_ratio: c: must be in [0, 1], got {c:g}")
        self.c = float(c)  # ASSUMPTION: 0.7 (the demo's default); Load-cell paper gives no value
        super().__init__(preset, obs_fields)

    def partition(self, o):
        tau_d = o["tau_d"]
        if power(tau_d, o["omega"]) > 0.0:
            return self.c * abs(tau_d), (1.0 - self.c) * tau_d
        return 0.0, tau_d

    def params(self):
        return {"c": self.c}
