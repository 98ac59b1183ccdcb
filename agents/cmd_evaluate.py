"""``hapticgym evaluate``: score one policy (a baseline by name, or an SB3 model .zip / run
directory) on a registered env for N seeded episodes; prints a metrics table, writes CSV/JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import math
from pathlib import Path

import numpy as np
import yaml
from hapticgym.baselines import BASELINES, baseline_class, make_baseline
from hapticgym.envs.errors import ConfigError, UsageError
from hapticgym.envs.evaluation import METRICS, SCALE, evaluate, make_env, summarize
from hapticgym.envs.trace import write_csv

from . import zoo
from .atomic import atomic_write_text
from .loading import load_agent

SB3_ALGOS = ("PPO", "SAC", "TD3", "A2C", "DDPG", "TQC", "RecurrentPPO")


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("evaluate", help="score a baseline or an SB3 model on an env",
                       description=__doc__)
    p.add_argument("--policy", default=None,
                   help="baseline name (see --list), NAME:key=value,... for parameters, an "
                        "SB3 model .zip / training run directory, or zoo:NAME (hapticgym zoo)")
    p.add_argument("--env", default="hapticgym/HybridWall-v0", help="env id (default %(default)s)")
    p.add_argument("--env-kwargs", default=None,
                   help="env kwargs as a JSON/YAML mapping, e.g. '{preset: rossa_mr}'")
    p.add_argument("--episodes", type=int, default=5, help="episodes (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed (default %(default)s)")
    p.add_argument("--out", default=None, help="output folder (default results/evaluate/...)")
    p.add_argument("--list", action="store_true", help="list the baseline names and exit")
    return p


def parse_policy_spec(spec: str) -> tuple[str, dict]:
    """``name:key=value,key=value`` -> (name, params) with YAML-typed values."""
    name, _, rest = spec.partition(":")
    params = {}
    for item in filter(None, rest.split(",")):
        k, eq, v = item.partition("=")
        if not eq or not k.strip():
            raise UsageError(f"--policy: parameter {item!r}: expected key=value")
        try:
            params[k.strip()] = yaml.safe_load(v)
        except yaml.YAMLError:
            raise UsageError(f"--policy: parameter {k}: cannot read value {v!r}") from None
    return name.strip(), params


def _load_sb3_zip(path: Path):
    """A bare SB3 .zip (no run directory): the algorithm from a sidecar JSON (``algo``) next to
    it, else the first SB3/sb3-contrib class that loads it."""
    side = [path.with_suffix(".json"), path.parent / "run.json"]
    algo = None
    for s in side:
        if s.exists():
            try:
                algo = json.loads(s.read_text()).get("algo")
            except (ValueError, AttributeError):
                algo = None
            if algo:
                break
    names = SB3_ALGOS
    if algo:
        want = {"recurrent_ppo": "RecurrentPPO"}.get(str(algo).lower(), str(algo).upper())
        names = (want,) + tuple(n for n in SB3_ALGOS if n != want)
    errors = []
    for n in names:
        mod = "sb3_contrib" if n in ("TQC", "RecurrentPPO") else "stable_baselines3"
        try:
            cls = getattr(importlib.import_module(mod), n)
            return cls.load(str(path), device="cpu")
        except Exception as exc:  # noqa: BLE001  (wrong class for this file: try the next)
            errors.append(f"{n}: {type(exc).__name__}")
    raise ConfigError(f"{path}: not loadable as an SB3 model ({'; '.join(errors)})")


def load_policy(spec: str, env):
    """A policy for ``env``: a baseline ``NAME[:k=v,...]``, a training run directory, or an SB3
    .zip, or ``zoo:NAME`` (SB3 imported lazily)."""
    if zoo.is_zoo(spec):
        spec = zoo.resolve(spec)
    name, params = parse_policy_spec(spec)
    if name in BASELINES:
        return make_baseline(name, env, **params)
    path = Path(spec)
    if path.is_dir() or path.suffix == ".zip":
        import torch

        # one sample per control tick: a single intra-op thread is ~20x faster than the
        # default pool on a shared 2-core machine (measured 0.6 vs 11 ms per predict)
        torch.set_num_threads(1)
        run_dir = path if path.is_dir() else path.parent
        if (run_dir / "config.yaml").exists():
            return load_agent(path, env)
        if path.suffix == ".zip" and path.exists():
            return _load_sb3_zip(path)
        raise ConfigError(f"{path}: no such model (.zip) or run directory with config.yaml")
    raise ConfigError(f"--policy: {spec!r} is neither a baseline ({', '.join(BASELINES)}) nor "
                      f"a model .zip / run directory / zoo:NAME")


def parse_kwargs(text: str | None) -> dict:
    if not text:
        return {}
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        raise UsageError("--env-kwargs: not a valid JSON/YAML mapping") from None
    if not isinstance(data, dict):
        raise UsageError("--env-kwargs: expected a mapping, e.g. '{preset: rossa_mr}'")
    return data


def fmt(key: str, v: float) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return f"{v * SCALE.get(key, 1.0):.4g}"


def run(args) -> int:
    if args.list:
        for n in BASELINES:
            c = baseline_class(n)
            print(f"{n:<24} {c.paper:<34} needs: {', '.join(c.requires) or '-'}")
        return 0
    if not args.policy:
        raise UsageError("--policy: required (a baseline name, a model .zip or a run directory)")
    if args.episodes < 1:
        raise UsageError(f"--episodes: must be >= 1, got {args.episodes}")
    kwargs = parse_kwargs(args.env_kwargs)
    try:
        env = make_env(args.env, **kwargs)
    except TypeError as exc:  # an unknown kwarg: the env's message names the allowed ones
        raise UsageError(f"--env-kwargs: {str(exc).splitlines()[0]}") from None
    except Exception as exc:
        if isinstance(exc, ConfigError):
            raise
        raise UsageError(f"--env {args.env}: {str(exc).splitlines()[0]}") from None
    policy = load_policy(args.policy, env)
    rows, _ = evaluate(policy, env, episodes=args.episodes, seed=args.seed)
    env.close()
    summary = summarize(rows)
    tag = Path(args.policy).stem if ("/" in args.policy or args.policy.endswith(".zip")) \
        else args.policy.replace(":", "_").replace(",", "_").replace("=", "")
    out = Path(args.out) if args.out else Path("results/evaluate") / (
        f"{tag}__{args.env.replace('/', '_')}")
    keys = sorted({k for r in rows for k in r})
    write_csv(out / "episodes.csv", {k: np.array([r.get(k, np.nan) for r in rows], dtype=float)
                                     for k in keys})
    atomic_write_text(out / "summary.json", json.dumps(
        {"policy": args.policy, "env": args.env, "env_kwargs": kwargs, "episodes": args.episodes,
         "seed": args.seed, "summary": summary}, indent=2, default=float))
    print(f"hapticgym evaluate — policy {args.policy} on {args.env}, {args.episodes} episodes "
          f"from seed {args.seed}")
    print(f"{'metric':<22}{'unit':>8}{'mean':>12}{'std':>12}")
    for k in [m for m in METRICS if m in summary]:
        v = np.array([r.get(k, np.nan) for r in rows], dtype=float)
        v = v[np.isfinite(v)]
        unit = METRICS.get(k, ("share", ""))[0]
        sd = float(v.std()) if v.size > 1 else float("nan")
        print(f"{k:<22}{unit:>8}{fmt(k, summary.get(k, float('nan'))):>12}{fmt(k, sd):>12}")
    print(f"wrote {out / 'episodes.csv'} and {out / 'summary.json'}")
    return 0
