"""Baselines over a batch of envs (the batched engine, docs/batched.md): one policy object
answers ``predict(obs [N, d], episode_start=[N])`` with actions [N, 2], each env with its own
controller state. ``motor_only``, ``brake_only``, ``constant_ratio`` and ``dills_model_based``
(without backlash) are written over arrays in the scalar baselines' float order (the same
actions, bit for bit; tests/test_batched_baselines.py); every other baseline runs as N scalar
policies (:class:`Looped`), which gives the same actions too, at the scalar policies' speed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hapticgym.envs.spaces import observation_fields

from . import baseline_class, make_baseline


class NoArrayVersion(Exception):
    """A baseline's array version does not cover this configuration (the looped scalar
    policies run it instead)."""


class BatchedPartitioner:
    """N controllers of one kind; subclasses implement :meth:`partition` over arrays and
    :meth:`_reset` for the envs in a mask."""

    name = "partitioner"

    def __init__(self, preset, obs_fields, n: int):
        self.preset, self.n = preset, n
        self.obs_fields = tuple(obs_fields) if obs_fields is not None else \
            observation_fields(preset)
        self._index = {f: i for i, f in enumerate(self.obs_fields)}
        m = preset.motor
        self._rated = preset.brake.rated_torque
        self._motor_scale = m.max_output_torque if m.drive == "current" else m.max_voltage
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
            if start.any():
                self.reset(start)
        o = {f: obs[:, i] for f, i in self._index.items()}
        brake, motor = self.partition(o)
        brake = np.where(0.0 > brake, 0.0, brake)
        a = np.empty((self.n, 2), dtype=np.float32)
        a[:, 0] = np.clip(2.0 * brake / self._rated - 1.0, -1.0, 1.0)
        a[:, 1] = np.clip(motor / self._motor_scale, -1.0, 1.0)
        return a, state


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
        if (zero & (self.cnt > 0)).any():
            self.reset(zero & (self.cnt > 0))
        act = ~zero
        self.ref = np.where(act & np.isnan(self.ref), theta, self.ref)
        x = theta - self.ref
        s1 = np.where(act, self.s1 + x, self.s1)
        s2 = np.where(act, self.s2 + x * x, self.s2)
        st = np.where(act, self.st + tau, self.st)
        sxt = np.where(act, self.sxt + x * tau, self.sxt)
        full = act & (self.cnt == self.n_max)
        if full.any():
            xo = self.xs[self.rows, self.pos]
            to = self.ts[self.rows, self.pos]
            s1 = np.where(full, s1 - xo, s1)
            s2 = np.where(full, s2 - xo * xo, s2)
            st = np.where(full, st - to, st)
            sxt = np.where(full, sxt - xo * to, sxt)
        r, p = self.rows[act], self.pos[act]
        self.xs[r, p] = x[act]
        self.ts[r, p] = tau[act]
        self.pos = np.where(act, (self.pos + 1) % self.n_max, self.pos)
        self.cnt = np.where(act, np.minimum(self.cnt + 1, self.n_max), self.cnt)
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
        if new.any():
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
            feasible = (tau_hat * tau_d > 0.0) | ((tau_hat == 0.0) & (-tau_d * o["omega"] > 0.0))
        else:
            feasible = tau_d != 0.0
        brake = np.where(feasible, w * np.abs(tau_d), 0.0)
        m.command_brake(brake)
        for _ in range(m.substeps):
            m._update_electrical()
        # 5. active feedback of the measured brake torque
        return brake, tau_d - o["brake_torque"]


class Looped(BatchedPartitioner):
    """N scalar baselines, one per env (any baseline; the scalar policies' speed)."""

    def __init__(self, name: str, env, n: int, factory=None, **params):
        factory = factory or make_baseline
        self.policies = [factory(name, env, **params) for _ in range(n)]
        self.name = name
        p0 = self.policies[0]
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
            if start.any():
                self.reset(start)
        return np.stack([p.predict(o, deterministic=True)[0] for p, o in
                         zip(self.policies, obs)]), state


_VECTORISED = {c.name: c for c in (BatchedMotorOnly, BatchedBrakeOnly, BatchedConstantRatio,
                                   BatchedDillsModelBased)}


def make_batched_baseline(name: str, env, n: int, **params) -> BatchedPartitioner:
    """A baseline for ``n`` envs of a batched env ``env`` (its preset and observation fields):
    written over arrays where available, otherwise :class:`Looped`."""
    cls = _VECTORISED.get(name)
    preset, fields = env.preset, env.obs_fields
    if cls is not None:
        try:
            return cls(preset, fields, n, **params)
        except NoArrayVersion:  # this configuration runs as one scalar policy per env
            pass
        except TypeError as exc:
            from hapticgym.envs.validation import ConfigError
            raise ConfigError(f"baseline {name}: bad parameters {sorted(params)}: {exc}") \
                from None
    return Looped(name, preset, n, **params)
