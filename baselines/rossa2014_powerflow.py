"""Interaction power flow partitioning (Rossa, Lozada & Micaelli).

Power P = (-M_h*) theta_dot* (Rossa, Lozada & Micaelli eq. 2; here M_h* = tau_d, the desired torque, and
theta_dot* the controller's velocity estimate). Three variants:

| name | brake gets abs(tau_d) when | otherwise |
|---|---|---|
| ``power_flow`` (eq. 3) | P >= 0 (times abs(sgn(theta_dot)): zero at rest) | motor tau_d |
| ``power_flow_measurement`` (eq. 5) | P >= 0 and the user torque opposes tau_d with at least min(abs(tau_d), motor peak) | motor tau_d |
| ``power_flow_detection`` (eq. 6) | P >= 0 and a user torque is detected (abs(M_z) > threshold) | motor tau_d |

Reading of the printed equations (the seed's slips): eq. 3 writes the brake torque as
``M_z sgn(theta_dot)`` and eq. 5 ``M_z* sgn(theta_dot)``; from the text ("the brake is activated
to dissipate energy", Fig. 3) the brake renders the desired torque, so its request is
abs(tau_d) (a brake request is a magnitude). In eq. 3 the factor sgn(theta_dot) makes the brake
torque zero at exactly zero velocity; ``zero_velocity`` sets the velocity below which the
estimate counts as zero (default 0: only an exactly zero estimate). In eq. 5-6 the torque
condition is what decides at zero velocity (Rossa, Lozada & Micaelli §3: "define the behavior of the system when
the velocity is zero"), so there the request is abs(tau_d). ``M_z >= M_h`` of eq. 5 is read with
signs: the user pushes against tau_d, -sgn(tau_d) M_z >= abs(tau_d).

The user torque M_z is the series transducer "between the handle and the brake" (Rossa, Lozada & Micaelli §2),
the observation field ``user_torque`` (positive pushes towards +theta).
"""

from __future__ import annotations

from .base import Partitioner, power, sgn


class PowerFlow(Partitioner):
    """Rossa, Lozada & Micaelli eq. 3: brake when P >= 0, motor when P < 0."""

    name = "power_flow"
    paper = "Rossa, Lozada & Micaelli eq. 3"

    def __init__(self, preset, obs_fields=None, zero_velocity: float = 0.0):
        self.zero_velocity = float(zero_velocity)  # rad/s; default: exact zero only
        super().__init__(preset, obs_fields)

    def partition(self, o):
        tau_d, w = o["tau_d"], o["omega"]
        if power(tau_d, w) >= 0.0:
            moving = abs(w) > self.zero_velocity
            return (abs(tau_d) if moving else 0.0), 0.0
        return 0.0, tau_d

    def params(self):
        return {"zero_velocity": self.zero_velocity}


class PowerFlowMeasurement(Partitioner):
    """Rossa, Lozada & Micaelli eq. 5: keep the brake only while the measured user torque is at least the
    desired torque (the user still pushes in); otherwise the motor renders tau_d."""

    name = "power_flow_measurement"
    paper = "Rossa, Lozada & Micaelli eq. 5"
    requires = ("user_torque",)

    def __init__(self, preset, obs_fields=None, motor_limit: bool = True):
        # Rossa, Lozada & Micaelli §3: "if motors and brakes do not have the same torque capacity, the measured
        # torque must be compared to the maximum torque of the motor to avoid undesirable
        # vibration at the transition brake/motor": the threshold is min(|tau_d|, motor peak).
        self.motor_limit = bool(motor_limit)
        self.motor_max = preset.motor.max_output_torque
        super().__init__(preset, obs_fields)

    def partition(self, o):
        tau_d = o["tau_d"]
        ref = min(abs(tau_d), self.motor_max) if self.motor_limit else abs(tau_d)
        pushing = -sgn(tau_d) * o["user_torque"] >= ref
        if power(tau_d, o["omega"]) >= 0.0 and pushing:
            return abs(tau_d), 0.0
        return 0.0, tau_d

    def params(self):
        return {"motor_limit": self.motor_limit}


class PowerFlowDetection(Partitioner):
    """Rossa, Lozada & Micaelli eq. 6: keep the brake while any user torque is detected (M_z != 0), so the
    transition waits until the user lets go (the "inherent delay" of Rossa, Lozada & Micaelli §4)."""

    name = "power_flow_detection"
    paper = "Rossa, Lozada & Micaelli eq. 6"
    requires = ("user_torque",)

    def __init__(self, preset, obs_fields=None, threshold: float = 0.005):
        # ASSUMPTION: detection threshold 5 mN·m (1.25 % of the 400 mN·m brake, 5x the
        # transducer noise of the rossa_mr preset); Rossa, Lozada & Micaelli only says "M_z != 0".
        self.threshold = float(threshold)
        super().__init__(preset, obs_fields)

    def partition(self, o):
        tau_d = o["tau_d"]
        detected = abs(o["user_torque"]) > self.threshold
        if power(tau_d, o["omega"]) >= 0.0 and detected:
            return abs(tau_d), 0.0
        return 0.0, tau_d

    def params(self):
        return {"threshold": self.threshold}
