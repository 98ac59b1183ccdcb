"""The batched engine as a Stable-Baselines3 ``VecEnv`` (``hapticgym train`` with
``env: {batched: true, n_envs: N}``, docs/batched.md).

:class:`BatchedSB3VecEnv` steps a :class:`~.env.HybridVectorEnv` (autoreset disabled: an ended
env is reset by this adapter right after its last step, SB3's convention, with the ended
episode's last observation in ``info["terminal_observation"]``) and applies the training
wrappers of ``hapticgym.agents.wrappers`` over arrays, in :func:`~hapticgym.agents.wrappers.
wrap_env`'s order: the action parameterization (``brake_fraction``, ``baseline_residual``),
the vibration penalty, the stiffness curriculum, action repeat, observation scaling and
history, then SB3's ``Monitor`` episode statistics. With the same seeds and actions it returns
what SB3's ``DummyVecEnv`` of wrapped, monitored single envs returns (tests/test_batched_sb3.py).
SB3 is imported only when this module is.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ..metrics import REWARD_TERMS, vibration_term


def make_vector_env(env_id: str, n: int, kwargs: dict | None = None):
    """``gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")`` with
    autoreset disabled (the adapter resets ended envs itself)."""
    import gymnasium as gym
    import hapticgym.envs  # noqa: F401  (registers the ids)
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.DISABLED, **(kwargs or {}))


class BatchedSB3VecEnv(VecEnv):
    """SB3 VecEnv over a batched hybrid env with the training wrappers ``wp``
    (:class:`hapticgym.agents.config.WrapperParams`)."""

    def __init__(self, venv, wp):
        from hapticgym.agents.wrappers import CLIP, obs_scales

        self.venv = venv.unwrapped if hasattr(venv, "unwrapped") else venv
        self.wp = wp
        v = self.venv
        n = v.num_envs
        preset, fields = v.preset, tuple(v.obs_fields)
        self.preset, self.fields = preset, fields
        # action parameterization (PartitionAction)
        self.mode = wp.action.mode
        self.base = None
        self.outward = None
        if self.mode == "brake_fraction":
            from hapticgym.agents.wrappers import Partition
            Partition(fields, preset, wp.action)  # its checks
            self.i_tau = fields.index("tau_d")
            self.i_brake = fields.index("brake_torque") if wp.action.measured_brake else -1
            self.i_gate = fields.index("brake_torque") if wp.action.brake_gate == "feasible" \
                else -1
            self.i_omega = fields.index("omega")
            self.i_theta = fields.index("theta")
            from hapticgym.agents.wrappers import OutwardGate
            from hapticgym.baselines.base import brake_feasible
            self._feasible = brake_feasible
            self.outward = (OutwardGate(n, wp.action.release_distance)
                            if wp.action.brake_gate == "outward" else None)
            self.tm = preset.motor.max_output_torque
        elif self.mode == "baseline_residual":
            from hapticgym.agents.wrappers import residual_on_baseline
            from hapticgym.baselines.batched import make_batched_baseline
            self.base = make_batched_baseline(wp.action.baseline, v, n)
            self._residual = residual_on_baseline
        elif wp.action.measured_brake or wp.action.motor != "complement":
            from ..validation import ConfigError
            raise ConfigError("wrappers: action: motor/measured_brake apply to mode "
                              "brake_fraction")
        self.k = max(1, int(wp.action_repeat))
        self.vib = float(wp.vibration_penalty)
        self.cur = wp.curriculum if wp.curriculum.steps > 0 else None
        if self.cur is not None:
            rng = v._templates[0].stiffness_range
            if rng is None:
                from ..validation import ConfigError
                raise ConfigError("wrappers: curriculum: needs an env with a per-episode "
                                  "stiffness range (virtual kind wall or spring without a fixed "
                                  "stiffness)")
            self.c_lo, self.c_hi = float(rng[0]), float(rng[1])
            self.c_steps = np.zeros(n, dtype=np.int64)
            self.c_rngs = [np.random.default_rng() for _ in range(n)]
        self.scale = obs_scales(fields, preset) if wp.scale_obs else None
        self.clip = CLIP
        self.hist = max(1, int(wp.history))
        d = len(fields)
        single = v.single_observation_space
        if self.scale is not None:
            single = spaces.Box(-CLIP, CLIP, (d,), np.float32)
        if self.hist > 1:
            single = spaces.Box(np.tile(single.low, self.hist), np.tile(single.high, self.hist),
                                (d * self.hist,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (2,), np.float32) if self.mode != "raw" \
            else v.single_action_space
        super().__init__(n, single, action_space)
        self._d = d
        self._raw = np.zeros((n, d), dtype=np.float32)
        self._hbuf = np.zeros((n, self.hist, d), dtype=np.float32)
        self._prev = np.zeros(n)
        self._ep_r = [0.0] * n
        self._ep_l = np.zeros(n, dtype=np.int64)
        self._t0 = time.time()
        self._actions = None

    # ------------------------------------------------------------------ wrappers over arrays
    def _env_action(self, a: np.ndarray) -> np.ndarray:
        if self.mode == "brake_fraction":
            a = np.clip(np.asarray(a, dtype=np.float64).reshape(self.num_envs, -1), -1.0, 1.0)
            raw = self._raw.astype(np.float64)
            tau_d = raw[:, self.i_tau]
            f = 0.5 * (a[:, 0] + 1.0)
            brake = f * np.abs(tau_d)
            if self.i_gate >= 0:
                brake = np.where(self._feasible(raw[:, self.i_gate], tau_d,
                                                raw[:, self.i_omega]), brake, 0.0)
            if self.outward is not None:
                brake = np.where(self.outward(raw[:, self.i_theta], tau_d), brake, 0.0)
            motor = tau_d - raw[:, self.i_brake] if self.i_brake >= 0 else (1.0 - f) * tau_d
            if self.wp.action.motor != "complement":
                res = a[:, 1] * self.wp.action.residual_scale * self.tm
                if self.wp.action.motor == "contact_residual":
                    res = np.where(tau_d != 0.0, res, 0.0)
                motor = motor + res
            out = np.empty((self.num_envs, 2), dtype=np.float32)
            out[:, 0] = np.clip(2.0 * brake / self.preset.brake.rated_torque - 1.0, -1.0, 1.0)
            out[:, 1] = np.clip(motor / self.tm, -1.0, 1.0)  # commands_to_action over arrays
            return out
        if self.mode == "baseline_residual":
            b, _ = self.base.predict(self._raw)
            return self._residual(b, a, self.wp.action.residual_scale,
                                  self.wp.action.residual_form,
                                  self.wp.action.residual_motor_scale,
                                  self.wp.action.residual_brake_max)
        return np.asarray(a, dtype=np.float32)

    def _observe(self, raw: np.ndarray, fresh: np.ndarray | None) -> np.ndarray:
        """Scaled observation pushed into the history (``fresh``: envs whose history restarts)."""
        o = raw
        if self.scale is not None:
            o = np.clip(np.asarray(raw, dtype=np.float64) / self.scale, -self.clip,
                        self.clip).astype(np.float32)
        if self.hist == 1:
            return np.asarray(o, dtype=np.float32)
        h = self._hbuf
        if fresh is None:
            h[:, :-1] = h[:, 1:]
            h[:, -1] = o
        else:
            h[fresh] = o[fresh][:, None, :]
        return h.reshape(self.num_envs, -1).copy()

    def _reset_envs(self, mask: np.ndarray, seeds=None) -> np.ndarray:
        opts: dict[str, Any] = {"reset_mask": mask}
        if self.cur is not None:
            ks = np.zeros(self.num_envs)
            for i in np.flatnonzero(mask).tolist():
                if seeds is not None and seeds[i] is not None:
                    self.c_rngs[i] = np.random.default_rng(seeds[i])
                g = self.cur.start_fraction + (1 - self.cur.start_fraction) * min(
                    1.0, self.c_steps[i] / max(self.cur.steps, 1))
                lo, hi = self.c_lo, self.c_lo * (self.c_hi / self.c_lo) ** g
                ks[i] = math.exp(self.c_rngs[i].uniform(math.log(lo), math.log(hi)))
            opts["stiffness"] = ks
        raw, _ = self.venv.reset(seed=seeds, options=opts)
        self._raw[mask] = raw[mask]
        if self.base is not None:
            self.base.reset(mask)
        if self.outward is not None:
            self.outward.reset(mask)
        self._prev[mask] = 0.0
        self._ep_l[mask] = 0
        for i in np.flatnonzero(mask).tolist():
            self._ep_r[i] = 0.0
        return self._observe(self._raw, mask)

    # ------------------------------------------------------------------ SB3 API
    def reset(self):
        seeds = list(self._seeds)
        obs = self._reset_envs(np.ones(self.num_envs, dtype=bool),
                               seeds if any(s is not None for s in seeds) else None)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        n = self.num_envs
        a = self._actions
        total = np.zeros(n)
        running = np.ones(n, dtype=bool)
        done = np.zeros(n, dtype=bool)
        term = np.zeros(n, dtype=bool)
        trunc = np.zeros(n, dtype=bool)
        last_raw = np.empty_like(self._raw)
        sums = {k: np.zeros(n) for k in REWARD_TERMS}
        rated = self.preset.brake.rated_torque
        for _ in range(self.k):
            raw, r, te, tr, info = self.venv.step(self._env_action(a))
            r = np.asarray(r, dtype=np.float64)
            if self.vib > 0:
                tau_r = info["tau_brake"] + info["tau_motor"]
                r = r - self.vib * vibration_term(tau_r, self._prev, rated)
                self._prev = np.where(running, tau_r, self._prev)
            if self.cur is not None:
                self.c_steps += running
            total = np.where(running, total + r, total)
            self._raw = np.where(running[:, None], raw, self._raw)
            ended = running & (te | tr)
            if ended.any():
                es = info["episode_sums"]
                for k in REWARD_TERMS:
                    sums[k] = np.where(ended, es[k], sums[k])
                term |= ended & te
                trunc |= ended & tr & ~te
                done |= ended
                last_raw[ended] = raw[ended]
            running &= ~ended
            if not running.any():
                break
        obs = self._observe(self._raw, None)
        infos: list[dict] = [{"TimeLimit.truncated": False} for _ in range(n)]
        self._ep_l += 1
        for i in range(n):
            self._ep_r[i] += float(total[i])
        if done.any():
            t = round(time.time() - self._t0, 6)
            for i in np.flatnonzero(done).tolist():
                infos[i] = {"TimeLimit.truncated": bool(trunc[i]), "terminal_observation":
                            obs[i].copy(), "episode_sums": {k: float(sums[k][i])
                                                            for k in REWARD_TERMS},
                            "episode": {"r": round(self._ep_r[i], 6), "l": int(self._ep_l[i]),
                                        "t": t}}
            fresh = self._reset_envs(done)
            obs[done] = fresh[done]
        return obs, total.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        tpl = self.venv._templates
        return [getattr(tpl[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"BatchedSB3VecEnv: cannot set {attr_name!r} on batched envs")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"BatchedSB3VecEnv: no per-env method {method_name!r} on batched "
                             f"envs")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [wrapper_class.__name__ == "Monitor" for _ in self._get_indices(indices)]


def make_sb3_vec_env(env_id: str, kwargs: dict | None, n: int, wp, seed: int) -> VecEnv:
    """The training VecEnv of ``hapticgym train`` on the batched engine, seeded as
    ``make_train_env`` seeds its DummyVecEnv (env i: ``seed + i``)."""
    venv = BatchedSB3VecEnv(make_vector_env(env_id, n, kwargs), wp)
    venv.seed(seed)
    venv.action_space.seed(seed)
    return venv
