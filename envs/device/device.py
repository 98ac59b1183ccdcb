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
from ..validation import ConfigError
from .amplifier import limit_current
from .brake import Brake
from .mechanics import Mechanics
from .motor import DCMotor
from .sensors import Sensors

# pymunk's C entry points (what Body.angle / Body.angular_velocity (get and set) and
# Space.step call); used directly in the hot loop to skip the Python property wrappers.
_GET_ANGLE = _cp.cpBodyGetAngle
_GET_W = _cp.cpBodyGetAngularVelocity
_SET_W = _cp.cpBodySetAngularVelocity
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
        if self.brake.has_stribeck:
            raise ConfigError("drag_stribeck: the Stribeck drag is a form of the prescribed-motion "
                              "brake (the calibration's brake rig); the device's free-rotor "
                              "integrator does not carry a speed-dependent capacity")
        if self.brake.keeps_strain:
            raise ConfigError("backlash_release: a brake rotor that keeps its strain inside the "
                              "dead band is a form of the prescribed-motion brake (the "
                              "calibration's brake rig); the device's shaft model needs 1")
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
        self._linear_brake = self.brake._linear and self.brake._queue is None
        self._rated_torque = bp.rated_torque
        self._rated_current = bp.rated_current
        # 0: Karnopp, 1: Dahl (both inlined in tick), 2: with backlash (Brake.rotor_torque)
        self._brake_mode = 2 if self.brake.has_backlash else (1 if self.brake.has_dahl else 0)
        self.reset(0.0, np.random.default_rng(0))

    def reset(self, theta: float, rng: np.random.Generator, hand: HandParams | None = None) -> None:
        if hand is not None and hand.inertia != self.hand_params.inertia:
            self.mech.hand.moment = hand.inertia
        if hand is not None:
            self.hand_params = hand
        hp = self.hand_params
        self.k_grip, self.b_grip = hp.grip_stiffness, hp.grip_damping
        self.mech.reset(theta)
        self._Jh = self.mech.hand.moment
        h = self.h
        # what tick reads, in one tuple: bodies, space, J, h, h/2, h/4, the rotor's half-kick
        # gain (h/2)/J and stopping gain J/(h/2), the hand's half-kick gain, brake mode, damping,
        # grip k and b, the per-substep part methods, and the constants of the motor's current
        # loop and the brake coil where tick inlines them (None: it calls DCMotor.torque /
        # Brake.update_electrical)
        self._tick_constants = (
            self._rb, self._hb, self._sp, self._J, h, 0.5 * h, 0.5 * (0.5 * h),
            (0.5 * h) / self._J, self._J / (0.5 * h), (0.5 * h) / self._Jh, self._brake_mode,
            self._damping,
            self.k_grip, self.b_grip, self.motor.torque, self.brake.update_electrical,
            self.brake.rotor_torque, self.brake._dahl,
            self.motor.pi_constants(h), self.brake.lag_constants(h))
        self.brake.reset()
        self.brake.set_angle(theta)
        self.motor.reset()
        self.sensors.reset(theta, rng)
        self.t = 0.0
        # the rotor's angle [rad] and velocity [rad/s] at the end of the last tick (its state,
        # as tick left it in the rotor body)
        self.tick_theta, self.tick_omega = self.theta, self.omega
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
        sample the sensors with the tick's mean brake and grip torques.

        Each substep is a velocity-Verlet (kick-drift-kick) step: a half kick with the torques
        at the substep's start, pymunk's ``space.step`` drifting the angles with the half-step
        velocities, then a half kick with the position-dependent torques (grip spring, hand
        servo spring, Dahl strain) at the new angles. Zero-order-held torques (motor, external,
        hand force) are integrated exactly, velocity-dependent ones (viscous and grip damping)
        are held from the substep's start, and the scheme is symplectic for the springs.
        Karnopp's stick is resolved in each half kick (the brake stops the rotor at its end if
        its capacity suffices); with backlash the brake acts only in the kicks where the shaft
        bears on an edge of the dead band. Work is booked per half kick as torque times the mean velocity
        (so the kinetic-energy books close exactly); when the brake stops the rotor inside a half
        kick, the work is that of the slide at capacity up to the stop.

        Optimised equivalent of the readable loop in tests/tick_reference.py (bit-identical
        states, checked by tests/test_envs.py): the pymunk bodies are read and written through
        pymunk's C functions directly (the same calls the ``Body`` properties and ``Space.step``
        make, minus their Python wrappers), attribute lookups are hoisted out of the substep
        loop, and the brake's command inversion is skipped for a linear current-torque curve,
        where Newton's iteration in :meth:`Brake.current_for_torque` returns its start value
        exactly."""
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
        (rb, hb, sp, J, h, hh, hq, kr, J_hh, kh, mode, b, kg, bg, m_torque, b_elec, b_rotor,
         b_dahl, m_inline, c_inline) = self._tick_constants
        if m_inline is not None:  # DCMotor.torque's current drive (pi_current_step), inlined
            (m_gain, i_max, ce, ratio, a_m, kp_kdt, den_m, a_r, kdt, kp, v_max, L_m,
             R_m) = m_inline
            i_ref = motor_cmd / m_gain
            i_min, v_min = -i_max, -v_max
            i_ref = i_max if i_ref > i_max else (i_min if i_ref < i_min else i_ref)
            im, integ, vm = motor.current, motor.integrator, motor.voltage
        if c_inline is not None:  # Brake.update_electrical, inlined
            lag_k, i_rated, t_rated, a1, a2, a3, sat, drag = c_inline
            i_cmd, ic, x = brake.current_cmd, brake.current, brake.x_prev
        get_a, get_w, set_w, step = _GET_ANGLE, _GET_W, _SET_W, _STEP
        wb = wm = wg = wd = wgd = dist = 0.0  # works [J], distance [rad]
        e_el = e_cu = e_bc = 0.0
        sb = sm = ss = sgd = 0.0  # sums of the kicks' torques (tick means)
        stuck = False
        th, w, thh, wh = get_a(rb), get_w(rb), get_a(hb), get_w(hb)
        spring = kg * (thh - th)
        for _ in self._substep_range:
            if m_inline is not None:
                emf = ce * w * ratio
                i_new = (a_m * im + kp_kdt * i_ref + integ - emf) / den_m
                integ_new = integ + kdt * (i_ref - i_new)
                v = kp * (i_ref - i_new) + integ_new
                if v > v_max or v < v_min:  # voltage saturation, the integrator holds
                    v = v_max if v > 0 else v_min
                    i_new = (a_m * im + v - emf) / a_r
                    integ_new = integ
                if not i_min <= i_new <= i_max:
                    i_new, v = limit_current(im, i_new, v, emf, h, L_m, R_m, i_max)
                im, integ, vm = i_new, integ_new, v
                tau_m = m_gain * i_new    # held over the substep
            else:
                tau_m = m_torque(h, w, th)
                im, vm = motor.current, motor.voltage
            if c_inline is not None:
                ic = i_cmd if lag_k is None else ic + (i_cmd - ic) * lag_k
                x = ic / i_rated
                if x < 0.0:
                    x = 0.0
                tau_c = t_rated * ((a3 * x + a2) * x + a1) * x
                if sat and tau_c > t_rated:
                    tau_c = t_rated
                tau_c = tau_c if tau_c > 0.0 else 0.0
                cap = tau_c + drag
                if mode:
                    brake.capacity = cap  # read by Brake.rotor_torque and Brake._dahl
            else:
                b_elec(h)
                cap = brake.capacity
                ic = brake.current
            tau_d = -b * w
            g_damp = bg * (wh - w)
            held = tau_m + g_damp + external + tau_d
            hand_held = hand_force + hand_b * (hand_ref_vel - wh) - g_damp + hand_k * hand_ref
            # first half kick, all torques at the substep's start (the spring at these angles
            # is the previous second kick's)
            tau_other = held + spring
            if mode == 0:  # Karnopp without backlash, inlined (Brake.rotor_torque's rule)
                tau_b = -(tau_other + w * J_hh)
                stuck = -cap <= tau_b <= cap
                if not stuck:
                    tau_b = -cap if w + tau_other * kr > 0 else cap
            elif mode == 1:  # Dahl without backlash: the strain is already at theta
                f = brake.friction
                f = 0.0 if cap <= 0.0 else (cap if f > cap else (-cap if f < -cap else f))
                brake.friction = f
                tau_b = -f
            else:
                tau_b = b_rotor(th, w, tau_other, J, hh, 0.0)
                stuck = brake.stuck
            if stuck:
                w1, d1 = 0.0, _stick_slide(w, tau_other, cap, J)
                wb -= cap * (d1 if d1 > 0.0 else -d1)
            else:
                w1 = w + kr * (tau_other + tau_b)
                d1 = hq * (w + w1)
                wb += tau_b * d1
            wg += spring * d1
            sb += tau_b
            ss += spring
            wh += kh * (hand_held - hand_k * thh - spring)
            set_w(rb, w1)
            set_w(hb, wh)
            step(sp, h)                   # drift: angles advance with the half-step velocities
            th, thh = get_a(rb), get_a(hb)
            # second half kick, the position-dependent torques at the new angles
            spring = kg * (thh - th)
            tau_other = held + spring
            if mode == 0:
                tau_b = -(tau_other + w1 * J_hh)
                stuck = -cap <= tau_b <= cap
                if not stuck:
                    tau_b = -cap if w1 + tau_other * kr > 0 else cap
            elif mode == 1:
                b_dahl(th - brake.theta_b)
                brake.theta_b = th
                tau_b = -brake.friction
            else:
                tau_b = b_rotor(th, w1, tau_other, J, hh, 0.0)
                stuck = brake.stuck
            if stuck:
                w, d2 = 0.0, _stick_slide(w1, tau_other, cap, J)
                wb -= cap * (d2 if d2 > 0.0 else -d2)
            else:
                w = w1 + kr * (tau_other + tau_b)
                d2 = hq * (w1 + w)
                wb += tau_b * d2
            wg += spring * d2
            sb += tau_b
            ss += spring
            wh += kh * (hand_held - hand_k * thh - spring)
            d = d1 + d2
            wm += tau_m * d
            wd += tau_d * d
            wgd += g_damp * d
            dist += d
            sm += tau_m
            sgd += g_damp
            e_el += vm * im
            e_cu += im * im
            e_bc += ic * ic
        set_w(rb, w)
        set_w(hb, wh)
        if m_inline is not None:
            motor.current, motor.integrator, motor.voltage = im, integ, vm
        if c_inline is not None:
            brake.current, brake.x_prev, brake.tau_c, brake.capacity = ic, x, tau_c, cap
        if mode == 0:  # the state Brake.rotor_torque would have left
            brake.friction, brake.stuck = -tau_b, stuck
        n = self.substeps
        self.tau_brake = sb / (2 * n)
        self.tau_grip = ss / (2 * n) + sgd / n
        self.tau_motor = sm / n
        self.work_brake += wb
        self.work_motor += wm
        self.work_grip += wg + wgd
        self.work_external += external * dist
        self.work_damping += wd
        e_el *= h
        e_cu *= self._R * h
        e_bc *= self._rc * h
        self.motor_electrical += e_el
        self.motor_copper += e_cu
        self.brake_copper += e_bc
        f = brake.friction if brake.friction > 0 else -brake.friction
        if f > self.brake_peak_friction:
            self.brake_peak_friction = f
        self.t += self.dt
        self.tick_theta, self.tick_omega = th, w
        self.sensors.measure(th, self.tau_brake, self.tau_grip)


def _stick_slide(w: float, tau_other: float, cap: float, inertia: float) -> float:
    """Signed distance [rad] a rotor at ``w`` [rad/s] slides before a brake of capacity ``cap``
    [N·m] stops it against the other torques ``tau_other`` [N·m] (Coulomb deceleration
    ``cap - sgn(w) tau_other > 0``, which a stop inside the half kick implies)."""
    if w == 0.0:
        return 0.0
    decel = cap - tau_other if w > 0.0 else cap + tau_other
    return 0.5 * w * inertia * (w if w > 0.0 else -w) / decel
