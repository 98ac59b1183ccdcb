"""Rigid-body mechanics of the rotary hybrid device on one pymunk space (docs/design.md, device physics).

Two bodies rotate about fixed pivots: the rotor/handle (brake and motor rotors reflected through
their ratios, plus the handle) and the user's hand, expressed as an equivalent rotary inertia at
the output. The hand is coupled to the handle by a damped spring (grip impedance); the coupling,
the actuator torques and the viscous damping are applied as body torques every physics substep
(pymunk clears ``body.torque`` after each ``space.step``), so every torque on the rotor is known
to the brake's Karnopp stick computation.
"""

from __future__ import annotations

from dataclasses import dataclass

import pymunk

from ..validation import param


@dataclass(frozen=True)
class MechanicsParams:
    """Rotor parameters at the output shaft (SI)."""

    inertia: float = param(3e-5, "kg·m²", 0.0, 10.0, "rotor + handle inertia at output",
                           lo_open=True)
    viscous_damping: float = param(1e-4, "N·m·s/rad", 0.0, 100.0, "viscous friction b")
    max_angle: float = param(6.0, "rad", 0.0, 1e3, "valid range |theta| (beyond: blow-up)",
                             lo_open=True)
    max_speed: float = param(200.0, "rad/s", 0.0, 1e5, "valid range |omega|", lo_open=True)
    effects: tuple[str, ...] = param(("viscous_damping",), src="named effects switched on")

    def check(self, where: str) -> None:
        from ..effects import check_effects
        check_effects(self.effects, f"{where}: effects")


class Mechanics:
    """pymunk space with the rotor and (optionally) the hand body."""

    def __init__(self, p: MechanicsParams, hand_inertia: float):
        self.p = p
        self.damping = p.viscous_damping if "viscous_damping" in p.effects else 0.0
        space = pymunk.Space()
        space.iterations = 1  # pivots through the centres of mass: nothing for the solver to fix
        self.rotor = pymunk.Body(1.0, p.inertia)
        self.hand = pymunk.Body(1.0, hand_inertia)
        for body in (self.rotor, self.hand):
            space.add(body, pymunk.PivotJoint(space.static_body, body, (0.0, 0.0)))
        self.space = space

    def reset(self, theta: float = 0.0, omega: float = 0.0, hand_theta: float | None = None) -> None:
        for body, th in ((self.rotor, theta), (self.hand, theta if hand_theta is None else hand_theta)):
            body.angle = th
            body.angular_velocity = omega
            body.velocity = (0.0, 0.0)
            body.position = (0.0, 0.0)
            body.torque = 0.0
