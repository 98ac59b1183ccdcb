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


# what a run's config may change between its calls without changing what the run learns: its
# length (a larger total extends a run), its bookkeeping and its held-out scoring
RESUME_FREE = ("description", "train.total_timesteps", "train.checkpoint_freq",
               "train.keep_checkpoints", "train.torch_threads", "train.progress_bar",
               "train.log_interval", "heldout")


def training_differences(old: AgentConfig, new: AgentConfig) -> list[str]:
    """The dotted keys (``wrappers.action.brake_gate``) where two configs differ in what a run
    learns (everything but :data:`RESUME_FREE`)."""
    a, b = _flatten(config_to_mapping(old)), _flatten(config_to_mapping(new))
    free = tuple(k + "." for k in RESUME_FREE)
    return [k for k in sorted(set(a) | set(b))
            if k not in RESUME_FREE and not k.startswith(free) and a.get(k) != b.get(k)]


def check_same_training(run_dir: Path, cfg: AgentConfig) -> None:
    """Refuse to resume (or to take as finished) a run trained with another config: a sweep or
    ``--resume`` call would otherwise return, and score, the old agent under the new config."""
    diffs = training_differences(load_run_config(run_dir), cfg)
    if diffs:
        more = f" and {len(diffs) - 3} more" if len(diffs) > 3 else ""
        raise ConfigError(f"{run_dir}: trained with another config ({', '.join(diffs[:3])}{more} "
                          "differ); resume it with the config it was trained with, or train "
                          "into a new run directory (train --run-dir, sweep --out)")


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out
