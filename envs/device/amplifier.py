"""PI current amplifier driving an R-L load (motor armature or brake coil).

``L di/dt + R i + emf = v``, ``v = Kp (i* - i) + Ki ∫(i* - i) dt``: the closed loop of Dills et al.
eq. 2, ``I/I* = (Kp s + Ki) / (L s^2 + (R + Kp) s + Ki)`` (plus the back-EMF disturbance).
Stepped fully implicitly (backward Euler in current and integrator), so it is stable and
non-oscillating for any substep, even one much longer than L/R; on voltage saturation the
integrator holds (anti-windup). The amplifier's current limit acts on the voltage too
(:func:`limit_current`): the step ends at the limit with the voltage that drives it there, so the
armature equation and the v·i energy books hold at saturation.
"""

from __future__ import annotations


def pi_current_step(i: float, integ: float, i_ref: float, emf: float, dt: float, L: float,
                    R: float, kp: float, ki: float, vmax: float) -> tuple[float, float, float]:
    """One step of the current loop; returns (current [A], integrator [V], voltage [V])."""
    kdt = ki * dt
    a = L / dt
    i_new = (a * i + (kp + kdt) * i_ref + integ - emf) / (a + R + kp + kdt)
    integ_new = integ + kdt * (i_ref - i_new)
    v = kp * (i_ref - i_new) + integ_new
    if v > vmax or v < -vmax:
        v = vmax if v > 0 else -vmax
        i_new = (a * i + v - emf) / (a + R)
        integ_new = integ
    return i_new, integ_new, v


def voltage_step(i: float, v: float, emf: float, dt: float, L: float, R: float) -> float:
    """One backward-Euler step of the R-L load driven by voltage v; returns the current [A]."""
    a = L / dt
    return (a * i + v - emf) / (a + R)


def limit_current(i: float, i_new: float, v: float, emf: float, dt: float, L: float, R: float,
                  imax: float) -> tuple[float, float]:
    """Current limit [A] of an amplifier that would reach ``i_new`` from ``i`` with voltage ``v``
    [V]: beyond ``imax`` it lowers the voltage to the one whose backward-Euler step ends at the
    limit, ``v = (L/dt + R) i_lim - (L/dt) i + emf``. Returns (current, voltage)."""
    if -imax <= i_new <= imax:
        return i_new, v
    i_lim = imax if i_new > 0.0 else -imax
    a = L / dt
    return i_lim, (a + R) * i_lim - a * i + emf
