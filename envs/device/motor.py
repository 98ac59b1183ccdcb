"""DC motor with armature dynamics and its amplifier (docs/design.md, device physics).

Armature: ``L di/dt + R i + Ce omega_m = v``, torque ``Cm i`` at the motor shaft, ``ratio`` times
that at the output (Ge et al. eq. 6-8 give one set of numbers). Two amplifier modes:

- ``current``: the usual haptic mode. The command is an output torque; a PI current loop
  (the same closed loop as Dills et al. eq. 2) drives the armature, against the back-EMF.
- ``voltage``: the command is the armature voltage (Ge et al.'s dual loop closes position and
  current loops around it).

Current and voltage saturate; the amplifier is :mod:`.amplifier` (implicit, stable for any dt);
the current limit lowers the applied voltage (:func:`.amplifier.limit_current`), so the armature
equation holds at the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..validation import param
from .amplifier import limit_current, pi_current_step, voltage_step


@dataclass(frozen=True)
class MotorParams:
    """DC motor and amplifier parameters (SI; torques at the motor shaft unless stated)."""

    torque_constant: float = param(0.034, "N·m/A", 0.0, 100.0, "Cm", lo_open=True)
    back_emf_constant: float = param(0.034, "V·s/rad", 0.0, 100.0, "Ce")
    resistance: float = param(2.0, "Ω", 0.0, 1e4, "armature resistance", lo_open=True)
    inductance: float = param(2e-4, "H", 0.0, 10.0, "armature inductance", lo_open=True)
    ratio: float = param(1.0, "", 0.0, 1000.0, "transmission ratio motor:output", lo_open=True)
    efficiency: float = param(1.0, "", 0.0, 1.0, "transmission efficiency", lo_open=True)
    max_current: float = param(4.4, "A", 0.0, 1000.0, "amplifier current limit", lo_open=True)
    max_voltage: float = param(24.0, "V", 0.0, 1e4, "supply voltage", lo_open=True)
    drive: str = param("current", choices=("current", "voltage"))
    current_kp: float = param(20.0, "V/A", 0.0, 1e6, "current-loop proportional gain")
    current_ki: float = param(2e5, "V/(A·s)", 0.0, 1e9, "current-loop integral gain")
    cogging_torque: float = param(0.0, "N·m", 0.0, 10.0, "cogging amplitude at the output")
    cogging_periods: int = param(0, "1/rev", 0, 1000, "cogging periods per output revolution")
    effects: tuple[str, ...] = param((), src="named effects switched on (envs.effects)")

    def check(self, where: str) -> None:
        from ..effects import check_effects
        check_effects(self.effects, f"{where}: effects")

    @property
    def max_output_torque(self) -> float:
        """Peak output torque [N·m] at the current limit."""
        return self.torque_constant * self.max_current * self.ratio * self.efficiency


class DCMotor:
    """Armature + amplifier state. ``command`` once per tick, ``torque(dt, omega_out)`` per substep."""

    def __init__(self, p: MotorParams):
        self.p = p
        self.gain = p.torque_constant * p.ratio * p.efficiency  # output N·m per ampere
        self.has_cogging = "cogging" in p.effects and p.cogging_torque > 0 and p.cogging_periods > 0
        self.reset()

    def reset(self) -> None:
        self.command_value = 0.0  # output torque [N·m] (current drive) or voltage [V]
        self.current = 0.0
        self.voltage = 0.0
        self.integrator = 0.0

    def command(self, value: float) -> None:
        """Output-torque command [N·m] (``current`` drive) or armature voltage [V] (``voltage``)."""
        self.command_value = value

    def pi_constants(self, dt: float) -> tuple | None:
        """The constants of :meth:`torque`'s current-drive step over ``dt`` [s], for a caller
        that inlines it (HybridDevice.tick): ``(gain, imax, Ce, ratio, L/dt, Kp + Ki dt,
        L/dt + R + Kp + Ki dt, L/dt + R, Ki dt, Kp, vmax, L, R)``, each computed by the same
        expression :func:`.amplifier.pi_current_step` evaluates (so the inlined step is
        bit-identical). ``None`` for a voltage drive or with cogging (no inlined form)."""
        p = self.p
        if p.drive != "current" or self.has_cogging:
            return None
        L, R, kp, ki = p.inductance, p.resistance, p.current_kp, p.current_ki
        kdt = ki * dt
        a = L / dt
        return (self.gain, p.max_current, p.back_emf_constant, p.ratio, a, kp + kdt,
                a + R + kp + kdt, a + R, kdt, kp, p.max_voltage, L, R)

    def torque(self, dt: float, omega_out: float, theta_out: float = 0.0) -> float:
        """Advance the armature over dt and return the torque on the output shaft [N·m]."""
        p = self.p
        L, R = p.inductance, p.resistance
        emf = p.back_emf_constant * omega_out * p.ratio
        vmax = p.max_voltage
        imax = p.max_current
        if p.drive == "current":
            i_ref = self.command_value / self.gain
            if i_ref > imax:
                i_ref = imax
            elif i_ref < -imax:
                i_ref = -imax
            i_new, self.integrator, v = pi_current_step(
                self.current, self.integrator, i_ref, emf, dt, L, R, p.current_kp, p.current_ki,
                vmax)
        else:
            v = self.command_value
            if v > vmax:
                v = vmax
            elif v < -vmax:
                v = -vmax
            i_new = voltage_step(self.current, v, emf, dt, L, R)
        if not -imax <= i_new <= imax:  # amplifier current limit, through the voltage
            i_new, v = limit_current(self.current, i_new, v, emf, dt, L, R, imax)
        self.current = i_new
        self.voltage = v
        tau = self.gain * i_new
        if self.has_cogging:
            tau += p.cogging_torque * math.sin(p.cogging_periods * theta_out)
        return tau

    def torque_series(self, cmd, omega, theta, dt: float, substeps: int = 1) -> list[float]:
        """Mean output torque [N·m] of each tick of ``dt`` [s], from :meth:`reset`, for the
        per-tick commands ``cmd`` and the shaft's per-tick speed ``omega`` [rad/s] and angle
        ``theta`` [rad] (a recorded motion), each tick :meth:`command` then ``substeps`` calls
        of :meth:`torque`: the motor's torque along a prescribed motion does not depend on the
        rest of the device (a replay of a recording, calibration). The current drive's step
        is inlined with the constants of :meth:`pi_constants` (bit for bit :meth:`torque`)."""
        self.reset()
        sub = max(1, int(substeps))
        h = dt / sub
        out = [0.0] * len(cmd)
        c = self.pi_constants(h)
        if c is None:  # voltage drive or cogging: tick by tick
            mt = self.torque
            for k, (u, w, th) in enumerate(zip(cmd, omega, theta)):
                self.command(u)
                tm = 0.0
                for _ in range(sub):
                    tm += mt(h, w, th)
                out[k] = tm / sub
            return out
        g, imax, ce, ratio, a, kpk, den, ar, kdt, kp, vmax = c[:11]
        i = integ = v = 0.0
        for k, (u, w) in enumerate(zip(cmd, omega)):
            i_ref = u / g
            if i_ref > imax:
                i_ref = imax
            elif i_ref < -imax:
                i_ref = -imax
            emf = ce * w * ratio
            tm = 0.0
            for _ in range(sub):  # amplifier.pi_current_step, then the current limit
                i_new = (a * i + kpk * i_ref + integ - emf) / den
                integ_new = integ + kdt * (i_ref - i_new)
                v = kp * (i_ref - i_new) + integ_new
                if v > vmax or v < -vmax:
                    v = vmax if v > 0 else -vmax
                    i_new = (a * i + v - emf) / ar
                    integ_new = integ
                if not -imax <= i_new <= imax:
                    i_new = imax if i_new > 0.0 else -imax
                    v = ar * i_new - a * i + emf
                i, integ = i_new, integ_new
                tm += g * i_new
            out[k] = tm / sub
        return out
