"""Envs and SB3 models built from an :class:`~hapticgym.agents.config.AgentConfig`.

SB3 and torch are imported inside the functions that need them, so that importing this module
(and the ``hapticgym`` command line) stays fast and torch-free.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import gymnasium as gym
import hapticgym.envs  # noqa: F401  (registers the hapticgym/ env ids)
import numpy as np
from hapticgym.envs.errors import ConfigError

from .config import ON_POLICY, AgentConfig
from .wrappers import wrap_env


# ------------------------------------------------------------------------------------ envs
def make_bare_env(env_id: str, kwargs: dict | None = None):
    """``gym.make`` with the config's kwargs; unknown ids or bad kwargs -> ConfigError."""
    try:
        return gym.make(env_id, **(kwargs or {}))
    except gym.error.Error as exc:
        raise ConfigError(f"env: id: {env_id!r}: {str(exc).splitlines()[0]}") from None
    except TypeError as exc:
        raise ConfigError(f"env: kwargs: {str(exc).splitlines()[0]}") from None


def make_train_env(cfg: AgentConfig, seed: int):
    """The vectorized, wrapped, monitored training env (env ``i`` seeded ``seed + i``)."""
    if cfg.env.batched:  # the batched engine with the same wrappers (docs/batched.md)
        from hapticgym.envs.batched.sb3 import make_sb3_vec_env
        return make_sb3_vec_env(cfg.env.id, cfg.env.kwargs, cfg.env.n_envs, cfg.wrappers, seed)
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    def factory(i: int):
        def _make():
            env = wrap_env(make_bare_env(cfg.env.id, cfg.env.kwargs), cfg.wrappers)
            env = Monitor(env)
            env.reset(seed=seed + i)
            env.action_space.seed(seed + i)
            return env
        return _make

    venv = DummyVecEnv([factory(i) for i in range(cfg.env.n_envs)])
    venv.seed(seed)
    return venv


def eval_env_kwargs(cfg: AgentConfig) -> dict:
    """Kwargs of the evaluation env: ``eval.env_kwargs`` over ``env.kwargs``."""
    return {**cfg.env.kwargs, **cfg.eval.env_kwargs}


def env_contract(env) -> tuple[tuple[str, ...] | None, Any]:
    """(observation fields, device preset) of a hapticgym env; ``None`` where it has none."""
    u = env.unwrapped
    fields = getattr(u, "obs_fields", None)
    return (tuple(fields) if fields is not None else None), getattr(u, "preset", None)


# ----------------------------------------------------------------------------------- models
def algo_class(algo: str):
    """The SB3 (or sb3-contrib) class of an algorithm name."""
    if algo == "ppo":
        from stable_baselines3 import PPO
        return PPO
    if algo == "sac":
        from stable_baselines3 import SAC
        return SAC
    if algo == "td3":
        from stable_baselines3 import TD3
        return TD3
    if algo == "tqc":
        from sb3_contrib import TQC
        return TQC
    if algo == "recurrent_ppo":
        from sb3_contrib import RecurrentPPO
        return RecurrentPPO
    raise ConfigError(f"algo: unknown {algo!r}")


def _policy_kwargs(cfg: AgentConfig) -> dict:
    from torch import nn

    p = cfg.policy_kwargs
    acts = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU,
            "gelu": nn.GELU, "silu": nn.SiLU}
    out: dict[str, Any] = {"activation_fn": acts[p.activation_fn]}
    on = cfg.algo in ON_POLICY
    base = list(p.net_arch)
    if p.pi or p.vf or p.qf:
        second = "vf" if on else "qf"
        out["net_arch"] = {"pi": list(p.pi or base), second: list((p.vf if on else p.qf) or base)}
    elif base:
        out["net_arch"] = base
    if p.log_std_init != 0.0:
        out["log_std_init"] = p.log_std_init
    if on:
        out["ortho_init"] = p.ortho_init
    if p.n_critics:
        out["n_critics"] = p.n_critics
    if p.n_quantiles:
        out["n_quantiles"] = p.n_quantiles
    if p.lstm_hidden_size:
        out["lstm_hidden_size"] = p.lstm_hidden_size
    if p.n_lstm_layers:
        out["n_lstm_layers"] = p.n_lstm_layers
    return out


def _algo_kwargs(cfg: AgentConfig, action_dim: int) -> dict:
    hp = dataclasses.asdict(cfg.algo_kwargs)
    lr = hp.pop("learning_rate")
    sched = hp.pop("lr_schedule")
    hp["learning_rate"] = (lambda progress: lr * progress) if sched == "linear" else lr
    if cfg.algo in ON_POLICY:
        hp["target_kl"] = hp["target_kl"] or None
    if cfg.algo in ("sac", "tqc"):
        for k in ("ent_coef", "target_entropy"):
            v = hp[k]
            hp[k] = v if v.startswith("auto") else float(v)
        top = hp.pop("top_quantiles_to_drop_per_net", None)
        if cfg.algo == "tqc":
            hp["top_quantiles_to_drop_per_net"] = top
    if cfg.algo == "td3":
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise
        kind, sigma = hp.pop("action_noise"), hp.pop("action_noise_sigma")
        z, s = np.zeros(action_dim), sigma * np.ones(action_dim)
        hp["action_noise"] = None if kind == "none" else (
            NormalActionNoise(z, s) if kind == "normal" else OrnsteinUhlenbeckActionNoise(z, s))
        hp.pop("use_sde")
        hp.pop("sde_sample_freq")
    if cfg.algo not in ON_POLICY:
        hp["train_freq"] = (hp["train_freq"], "step")
    return hp


def build_model(cfg: AgentConfig, venv, tb_dir: Path, seed: int):
    """A fresh SB3 model of the config's algorithm, policy network and hyperparameters."""
    cls = algo_class(cfg.algo)
    policy = "MlpLstmPolicy" if cfg.algo == "recurrent_ppo" else "MlpPolicy"
    return cls(policy, venv, seed=seed, tensorboard_log=str(tb_dir), verbose=0,
               policy_kwargs=_policy_kwargs(cfg),
               **_algo_kwargs(cfg, venv.action_space.shape[0]))
