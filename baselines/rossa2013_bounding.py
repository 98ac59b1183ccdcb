"""Energy- and stiffness-bounding partitioning (Rossa, Lozada & Micaelli 2013).

Source: the abstract of C. Rossa, J. Lozada, A. Micaelli, "Stable Haptic Interaction Using
Passive and Active Actuators", ICRA 2013 (doi 10.1109/ICRA.2013.6630901). The full text was not
available; only the abstract was. What the abstract states, and how this module uses it:

| the abstract says | here |
|---|---|
| "brakes are intrinsically stable, an active device is limited in terms of stiffness" | the motor's share of the virtual stiffness is bounded; the brake's is not |
| "the stability is however improved if the brake simulates a physical damping" | while the user presses into the object the brake adds a damping torque ``brake_damping``·\\|θ̇\\|, counted as physical damping in the motor's stiffness bound |
| "the stiffness is improved by engaging both actuators to create resistive forces" | while the interaction is resistive (P = −τ_d·θ̇ > 0, the user moves against τ_d) both actuators render τ_d: the motor up to its bound, the brake the rest |
| "an energy and a stiffness-bounding algorithms ... assure the stability of the coupled system" | stiffness bounding: motor stiffness ≤ ``margin``·2(b + brake_damping)/T; energy bounding: the motor delivers energy to the user only while the device port has absorbed more than it returned |

Everything else is this module's reconstruction, marked ASSUMPTION below: the stiffness bound
is the sampled-data passivity condition b > K·T/2 of Colgate & Schenkel 1997 (the condition the
abstract's "passivity condition analysis" refers to by name; its own derivation is not in the
abstract), with the brake's damping added to the device damping b; the local stiffness of the
virtual object is estimated from the controller's own signals, K̂ = \\|Δτ_d / Δθ\\| over one tick
(τ_d is computed from the measured angle); the energy tank is the passivity observer of the
device's port, E = Σ −τ̂_r·θ̇·T over the episode, with τ̂_r the torques the controller
commanded the tick before (the brake's signed against the motion); when the interaction is not
resistive (release, or an active object) the brake is off (it cannot push, and holding it would
be stiction) and the motor renders τ_d, scaled down whenever its power τ_m·θ̇ would take more
than E out of the tank in this tick.
"""

from __future__ import annotations

from .base import Partitioner, power, sgn

# ASSUMPTION: handle speeds in the press/release protocol are O(1-10) rad/s (the same reference
# as the agents' observation scale, agents/wrappers.py OMEGA_SCALE); the default brake damping
# reaches the rated brake torque at 10 rad/s.
OMEGA_REF = 10.0  # rad/s
# ASSUMPTION: 10 % below the passivity bound, for the velocity filter and the brake's coil lag
# that the bound does not model.
MARGIN = 0.9


class EnergyStiffnessBounding(Partitioner):
    """Resistive interaction: the motor renders τ_d up to the stiffness bound, the brake the rest
    plus its damping; otherwise the motor alone, energy-bounded (module docstring)."""

    name = "energy_stiffness_bounding"
    paper = "Rossa, Lozada & Micaelli 2013 (abstract)"

    def __init__(self, preset, obs_fields=None, brake_damping: float | None = None,
                 margin: float = MARGIN):
        self.brake_damping = float(preset.brake.rated_torque / OMEGA_REF
                                   if brake_damping is None else brake_damping)  # N·m·s/rad
        self.margin = float(margin)
        b = preset.mechanics.viscous_damping  # N·m·s/rad, the device's physical damping
        self.k_bound = self.margin * 2.0 * (b + self.brake_damping) / preset.dt  # N·m/rad
        self.rated = preset.brake.rated_torque
        super().__init__(preset, obs_fields)

    def _reset(self):
        self.energy = 0.0        # J, the port's absorbed energy (passivity observer)
        self.k_hat = 0.0         # N·m/rad, local stiffness estimate
        self.prev = None         # (theta, tau_d) of the last tick
        self.resistive = False   # the mode, kept while the velocity is exactly zero
        self.tau_r = 0.0         # N·m, the signed torque commanded last tick (brake + motor)

    def partition(self, o):
        tau_d, w, th = o["tau_d"], o["omega"], o["theta"]
        # energy the device absorbed over the last tick (positive: from the user)
        self.energy = max(0.0, self.energy - self.tau_r * w * self.dt)
        if self.prev is not None:
            dth, dtau = th - self.prev[0], tau_d - self.prev[1]
            if dth != 0.0:
                self.k_hat = abs(dtau / dth)
        if tau_d == 0.0:
            self.k_hat = 0.0
        self.prev = (th, tau_d)
        p = power(tau_d, w)
        if w != 0.0:
            self.resistive = p > 0.0
        if tau_d == 0.0:
            brake, motor = 0.0, 0.0
        elif self.resistive:
            share = 1.0 if self.k_hat <= self.k_bound else self.k_bound / self.k_hat
            motor = share * tau_d
            brake = (1.0 - share) * abs(tau_d) + self.brake_damping * abs(w)
        else:
            brake, motor = 0.0, tau_d
            out = motor * w * self.dt  # J the motor would give the user this tick
            if out > self.energy:
                motor *= self.energy / out
        brake_signed = -sgn(w) * min(brake, self.rated)
        self.tau_r = brake_signed + motor
        return brake, motor

    def params(self):
        return {"brake_damping": self.brake_damping, "margin": self.margin}
