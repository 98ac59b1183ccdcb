"""``hapticgym train``: train an SB3 agent from a YAML config into a self-describing run dir.

    hapticgym train --config configs/agents/ppo_wall_fast.yaml [--total-timesteps N]
                    [--seed S] [--run-dir DIR] [--resume] [--no-progress]

The run directory (default ``runs/<config name>_s<seed>``) holds the resolved config, TensorBoard
logs (``tensorboard --logdir RUN_DIR/tb``), checkpoints, ``best_model.zip`` (best domain score on
the evaluation env) and ``final_model.zip``; score it with
``hapticgym evaluate --policy RUN_DIR/best_model.zip`` or
``hapticgym leaderboard --include-agents RUN_DIR``. ``--resume`` continues an interrupted run
from its last checkpoint (the config is read back from ``RUN_DIR/config.yaml``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
from pathlib import Path

from hapticgym.envs.errors import UsageError

from .atomic import atomic_write_text
from .config import load_config
from .heldout import (
    HELDOUT_METRICS,
    device_table,
    heldout_table,
    score_heldout,
    score_heldout_devices,
    with_paired_columns,
)
from .rundir import load_run_config, read_state


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("train", help="train an RL partitioner (SB3) from a YAML config",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", help="agent config YAML (configs/agents/*.yaml); with --resume "
                   "optional (the run's config.yaml is used)")
    p.add_argument("--total-timesteps", type=int, default=None, help="override train.total_timesteps")
    p.add_argument("--seed", type=int, default=None, help="override train.seed")
    p.add_argument("--run-dir", default=None, help="run directory (default runs/<name>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--score-heldout", nargs="+", metavar="RUN_DIR", default=None,
                   help="do not train: score these runs' best models beside every baseline on "
                        "the first run's held-out set (config section heldout) and write "
                        "RUN_DIR/heldout.md, .csv")
    p.add_argument("--episodes", type=int, default=None,
                   help="with --score-heldout: episodes (default heldout.episodes)")
    p.add_argument("--devices", type=int, default=None, metavar="N",
                   help="with --score-heldout: score on N held-out devices (every randomized "
                        "factor outside the first run's training ranges, "
                        "agents.heldout.heldout_devices) instead of the nominal preset, and "
                        "write RUN_DIR/heldout_devices.md, .csv (mean +- std over the devices)")
    return p


def run(args) -> int:
    if args.devices is not None and not args.score_heldout:
        raise UsageError("--devices: only with --score-heldout")
    if args.score_heldout:
        return _score(args)
    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise UsageError(f"--total-timesteps: must be >= 1, got {args.total_timesteps}")
    if args.seed is not None and not 0 <= args.seed < 2**31:
        raise UsageError(f"--seed: must be in [0, 2^31), got {args.seed}")
    overrides = {}
    if args.total_timesteps is not None:
        overrides["train.total_timesteps"] = args.total_timesteps
    if args.seed is not None:
        overrides["train.seed"] = args.seed
    if args.resume:
        if not args.run_dir:
            raise UsageError("--resume: needs --run-dir of the interrupted run")
        run_dir = Path(args.run_dir)
        cfg = load_run_config(run_dir)
        if not read_state(run_dir).get("checkpoint") and not read_state(run_dir).get("finished"):
            if args.config is None:
                raise UsageError(f"--resume: {run_dir} has no checkpoint yet; give --config "
                                 "to start it again")
            cfg = load_config(args.config)
        if overrides:
            cfg = dataclasses.replace(cfg, train=dataclasses.replace(
                cfg.train, **{k.split(".")[1]: v for k, v in overrides.items()}))
    else:
        if not args.config:
            raise UsageError("--config: required (or --resume --run-dir DIR)")
        cfg = load_config(args.config, overrides)
        run_dir = Path(args.run_dir or f"runs/{Path(args.config).stem}_s{cfg.train.seed}")
        if (run_dir / "state.json").exists():
            raise UsageError(f"--run-dir: {run_dir} already holds a run; use --resume or "
                             "another --run-dir")
    from .train import train  # SB3 and torch: only when training

    state = train(cfg, run_dir, resume=args.resume,
                  progress_bar=False if args.no_progress else None)
    print(f"hapticgym train: {cfg.algo} on {cfg.env.id}: {state['num_timesteps']} steps; "
          f"best domain score {state.get('best_score', float('nan')):.4g} at "
          f"{state.get('best_timesteps', 0)} steps")
    print(f"run directory: {run_dir}  (tensorboard --logdir {run_dir / 'tb'})")
    print(f"evaluate: hapticgym evaluate --policy {run_dir / 'best_model.zip'}")
    return 0


def _score(args) -> int:
    if args.episodes is not None and args.episodes < 1:
        raise UsageError(f"--episodes: must be >= 1, got {args.episodes}")
    runs = [Path(r) for r in args.score_heldout]
    for r in runs:
        if not (r / "best_model.zip").exists():
            raise UsageError(f"--score-heldout: {r}: no best_model.zip (not a finished run)")
    if args.devices is not None:
        return _score_devices(args, runs)
    cfg = load_run_config(runs[0])
    n = args.episodes or cfg.heldout.episodes
    print(f"held-out set of {runs[0]}: {cfg.env.id} kwargs {cfg.env.kwargs} overridden by "
          f"{cfg.heldout.env_kwargs}; {n} episodes from seed {cfg.heldout.seed}", flush=True)
    rows = score_heldout(runs, n, progress=lambda name, row: print(
        f"  scored {name}: return {row.get('return', float('nan')):.4g}", flush=True))
    table = heldout_table(rows)
    out = runs[0]
    cmd = "hapticgym train --score-heldout " + " ".join(str(r) for r in runs) + (
        f" --episodes {args.episodes}" if args.episodes else "")
    return _write_tables(out, "heldout", f"Held-out scores (`{cmd}`)\n\n" + table,
                         with_paired_columns(rows),
                         ["policy", *HELDOUT_METRICS, "return_vs_best", "return_vs_best_se"],
                         table)


def _write_tables(out: Path, stem: str, md: str, rows: list[dict], fields: list[str],
                  table: str) -> int:
    """``out/stem.md`` and ``out/stem.csv`` (one row per entry of ``rows``), then print."""
    atomic_write_text(out / f"{stem}.md", md)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(out / f"{stem}.csv", buf.getvalue())
    print(table)
    print(f"wrote {out / (stem + '.md')} and {out / (stem + '.csv')}")
    return 0


def _score_devices(args, runs: list[Path]) -> int:
    """``--score-heldout RUN... --devices N``: every run and baseline on N held-out devices."""
    if not 1 <= args.devices <= 64:
        raise UsageError(f"--devices: must be in [1, 64], got {args.devices}")
    cfg = load_run_config(runs[0])
    n = args.episodes or cfg.heldout.episodes
    print(f"held-out devices of {runs[0]}: {args.devices} devices, every factor outside the "
          f"training ranges; {n} held-out episodes each from seed {cfg.heldout.seed}", flush=True)
    rows = score_heldout_devices(runs, args.devices, n)
    table, _ = device_table(rows)
    out = runs[0]
    cmd = ("hapticgym train --score-heldout " + " ".join(str(r) for r in runs)
           + f" --devices {args.devices}" + (f" --episodes {args.episodes}" if args.episodes else ""))
    md = (f"Held-out devices (`{cmd}`): mean ± std over the {args.devices} devices of each "
          "policy's episode means\n\n" + table)
    return _write_tables(out, "heldout_devices", md, rows, ["policy", "device", *HELDOUT_METRICS],
                         table)
