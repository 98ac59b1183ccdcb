"""A trained run's model as a policy on the bare env."""

from __future__ import annotations

import json
from pathlib import Path

from hapticgym.envs.errors import ConfigError

from .config import config_to_mapping
from .factories import algo_class, env_contract, eval_env_kwargs, make_bare_env
from .rundir import load_run_config, read_run_info
from .wrappers import AgentPolicy


def load_agent(path: str | Path, env=None, name: str | None = None) -> AgentPolicy:
    """A run's model (``RUN_DIR`` or ``RUN_DIR/best_model.zip`` / any zip in it) as a policy
    on the bare env: :class:`~hapticgym.agents.wrappers.AgentPolicy`.

    ``env`` (optional): the env it will act in; its observation fields must be the ones the
    agent was trained on. Without it the run's evaluation env is built to read the preset."""
    path = Path(path)
    run_dir, zip_path = (path, path / "best_model.zip") if path.is_dir() else (path.parent, path)
    if not zip_path.exists():
        raise ConfigError(f"{zip_path}: no such model file")
    cfg = load_run_config(run_dir)
    own = env is None
    if own:
        env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    fields, preset = env_contract(env)
    trained = read_run_info(run_dir).get("obs_fields")
    trained = tuple(trained) if trained is not None else fields
    if fields is not None and preset is not None and cfg.env.kwargs.get("preset") not in (
            None, preset.name) and isinstance(cfg.env.kwargs.get("preset"), str):
        raise ConfigError(f"{zip_path}: trained on preset {cfg.env.kwargs['preset']!r}, the env "
                          f"uses {preset.name!r}")
    info_wrappers = read_run_info(run_dir).get("wrappers")
    if info_wrappers is not None and info_wrappers != json.loads(
            json.dumps(config_to_mapping(cfg)["wrappers"])):
        raise ConfigError(f"{run_dir}: run.json and config.yaml disagree on the wrappers")
    # unpickles the model: runs code from the file (only zoo files or one's own runs)
    model = algo_class(cfg.algo).load(str(zip_path), device="cpu")
    if own:
        env.close()
    check_model_contract(model, cfg.wrappers, trained, str(zip_path))
    return AgentPolicy(model, cfg.wrappers, trained, preset,
                       name=name or f"agent:{run_dir.name}", env_fields=fields)


def check_model_contract(model, wp, fields, where: str) -> None:
    """The model's observation/action spaces must be what its fields and wrappers give:
    len(fields) x history inputs, 2 actions (ConfigError otherwise)."""
    obs_shape = getattr(model.observation_space, "shape", None)
    want = len(fields) * wp.history
    if obs_shape is None or tuple(obs_shape) != (want,):
        raise ConfigError(f"{where}: the model takes observations of shape {obs_shape}, its "
                          f"fields and wrappers give ({want},) ({len(fields)} fields x history "
                          f"{wp.history})")
    act_shape = getattr(model.action_space, "shape", None)
    if act_shape is None or tuple(act_shape) != (2,):
        raise ConfigError(f"{where}: the model's action shape {act_shape} is not (2,)")


def agent_factory(name: str, env, **params) -> AgentPolicy:
    """Picklable policy factory for :mod:`hapticgym.envs.zwidth` jobs: ``name`` is the path of
    a model zip inside a run directory."""
    return load_agent(name, env)
