"""Baselines over a batch of envs (the batched engine, docs/batched.md): one policy object
answers ``predict(obs [N, d], episode_start=[N])`` with actions [N, 2], each env with its own
controller state. ``motor_only``, ``brake_only``, ``constant_ratio``, the three power-flow
partitioners, ``energy_stiffness_bounding``, ``loadcell_deltaF`` and ``dills_model_based``
(without backlash) are written over arrays in the scalar baselines' float
order (the same actions, bit for bit; tests/test_batched_baselines.py); every other baseline
runs as N scalar policies (:class:`Looped`), which gives the same actions too, at the scalar
policies' speed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hapticgym.envs.spaces import observation_fields

from . import baseline_class, make_baseline
from .base import Partitioner, brake_feasible

_count = np.count_nonzero  # a mask's any() at a sixth of its cost on small arrays
_ZERO, _ONE, _MINUS_ONE, _TWO = (np.array(v) for v in (0.0, 1.0, -1.0, 2.0))  # 0-d constants


class NoArrayVersion(Exception):
    """A baseline's array version does not cover this configuration (the looped scalar
    policies run it instead)."""


class BatchedPartitioner:
    """N controllers of one kind; subclasses implement :meth:`partition` over arrays and
    :meth:`_reset` for the envs in a mask."""

    name = "partitioner"
    # the batch size from which this array version outruns n scalar policies (Looped): an
    # array version's step has a fixed cost of its numpy calls, a scalar policy a cost per env
    # (measured on dills_particle and rossa_loadcell, docs/batched.md)
    min_envs = 1

    def __init__(self, preset, obs_fields, n: int):
        self.preset, self.n = preset, n
        self.obs_fields = tuple(obs_fields) if obs_fields is not None else \
            observation_fields(preset)
        self._index = {f: i for i, f in enumerate(self.obs_fields)}
        m = preset.motor
        self._rated = preset.brake.rated_torque
        self._motor_scale = m.max_output_torque if m.drive == "current" else m.max_voltage
        # 0-d arrays: numpy takes them faster than Python floats (the same results)
        self._c_rated, self._c_motor = np.array(self._rated), np.array(self._motor_scale)
        self.reset()

    def reset(self, mask=None) -> None:
        mask = np.ones(self.n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self._reset(mask)

    def _reset(self, mask: np.ndarray) -> None:
        pass

    def partition(self, o: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(brake request [N·m], motor torque [N·m]) per env from the named observations;
        the array baselines define it (:class:`Looped` overrides ``predict`` instead)."""
        raise TypeError(f"{type(self).__name__}: no array partition")

    def predict(self, observation, state: Any = None, episode_start=None,
                deterministic: bool = True):
        """(actions float32 [N, 2], state); ``episode_start`` [N] resets those envs' state."""
        obs = np.asarray(observation, dtype=np.float64).reshape(self.n, -1)
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if _count(start):
                self.reset(start)
        o = {f: obs[:, i] for f, i in self._index.items()}
        return self._actions(*self.partition(o)), state

    def _actions(self, brake, motor) -> np.ndarray:
        """Actions float32 [N, 2] from brake requests and motor torques [N·m] [N]:
        :func:`~hapticgym.envs.spaces.commands_to_action` over arrays (the same floats)."""
        brake = np.where(_ZERO > brake, _ZERO, brake)
        a = np.empty((self.n, 2), dtype=np.float32)
        # clipped to [-1, 1] (np.minimum/np.maximum: np.clip's result, without its overhead)
        a[:, 0] = np.minimum(np.maximum(_TWO * brake / self._c_rated - _ONE, _MINUS_ONE), _ONE)
        a[:, 1] = np.minimum(np.maximum(motor / self._c_motor, _MINUS_ONE), _ONE)
        return a


class BatchedMotorOnly(BatchedPartitioner):
    name = "motor_only"

    def partition(self, o):
        return np.zeros(self.n), o["tau_d"]


class BatchedBrakeOnly(BatchedPartitioner):
    name = "brake_only"

    def partition(self, o):
        return np.abs(o["tau_d"]), np.zeros(self.n)


class BatchedConstantRatio(BatchedPartitioner):
    name = "constant_ratio"

    def __init__(self, preset, obs_fields, n: int, c: float = 0.7):
        self.c = baseline_class("constant_ratio")(preset, obs_fields, c=c).c  # its checks
        super().__init__(preset, obs_fields, n)

    def partition(self, o):
        tau_d = o["tau_d"]
        p = -tau_d * o["omega"] > 0.0
        return (np.where(p, self.c * np.abs(tau_d), 0.0),
                np.where(p, (1.0 - self.c) * tau_d, tau_d))


class BatchedPowerFlow(BatchedPartitioner):
    """:class:`~.rossa2014_powerflow.PowerFlow` (Rossa, Lozada & Micaelli eq. 3) over N envs."""

    name = "power_flow"

    def __init__(self, preset, obs_fields, n: int, **params):
        self.zero_velocity = baseline_class(self.name)(preset, obs_fields,
                                                       **params).zero_velocity
        super().__init__(preset, obs_fields, n)

    def partition(self, o):
        tau_d, w = o["tau_d"], o["omega"]
        p = -tau_d * w >= 0.0
        moving = np.abs(w) > self.zero_velocity
        return np.where(p & moving, np.abs(tau_d), 0.0), np.where(p, 0.0, tau_d)


class BatchedPowerFlowMeasurement(BatchedPartitioner):
    """:class:`~.rossa2014_powerflow.PowerFlowMeasurement` (eq. 5) over N envs."""

    name = "power_flow_measurement"

    def __init__(self, preset, obs_fields, n: int, **params):
        ref = baseline_class(self.name)(preset, obs_fields, **params)
        self.motor_limit, self.motor_max = ref.motor_limit, ref.motor_max
        super().__init__(preset, obs_fields, n)

    def partition(self, o):
        tau_d = o["tau_d"]
        mag = np.abs(tau_d)
        ref = np.minimum(mag, self.motor_max) if self.motor_limit else mag
        brake = (-tau_d * o["omega"] >= 0.0) & (-_sgn(tau_d) * o["user_torque"] >= ref)
        return np.where(brake, mag, 0.0), np.where(brake, 0.0, tau_d)


class BatchedPowerFlowDetection(BatchedPartitioner):
    """:class:`~.rossa2014_powerflow.PowerFlowDetection` (eq. 6) over N envs."""

    name = "power_flow_detection"

    def __init__(self, preset, obs_fields, n: int, **params):
        self.threshold = baseline_class(self.name)(preset, obs_fields, **params).threshold
        super().__init__(preset, obs_fields, n)

    def partition(self, o):
        tau_d = o["tau_d"]
        brake = (-tau_d * o["omega"] >= 0.0) & (np.abs(o["user_torque"]) > self.threshold)
        return np.where(brake, np.abs(tau_d), 0.0), np.where(brake, 0.0, tau_d)


class BatchedEnergyStiffnessBounding(BatchedPartitioner):
    """:class:`~.rossa2013_bounding.EnergyStiffnessBounding` over N envs (the same float
    order, elementwise)."""

    name = "energy_stiffness_bounding"
    min_envs = 18

    def __init__(self, preset, obs_fields, n: int, **params):
        ref = baseline_class(self.name)(preset, obs_fields, **params)
        self.brake_damping, self.k_bound = ref.brake_damping, ref.k_bound
        self.rated, self.dt = ref.rated, ref.dt
        self.energy, self.k_hat = np.zeros(n), np.zeros(n)
        self.prev_theta, self.prev_tau = np.zeros(n), np.zeros(n)
        self.has_prev = np.zeros(n, dtype=bool)
        self.resistive = np.zeros(n, dtype=bool)
        self.tau_r = np.zeros(n)
        super().__init__(preset, obs_fields, n)

    def _reset(self, mask):
        for a in (self.energy, self.k_hat, self.tau_r):
            a[mask] = 0.0
        self.has_prev[mask] = False
        self.resistive[mask] = False

    def partition(self, o):
        tau_d, w, th = o["tau_d"], o["omega"], o["theta"]
        self.energy = np.maximum(0.0, self.energy - self.tau_r * w * self.dt)
        dth, dtau = th - self.prev_theta, tau_d - self.prev_tau
        upd = self.has_prev & (dth != 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.k_hat = np.where(upd, np.abs(dtau / dth), self.k_hat)
        self.k_hat = np.where(tau_d == 0.0, 0.0, self.k_hat)
        self.prev_theta, self.prev_tau = th.copy(), tau_d.copy()
        self.has_prev[:] = True
        self.resistive = np.where(w != 0.0, -tau_d * w > 0.0, self.resistive)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(self.k_hat <= self.k_bound, 1.0, self.k_bound / self.k_hat)
            out = tau_d * w * self.dt
            free = np.where(out > self.energy, tau_d * (self.energy / out), tau_d)
        zero = tau_d == 0.0
        res = ~zero & self.resistive
        motor = np.where(zero, 0.0, np.where(res, share * tau_d, free))
        brake = np.where(res, (1.0 - share) * np.abs(tau_d) + self.brake_damping * np.abs(w),
                         0.0)
        self.tau_r = -_sgn(w) * np.minimum(brake, self.rated) + motor
        return brake, motor


class BatchedStiffnessLS:
    """:class:`~.dills_model_based.StiffnessLS` over N envs (ring buffers of the window)."""

    def __init__(self, n: int, window: int, min_spread: float):
        self.n, self.n_max, self.min_spread = n, max(3, int(window)), min_spread
        self.xs = np.zeros((n, self.n_max))
        self.ts = np.zeros((n, self.n_max))
        self.rows = np.arange(n)
        self.ref = np.full(n, np.nan)
        self.cnt = np.zeros(n, dtype=np.intp)
        self.pos = np.zeros(n, dtype=np.intp)
        self.s1, self.s2, self.st, self.sxt, self.k = (np.zeros(n) for _ in range(5))

    def reset(self, mask: np.ndarray) -> None:
        self.ref[mask] = np.nan
        self.cnt[mask] = 0
        self.pos[mask] = 0
        for a in (self.s1, self.s2, self.st, self.sxt, self.k):
            a[mask] = 0.0

    def update(self, theta: np.ndarray, tau: np.ndarray) -> np.ndarray:
        zero = tau == 0.0
        if _count(zero & (self.cnt > 0)):
            self.reset(zero & (self.cnt > 0))
        act = ~zero
        pick = _picker(act)
        self.ref = np.where(act & np.isnan(self.ref), theta, self.ref)
        x = theta - self.ref
        s1 = pick(self.s1 + x, self.s1)
        s2 = pick(self.s2 + x * x, self.s2)
        st = pick(self.st + tau, self.st)
        sxt = pick(self.sxt + x * tau, self.sxt)
        full = act & (self.cnt == self.n_max)
        if _count(full):
            xo = self.xs[self.rows, self.pos]
            to = self.ts[self.rows, self.pos]
            drop = _picker(full)
            s1 = drop(s1 - xo, s1)
            s2 = drop(s2 - xo * xo, s2)
            st = drop(st - to, st)
            sxt = drop(sxt - xo * to, sxt)
        if pick is _first:
            self.xs[self.rows, self.pos] = x
            self.ts[self.rows, self.pos] = tau
        else:
            r, p = self.rows[act], self.pos[act]
            self.xs[r, p] = x[act]
            self.ts[r, p] = tau[act]
        self.pos = pick((self.pos + 1) % self.n_max, self.pos)
        self.cnt = pick(np.minimum(self.cnt + 1, self.n_max), self.cnt)
        self.s1, self.s2, self.st, self.sxt = s1, s2, st, sxt
        n = self.cnt.astype(np.float64)
        den = n * s2 - s1 * s1
        with np.errstate(all="ignore"):
            upd = act & (self.cnt >= 3) & (den > (n * self.min_spread) ** 2)
            self.k = np.where(upd, -(n * sxt - s1 * st) / den, self.k)
        return np.where(zero, 0.0, self.k)


class BatchedDillsModelBased(BatchedPartitioner):
    """:class:`~.dills_model_based.DillsModelBased` over N envs; its brake model is a
    :class:`~hapticgym.envs.batched.device.BatchedDevice`'s brake (the engine's brake laws)."""

    name = "dills_model_based"
    min_envs = 24

    def __init__(self, preset, obs_fields, n: int, **params):
        from hapticgym.envs.batched.device import BatchedDevice
        ref = baseline_class(self.name)(preset, obs_fields, **params)  # its checks and constants
        if ref.model.has_backlash:
            raise NoArrayVersion("batched dills_model_based: a brake model with backlash")
        self.ref = ref
        self.stiffness = ref.stiffness
        self.k_lo, self.k_hi = ref.k_lo, ref.k_hi
        self.feasibility = ref.feasibility
        self.k_known = (ref.stiffness * 1e3 * preset.moment_arm ** 2
                        if ref.stiffness is not None else None)
        self.model = BatchedDevice(preset, n)
        self.estimator = BatchedStiffnessLS(n, ref.window, ref.estimator.min_spread)
        self.started = np.zeros(n, dtype=bool)
        super().__init__(preset, obs_fields, n)

    def _reset(self, mask):
        idx = np.flatnonzero(mask)
        self.model.reset_brake(idx, 0.0)
        self.started[idx] = False
        self.estimator.reset(mask)

    def partition(self, o):
        tau_d, theta = o["tau_d"], o["theta"]
        m = self.model
        new = ~self.started
        if _count(new):
            m.theta_b = np.where(new, theta, m.theta_b)
            self.started[:] = True
        # 1. open-loop model estimate at the measured angle (Brake.prescribed_torque)
        d = theta - m.theta_b
        m.theta_b = theta.copy()
        if m.has_dahl:
            m._dahl(d)
            f = m.friction
        else:
            cap, f = m.capacity, m.friction
            f = np.where(d > 0.0, cap, np.where(d < 0.0, -cap, np.where(
                f > cap, cap, np.where(f < -cap, -cap, f))))
            m.friction = f
        tau_hat = -f
        # 2. stiffness
        if self.k_known is not None:
            k = np.where(tau_d != 0.0, self.k_known, 0.0)
        else:
            k = self.estimator.update(theta, tau_d)
        # 3. transition
        with np.errstate(all="ignore"):
            w = np.where(k <= self.k_lo, 0.0, np.where(
                k >= self.k_hi, 1.0, (k - self.k_lo) / (self.k_hi - self.k_lo)))
        # 4. passive partitioning
        if self.feasibility:
            feasible = brake_feasible(tau_hat, tau_d, o["omega"])
        else:
            feasible = tau_d != 0.0
        brake = np.where(feasible, w * np.abs(tau_d), 0.0)
        m.command_brake(brake)
        for _ in range(m.substeps):
            m._update_electrical()
        # 5. active feedback of the measured brake torque
        return brake, tau_d - o["brake_torque"]


class BatchedDeltaFDetector:
    """:class:`~.loadcell_deltaF.DeltaFDetector` over N envs: ring buffers of the last
    ``Nd + 1`` forces and ``N0 + 1`` differences (one write position for all envs; an env that
    starts fills its own rows, as the scalar detector fills its deques)."""

    def __init__(self, n: int, dt: float, n0: int, nd: int):
        self.dt = dt
        self.f = np.zeros((n, nd + 1))
        self.d = np.zeros((n, n0 + 1))
        self.fi = self.di = 0  # the oldest entry's column
        self.k = np.zeros(n)
        self.started = np.zeros(n, dtype=bool)

    def reset(self, mask: np.ndarray) -> None:
        self.k[mask] = 0.0
        self.started[mask] = False

    def update(self, F: np.ndarray) -> np.ndarray:
        new = ~self.started
        if _count(new):  # start from rest: the past equals the first sample
            idx = np.flatnonzero(new)
            self.f[idx] = F[idx, None]
            self.d[idx] = 0.0
            self.started[idx] = True
        self.f[:, self.fi] = F
        self.fi = (self.fi + 1) % self.f.shape[1]
        D = F - self.f[:, self.fi]
        self.d[:, self.di] = D
        self.di = (self.di + 1) % self.d.shape[1]
        self.k += self.dt * (D - self.d[:, self.di])
        return -self.k * _sgn(F)


def _first(a, b):
    return a


def _picker(mask: np.ndarray):
    """``np.where(mask, a, b)`` as a function of (a, b); ``a`` itself where the mask holds
    everywhere (the same values, one call fewer)."""
    if _count(mask) == mask.size:
        return _first
    return lambda a, b: np.where(mask, a, b)


def _sgn(x: np.ndarray) -> np.ndarray:
    """:func:`~.base.sgn` over an array (0 at 0)."""
    return np.where(x > 0.0, 1.0, np.where(x < 0.0, -1.0, 0.0))


class BatchedLoadCellDeltaF(BatchedPartitioner):
    """:class:`~.loadcell_deltaF.LoadCellDeltaF` over N envs (Load-cell paper eq. 3-8); its
    constants from one scalar instance. ``exp(-beta t)`` is taken with ``math.exp`` per env in
    the brake branch, so the actions equal the scalar baseline's bit for bit."""

    name = "loadcell_deltaF"
    min_envs = 18

    def __init__(self, preset, obs_fields, n: int, **params):
        self.ref = ref = baseline_class(self.name)(preset, obs_fields, **params)
        self.alpha, self.beta, self.latch = ref.alpha, ref.beta, ref.latch
        self.tau_bm, self.dt, self.reengage_speed = ref.tau_bm, ref.dt, ref.reengage_speed
        det = ref.detector
        self.detector = BatchedDeltaFDetector(n, det.dt, det.n0, det.nd)
        self.t_on = np.zeros(n)
        self.on = np.zeros(n, dtype=bool)        # in the brake branch (scalar: t_on not None)
        self.offset = np.zeros(n)
        self.off_sum = np.zeros(n)
        self.off_n = np.zeros(n)
        self.calibrating = np.zeros(n, dtype=bool)
        self.released = np.zeros(n, dtype=bool)
        self.last_brake = np.zeros(n)
        super().__init__(preset, obs_fields, n)

    def _reset(self, mask):
        self.detector.reset(mask)
        self.on[mask] = False
        fixed = self.ref.offset_fixed
        self.offset[mask] = fixed if fixed is not None else 0.0
        self.off_sum[mask] = 0.0
        self.off_n[mask] = 0.0
        self.calibrating[mask] = fixed is None
        self.released[mask] = False
        self.last_brake[mask] = 0.0

    def partition(self, o):
        tau_d, w, raw = o["tau_d"], o["omega"], o["brake_torque"]
        cal = self.calibrating
        if _count(cal):  # offset: mean reading with the brake off, before any contact
            add = cal & (tau_d == 0.0) & (self.last_brake == 0.0)
            self.off_sum = np.where(add, self.off_sum + raw, self.off_sum)
            self.off_n = np.where(add, self.off_n + 1.0, self.off_n)
            with np.errstate(invalid="ignore", divide="ignore"):
                self.offset = np.where(add, self.off_sum / self.off_n, self.offset)
            self.calibrating = add
        dF = self.detector.update(raw - self.offset)
        mag = np.abs(tau_d)
        s = _sgn(tau_d)
        clear = (mag == 0.0) | (-s * w > self.reengage_speed)
        if not self.latch:
            clear = np.ones(self.n, dtype=bool)
        self.released = np.where(dF >= self.alpha, True, np.where(clear, False, self.released))
        branch = (-tau_d * w >= 0.0) & ~self.released & (mag > 0.0)
        self.t_on = np.where(branch, np.where(self.on, self.t_on + self.dt, 0.0), 0.0)
        self.on = branch
        tau_bs = np.maximum(0.0, mag - self.tau_bm)                         # eq. 3
        h = np.zeros(self.n)
        if math.isfinite(self.beta):                                        # eq. 5
            idx = branch.nonzero()[0]
            h[idx] = [math.exp(-self.beta * t) for t in self.t_on[idx].tolist()]
        brake_b = mag - tau_bs                                              # eq. 4
        brake = np.where(branch, brake_b, 0.0)
        motor = np.where(branch, (tau_bs + brake_b * h) * s, tau_d)
        self.last_brake = brake
        return brake, motor


class Looped(BatchedPartitioner):
    """N scalar policies, one per env (any baseline, or any policy with SB3's ``predict``; the
    scalar policies' speed). Baselines are asked for their :meth:`Partitioner.partition`
    directly and their actions mapped over the batch: what their ``predict`` gives, without
    its per-call array conversions."""

    def __init__(self, name: str, env, n: int, factory=None, **params):
        factory = factory or make_baseline
        self.policies = [factory(name, env, **params) for _ in range(n)]
        self.name = name
        p0 = self.policies[0]
        self._direct = all(isinstance(p, Partitioner) and type(p).predict is Partitioner.predict
                           for p in self.policies)
        if hasattr(p0, "preset"):  # a baseline knows its preset and fields
            super().__init__(p0.preset, p0.obs_fields, n)
        else:  # another policy (a trained agent) on the env's
            base = env.unwrapped
            super().__init__(base.preset, tuple(base.obs_fields), n)

    def _reset(self, mask):
        for i in np.flatnonzero(mask).tolist():
            self.policies[i].reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if _count(start):
                self.reset(start)
        if not self._direct:
            return np.stack([p.predict(o, deterministic=True)[0] for p, o in
                             zip(self.policies, obs)]), state
        brake, motor = np.empty(self.n), np.empty(self.n)
        rows = np.asarray(obs, dtype=np.float64).reshape(self.n, -1).tolist()
        for k, (p, row) in enumerate(zip(self.policies, rows)):
            b, m = p.last = p.partition({f: row[i] for f, i in p._index.items()})
            brake[k], motor[k] = b, m
        return self._actions(brake, motor), state


_VECTORISED = {c.name: c for c in (BatchedMotorOnly, BatchedBrakeOnly, BatchedConstantRatio,
                                   BatchedDillsModelBased, BatchedLoadCellDeltaF,
                                   BatchedPowerFlow, BatchedPowerFlowMeasurement,
                                   BatchedPowerFlowDetection, BatchedEnergyStiffnessBounding)}


def make_batched_baseline(name: str, env, n: int, *, version: str = "fastest",
                          **params) -> BatchedPartitioner:
    """A baseline for ``n`` envs of a batched env ``env`` (its preset and observation fields):
    written over arrays where available, otherwise :class:`Looped`. Both give the same actions;
    ``version`` "fastest" takes the array version from its ``min_envs`` envs on (below that,
    n scalar policies are faster), "array" whenever there is one."""
    if version not in ("fastest", "array"):
        raise ValueError(f"make_batched_baseline: version must be 'fastest' or 'array', "
                         f"got {version!r}")
    cls = _VECTORISED.get(name)
    preset, fields = env.preset, env.obs_fields
    if cls is not None and (version == "array" or n >= cls.min_envs):
        try:
            return cls(preset, fields, n, **params)
        except NoArrayVersion:  # this configuration runs as one scalar policy per env
            pass
        except TypeError as exc:
            from hapticgym.envs.validation import ConfigError
            raise ConfigError(f"baseline {name}: bad parameters {sorted(params)}: {exc}") \
                from None
    return Looped(name, preset, n, **params)
