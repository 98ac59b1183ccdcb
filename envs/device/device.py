"""The rotary hybrid device: brake and DC motor in parallel on one shaft, a hand on the handle,
sampled by a controller at ``control_rate`` with zero-order hold and optional one-sample
computational delay; ``substeps`` physics steps per control tick (docs/design.md, device physics).

:meth:`HybridDevice.tick` is the hot path (millions of calls): plain floats, no numpy.
"""

from __future__ import annotations

import numpy as np
from pymunk._chipmunk_cffi import lib as _cp

from ..presets import DevicePreset
from ..users import HandParams
from .brake import Brake
from .mechanics import Mechanics
from .motor import DCMotor
from .sensors import Sensors

# pymunk's C entry points (what Body.angle / Body.angular_velocity / Body.torque and
# Space.step call); used directly in the hot loop to skip the Python property wrappers.
_GET_ANGLE = _cp.cpBodyGetAngle
_GET_W = _cp.cpBodyGetAngularVelocity
_SET_TORQUE = _cp.cpBodySetTorque
_STEP = _cp.cpSpaceStep


class HybridDevice:
    """Device physics + sensors. Commands are a brake torque request [N·m, >= 0] and a motor
    command (output torque [N·m] for a current-driven motor, voltage [V] for a voltage drive)."""

    def __init__(self, preset: DevicePreset, hand: HandParams | None = None):
        self.preset = preset
        self.dt = preset.dt
        self.substeps = preset.substeps
        self.h = self.dt / self.substeps
        self.hand_params = hand if hand is not None else preset.hand
        self.mech = Mechanics(preset.mechanics, self.hand_params.inertia)
        self.brake = Brake(preset.brake, self.dt)
        self.motor = DCMotor(preset.motor)
        self.sensors = Sensors(preset.sensors, self.dt)
        # hot-loop constants (tick)
        self._rb, self._hb = self.mech.rotor._body, self.mech.hand._body
        self._sp = self.mech.space._space
        self._J = self.mech.rotor.moment
        self._damping = self.mech.damping
        self._R = self.motor.p.resistance
        self._rc = self.brake.p.coil_resistance
        self._substep_range = range(self.substeps)
        bp = preset.brake
        self._linear_brake = (tuple(bp.qs_poly) == (1.0, 0.0, 0.0)
                              and self.brake._queue is None)
        self._rated_torque = bp.rated_torque
        self._rated_current = bp.rated_current
        self.reset(0.0, np.random.default_rng(0))

    def reset(self, theta: float, rng: np.random.Generator, hand: HandParams | None = None) -> None:
        if hand is not None and hand.inertia != self.hand_params.inertia:
            self.mech.hand.moment = hand.inertia
        if hand is not None:
            self.hand_params = hand
        hp = self.hand_params
        self.k_grip, self.b_grip = hp.grip_stiffness, hp.grip_damping
        self.mech.reset(theta)
        self.brake.reset()
        self.brake.set_angle(theta)
        self.motor.reset()
        self.sensors.reset(theta, rng)
        self.t = 0.0
        self.pending = (0.0, 0.0)  # commands waiting one sample (computational delay)
        # last-substep torques on the rotor [N·m]
        self.tau_brake = 0.0
        self.tau_motor = 0.0
        self.tau_grip = 0.0
        # energy bookkeeping [J] (work done on the rotor by each torque)
        self.work_brake = 0.0
        self.work_motor = 0.0
        self.work_grip = 0.0
        self.work_external = 0.0
        self.work_damping = 0.0
        self.motor_electrical = 0.0  # integral of v*i (amplifier output) [J]
        self.motor_copper = 0.0      # integral of R i^2 [J]
        self.brake_copper = 0.0      # integral of R_coil i^2 (first-order coil: i^2 * R) [J]
        self.brake_peak_friction = 0.0

    @property
    def theta(self) -> float:
        return self.mech.rotor.angle

    @property
    def omega(self) -> float:
        return self.mech.rotor.angular_velocity

    def kinetic_energy(self) -> float:
        r, h = self.mech.rotor, self.mech.hand
        return 0.5 * (r.moment * r.angular_velocity ** 2 + h.moment * h.angular_velocity ** 2)

    def grip_energy(self) -> float:
        d = self.mech.hand.angle - self.mech.rotor.angle
        return 0.5 * self.k_grip * d * d

    def tick(self, brake_cmd: float, motor_cmd: float, hand_force: float = 0.0,
             hand_ref: float = 0.0, hand_ref_vel: float = 0.0, hand_k: float = 0.0,
             hand_b: float = 0.0, external: float = 0.0) -> None:
        """One control tick: latch the commands (ZOH, optional one-sample delay), integrate
        ``substeps`` physics steps with the hand intent ``hand_force + hand_k (hand_ref -
        theta_h) + hand_b (hand_ref_vel - omega_h)`` [N·m] and an external rotor torque, then
        sample the sensors.

        Optimised equivalent of the readable loop in tests/tick_reference.py (bit-identical
        states, checked by tests/test_envs.py): the pymunk bodies are read and written through pymunk's C
        functions directly (the same calls the ``Body`` properties and ``Space.step`` make, minus
        their Python wrappers), attribute lookups are hoisted out of the substep loop, and the
        brake's command inversion is skipped for a linear current-torque curve, where Newton's
        iteration in :meth:`Brake.current_for_torque` returns its start value exactly."""
        if self.preset.computational_delay:
            (brake_cmd, motor_cmd), self.pending = self.pending, (brake_cmd, motor_cmd)
        brake, motor = self.brake, self.motor
        if self._linear_brake:
            y = brake_cmd / self._rated_torque
            y = 0.0 if y < 0.0 else (1.0 if y > 1.0 else y)
            brake.current_cmd = y * self._rated_current if y != 0.0 else 0.0
        else:
            brake.command(brake_cmd)
        motor.command_value = motor_cmd
        rb, hb, sp = self._rb, self._hb, self._sp
        get_a, get_w, set_t, step = _GET_ANGLE, _GET_W, _SET_TORQUE, _STEP
        J = self._J
        h = self.h
        b = self._damping
        kg, bg = self.k_grip, self.b_grip
        R = self._R
        rc = self._rc
        m_torque = motor.torque
        b_elec = brake.update_electrical
        b_rotor = brake.rotor_torque
        wb = wm = wg = we = wd = 0.0
        e_el = e_cu = e_bc = 0.0
        tau_b = tau_m = tau_g = 0.0
        th, w, thh, wh = get_a(rb), get_w(rb), get_a(hb), get_w(hb)
        for _ in self._substep_range:
            tau_g = kg * (thh - th) + bg * (wh - w)
            tau_m = m_torque(h, w, th)
            b_elec(h)
            tau_d = -b * w
            tau_other = tau_m + tau_g + external + tau_d
            tau_b = b_rotor(th, w, tau_other, J, h)
            set_t(rb, tau_other + tau_b)
            set_t(hb, hand_force + hand_k * (hand_ref - thh) + hand_b * (hand_ref_vel - wh)
                  - tau_g)
            step(sp, h)
            th, w, thh, wh = get_a(rb), get_w(rb), get_a(hb), get_w(hb)  # next substep's state
            dth = w * h
            wb += tau_b * dth
            wm += tau_m * dth
            wg += tau_g * dth
            we += external * dth
            wd += tau_d * dth
            i = motor.current
            e_el += motor.voltage * i * h
            e_cu += R * i * i * h
            ic = brake.current
            e_bc += rc * ic * ic * h
        self.tau_brake, self.tau_motor, self.tau_grip = tau_b, tau_m, tau_g
        self.work_brake += wb
        self.work_motor += wm
        self.work_grip += wg
        self.work_external += we
        self.work_damping += wd
        self.motor_electrical += e_el
        self.motor_copper += e_cu
        self.brake_copper += e_bc
        f = brake.friction if brake.friction > 0 else -brake.friction
        if f > self.brake_peak_friction:
            self.brake_peak_friction = f
        self.t += self.dt
        self.sensors.measure(th, tau_b, tau_g)
