"""The model zoo: trained partitioners shipped with the package (``hapticgym.models``).

Each model is a folder ``models/<NAME>/`` laid out like a training run directory
(``config.yaml``, ``run.json``, ``best_model.zip``) plus ``card.yaml``: the config it was
trained from, seed, training budget, held-out metrics and the command that reproduces it.
``zoo:NAME`` names one wherever a run directory is accepted (``hapticgym evaluate --policy``,
``zwidth --policy``, ``export --policy``, ``leaderboard --include-agents``).

Loading a model file (``best_model.zip``) unpickles Python objects, i.e. runs code: load only
zoo files or your own runs.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from hapticgym.envs.errors import ConfigError
from hapticgym.envs.presets import load_yaml

PREFIX = "zoo:"
MAX_FILE_BYTES = 1_000_000


def zoo_root() -> Path:
    return Path(str(resources.files("hapticgym.models")))


def zoo_names() -> list[str]:
    root = zoo_root()
    return sorted(p.name for p in root.iterdir() if (p / "card.yaml").exists())


def zoo_dir(name: str) -> Path:
    """The folder of zoo model ``name``; an unknown name -> ConfigError naming the known ones."""
    names = zoo_names()
    if name not in names:
        raise ConfigError(f"zoo: unknown model {name!r}; known: {', '.join(names) or 'none'} "
                          "(hapticgym zoo lists them)")
    return zoo_root() / name


def is_zoo(spec: str) -> bool:
    return str(spec).startswith(PREFIX)


def resolve(spec: str) -> str:
    """``zoo:NAME`` -> the model's folder (as a run directory path); anything else unchanged."""
    return str(zoo_dir(spec[len(PREFIX):])) if is_zoo(spec) else spec


def load_card(name: str) -> dict:
    card = load_yaml(zoo_dir(name) / "card.yaml")
    if not isinstance(card, dict):
        raise ConfigError(f"zoo: {name}: card.yaml is not a mapping")
    return card


# ------------------------------------------------------------------- cards (held-out scores)
CHECK_METRICS = ("return", "rendering_error", "stiction_impulse", "release_delay", "chatter_rate",
                 "energy")


def heldout_check(run_dir: Path, episodes: int, seed: int | None = None) -> dict[str, float]:
    """Means of :data:`CHECK_METRICS` over ``episodes`` held-out episodes of a run's
    ``best_model.zip`` (the config's ``heldout`` env and seeds): what a zoo card records and the
    zoo test re-measures."""
    import torch

    from .factories import make_bare_env
    from .loading import load_agent
    from .rundir import load_run_config
    from .scoring import evaluate_agent, mean_rows

    torch.set_num_threads(1)
    cfg = load_run_config(run_dir)
    env = make_bare_env(cfg.env.id, {**cfg.env.kwargs, **cfg.heldout.env_kwargs})
    agent = load_agent(Path(run_dir) / "best_model.zip", env)
    rows = evaluate_agent(agent, env, episodes, cfg.heldout.seed if seed is None else seed)
    env.close()
    m = mean_rows(rows)
    return {k: float(m[k]) for k in CHECK_METRICS if k in m}


def write_entry(run_dir: Path, name: str, config: str, note: str, reproduce: list[str],
                cpu_seconds: float | None = None, check_episodes: int = 3) -> Path:
    """Copy a finished run into the zoo as ``name`` and write its card: the held-out metrics
    (``hapticgym train --score-heldout``'s scoring, the config's episodes) and the short check
    the zoo test repeats."""
    import hashlib
    import shutil

    from .config import load_config
    from .rundir import load_run_config, read_run_info, read_state

    run_dir = Path(run_dir)
    dest = zoo_root() / name
    dest.mkdir(parents=True, exist_ok=True)
    for f in ("config.yaml", "run.json", "best_model.zip"):
        shutil.copy2(run_dir / f, dest / f)
    size = (dest / "best_model.zip").stat().st_size
    if size >= MAX_FILE_BYTES:
        raise ConfigError(f"zoo: {name}: best_model.zip is {size} bytes (limit {MAX_FILE_BYTES})")
    cfg = load_run_config(dest)
    info, state = read_run_info(dest), read_state(run_dir)
    metrics, check = _measure(dest, check_episodes)
    if metrics.get("diverged", 0.0) > 0:
        note += _diverged_note(metrics)
    card = {
        "name": name,
        "note": note,
        "config": config,
        "algo": cfg.algo,
        "env_id": cfg.env.id,
        "preset": cfg.env.kwargs.get("preset"),
        "sensors": cfg.env.kwargs.get("sensors", "device"),
        "obs_fields": info.get("obs_fields"),
        "wrappers": info.get("wrappers"),
        "seed": cfg.train.seed,
        "training": {"total_timesteps": state.get("num_timesteps"),
                     "config_total_timesteps": load_config(config).train.total_timesteps,
                     "best_model_at_timesteps": state.get("best_timesteps"),
                     "best_eval_score": state.get("best_score"),
                     "cpu_seconds": cpu_seconds},
        "heldout": {"env_kwargs": dict(cfg.heldout.env_kwargs), "episodes": cfg.heldout.episodes,
                    "seed": cfg.heldout.seed, "metrics": metrics},
        "check": {"episodes": check_episodes, "seed": cfg.heldout.seed, "metrics": check},
        "reproduce": reproduce,
        "files": {"best_model.zip": {"bytes": size, "sha256": hashlib.sha256(
            (dest / "best_model.zip").read_bytes()).hexdigest()}},
    }
    _write_card(dest, card)
    return dest


def rescore_entry(name: str, note: str, check_episodes: int | None = None) -> Path:
    """Re-measure a zoo model's held-out metrics and check on the current environments (after a
    change of the reward or the physics) and rewrite its card with ``note``; the training
    record stays as it was."""
    dest = zoo_dir(name)
    card = load_card(name)
    n = check_episodes or int(card["check"]["episodes"])
    metrics, check = _measure(dest, n)
    if metrics.get("diverged", 0.0) > 0:
        note += _diverged_note(metrics)
    card["note"] = note
    card["heldout"]["metrics"] = metrics
    card["check"].update(episodes=n, metrics=check)
    _write_card(dest, card)
    return dest


def _measure(dest: Path, check_episodes: int) -> tuple[dict[str, float], dict[str, float]]:
    """A zoo run's held-out metrics (``hapticgym train --score-heldout``'s scoring, the
    config's episodes) and its short check (:func:`heldout_check`)."""
    from .heldout import score_heldout

    row = score_heldout([dest], baselines=False)[0]
    metrics = {k: float(v) for k, v in row.items() if k not in ("policy", "seed", "returns")}
    return metrics, heldout_check(dest, check_episodes)


def _diverged_note(metrics: dict[str, float]) -> str:
    return (f" It diverged (left the valid range) in {100 * metrics['diverged']:.0f} % of the "
            f"held-out episodes.")


def _write_card(dest: Path, card: dict) -> None:
    import json

    import yaml

    head = ("# Zoo card, written by hapticgym.agents.zoo.write_entry. Loading best_model.zip runs\n"
            "# pickled code: load only zoo files or your own runs.\n")
    (dest / "card.yaml").write_text(head + yaml.safe_dump(json.loads(json.dumps(card)),
                                                          sort_keys=False, width=100))
