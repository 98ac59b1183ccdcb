"""The run directory of ``hapticgym train``: its config and info files, and reading them back.

::

    RUN_DIR/
      config.yaml        resolved agent config (reloadable) + top-level algo, env_id, env_kwargs
      run.json           algo, env id/kwargs, observation fields, wrappers (for loaders)
      state.json         progress: num_timesteps, last checkpoint, best score, finished
      tb/                TensorBoard logs (SB3 scalars + domain/* and zwidth/*)
      checkpoints/       ckpt_<steps>.zip (+ ckpt_<steps>_replay.pkl for off-policy)
      best_model.zip     best domain score on the separate evaluation env
      final_model.zip    the model at the end of training
      evaluations.csv    one row per evaluation (domain metrics)

Every file is written atomically (:mod:`hapticgym.agents.atomic`).
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from hapticgym.envs.errors import ConfigError
from hapticgym.envs.presets import load_yaml

from .atomic import atomic_write_json, atomic_write_text
from .config import AgentConfig, config_from_mapping, config_to_mapping
from .factories import eval_env_kwargs

RUN_INFO_KEYS = ("env_id", "env_kwargs", "obs_fields")


def write_run_files(cfg: AgentConfig, run_dir: Path, fields) -> None:
    """``config.yaml`` (reloadable) and ``run.json`` of a run trained on ``fields``."""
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
    path = Path(run_dir) / "config.yaml"
    if not path.exists():
        raise ConfigError(f"{run_dir}: not a run directory (no config.yaml)")
    data = load_yaml(path)
    info = {k: data.pop(k, None) for k in RUN_INFO_KEYS}
    cfg = config_from_mapping(data, str(path))
    if info["env_id"] is not None and info["env_id"] != cfg.env.id:
        raise ConfigError(f"{path}: env_id: {info['env_id']!r} disagrees with env.id")
    return cfg


def read_run_info(run_dir: Path) -> dict:
    """``run.json`` of a run directory ({} when absent)."""
    p = Path(run_dir) / "run.json"
    return json.loads(p.read_text()) if p.exists() else {}


def read_state(run_dir: Path) -> dict:
    """``state.json`` of a run directory ({} before the first checkpoint)."""
    p = Path(run_dir) / "state.json"
    return json.loads(p.read_text()) if p.exists() else {}
