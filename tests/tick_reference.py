"""Readable specification of :meth:`HybridDevice.tick` (plain pymunk properties, no
shortcuts): tests/test_envs.py checks the optimised tick gives bit-identical states."""

from __future__ import annotations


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
    J = rotor.moment
    h = self.h
    b = mech.damping
    kg, bg = self.k_grip, self.b_grip
    R = motor.p.resistance
    rc = brake.p.coil_resistance
    wb = wm = wg = we = wd = 0.0
    e_el = e_cu = e_bc = 0.0
    tau_b = tau_m = tau_g = 0.0
    for _ in range(self.substeps):
        th = rotor.angle
        w = rotor.angular_velocity
        thh = handb.angle
        wh = handb.angular_velocity
        tau_g = kg * (thh - th) + bg * (wh - w)
        tau_m = motor.torque(h, w, th)
        brake.update_electrical(h)
        tau_d = -b * w
        tau_other = tau_m + tau_g + external + tau_d
        tau_b = brake.rotor_torque(th, w, tau_other, J, h)
        rotor.torque = tau_other + tau_b
        handb.torque = (hand_force + hand_k * (hand_ref - thh) + hand_b * (hand_ref_vel - wh)
                        - tau_g)
        space.step(h)
        dth = rotor.angular_velocity * h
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
    self.sensors.measure(rotor.angle, tau_b, tau_g)
