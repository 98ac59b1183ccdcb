"""Readable specification of :meth:`HybridDevice.tick` (plain pymunk properties, no
shortcuts): tests/test_envs.py checks the optimised tick gives bit-identical states.

Each substep is velocity Verlet (kick-drift-kick) with pymunk drifting the angles: a half kick
with every torque at the substep's start, ``space.step`` moving the angles with the half-step
velocities (no torque on the bodies, so pymunk leaves the velocities alone), then a half kick
with the position-dependent torques (grip spring, hand servo spring, Dahl strain) at the new
angles; the velocity-dependent and zero-order-held torques are held over the substep.
"""

from __future__ import annotations

from hapticgym.envs.device.device import _stick_slide


def tick_reference(self, brake_cmd: float, motor_cmd: float, hand_force: float = 0.0,
                   hand_ref: float = 0.0, hand_ref_vel: float = 0.0, hand_k: float = 0.0,
                   hand_b: float = 0.0, external: float = 0.0) -> None:
    """One control tick of ``self`` (a HybridDevice), written for reading."""
    if self.preset.computational_delay:
        (brake_cmd, motor_cmd), self.pending = self.pending, (brake_cmd, motor_cmd)
    brake, motor, mech = self.brake, self.motor, self.mech
    brake.command(brake_cmd)
    motor.command(motor_cmd)
    rotor, handb, space = mech.rotor, mech.hand, mech.space
    J, Jh = rotor.moment, handb.moment
    h = self.h
    b = mech.damping
    kg, bg = self.k_grip, self.b_grip
    work = dict(brake=0.0, spring=0.0, motor=0.0, damping=0.0, grip_damping=0.0)
    distance = 0.0
    sums = dict(brake=0.0, spring=0.0, motor=0.0, grip_damping=0.0)
    e_el = e_cu = e_bc = 0.0
    th, w = rotor.angle, rotor.angular_velocity
    thh, wh = handb.angle, handb.angular_velocity

    def kick(th, w, thh, held, reach_time):
        """Half kick of the rotor from velocity w; returns (new velocity, distance, spring)."""
        spring = kg * (thh - th)
        tau_other = held + spring
        tau_b = brake.rotor_torque(th, w, tau_other, J, 0.5 * h, reach_time)
        cap = brake.capacity
        if brake.stuck:  # the brake stops the rotor inside the half kick: work of the slide
            w_new, d = 0.0, _stick_slide(w, tau_other, cap, J)
            work["brake"] -= cap * abs(d)
        else:
            w_new = w + 0.5 * h / J * (tau_other + tau_b)
            d = 0.5 * h * 0.5 * (w + w_new)
            work["brake"] += tau_b * d
        work["spring"] += spring * d
        sums["brake"] += tau_b
        sums["spring"] += spring
        return w_new, d, spring

    for _ in range(self.substeps):
        tau_m = motor.torque(h, w, th)
        brake.update_electrical(h)
        tau_d = -b * w
        g_damp = bg * (wh - w)
        held = tau_m + g_damp + external + tau_d
        hand_held = hand_force + hand_b * (hand_ref_vel - wh) - g_damp + hand_k * hand_ref
        w_half, d1, spring = kick(th, w, thh, held, 0.0)
        wh += 0.5 * h / Jh * (hand_held - hand_k * thh - spring)
        rotor.angular_velocity = w_half
        handb.angular_velocity = wh
        space.step(h)
        th, thh = rotor.angle, handb.angle
        w, d2, spring = kick(th, w_half, thh, held, 0.0)
        wh += 0.5 * h / Jh * (hand_held - hand_k * thh - spring)
        d = d1 + d2
        work["motor"] += tau_m * d
        work["damping"] += tau_d * d
        work["grip_damping"] += g_damp * d
        distance += d
        sums["motor"] += tau_m
        sums["grip_damping"] += g_damp
        i = motor.current
        e_el += motor.voltage * i
        e_cu += i * i
        ic = brake.current
        e_bc += ic * ic
    rotor.angular_velocity = w
    handb.angular_velocity = wh
    n = self.substeps
    self.tau_brake = sums["brake"] / (2 * n)
    self.tau_grip = sums["spring"] / (2 * n) + sums["grip_damping"] / n
    self.tau_motor = sums["motor"] / n
    self.work_brake += work["brake"]
    self.work_motor += work["motor"]
    self.work_grip += work["spring"] + work["grip_damping"]
    self.work_external += external * distance
    self.work_damping += work["damping"]
    self.motor_electrical += e_el * h
    self.motor_copper += e_cu * (motor.p.resistance * h)
    self.brake_copper += e_bc * (brake.p.coil_resistance * h)
    f = abs(brake.friction)
    if f > self.brake_peak_friction:
        self.brake_peak_friction = f
    self.t += self.dt
    self.sensors.measure(rotor.angle, self.tau_brake, self.tau_grip)
