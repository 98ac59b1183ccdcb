"""Model-based passive partitioning with measured-brake-torque feedback, stiffness-based hybrid
transition and online stiffness estimation (Dills et al. §I.B-C, appendix A-B).

Each control tick (readable top to bottom):

1. The controller's brake model -- the simulator's own :class:`~hapticgym.envs.device.brake.Brake`
   with the preset's parameters (Dahl mechanical hysteresis, Dills et al. eq. 1; PI-loop coil
   electrics, eq. 2; quasi-static current-torque hysteresis, appendix A), one definition of the
   physics -- is moved to the measured angle and gives the open-loop brake torque estimate.
2. The stiffness of the virtual environment is known (``stiffness``) or estimated online by least
   squares over the last ``window`` samples of (measured angle, desired torque) (Dills et al.
   appendix B, restoring-force surface; an intercept is fitted with K because the controller does
   not know where the surface is -- appendix B's "position error").
3. Stiffness-based transition (Dills et al. §I.C, Fig. 5): the brake's share w rises linearly from 0
   at ``transition[0]`` to 1 at ``transition[1]`` N/mm at the finger (20-21 N/mm in the paper);
   below it the device renders actively only, which removes the sticky wall at low stiffness.
4. Passive partitioning (§I.B): the brake is asked for w abs(tau_d) only when the model's torque
   estimate has the sign of tau_d ("physically feasible given the brake's current state");
   otherwise the brake request is zero.
5. Active feedback (§I, Fig. 1): the motor gets tau_d minus the MEASURED brake torque (ATI Nano43
   in the paper, observation field ``brake_torque``), which also masks the latent drag
   (transparency, §III.C).

Stiffness in N/mm at the finger converts with the moment arm r: K_rot = K_lin r^2 [N·m/rad].
"""

from __future__ import annotations

from collections import deque

from hapticgym.envs.device.brake import Brake
from hapticgym.envs.errors import ConfigError

from .base import IDEAL_ENCODER_QUANTUM, Partitioner, brake_feasible


class StiffnessLS:
    """Online stiffness estimate: least-squares slope of tau = -K theta + c over a sliding window
    (Dills et al. appendix B, eq. 3, with an intercept). Running sums, O(1) per sample."""

    def __init__(self, window: int, min_spread: float):
        self.n_max = max(3, int(window))
        self.min_spread = min_spread  # rad: smallest position spread that defines a slope
        self.reset()

    def reset(self) -> None:
        self.buf: deque = deque()
        self.ref = None
        self.s1 = self.s2 = self.st = self.sxt = 0.0
        self.k = 0.0

    def update(self, theta: float, tau: float) -> float:
        if tau == 0.0:  # no contact: nothing rendered, nothing to estimate
            if self.buf:
                self.reset()
            return 0.0
        if self.ref is None:
            self.ref = theta
        x = theta - self.ref
        self.buf.append((x, tau))
        self.s1 += x
        self.s2 += x * x
        self.st += tau
        self.sxt += x * tau
        if len(self.buf) > self.n_max:
            xo, to = self.buf.popleft()
            self.s1 -= xo
            self.s2 -= xo * xo
            self.st -= to
            self.sxt -= xo * to
        n = len(self.buf)
        den = n * self.s2 - self.s1 * self.s1  # n^2 var(x)
        if n >= 3 and den > (n * self.min_spread) ** 2:
            self.k = -(n * self.sxt - self.s1 * self.st) / den
        return self.k


class DillsModelBased(Partitioner):
    """Dills et al.: model-based passive partitioning + measured brake-torque feedback."""

    name = "dills_model_based"
    paper = "Dills et al. §I.B-C, appendix A-B"
    requires = ("brake_torque",)

    def __init__(self, preset, obs_fields=None, stiffness: float | None = None,
                 transition: tuple[float, float] = (20.0, 21.0), window: int = 25,
                 feasibility: bool = True):
        # transition 20-21 N/mm: Dills et al. §I.C ("hybrid transition points ... 20-21 [N/mm]").
        lo, hi = float(transition[0]), float(transition[1])
        if not 0.0 <= lo < hi:
            raise ConfigError(f"baseline dills_model_based: transition: expected [lo, hi] N/mm "
                              f"with 0 <= lo < hi, got {[lo, hi]}")
        self.transition = (lo, hi)
        self.stiffness = None if stiffness is None else float(stiffness)  # known K [N/mm]
        # ASSUMPTION: 25 samples = 5 ms at 5 kHz (appendix B gives no window length).
        self.window = int(window)
        self.feasibility = bool(feasibility)  # False: ablation, brake always gets w abs(tau_d)
        r2 = preset.moment_arm ** 2
        self.k_lo, self.k_hi = lo * 1e3 * r2, hi * 1e3 * r2  # N·m/rad
        self.model = Brake(preset.brake, preset.dt)  # the controller's internal brake model
        self.substeps = preset.substeps
        q = preset.sensors.quantum or IDEAL_ENCODER_QUANTUM
        self.estimator = StiffnessLS(self.window, 2.0 * q)
        super().__init__(preset, obs_fields)

    def _reset(self):
        self.model.reset()
        self._model_started = False
        self.estimator.reset()
        self.k_est = 0.0
        self.weight = 0.0
        self.tau_hat = 0.0
        self.feasible = False

    def hybrid_weight(self, k_rot: float) -> float:
        """Brake share w in [0, 1] at stiffness k_rot [N·m/rad] (Dills et al. Fig. 5 transition)."""
        if k_rot <= self.k_lo:
            return 0.0
        if k_rot >= self.k_hi:
            return 1.0
        return (k_rot - self.k_lo) / (self.k_hi - self.k_lo)

    def partition(self, o):
        tau_d, theta = o["tau_d"], o["theta"]
        model = self.model
        if not self._model_started:
            model.set_angle(theta)
            self._model_started = True
        # 1. open-loop model estimate at the measured angle (torque on the rotor)
        self.tau_hat = -model.prescribed_torque(theta, self.dt)
        # 2. stiffness: known or least squares
        if self.stiffness is not None:
            k = self.stiffness * 1e3 * self.preset.moment_arm ** 2 if tau_d != 0.0 else 0.0
        else:
            k = self.estimator.update(theta, tau_d)
        self.k_est = k
        # 3. stiffness-based transition
        w = self.hybrid_weight(k)
        self.weight = w
        # 4. passive partitioning: only physically feasible brake commands
        if self.feasibility:
            feasible = bool(brake_feasible(self.tau_hat, tau_d, o["omega"]))
        else:
            feasible = tau_d != 0.0
        self.feasible = feasible
        brake = w * abs(tau_d) if feasible else 0.0
        model.command(brake)
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            model.update_electrical(h)
        # 5. active feedback of the measured brake torque
        motor = tau_d - o["brake_torque"]
        return brake, motor

    def params(self):
        return {"stiffness": self.stiffness if self.stiffness is not None else "estimated",
                "transition": f"{self.transition[0]:g}-{self.transition[1]:g} N/mm",
                "window": self.window}
