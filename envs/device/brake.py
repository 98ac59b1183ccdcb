"""Particle / MR brake: coil electrics, quasi-static current-torque map with magnetic hysteresis,
Dahl mechanical hysteresis or Karnopp stick-slip, off-state drag, saturation, backlash, delay.

Sources (full citations in docs/references.md):
- electrical dynamics: Dills et al. eq. 2, the amplifier's PI current loop on the coil,
  ``I/I* = (Kp s + Ki) / (L s^2 + (R + Kp) s + Ki)``; the load-cell paper drives its brake with a voltage
  (H-bridge), a first-order lag of rate beta (Load-cell paper eq. 5, beta = 5 1/s). Optionally an
  eddy-current flux lag behind the coil current (``eddy_time_constant``, an ASSUMPTION).
- quasi-static current->torque with rate-independent magnetic hysteresis between a rising and a
  falling third-order polynomial: Dills et al. appendix A and Fig. 12.
- mechanical hysteresis at velocity reversals, modified Dahl model, Dills et al. eq. 1 with the slip
  noted in docs/references.md (misprints) corrected: ``dtau/dtheta = sigma (1 - (tau/tau_c) sgn(dtheta))^alpha``.
- stick-slip at zero velocity, Karnopp's model (Load-cell paper eq. 1): a stuck brake opposes the sum of
  the other torques up to its capacity tau_c.
- optionally a Stribeck drag under prescribed motion (``drag_stribeck``, an ASSUMPTION): the drag
  falls from a breakaway level at rest to its Coulomb level with speed,
  ``T_c + T_b exp(-(w/w_s)^2)`` (Armstrong-Hélouvry et al. 1994; Canudas de Wit et al. 1995).

Sign convention: ``friction`` (N·m) is the torque the brake transmits to its housing, positive when
it resists positive rotation; the torque on the rotor is ``-friction`` (Coulomb/Karnopp) or the
return value of :meth:`Brake.rotor_torque`.

Energy: the Karnopp element is discretised implicitly (the brake never reverses the rotor's
velocity within a substep), so its work on the rotor is never positive. The Dahl element stores at
most ``tau_c^2 / (2 sigma)`` of strain energy (for alpha = 1) and dissipates for any alpha > 0:
with s = (tau/tau_c) sgn(omega) the dissipated power is tau_c |omega| s (1 - (1 - s)^alpha) >= 0.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from ..validation import ConfigError, param
from .amplifier import pi_current_step


@dataclass(frozen=True)
class BrakeParams:
    """Brake parameters, referred to the output shaft (SI)."""

    rated_torque: float = param(0.11, "N·m", 0.0, 100.0, "rated (max) brake torque at output",
                                lo_open=True)
    rated_current: float = param(0.3, "A", 0.0, 100.0, "coil current giving rated torque",
                                 lo_open=True)
    # tau_ss(i)/rated_torque = a1 x + a2 x^2 + a3 x^3, x = i/rated_current; a1+a2+a3 = 1
    qs_poly: tuple[float, ...] = param((0.3, 1.2, -0.5), "", None, None,
                                       "mean quasi-static curve (Dills et al. Fig. 12 shape)")
    # ASSUMPTION (no seed gives it): the magnetic circuit saturates, the flux (as a fraction x
    # of its rated value) following tanh(k x)/tanh(k) of the coil current; 0 = none (the seeds'
    # curves). A generalisation of the quasi-static curve's form for calibration.
    coil_saturation: float = param(0.0, "", 0.0, 10.0,
                                   "saturation sharpness k of the flux-current curve "
                                   "tanh(k x)/tanh(k) (coil_saturation; 0: none)")
    magnetic_hysteresis_width: float = param(0.05, "", 0.0, 0.5,
                                             "half-gap between falling and rising branch at mid "
                                             "current, fraction of rated torque")
    magnetic_hysteresis_current_width: float = param(0.1, "", 0.0, 1.0,
                                                     "current change (fraction of rated) over "
                                                     "which the branch transition completes",
                                                     lo_open=True)
    coil_model: str = param("first_order", choices=("first_order", "pi_loop"))
    coil_time_constant: float = param(0.2, "s", 0.0, 10.0, "first-order coil lag (1/beta)")
    # ASSUMPTION (no seed gives it): eddy currents in the yoke and the particle/MR gap delay
    # the flux behind the coil current, a first-order flux lag; 0 = none (the seed models)
    eddy_time_constant: float = param(0.0, "s", 0.0, 10.0,
                                      "first-order flux lag behind the coil current "
                                      "(electrical_lag)")
    coil_resistance: float = param(10.0, "Ω", 0.0, 1e4, "coil resistance (pi_loop)", lo_open=True)
    coil_inductance: float = param(0.05, "H", 0.0, 100.0, "coil inductance (pi_loop)",
                                   lo_open=True)
    amp_kp: float = param(50.0, "V/A", 0.0, 1e6, "amplifier PI proportional gain (pi_loop)")
    amp_ki: float = param(5e4, "V/(A·s)", 0.0, 1e9, "amplifier PI integral gain (pi_loop)")
    amp_max_voltage: float = param(24.0, "V", 0.0, 1e4, "amplifier supply (pi_loop)",
                                   lo_open=True)
    drag_torque: float = param(0.002, "N·m", 0.0, 10.0, "off-state (latent) drag")
    # Stribeck drag (drag_stribeck), a generalised form of the Coulomb drag's velocity shape:
    # tau_drag(w) = T_c + T_b exp(-(w/w_s)^2), T_c = drag_torque (with coulomb_drag), T_b =
    # drag_breakaway, w_s = drag_stribeck_speed: the Stribeck curve (Armstrong-Hélouvry et al.
    # 1994) in the Gaussian form of Canudas de Wit et al. 1995, w the shaft speed [rad/s].
    # ASSUMPTION (no seed gives it): that a particle/MR brake's off-state drag has this shape;
    # 0 = none (the seeds' constant drag). A generalisation of the drag for calibration.
    drag_breakaway: float = param(0.0, "N·m", 0.0, 10.0,
                                  "breakaway drag above the Coulomb drag at rest, decaying "
                                  "with speed (drag_stribeck; 0: none)")
    drag_stribeck_speed: float = param(0.5, "rad/s", 0.0, 1e4,
                                       "Stribeck speed w_s of the breakaway drag's decay "
                                       "exp(-(w/w_s)^2) (drag_stribeck)", lo_open=True)
    dahl_stiffness: float = param(20.0, "N·m/rad", 0.0, 1e6, "Dahl sigma", lo_open=True)
    dahl_alpha: float = param(1.0, "", 0.0, 10.0, "Dahl shape parameter", lo_open=True)
    # Presliding stiffness that grows with the torque level (presliding_scaling), a generalised
    # form of the Dahl brake: sigma(tau_c) = dahl_stiffness (capacity / rated_torque)^beta,
    # beta = dahl_stiffness_exponent. beta = 0 is Dahl's constant sigma (Dills et al. eq. 1);
    # beta = 1 a presliding length tau_c/sigma that does not change with the current, as for
    # a bristle (LuGre) stiffness proportional to the normal load (Canudas de Wit et al. 1995)
    # or particle chains stiffened by the field. ASSUMPTION (no seed gives it): a form for
    # calibration, not a property of the seed devices.
    dahl_stiffness_exponent: float = param(0.0, "", 0.0, 1.5,
                                           "presliding stiffness ~ (capacity/rated)^beta "
                                           "(presliding_scaling; 0: constant sigma)")
    backlash: float = param(0.0, "rad", 0.0, 1.0, "total dead band at the brake rotor")
    # What a Dahl brake rotor does with its presliding strain while it is free of the shaft
    # inside the dead band (backlash): 1, the massless rotor of Brake._dahl_play, releases it
    # along the Dahl unloading curve; 0 keeps it (a rotor held by its own bearing or seal
    # friction), so the torque on the brake's housing stays at its last value while the shaft
    # crosses the band; between, the strain falls to (1 - release) of its value. ASSUMPTION
    # (no seed gives it): a form for the prescribed-motion brake rig's calibration.
    backlash_release: float = param(1.0, "", 0.0, 1.0,
                                    "fraction of the Dahl strain a rotor free inside the "
                                    "dead band releases (backlash; 1: all)")
    transport_delay: float = param(0.0, "s", 0.0, 1.0, "command-to-coil delay")
    effects: tuple[str, ...] = param(("electrical_lag", "coulomb_drag", "torque_saturation"),
                                     src="named effects switched on (envs.effects)")

    def check(self, where: str) -> None:
        if len(self.qs_poly) != 3:
            raise ConfigError(f"{where}: qs_poly: expected 3 coefficients [a1, a2, a3], "
                              f"got {len(self.qs_poly)}")
        a1, a2, a3 = self.qs_poly
        if abs(a1 + a2 + a3 - 1.0) > 1e-6:
            raise ConfigError(f"{where}: qs_poly: coefficients must sum to 1 (rated torque at "
                              f"rated current), got {a1 + a2 + a3:g}")
        if min(a1 + 2 * a2 * x + 3 * a3 * x * x for x in (0.0, 0.25, 0.5, 0.75, 1.0)) <= 0:
            raise ConfigError(f"{where}: qs_poly: curve must increase on [0, rated current]")
        from ..effects import check_effects
        check_effects(self.effects, f"{where}: effects")


def eddy_coefficients(tau_eddy: float, tau_coil: float, dt: float) -> tuple[float, float]:
    """Exact ZOH step of a flux lag ``tau_eddy`` [s] behind a first-order coil ``tau_coil``
    [s] (0: none) under a held command u: ``f' = u + (f - u) g + (i - u) c`` with
    ``g = exp(-dt/tau_eddy)`` and ``c = tau_coil (exp(-dt/tau_coil) - g) / (tau_coil -
    tau_eddy)`` (``(dt/tau) g`` for equal lags); ``i`` and ``f`` are the coil current and the
    flux (as a current) at the start of the step."""
    g = math.exp(-dt / tau_eddy)
    if tau_coil <= 0.0:
        return g, 0.0
    if abs(tau_coil - tau_eddy) < 1e-9 * tau_coil:
        return g, dt / tau_eddy * g
    return g, tau_coil * (math.exp(-dt / tau_coil) - g) / (tau_coil - tau_eddy)


class Brake:
    """Brake state and per-substep physics. ``command(torque)`` once per control tick."""

    def __init__(self, p: BrakeParams, control_dt: float):
        self.p = p
        eff = set(p.effects)
        self.has_lag = "electrical_lag" in eff
        self.has_mag = "magnetic_hysteresis" in eff and p.magnetic_hysteresis_width > 0
        self.has_dahl = "dahl_hysteresis" in eff
        self.has_pscale = (self.has_dahl and "presliding_scaling" in eff
                           and p.dahl_stiffness_exponent != 0.0)
        self.has_drag = "coulomb_drag" in eff
        self.has_sat = "torque_saturation" in eff
        self.has_backlash = "backlash" in eff and p.backlash > 0
        # a rotor that keeps some strain inside the band (backlash_release < 1): Dahl only
        self.keeps_strain = self.has_backlash and self.has_dahl and p.backlash_release < 1.0
        self.has_coilsat = "coil_saturation" in eff and p.coil_saturation > 0
        self.sat_k = p.coil_saturation if self.has_coilsat else 0.0
        self.sat_tanh_k = math.tanh(self.sat_k) if self.has_coilsat else 1.0
        self.delay_ticks = (int(round(p.transport_delay / control_dt))
                            if "transport_delay" in eff else 0)
        self.a1, self.a2, self.a3 = p.qs_poly
        self._linear = tuple(p.qs_poly) == (1.0, 0.0, 0.0) and not self.has_coilsat
        self.drag = p.drag_torque if self.has_drag else 0.0
        self.has_stribeck = "drag_stribeck" in eff and p.drag_breakaway > 0
        self.stribeck_T = p.drag_breakaway if self.has_stribeck else 0.0
        self.stribeck_w = p.drag_stribeck_speed
        if self.has_stribeck:  # the step's capacity depends on the shaft's speed
            self.prescribed_torque = self._prescribed_stribeck
        self._lag_dt = None
        self.has_eddy = self.has_lag and p.eddy_time_constant > 0
        self._eddy_dt = None
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        self.current_cmd = 0.0  # coil current command [A]
        self.current = 0.0      # coil current [A]
        self.flux_current = 0.0  # current equivalent of the (eddy-lagged) flux [A]
        self.integrator = 0.0   # PI integrator [V]
        self.voltage = 0.0      # coil voltage [V] (pi_loop)
        self.lam = 1.0          # magnetic-hysteresis branch state in [-1, 1] (+1: rising)
        self.x_prev = 0.0       # previous normalised current
        self.tau_c = 0.0        # current-dependent capacity [N·m]
        self.capacity = self.drag
        self.friction = 0.0     # Dahl state / last Coulomb torque [N·m]
        self.theta_b = 0.0      # brake-rotor angle behind the backlash [rad]
        self.kept = -1.0        # strain [N·m] a free rotor keeps (backlash_release; <0: none yet)
        self.stuck = False      # Karnopp: the last kick ended with the rotor held at rest
        self.theta_prev = 0.0   # shaft angle at the last prescribed_torque [rad] (Stribeck)
        self._queue = deque([0.0] * self.delay_ticks) if self.delay_ticks else None

    def set_angle(self, theta: float) -> None:
        """Start the backlash element centred at ``theta`` (call after reset)."""
        self.theta_b = theta
        self.theta_prev = theta

    # ------------------------------------------------------------- controller
    def current_for_torque(self, torque: float) -> float:
        """Invert the mean quasi-static curve: coil current [A] for a steady torque [N·m]."""
        y = min(max(torque / self.p.rated_torque, 0.0), 1.0)
        if y == 0.0:
            return 0.0
        a1, a2, a3 = self.a1, self.a2, self.a3
        x = y
        for _ in range(6):  # Newton on a monotone cubic, started inside [0, 1]
            f = ((a3 * x + a2) * x + a1) * x - y
            if f == 0.0:  # converged exactly: further iterations cannot change x
                break
            x -= f / ((3 * a3 * x + 2 * a2) * x + a1)
            x = min(max(x, 0.0), 1.0)
        if self.has_coilsat:  # the flux fraction x back to the coil current
            x = min(self.unsaturate(x), 1.0)
        return x * self.p.rated_current

    def command(self, torque: float) -> None:
        """Brake torque command [N·m], clipped to [0, rated]; the driver inverts the mean
        quasi-static curve (Dills et al. Fig. 11) into a coil current command."""
        if self._linear:  # Newton's iteration would return its start value exactly
            y = torque / self.p.rated_torque
            y = 0.0 if y < 0.0 else (1.0 if y > 1.0 else y)
            self.command_current(y * self.p.rated_current if y != 0.0 else 0.0)
        else:
            self.command_current(self.current_for_torque(torque))

    def command_current(self, i_cmd: float) -> None:
        """Coil current command [A] (e.g. a measured one), through the ``transport_delay``
        queue; ``command(torque)`` calls this after inverting the quasi-static curve."""
        if self._queue is not None:
            self._queue.append(i_cmd)
            i_cmd = self._queue.popleft()
        self.current_cmd = i_cmd

    # ---------------------------------------------------------------- physics
    def static_torque(self, x: float) -> float:
        """Mean quasi-static torque [N·m] at normalised current x = i/rated_current."""
        if self.has_coilsat:
            x = self.saturate(x)
        return self.p.rated_torque * ((self.a3 * x + self.a2) * x + self.a1) * x

    def lag_constants(self, dt: float) -> tuple | None:
        """The constants of :meth:`update_electrical` over ``dt`` [s] for a caller that inlines
        it (HybridDevice.tick): ``(lag gain, rated current, rated torque, a1, a2, a3,
        saturates, drag)``, the lag gain being ``1 - exp(-dt/tau)`` of the first-order coil
        (None without ``electrical_lag``), computed as here. ``None`` where the step has no inlined
        form (the PI coil, eddy currents, magnetic hysteresis, a saturating coil)."""
        p = self.p
        if (self.has_eddy or self.has_mag or self.has_coilsat
                or (self.has_lag and p.coil_model != "first_order")):
            return None
        k = None  # no electrical_lag: the current is the command
        if self.has_lag:
            tc = p.coil_time_constant
            k = 1.0 - math.exp(-dt / tc) if tc > 0 else 1.0
        return (k, p.rated_current, p.rated_torque, self.a1, self.a2, self.a3, self.has_sat,
                self.drag)

    def saturate(self, x: float) -> float:
        """Flux fraction of a saturating magnetic circuit at normalised current ``x`` >= 0:
        ``tanh(k x) / tanh(k)`` (1 at rated current; the identity as k -> 0)."""
        return math.tanh(self.sat_k * x) / self.sat_tanh_k

    def unsaturate(self, y: float) -> float:
        """The normalised current whose flux fraction is ``y`` in [0, 1] (:meth:`saturate`
        inverted)."""
        return math.atanh(y * self.sat_tanh_k) / self.sat_k if y > 0.0 else 0.0

    def update_electrical(self, dt: float) -> None:
        """Advance coil current and the current-dependent capacity tau_c over dt."""
        p = self.p
        i_cmd = self.current_cmd
        i0 = self.current
        if not self.has_lag:
            self.current = i_cmd
        elif p.coil_model == "first_order":
            if self._lag_dt != dt:
                self._lag_dt = dt
                tc = p.coil_time_constant
                self._lag_k = 1.0 - math.exp(-dt / tc) if tc > 0 else 1.0
            self.current += (i_cmd - self.current) * self._lag_k
        else:  # Dills et al. eq. 2: PI current loop on the R-L coil
            self.current, self.integrator, self.voltage = pi_current_step(
                self.current, self.integrator, i_cmd, 0.0, dt, p.coil_inductance,
                p.coil_resistance, p.amp_kp, p.amp_ki, p.amp_max_voltage)
        if self.has_eddy:
            if self._eddy_dt != dt:
                self._eddy_dt = dt
                self._eddy_g, self._eddy_c = eddy_coefficients(
                    p.eddy_time_constant, p.coil_time_constant
                    if p.coil_model == "first_order" else 0.0, dt)
            # exact for the first-order coil under a held command (the cascade of two lags);
            # behind the PI loop the flux follows the step's final current
            f0 = self.flux_current
            self.flux_current = (i_cmd + (f0 - i_cmd) * self._eddy_g
                                 + (i0 - i_cmd) * self._eddy_c) if self._eddy_c else \
                self.current + (f0 - self.current) * self._eddy_g
            x = self.flux_current / p.rated_current
        else:
            x = self.current / p.rated_current
        if x < 0.0:
            x = 0.0
        if self.has_coilsat:  # the flux saturates (hysteresis acts on the flux fraction)
            x = math.tanh(self.sat_k * x) / self.sat_tanh_k
        tau = self.p.rated_torque * ((self.a3 * x + self.a2) * x + self.a1) * x
        if self.has_mag:
            dx = x - self.x_prev
            if dx != 0.0:
                s = 1.0 if dx > 0 else -1.0
                self.lam = s + (self.lam - s) * math.exp(-abs(dx) / p.magnetic_hysteresis_current_width)
            if x < 1.0:  # branches meet at zero and at rated current: cubic polynomials
                tau -= self.lam * 4.0 * p.magnetic_hysteresis_width * p.rated_torque * x * (1.0 - x)
        self.x_prev = x
        if self.has_sat and tau > p.rated_torque:
            tau = p.rated_torque
        self.tau_c = tau if tau > 0.0 else 0.0
        self.capacity = self.tau_c + self.drag

    def _dahl(self, dtheta: float) -> None:
        """Exact update of the Dahl state along a monotone displacement dtheta [rad]."""
        cap = self.capacity
        if cap <= 0.0:
            self.friction = 0.0
            return
        if dtheta != 0.0:
            s = 1.0 if dtheta > 0 else -1.0
            w0 = 1.0 - self.friction * s / cap  # in [0, 2]
            if w0 < 0.0:
                w0 = 0.0
            sigma = self.dahl_sigma(cap) if self.has_pscale else self.p.dahl_stiffness
            d = sigma * abs(dtheta) / cap
            a = self.p.dahl_alpha
            if a == 1.0:
                w = w0 * math.exp(-d)
            elif a > 1.0:
                w = (w0 ** (1.0 - a) + (a - 1.0) * d) ** (1.0 / (1.0 - a)) if w0 > 0 else 0.0
            else:
                base = w0 ** (1.0 - a) - (1.0 - a) * d
                w = base ** (1.0 / (1.0 - a)) if base > 0 else 0.0
            self.friction = s * cap * (1.0 - w)
        if self.friction > cap:
            self.friction = cap
        elif self.friction < -cap:
            self.friction = -cap

    def _play(self, theta: float) -> float:
        """Backlash (play operator): move the brake rotor, return its displacement [rad]."""
        half = 0.5 * self.p.backlash
        tb = self.theta_b
        if theta - tb > half:
            tb = theta - half
        elif tb - theta > half:
            tb = theta + half
        d = tb - self.theta_b
        self.theta_b = tb
        return d

    def _dahl_play(self, theta: float) -> None:
        """Dahl brake behind a backlash dead band (massless brake rotor at ``theta_b``).

        Beyond an edge the shaft pushes the rotor and the Dahl state follows the rotor's
        displacement. Inside the band the rotor is free of the shaft, so its Dahl strain
        relaxes: the strain pushes the rotor back along the Dahl unloading curve until the
        friction reaches zero or the rotor meets the shaft's edge again (then the strain is
        partly kept). A reversal therefore first unloads the presliding elastically, with the
        rotor following the shaft, and only then crosses the band torque-free; at a zero band
        this is the Dahl brake without backlash (the effect is nested at backlash = 0)."""
        half = 0.5 * self.p.backlash
        gap = theta - self.theta_b
        if gap > half:
            d = gap - half
            self.kept = -1.0
        elif gap < -half:
            d = gap + half
            self.kept = -1.0
        else:
            f = self.friction
            if f == 0.0:
                return
            cap = self.capacity
            if not cap > 0.0:  # no capacity: no strain
                self.friction = 0.0
                return
            if self.keeps_strain:
                self._keep_strain(gap, half)
                return
            s = -1.0 if f > 0.0 else 1.0  # the rotor relaxes against its friction's sign
            d = gap + s * half  # the rotor's displacement to the shaft's edge (>= 0 along s)
            if d * s > 0.0:
                free = self._dahl_unload_length(abs(f), cap)
                if d * s >= free:  # the strain is released before the rotor meets the edge
                    self.theta_b += s * free
                    self.friction = 0.0
                    return
            # else d == 0: the shaft rests on the edge; the friction is kept within the
            # capacity (which may have fallen), as without backlash
        self._dahl(d)
        self.theta_b += d

    def _keep_strain(self, gap: float, half: float) -> None:
        """:meth:`_dahl_play` inside the band for a rotor that keeps ``1 - backlash_release``
        of its strain: after the shaft leaves an edge the friction falls to that part of its
        value then along the unloading curve, the rotor following the shaft back (by the
        difference of the unloading lengths, or up to the shaft's edge in this tick), and
        then holds, within the capacity."""
        f, cap = self.friction, self.capacity
        if self.kept < 0.0:
            self.kept = (1.0 - self.p.backlash_release) * min(abs(f), cap)
        if abs(f) <= self.kept:
            self.friction = cap if f > cap else (-cap if f < -cap else f)
            return
        s = -1.0 if f > 0.0 else 1.0
        d = gap + s * half  # to the shaft's edge, >= 0 along s
        free = self._dahl_unload_length(abs(f), cap) - self._dahl_unload_length(self.kept, cap)
        if d * s >= free:
            self.theta_b += s * free
            self.friction = -s * self.kept
        else:  # the rotor meets the shaft's edge first: the Dahl unloading up to it
            self._dahl(d)
            self.theta_b += d

    def dahl_sigma(self, cap):
        """Presliding stiffness [N·m/rad] at the capacity ``cap`` [N·m] (a float or an
        array): ``dahl_stiffness``, times ``(cap / rated_torque)^beta`` with
        ``presliding_scaling``."""
        if not self.has_pscale:
            return self.p.dahl_stiffness
        return self.p.dahl_stiffness * (cap / self.p.rated_torque) ** self.p.dahl_stiffness_exponent

    def _dahl_unload_length(self, f: float, cap: float) -> float:
        """Displacement [rad] over which a Dahl friction of magnitude ``f`` (<= ``cap``) falls
        to zero when the motion reverses (the inverse of :meth:`_dahl`)."""
        w0 = 1.0 + min(f, cap) / cap  # in [1, 2]
        a = self.p.dahl_alpha
        if a == 1.0:
            D = math.log(w0)
        else:
            D = (w0 ** (1.0 - a) - 1.0) / (1.0 - a)
        return D * cap / self.dahl_sigma(cap)

    def _at_edge(self, theta: float) -> int:
        """+1 / -1 when the shaft touches the + / - edge of the backlash dead band, else 0."""
        half = 0.5 * self.p.backlash
        gap = theta - self.theta_b
        tol = 1e-12 + 1e-9 * half
        if gap >= half - tol:
            return 1
        if gap <= -half + tol:
            return -1
        return 0

    def hold(self, theta: float, friction: float, tol: float = 0.0,
             arrived: float = 0.0) -> float:
        """The shaft is at rest at ``theta`` [rad] and the rest of the system pushes it against
        the brake with ``friction`` [N·m] (positive: towards +theta, within the capacity).
        Returns the friction the brake transmits. With backlash the brake holds only if the
        shaft bears on the edge resisting the push, within ``tol`` [rad] (the uncertainty of
        the measured angle), and the dead band is then placed at that edge; otherwise nothing
        is transmitted. ``arrived`` is the sign of the shaft's last motion before it came to
        rest (0: unknown): a shaft that last moved against the push has left the edge that
        resists it (an edge only pushes the brake rotor outwards), so it rests inside the band
        whatever ``tol`` allows, and nothing is transmitted. (The converse does not hold: a
        shaft can come to rest inside the band while the push crosses zero.)"""
        if self.has_backlash and friction != 0.0:
            half = 0.5 * self.p.backlash
            gap = theta - self.theta_b
            if arrived * friction < 0.0:
                friction = 0.0
            elif friction > 0.0:
                if gap < half - tol - 1e-12:
                    friction = 0.0
                else:
                    self.theta_b = theta - half
            elif gap > -half + tol + 1e-12:
                friction = 0.0
            else:
                self.theta_b = theta + half
        self.friction = friction
        return friction

    def rotor_torque(self, theta: float, omega: float, tau_other: float, inertia: float,
                     dt: float, reach_time: float | None = None) -> float:
        """Brake torque on a free rotor over the next kick of length ``dt`` [s] (N·m).

        ``tau_other`` is the sum of all other torques on the rotor and ``inertia`` its moment.
        Dahl: the strain state moved to ``theta`` (presliding is elastic: a Dahl brake holds a
        load below capacity by a bounded strain, no separate stick state). Karnopp: stick is
        resolved implicitly: if the capacity suffices to bring the rotor to rest at the end of
        the kick the brake does exactly that (``self.stuck`` is then True), otherwise it slides at
        capacity. With backlash the brake acts only while the shaft bears on an edge of the dead
        band, or reaches one within ``reach_time`` [s] (default ``dt``) moving outwards.
        """
        self.stuck = False
        if self.has_dahl:
            if self.has_backlash:
                self._dahl_play(theta)
            else:
                self._dahl(theta - self.theta_b)
                self.theta_b = theta
            return -self.friction
        cap = self.capacity
        if self.has_backlash:
            self._play(theta)
            half = 0.5 * self.p.backlash
            w_free = omega + tau_other * dt / inertia
            # the brake acts while the shaft bears on an edge and is pushed outwards (with a
            # reach_time > 0 also when its free motion reaches the edge within it)
            reach = theta - self.theta_b + w_free * (dt if reach_time is None else reach_time)
            if not ((reach >= half - 1e-12 and w_free > 0) or
                    (reach <= -half + 1e-12 and w_free < 0)):
                self.friction = 0.0
                return 0.0
        if cap <= 0.0:
            self.friction = 0.0
            return 0.0
        tau_stop = -(tau_other + omega * (inertia / dt))
        if -cap <= tau_stop <= cap:
            self.friction = -tau_stop
            self.stuck = True
            return tau_stop
        w_free = omega + tau_other * (dt / inertia)
        tau = -cap if w_free > 0 else cap
        self.friction = -tau
        return tau

    def _prescribed_stribeck(self, theta: float, dt: float) -> float:
        """:meth:`prescribed_torque` of a Stribeck drag: the step's capacity is raised by
        :meth:`stribeck_excess` at the shaft's speed over the step, ``(theta - theta_prev) /
        dt`` (``capacity`` itself stays the Coulomb level, as read by the holds and metrics)."""
        w = (theta - self.theta_prev) / dt
        self.theta_prev = theta
        cap = self.capacity
        self.capacity = cap + self.stribeck_excess(w)
        try:
            return Brake.prescribed_torque(self, theta, dt)
        finally:
            self.capacity = cap

    def stribeck_excess(self, w: float) -> float:
        """The Stribeck drag's breakaway part [N·m] at shaft speed ``w`` [rad/s]:
        ``drag_breakaway * exp(-(w / drag_stribeck_speed)^2)`` (0 without ``drag_stribeck``),
        added to the capacity: the drag is ``drag_torque`` + this (Coulomb level at speed, the
        breakaway level at rest)."""
        if not self.has_stribeck:
            return 0.0
        r = w / self.stribeck_w
        return self.stribeck_T * math.exp(-(r * r))

    def prescribed_torque(self, theta: float, dt: float) -> float:
        """Brake friction [N·m] (positive resists +rotation) under prescribed motion theta(t).

        Coulomb/Karnopp: +/-capacity opposing the brake rotor's motion, holding its last value
        (clipped to capacity) while the rotor is at rest. Dahl: the exact Dahl update. With
        backlash the brake transmits nothing while the shaft is inside the dead band (the same
        rule as :meth:`rotor_torque`). With ``drag_stribeck`` the instance's
        ``prescribed_torque`` is :meth:`_prescribed_stribeck`.
        """
        if self.has_dahl and self.has_backlash:
            self._dahl_play(theta)
            return self.friction
        d = self._play(theta) if self.has_backlash else theta - self.theta_b
        if not self.has_backlash:
            self.theta_b = theta
        if self.has_dahl:
            self._dahl(d)
            return self.friction
        cap = self.capacity
        if self.has_backlash and d == 0.0 and not self._at_edge(theta):
            self.friction = 0.0  # inside the dead band: the shaft is free of the brake rotor
            return 0.0
        if d > 0.0:
            self.friction = cap
        elif d < 0.0:
            self.friction = -cap
        elif self.friction > cap:
            self.friction = cap
        elif self.friction < -cap:
            self.friction = -cap
        return self.friction

    # ------------------------------------------------------------ series forms
    # A recording replayed through the brake (calibration, prescribed motion): the per-tick
    # laws above written over a whole series of ticks. The linear lags are IIR filters, the
    # elements with a state that is not linear (Dahl, the play operator, the Coulomb hold)
    # loops over floats in the scalar code's order; tests/test_physics_brake.py checks each
    # form against the per-tick methods. Both start from the reset state (reset, then
    # set_angle at the first angle) and leave the brake's own state unspecified.
    def capacity_series(self, i_cmd, dt: float):
        """Capacity [N·m] after each tick's ``command_current(i_cmd[k])`` then
        ``update_electrical(dt)``, from the reset state, for current commands ``i_cmd`` [A]
        (one per tick of ``dt`` [s]): the transport delay a shift, the first-order coil and
        the eddy-current flux lag behind it exact IIR filters of the held command (the same
        ZOH steps), the quasi-static curve, coil saturation, magnetic hysteresis and the
        torque saturation elementwise. A PI-driven coil is replayed tick by tick."""
        import numpy as np
        from scipy.signal import lfilter

        p = self.p
        i_cmd = np.asarray(i_cmd, dtype=np.float64)
        n = i_cmd.size
        if self.has_lag and p.coil_model != "first_order":  # no series form: tick by tick
            self.reset()
            out = np.empty(n)
            for k, i in enumerate(i_cmd.tolist()):
                self.command_current(i)
                self.update_electrical(dt)
                out[k] = self.capacity
            return out
        u = i_cmd
        if self.delay_ticks:  # the queue starts full of zeros (reset)
            t = min(self.delay_ticks, n)
            u = np.concatenate([np.zeros(t), i_cmd[:n - t]])
        if not self.has_lag:
            cur = u
        else:
            tc = p.coil_time_constant
            k = 1.0 - math.exp(-dt / tc) if tc > 0 else 1.0  # as update_electrical
            cur = lfilter([k], [1.0, k - 1.0], u)  # i' = i + (u - i) k, from i = 0
        if self.has_eddy:
            g, c = eddy_coefficients(p.eddy_time_constant, p.coil_time_constant, dt)
            if c:  # f' = u + (f - u) g + (i - u) c, i the coil current before the step
                prev = np.concatenate([[0.0], cur[:-1]])
                flux = lfilter([1.0], [1.0, -g], (1.0 - g - c) * u + c * prev)
            else:  # f' = i' + (f - i') g
                flux = lfilter([1.0 - g], [1.0, -g], cur)
            x = flux / p.rated_current
        else:
            x = cur / p.rated_current
        x = np.where(x < 0.0, 0.0, x)
        if self.has_coilsat:
            x = np.tanh(self.sat_k * x) / self.sat_tanh_k
        tau = p.rated_torque * ((self.a3 * x + self.a2) * x + self.a1) * x
        if self.has_mag:  # the branch state: lam' = s + (lam - s) exp(-|dx| / width)
            from .capacity_kernels import branch_state

            lam = branch_state(x, p.magnetic_hysteresis_current_width)
            tau = np.where(x < 1.0, tau - lam * 4.0 * p.magnetic_hysteresis_width
                           * p.rated_torque * x * (1.0 - x), tau)
        if self.has_sat:
            tau = np.where(tau > p.rated_torque, p.rated_torque, tau)
        return np.where(tau > 0.0, tau, 0.0) + self.drag

    def prescribed_series(self, theta, capacity, stuck=None, held=None, tol: float = 0.0,
                          arrived=None, play=None, dt: float | None = None):
        """Friction [N·m] after each tick's ``prescribed_torque(theta[k], dt)`` with the
        tick's ``capacity[k]`` (:meth:`capacity_series`), from the reset state at
        ``theta[0]``; where ``stuck[k]`` the tick ends with ``hold(theta[k], held[k], tol,
        arrived[k])`` (the shaft at rest, pushed by ``held[k]``, already within the
        capacity). A Coulomb brake is evaluated over arrays (a slip sets +-capacity, a rest
        holds the last friction within the capacity since; behind a dead band the play
        operator's pass, :meth:`play_series`, says where the shaft is free), a Dahl brake is a
        loop in the order of :meth:`_dahl` (behind a dead band :meth:`_dahl_play`) and
        :meth:`hold`. ``play`` is :meth:`play_series` of this motion when the caller has it
        already. With ``drag_stribeck`` the tick period ``dt`` [s] is needed: each tick's
        capacity is raised by :meth:`stribeck_excess` at the shaft's speed over the tick (the
        holds' pushes are given within the Coulomb-level capacity, as per tick)."""
        import numpy as np

        th = np.asarray(theta, dtype=np.float64)
        cap = np.asarray(capacity, dtype=np.float64)
        if self.has_stribeck:
            if dt is None:
                raise ValueError("prescribed_series: drag_stribeck needs the tick period dt")
            from .capacity_kernels import stribeck_excess

            cap = cap + stribeck_excess(np.diff(th, prepend=th[0]) / dt, self.stribeck_T,
                                        self.stribeck_w)
        if stuck is not None and not np.any(stuck):
            stuck = None
        if stuck is not None:
            stuck = np.asarray(stuck, dtype=bool)
            held = np.asarray(held, dtype=np.float64)
        if not self.has_dahl:
            if not self.has_backlash:
                d = np.diff(th, prepend=th[0])
                event = d != 0.0
                f = np.where(d > 0.0, cap, np.where(d < 0.0, -cap, 0.0))
                if stuck is not None:
                    event |= stuck
                    f = np.where(stuck, held, f)
            else:  # behind the dead band: the rotor's displacement, free ticks and holds
                if play is None:
                    play = self.play_series(th, stuck, None if stuck is None else
                                            np.sign(held), tol, arrived)
                d, free, passes = play
                event = (d != 0.0) | free
                f = np.where(d > 0.0, cap, np.where(d < 0.0, -cap, 0.0))
                if stuck is not None:
                    event |= stuck
                    f = np.where(stuck, np.where(passes, held, 0.0), f)
            return self._coulomb_rests(f, event, cap)
        return self._dahl_series(th, cap, stuck, held, tol, arrived)

    @staticmethod
    def _coulomb_rests(f, event, cap):
        """A Coulomb brake's friction between events (a slip sets +-capacity, a free tick 0, a
        hold its push): a rest holds the last event's friction clipped to the capacity tick by
        tick, |f| = min(|f_event|, the capacities since) (the else branch of
        :meth:`prescribed_torque`)."""
        import numpy as np

        rest = np.flatnonzero(~event)
        if rest.size:
            brk = np.flatnonzero(np.diff(rest) != 1) + 1
            for r in np.split(rest, brk):
                a = r[0]
                f0 = f[a - 1] if a > 0 else 0.0
                if f0 == 0.0:
                    f[r] = 0.0
                    continue
                m = np.minimum.accumulate(cap[r])
                f[r] = np.where(f0 > 0.0, np.minimum(f0, m), np.maximum(f0, -m))
        return f

    def play_series(self, theta, stuck=None, push=None, tol: float = 0.0, arrived=None):
        """The dead band of a Coulomb brake along ``theta`` [rad] from ``set_angle(theta[0])``
        (:meth:`_play`, :meth:`_at_edge`, and where ``stuck`` :meth:`hold` with a push of
        sign ``push``): per tick the brake rotor's displacement [rad], whether the shaft is
        free inside the band (no torque), and whether a hold transmits its push. None of it
        depends on the capacity, so a replay varying only the brake's torque reuses it
        (:meth:`prescribed_series` ``play``)."""
        import numpy as np

        th_l = np.asarray(theta, dtype=np.float64).tolist()
        n = len(th_l)
        st_l = [False] * n if stuck is None else np.asarray(stuck, dtype=bool).tolist()
        pu_l = st_l if stuck is None else np.asarray(push, dtype=np.float64).tolist()
        arr_l = [0.0] * n if arrived is None else np.asarray(arrived, np.float64).tolist()
        d_l, free_l, pass_l = [0.0] * n, [False] * n, [False] * n
        tb = th_l[0]
        half = 0.5 * self.p.backlash
        etol = 1e-12 + 1e-9 * half  # _at_edge
        hi, lo = half - etol, -half + etol
        for k, (x, stk, fr, ak) in enumerate(zip(th_l, st_l, pu_l, arr_l)):
            g = x - tb  # tb - x is -g exactly
            if g > half:
                nb = x - half
            elif -g > half:
                nb = x + half
            else:
                nb = tb
            d = nb - tb
            tb = nb
            d_l[k] = d
            if d == 0.0 and not (g >= hi or g <= lo):  # d == 0: tb unchanged, x - tb is g
                free_l[k] = True  # inside the dead band
            if stk and fr != 0.0:  # hold
                gap = x - tb
                if ak * fr < 0.0:
                    continue
                if fr > 0.0:
                    if gap < half - tol - 1e-12:
                        continue
                    tb = x - half
                elif gap > -half + tol + 1e-12:
                    continue
                else:
                    tb = x + half
                pass_l[k] = True
        return np.asarray(d_l), np.asarray(free_l), np.asarray(pass_l)

    def _dahl_series(self, th, cap, stuck, held, tol, arrived):
        """:meth:`prescribed_series` of a Dahl brake: :func:`.dahl_kernel.dahl_replay`, the
        per-tick laws in their order (compiled with numba when it is installed)."""
        import numpy as np

        from .dahl_kernel import dahl_replay, replay_inputs

        n = th.size
        sig = (self.dahl_sigma(np.where(cap > 0.0, cap, 1.0)) if self.has_pscale
               else np.full(n, float(self.p.dahl_stiffness)))
        if stuck is None:  # (prescribed_series gives bool and float64 arrays otherwise)
            stuck, held = np.zeros(n, dtype=np.bool_), np.zeros(n)
        arr = np.zeros(n) if arrived is None else np.asarray(arrived, dtype=np.float64)
        inputs = replay_inputs(th, cap, sig, stuck, held, arr)
        return np.asarray(dahl_replay(*inputs, float(self.p.dahl_alpha), 0.5 * self.p.backlash,
                                      self.has_backlash, self.keeps_strain,
                                      1.0 - self.p.backlash_release, float(tol)))

    def strain_energy_bound(self) -> float:
        """Upper bound [J] of the energy the Dahl state can give back: tau_max^2 / (2 sigma).

        Unloading from tau0 follows a slope sigma (1 + |tau|/tau_c)^alpha >= sigma, so at most
        tau0^2 / (2 sigma) is returned, for every alpha > 0. Zero without Dahl (pure dissipation).
        With ``presliding_scaling`` sigma is the one at tau_max: c^2 / sigma(c) grows with c
        for beta < 2, and a friction is never above its capacity.
        """
        if not self.has_dahl:
            return 0.0
        cap = self.p.rated_torque * (1.0 + self.p.magnetic_hysteresis_width) + self.drag
        return cap * cap / (2.0 * self.dahl_sigma(cap))
