# ruff: noqa: N999  (module name: the Load-cell paper's symbol dF)
"""Drum load-cell release detection with brake saturation split and transient compensation
(Load-cell paper, "Hybrid actuator with a 1-DOF load cell in the brake housing").

Readable top to bottom (CleanRL style); the parameters are the paper's symbols:

- P = -tau_d * theta_dot (eq. 2);
- tau_bs = max(0, abs(tau_d) - tau_bm), the torque the saturated brake cannot give (eq. 3);
- dissipative branch: brake request abs(tau_d) - tau_bs, motor (tau_bs + (abs(tau_d) - tau_bs)
  h(t)) sgn(tau_d) (eq. 4), h(t) = exp(-beta t) with t the time since the brake was switched on
  (eq. 5): the motor covers the brake's rise and whatever exceeds its saturation;
- release detection: k(t) = integral over [t - t0, t] of (F(s) - F(s - dt_delay)) ds (eq. 6),
  dF = -k(t) sgn(F(t)) (eq. 7) rises when the magnitude of the load-cell force falls;
- switching (eq. 8): brake branch when P >= 0 and dF < alpha, motor only when P < 0 or
  dF >= alpha. Eq. 8 as extracted prints "P > 0"; with a strict inequality the brake could not
  hold at rest, which contradicts the paper's "P = 0" discussion, so P >= 0 is used (the motor
  branch is "P < 0 or dF > alpha").

F is the load-cell reading expressed as the brake torque on the rotor (observation field
``brake_torque``); F = tau_b / r only rescales (Load-cell paper §II.A), and eq. 6-7 are linear in F.
The offset (pretension) is removed as in Load-cell paper §III by averaging the reading while the brake
is off before the first contact (the paper averages 2 s before each test).
"""

from __future__ import annotations

import math
from collections import deque

from .base import IDEAL_ENCODER_QUANTUM, Partitioner, power, sgn


class DeltaFDetector:
    """Eq. 6-7 on a sampled force F_k [any unit]: ``update(F) -> dF`` [unit·s].

    k_k = dt * sum_{j=0}^{N0-1} (F_{k-j} - F_{k-j-Nd}), N0 = round(t0/dt), Nd = round(delta/dt),
    kept as a running sum (O(1) per sample)."""

    def __init__(self, dt: float, t0: float, delta: float):
        self.dt = dt
        self.n0 = max(1, round(t0 / dt))
        self.nd = max(1, round(delta / dt))
        self.reset()

    def reset(self) -> None:
        self.f = deque(maxlen=self.nd + 1)  # F_{k-Nd} .. F_k
        self.d = deque(maxlen=self.n0 + 1)  # D_{k-N0} .. D_k
        self.k = 0.0
        self.df = 0.0

    def update(self, F: float) -> float:
        f = self.f
        if not f:  # start from rest: the past equals the first sample
            f.extend([F] * (self.nd + 1))
            self.d.extend([0.0] * (self.n0 + 1))
        f.append(F)
        D = F - f[0]
        self.d.append(D)
        self.k += self.dt * (D - self.d[0])
        self.df = -self.k * sgn(F)
        return self.df


class LoadCellDeltaF(Partitioner):
    """Load-cell paper eq. 3-8 on the drum load cell (``brake_torque``)."""

    name = "loadcell_deltaF"
    paper = "Load-cell paper eq. 3-8"
    requires = ("brake_torque",)

    def __init__(self, preset, obs_fields=None, t0: float = 0.03, delta: float | None = None,
                 alpha: float | None = None, beta: float = 5.0, offset: float | None = None,
                 latch: bool = True):
        # t0 = 30 ms: Load-cell paper §III Experiment 2 ("when t0 = 0.03 sec").
        self.t0 = float(t0)
        # ASSUMPTION: the delay term of eq. 6 is not printed; delta = t0 makes k the difference
        # of two adjacent window means (times t0), whose noise averages down as t0 grows
        # (the SNR trend of Load-cell paper Fig. 3 and Fig. 5).
        self.delta = float(delta) if delta is not None else self.t0
        # ASSUMPTION: Load-cell paper sets alpha = 0.9 max(dF) of its own step test (§III Exp. 2), a
        # value in its units that is not printed, and warns that a low threshold disengages the
        # brake too early. Here alpha = a drop of 5 % of the rated brake torque sustained over
        # the window, alpha = 0.05 tau_bm min(t0, delta) [N·m·s], and at least 6 sigma of the dF
        # noise of the device's load cell (white noise sigma_F per sample: sigma_k = dt sigma_F
        # sqrt(2 N0)). Measured trade-off on rossa_loadcell walls (12 users, docs/baselines.md):
        # 6 sigma releases during the hold in 11/12 episodes, 5 % in 7/12, 7.5 % in 5/12, 10 %
        # in 4/12 and leaves 1/12 stuck.
        self.tau_bm = preset.brake.rated_torque  # Load-cell paper §III: 110 mN·m (rossa_loadcell)
        s = preset.sensors
        n0 = max(1, round(min(self.t0, self.delta) / preset.dt))
        sigma_k = preset.dt * s.torque_sensor_noise * (2.0 * n0) ** 0.5
        self.alpha = (float(alpha) if alpha is not None else
                      max(6.0 * sigma_k, 0.05 * self.tau_bm * min(self.t0, self.delta)))
        # beta = 5 1/s: Load-cell paper §III ("maximum torque of 110 mNm and beta = 5"); beta = inf
        # disables the transient compensation (Load-cell paper §II.B remark 4).
        self.beta = float(beta)
        self.offset_fixed = offset
        # latch: once dF >= alpha released the brake, it stays off until the user moves into
        # the object again (P > 0) or contact ends. Load-cell paper §II.B relies on "the condition
        # P < 0 ensures that the controller does not switch the brake back on"; that assumes the
        # handle moves as soon as the brake is released, but a lagging coil (beta = 5 1/s) keeps
        # it stuck while dF falls back below alpha, and eq. 8 read literally re-engages the brake
        # (and restarts h(t)). latch=False is the literal eq. 8 (measured: docs/baselines.md).
        self.latch = bool(latch)
        # ASSUMPTION: "moves into the object again" = inward speed above one encoder count per
        # 10 control ticks (the filtered velocity estimate decays slowly but never exactly to 0
        # after a stop, so P > 0 alone would clear the latch at once).
        q = preset.sensors.quantum or IDEAL_ENCODER_QUANTUM
        self.reengage_speed = q / (10.0 * preset.dt)
        super().__init__(preset, obs_fields)
        self.detector = DeltaFDetector(self.dt, self.t0, self.delta)

    def _reset(self):
        if hasattr(self, "detector"):
            self.detector.reset()
        self.t_on = None      # time since the brake branch was entered [s] (None: motor branch)
        self.offset = self.offset_fixed if self.offset_fixed is not None else 0.0
        self._off_sum = 0.0
        self._off_n = 0
        self._calibrating = self.offset_fixed is None
        self.released = False  # the dF release is active (latched)

    def partition(self, o):
        tau_d, w = o["tau_d"], o["omega"]
        raw = o["brake_torque"]
        if self._calibrating:  # offset: mean reading with the brake off, before any contact
            if tau_d == 0.0 and self.last[0] == 0.0:
                self._off_sum += raw
                self._off_n += 1
                self.offset = self._off_sum / self._off_n
            else:
                self._calibrating = False
        F = raw - self.offset
        dF = self.detector.update(F)
        mag = abs(tau_d)
        P = power(tau_d, w)
        if dF >= self.alpha:
            self.released = True
        elif (not self.latch or mag == 0.0
              or -sgn(tau_d) * w > self.reengage_speed):  # P > 0 beyond the noise
            self.released = False
        if P >= 0.0 and not self.released and mag > 0.0:
            if self.t_on is None:
                self.t_on = 0.0
            else:
                self.t_on += self.dt
            tau_bs = max(0.0, mag - self.tau_bm)                       # eq. 3
            h = math.exp(-self.beta * self.t_on) if math.isfinite(self.beta) else 0.0  # eq. 5
            brake = mag - tau_bs                                       # eq. 4
            motor = (tau_bs + brake * h) * sgn(tau_d)
            return brake, motor
        self.t_on = None
        return 0.0, tau_d

    def params(self):
        return {"t0": self.t0, "delta": self.delta, "alpha": self.alpha, "beta": self.beta,
                "latch": self.latch}
