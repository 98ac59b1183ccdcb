"""Train an SB3 agent from an :class:`~hapticgym.agents.config.AgentConfig` into a run directory.

The run directory is self-describing::

    RUN_DIR/
      config.yaml        resolved agent config (reloadable) + top-level algo, env_id, env_kwargs
      run.json           algo, env id/kwargs, observation fields, wrappers (for loaders)
      state.json         progress: num_timesteps, last checkpoint, best score, finished
      tb/                TensorBoard logs (SB3 scalars + domain/* and zwidth/*)
      checkpoints/       ckpt_<steps>.zip (+ ckpt_<steps>_replay.pkl for off-policy)
      best_model.zip     best domain score on the separate evaluation env
      final_model.zip    the model at the end of training
      evaluations.csv    one row per evaluation (domain metrics)

Every file is written to a temporary name and moved into place with ``os.replace``.
``--resume`` loads the last checkpoint and continues to the configured total step count
(on-policy checkpoints sit on rollout boundaries so the step count matches an uninterrupted
run; the env RNG streams restart from new seeds, so a resumed run is not bit-identical).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hapticgym.envs.validation import ConfigError

from .config import ON_POLICY, AgentConfig, config_from_mapping, config_to_mapping

RUN_INFO_KEYS = ("env_id", "env_kwargs", "obs_fields")


# ------------------------------------------------------------------------------ atomic files
def atomic_write_text(path: Path, text: str) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def atomic_save_model(model, path: Path) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    model.save(str(tmp))
    os.replace(tmp, path)


def atomic_save_replay(model, path: Path) -> None:
    tmp = Path(path).with_name(Path(path).name + ".tmp")
    model.save_replay_buffer(str(tmp))
    os.replace(tmp, path)


# ------------------------------------------------------------------------------------ envs
def _ensure_registered(env_id: str) -> None:
    if env_id.startswith("hapticgym/"):
        import hapticgym.envs
        reg = getattr(hapticgym.envs, "register_envs", None)
        if reg is not None:
            reg()


def make_bare_env(env_id: str, kwargs: dict | None = None):
    """``gym.make`` with the config's kwargs; unknown ids or bad kwargs -> ConfigError."""
    import gymnasium as gym

    _ensure_registered(env_id)
    try:
        return gym.make(env_id, **(kwargs or {}))
    except gym.error.Error as exc:
        raise ConfigError(f"env: id: {env_id!r}: {str(exc).splitlines()[0]}") from None
    except TypeError as exc:
        raise ConfigError(f"env: kwargs: {str(exc).splitlines()[0]}") from None


def make_train_env(cfg: AgentConfig, seed: int):
    """The vectorized, wrapped, monitored training env."""
    if cfg.env.batched:  # the batched engine with the same wrappers (docs/batched.md)
        from hapticgym.envs.batched.sb3 import make_sb3_vec_env
        return make_sb3_vec_env(cfg.env.id, cfg.env.kwargs, cfg.env.n_envs, cfg.wrappers, seed)
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from .wrappers import wrap_env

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
    return {**cfg.env.kwargs, **cfg.eval.env_kwargs}


def env_contract(env) -> tuple[tuple[str, ...] | None, Any]:
    u = env.unwrapped
    fields = getattr(u, "obs_fields", None)
    return (tuple(fields) if fields is not None else None), getattr(u, "preset", None)


# ----------------------------------------------------------------------------------- models
def algo_class(algo: str):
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
    import dataclasses

    import numpy as np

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
    cls = algo_class(cfg.algo)
    policy = "MlpLstmPolicy" if cfg.algo == "recurrent_ppo" else "MlpPolicy"
    return cls(policy, venv, seed=seed, tensorboard_log=str(tb_dir), verbose=0,
               policy_kwargs=_policy_kwargs(cfg),
               **_algo_kwargs(cfg, venv.action_space.shape[0]))


# ------------------------------------------------------------------------------ run directory
def write_run_files(cfg: AgentConfig, run_dir: Path, fields) -> None:
    data = config_to_mapping(cfg)
    data["env_id"] = cfg.env.id
    data["env_kwargs"] = dict(cfg.env.kwargs)
    data["obs_fields"] = list(fields) if fields is not None else None
    header = "# Resolved agent config written by `hapticgym train` (reload: --resume).\n"
    atomic_write_text(run_dir / "config.yaml", header + yaml.safe_dump(data, sort_keys=False))
    atomic_write_json(run_dir / "run.json", {
        "algo": cfg.algo, "env_id": cfg.env.id, "env_kwargs": dict(cfg.env.kwargs),
        "eval_env_kwargs": eval_env_kwargs(cfg), "obs_fields": data["obs_fields"],
        "wrappers": data["wrappers"], "policy": "best_model.zip"})


def load_run_config(run_dir: Path) -> AgentConfig:
    """The resolved config of a run directory (the run-info keys are dropped and checked)."""
    from hapticgym.envs.presets import load_yaml

    path = Path(run_dir) / "config.yaml"
    if not path.exists():
        raise ConfigError(f"{run_dir}: not a run directory (no config.yaml)")
    data = load_yaml(path)
    info = {k: data.pop(k, None) for k in RUN_INFO_KEYS}
    cfg = config_from_mapping(data, str(path))
    if info["env_id"] is not None and info["env_id"] != cfg.env.id:
        raise ConfigError(f"{path}: env_id: {info['env_id']!r} disagrees with env.id")
    return cfg


def read_state(run_dir: Path) -> dict:
    p = Path(run_dir) / "state.json"
    return json.loads(p.read_text()) if p.exists() else {}


# ------------------------------------------------------------------------------------ train
def train(cfg: AgentConfig, run_dir: Path, resume: bool = False,
          progress_bar: bool | None = None) -> dict:
    """Train (or resume) into ``run_dir``; returns the final state dict."""
    import torch

    from .callbacks import CheckpointCallback, DomainEvalCallback, TrainInfoCallback, ZWidthCallback

    torch.set_num_threads(cfg.train.torch_threads)
    run_dir = Path(run_dir)
    seed = cfg.train.seed
    state = read_state(run_dir) if resume else {}
    if resume and state.get("finished"):
        if cfg.train.total_timesteps <= int(state.get("num_timesteps", 0)):
            return state
        state["checkpoint"] = "final_model.zip"  # extend a finished run
    # validate the env (and its kwargs) before anything is written
    probe = make_bare_env(cfg.env.id, cfg.env.kwargs)
    fields, _ = env_contract(probe)
    probe.close()
    probe = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    probe.close()
    from .wrappers import wrap_env
    wrap_env(make_bare_env(cfg.env.id, cfg.env.kwargs), cfg.wrappers).close()

    run_dir.mkdir(parents=True, exist_ok=True)
    write_run_files(cfg, run_dir, fields)
    ckpt = state.get("checkpoint")
    if ckpt:  # fresh env seeds after a resume (the interrupted streams cannot be restored)
        state["resumes"] = int(state.get("resumes", 0)) + 1
    venv = make_train_env(cfg, seed + 7919 * int(state.get("resumes", 0)))
    tb_dir = run_dir / "tb"
    cls = algo_class(cfg.algo)
    if ckpt:
        model = cls.load(str(run_dir / ckpt), env=venv, device="cpu")
        replay = run_dir / ckpt.replace(".zip", "_replay.pkl")
        if cfg.algo not in ON_POLICY and replay.exists():
            model.load_replay_buffer(str(replay))
        done = int(model.num_timesteps)
    else:
        model = build_model(cfg, venv, tb_dir, seed)
        done = 0
    state.update({"total_timesteps": cfg.train.total_timesteps, "algo": cfg.algo,
                  "finished": False})
    callbacks = [TrainInfoCallback(),
                 CheckpointCallback(run_dir, cfg, state),
                 DomainEvalCallback(run_dir, cfg, state)]
    if cfg.eval.zwidth_freq > 0:
        callbacks.append(ZWidthCallback(run_dir, cfg, state))
    remaining = cfg.train.total_timesteps - done
    show = cfg.train.progress_bar if progress_bar is None else progress_bar
    if remaining > 0:
        model.learn(remaining, callback=callbacks, log_interval=cfg.train.log_interval,
                    tb_log_name="run", reset_num_timesteps=not ckpt, progress_bar=show)
    callbacks[2].final(model)  # a last evaluation at the final step (may update best)
    atomic_save_model(model, run_dir / "final_model.zip")
    if not (run_dir / "best_model.zip").exists():
        atomic_save_model(model, run_dir / "best_model.zip")
    state.update({"num_timesteps": int(model.num_timesteps), "finished": True})
    atomic_write_json(run_dir / "state.json", state)
    venv.close()
    return state


# ----------------------------------------------------------------------------------- loading
def load_agent(path: str | Path, env=None, name: str | None = None):
    """A run's model (``RUN_DIR`` or ``RUN_DIR/best_model.zip`` / any zip in it) as a policy
    on the bare env: :class:`~hapticgym.agents.wrappers.AgentPolicy`.

    ``env`` (optional): the env it will act in; its observation fields must be the ones the
    agent was trained on. Without it the run's evaluation env is built to read the preset."""
    from .wrappers import AgentPolicy

    path = Path(path)
    run_dir, zip_path = (path, path / "best_model.zip") if path.is_dir() else (path.parent, path)
    if not zip_path.exists():
        raise ConfigError(f"{zip_path}: no such model file")
    cfg = load_run_config(run_dir)
    own = env is None
    if own:
        env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    fields, preset = env_contract(env)
    info = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").exists() \
        else {}
    trained = info.get("obs_fields")
    trained = tuple(trained) if trained is not None else fields
    if fields is not None and preset is not None and cfg.env.kwargs.get("preset") not in (
            None, preset.name) and isinstance(cfg.env.kwargs.get("preset"), str):
        raise ConfigError(f"{zip_path}: trained on preset {cfg.env.kwargs['preset']!r}, the env "
                          f"uses {preset.name!r}")
    model = algo_class(cfg.algo).load(str(zip_path), device="cpu")
    if own:
        env.close()
    return AgentPolicy(model, cfg.wrappers, trained, preset,
                       name=name or f"agent:{run_dir.name}", env_fields=fields)


def agent_factory(name: str, env, **params):
    """Picklable policy factory for :mod:`hapticgym.envs.zwidth` jobs: ``name`` is the path of
    a model zip inside a run directory."""
    return load_agent(name, env)


def zwidth_probe(model, cfg: AgentConfig, run_dir: Path) -> dict[str, float]:
    """Z-width of the current model on the small grid ``eval.zwidth_stiffness`` x
    ``eval.zwidth_damping`` (both stability tests, in this process) with
    :mod:`hapticgym.envs.zwidth`; returns max stable K at B = 0 and the stable share."""
    from hapticgym.envs import zwidth as Z

    preset = cfg.env.kwargs.get("preset", "rossa_loadcell")
    tmp = Path(run_dir) / "zwidth_probe_model.zip"
    atomic_save_model(model, tmp)
    jobs = Z.grid_jobs(str(tmp), preset, cfg.eval.zwidth_stiffness, cfg.eval.zwidth_damping,
                       factory=agent_factory)
    res = Z.run_jobs(jobs, max_workers=1)
    smap = Z.stability_map(res)
    return {"max_stable_k": float(Z.max_stable_k(smap, 0.0)),
            "stable_share": float(np.mean(list(smap.values()))) if smap else float("nan")}


# -------------------------------------------------------------------------- held-out scoring
HELDOUT_METRICS = ("return", "rendering_error", "stiction_impulse", "stiction_peak",
                   "release_delay", "stuck", "chatter_rate", "hf_share", "vibration", "energy",
                   "unstable", "max_stable_k")
ZWIDTH_GRID = (5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0)  # N·m/rad, log-spaced, B = 0


def _baseline_factory(name: str, env, **params):
    from hapticgym.baselines import make_baseline
    return make_baseline(name, env, **params)


def score_heldout(run_dirs: list[Path], episodes: int | None = None,
                  zwidth_grid: tuple[float, ...] = ZWIDTH_GRID, baselines: bool = True,
                  progress=None) -> list[dict]:
    """Score each run's ``best_model.zip`` and every applicable baseline on the FIRST run's
    held-out set (``heldout`` section: env kwargs over ``env.kwargs``, seeds from
    ``heldout.seed``), plus max stable K at B = 0 on ``zwidth_grid`` with the preset's
    Z-width protocol (:mod:`hapticgym.envs.zwidth`). One row per policy (episode means)."""
    from hapticgym.baselines import BASELINES, supports
    from hapticgym.envs import zwidth as Z
    from hapticgym.envs.evaluation import summarize

    from .callbacks import evaluate_agent

    run_dirs = [Path(r) for r in run_dirs]
    cfg = load_run_config(run_dirs[0])
    kwargs = {**cfg.env.kwargs, **cfg.heldout.env_kwargs}
    n = episodes or cfg.heldout.episodes
    env = make_bare_env(cfg.env.id, kwargs)
    _, preset = env_contract(env)
    sensors = kwargs.get("sensors", "device")
    names = [b for b in BASELINES if supports(b, preset, sensors)] if baselines else []
    rows = []
    entries = [(b, None) for b in names] + [(None, r) for r in run_dirs]
    for b, r in entries:
        if b is not None:
            policy = _baseline_factory(b, env)
            label, zname, factory = b, b, _baseline_factory
        else:
            policy = load_agent(r / "best_model.zip", env)
            label, zname, factory = f"agent:{r.name}", str(r / "best_model.zip"), agent_factory
        ep_rows = evaluate_agent(policy, env, n, cfg.heldout.seed)
        row = {"policy": label, **summarize(ep_rows)}
        if zwidth_grid:
            # the Z-width env has the device's sensors; a sensor-light agent reads only its own
            jobs = Z.grid_jobs(zname, preset.name, zwidth_grid, (0.0,), factory=factory)
            smap = Z.stability_map(Z.run_jobs(jobs, max_workers=1))
            row["max_stable_k"] = Z.max_stable_k(smap, 0.0)
        rows.append(row)
        if progress:
            progress(label, row)
    env.close()
    return rows


def heldout_table(rows: list[dict]) -> str:
    """Markdown table, best value per column in bold (higher is better for return and
    max_stable_k, lower otherwise)."""
    from hapticgym.envs.evaluation import SCALE

    cols = [c for c in HELDOUT_METRICS if any(c in r for r in rows)]
    units = {"stiction_impulse": "mN·m·s", "stiction_peak": "mN·m", "release_delay": "ms",
             "hf_share": "%", "energy": "J", "max_stable_k": "N·m/rad"}
    best = {}
    for c in cols:
        vals = [r.get(c, float("nan")) for r in rows]
        fin = [v for v in vals if not np.isnan(v)]
        if fin:
            best[c] = max(fin) if c in ("return", "max_stable_k") else min(fin)
    head = "| policy | " + " | ".join(c + (f" [{units[c]}]" if c in units else "")
                                      for c in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 1)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, float("nan"))
            if np.isnan(v):
                cells.append("—")
                continue
            s = f"{v * SCALE.get(c, 1.0):.4g}"
            cells.append(f"**{s}**" if v == best.get(c) else s)
        lines.append(f"| {r['policy']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
