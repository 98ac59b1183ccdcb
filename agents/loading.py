"""A trained run's model as a policy on the bare env, and what an env must share with the
device it was trained on.

An agent may act on another device than the one it was trained on (a perturbed or calibrated
preset, or another preset of the same control rate): :func:`check_compatible` refuses only
what changes the meaning of its inputs or outputs -- the observation fields it reads, the
meaning of its action (current- or voltage-driven motor) and the control rate (one decision,
one history entry and one action-repeat count per tick) -- and :func:`device_note` says in one
line how the device differs, for the commands to print beside the scores.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from hapticgym.envs.errors import ConfigError
from hapticgym.envs.validation import as_mapping, build

from .config import WrapperParams
from .factories import algo_class, env_contract, eval_env_kwargs, make_bare_env
from .rundir import load_run_config, read_run_info
from .wrappers import AgentPolicy


def trained_preset(cfg):
    """The device preset a run was trained on: its training env's (``env.kwargs``) preset,
    with the env's overrides (control rate, substeps, sensor noise) applied; the nominal preset
    when the run randomizes the device."""
    env = make_bare_env(cfg.env.id, cfg.env.kwargs)
    try:
        return env_contract(env)[1]
    finally:
        env.close()


def _flat(obj, prefix: str = "") -> dict:
    """Dotted-key view of a (nested) preset dataclass, for naming what differs."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out.update(_flat(v, f"{prefix}{f.name}."))
        elif f.name not in ("name", "description"):
            out[prefix + f.name] = v
    return out


def preset_differences(a, b) -> list[str]:
    """Dotted keys (``brake.rated_torque``, ...) whose values differ between two presets."""
    fa, fb = _flat(a), _flat(b)
    return sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))


def device_note(trained, evaluated) -> str | None:
    """One line saying how the evaluation device differs from the training device, or None.

    ``trained on preset 'rossa_loadcell', evaluated on 'perturbed'`` for another preset name;
    for a preset of the same name with other numbers (a calibrated copy, sensor noise off), the
    differing keys."""
    if trained is None or evaluated is None:
        return None
    diff = preset_differences(trained, evaluated)
    if trained.name != evaluated.name:
        return f"trained on preset {trained.name!r}, evaluated on {evaluated.name!r}"
    if diff:
        shown = ", ".join(diff[:4]) + (f" and {len(diff) - 4} more" if len(diff) > 4 else "")
        return (f"trained on preset {trained.name!r}, evaluated on a preset of that name with "
                f"other parameters ({shown})")
    return None


def check_compatible(trained, evaluated, where: str) -> None:
    """ConfigError if an agent trained on device ``trained`` cannot act on ``evaluated``: another
    control rate (its decisions, history and action repeat count ticks) or another motor drive
    (action 1 means the motor's output torque when current-driven, its armature voltage when
    voltage-driven). Every other difference (ratings, time constants, inertia, noise, hand) is a
    device mismatch to report, not to refuse. The observation fields are checked by
    :class:`~hapticgym.agents.wrappers.AgentPolicy` (the env must measure each of them)."""
    if trained is None or evaluated is None:
        return
    ra, rb = float(trained.control_rate), float(evaluated.control_rate)
    if not math.isclose(ra, rb, rel_tol=1e-9):
        raise ConfigError(f"{where}: trained at a control rate of {ra:g} Hz (preset "
                          f"{trained.name!r}), the env runs at {rb:g} Hz (preset "
                          f"{evaluated.name!r}); the agent's ticks would change meaning")
    da, db = trained.motor.drive, evaluated.motor.drive
    if da != db:
        raise ConfigError(f"{where}: trained with a {da}-driven motor (preset {trained.name!r}), "
                          f"preset {evaluated.name!r} drives it by {db}; the motor action "
                          f"would change meaning")


def load_agent(path: str | Path, env=None, name: str | None = None) -> AgentPolicy:
    """A run's model (``RUN_DIR`` or ``RUN_DIR/best_model.zip`` / any zip in it) as a policy
    on the bare env: :class:`~hapticgym.agents.wrappers.AgentPolicy`.

    ``env`` (optional): the env it will act in; it must measure the observation fields the
    agent was trained on and share its control rate and motor drive (:func:`check_compatible`);
    any other device difference is allowed and described by the policy's ``device_note``
    (:func:`device_note`). The agent's fixed transforms (observation scales, brake-fraction
    torque-to-command map) stay those of its training device, as in the exported controller.
    Without ``env`` the run's evaluation env is built to read the preset."""
    path = Path(path)
    run_dir, zip_path = (path, path / "best_model.zip") if path.is_dir() else (path.parent, path)
    if not zip_path.exists():
        raise ConfigError(f"{zip_path}: no such model file")
    cfg = load_run_config(run_dir)
    own = env is None
    if own:
        env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    fields, preset = env_contract(env)
    train_preset = trained_preset(cfg)
    trained = read_run_info(run_dir).get("obs_fields")
    trained = tuple(trained) if trained is not None else fields
    check_compatible(train_preset, preset, str(zip_path))
    info_wrappers = read_run_info(run_dir).get("wrappers")
    # a key added to the wrappers since the run was made reads as its default in both
    if info_wrappers is not None and as_mapping(build(
            WrapperParams, info_wrappers, f"{run_dir}/run.json: wrappers")) != as_mapping(
            cfg.wrappers):
        raise ConfigError(f"{run_dir}: run.json and config.yaml disagree on the wrappers")
    # unpickles the model: runs code from the file (only zoo files or one's own runs)
    model = algo_class(cfg.algo).load(str(zip_path), device="cpu")
    if own:
        env.close()
    check_model_contract(model, cfg.wrappers, trained, str(zip_path))
    policy = AgentPolicy(model, cfg.wrappers, trained, train_preset,
                         name=name or f"agent:{run_dir.name}", env_fields=fields)
    policy.trained_preset = train_preset
    policy.device_note = device_note(train_preset, preset)
    return policy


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
