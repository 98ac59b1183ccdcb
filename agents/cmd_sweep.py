"""``hapticgym sweep``: train one config over several seeds as independent Ray tasks, then score
every seed beside the baselines on the config's held-out set.

    hapticgym sweep --config configs/agents/ppo_wall_light.yaml --seeds 0-4
                    [--set train.total_timesteps=300000 ...] [--address ADDR] [--out DIR]
                    [--num-cpus N] [--episodes N] [--zwidth | --no-zwidth]

Each seed is a run directory ``OUT/<config name>_s<seed>`` (default OUT: ``runs/sweep_<config
name>``), exactly as ``hapticgym train`` writes it. Ray starts and stops a local instance by
itself; ``--address`` joins an existing cluster instead (``ray start --head`` on one machine,
``ray start --address HEAD:6379`` on the others, then ``--address HEAD:6379`` here). Calling the
same sweep again resumes killed jobs from their last checkpoint and skips finished ones. Written
to OUT: ``sweep.md`` and ``sweep.csv`` (mean ± std over the seeds per metric, the per-seed rows,
the baselines beside) and ``curves.png`` (every seed's evaluation curve).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hapticgym.envs.errors import UsageError

from .atomic import atomic_write_text
from .heldout import HELDOUT_METRICS, ZWIDTH_GRID, score_heldout
from .sweep import make_jobs, parse_seeds, parse_sets, plot_curves, run_sweep, seed_table, write_csv


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("sweep", help="train a config over several seeds on Ray, then score them",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", required=True, help="agent config YAML (configs/agents/*.yaml)")
    p.add_argument("--seeds", required=True, help="seeds: 0-4, 0,2,5 or 0-2,7")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="config override for every job (repeatable), e.g. "
                        "train.total_timesteps=300000")
    p.add_argument("--address", default=None,
                   help="an existing Ray cluster (default: a local instance started and "
                        "stopped by the sweep)")
    p.add_argument("--num-cpus", type=int, default=None,
                   help="CPUs of the local Ray instance (default: all); one job per CPU")
    p.add_argument("--out", default=None, help="sweep folder (default runs/sweep_<config name>)")
    p.add_argument("--episodes", type=int, default=None,
                   help="held-out episodes per policy (default: the config's heldout.episodes)")
    p.add_argument("--zwidth", action=argparse.BooleanOptionalAction, default=True,
                   help="also measure each policy's max stable K at B = 0 (default on)")
    return p


def run(args) -> int:
    seeds = parse_seeds(args.seeds)
    overrides = parse_sets(args.set)
    if args.num_cpus is not None and args.num_cpus < 1:
        raise UsageError(f"--num-cpus: must be >= 1, got {args.num_cpus}")
    if args.episodes is not None and args.episodes < 1:
        raise UsageError(f"--episodes: must be >= 1, got {args.episodes}")
    if args.address is not None and args.num_cpus is not None:
        raise UsageError("--num-cpus: only for the local instance, not with --address")
    name = Path(args.config).stem
    out = Path(args.out or f"runs/sweep_{name}")
    jobs = make_jobs(args.config, seeds, out, overrides)
    out.mkdir(parents=True, exist_ok=True)
    where = args.address or f"a local Ray instance ({args.num_cpus or 'all'} CPUs)"
    print(f"hapticgym sweep: {name}, seeds {seeds}, on {where}", flush=True)
    t0 = time.perf_counter()
    states = run_sweep(jobs, address=args.address, num_cpus=args.num_cpus, progress=lambda s: print(
        f"  seed {s['seed']}: {s.get('num_timesteps', 0)} steps"
        f"{' (resumed)' if s['resumed'] else ''}, best domain score "
        f"{s.get('best_score', float('nan')):.4g}", flush=True))
    t_train = time.perf_counter() - t0
    run_dirs = {s["seed"]: Path(s["run_dir"]) for s in states}
    print(f"trained in {t_train:.0f} s; scoring on the held-out set", flush=True)
    rows = score_heldout(list(run_dirs.values()), args.episodes,
                         zwidth_grid=ZWIDTH_GRID if args.zwidth else None)
    seed_rows = {s: f"agent:{d.name}" for s, d in run_dirs.items()}
    metrics = tuple(m for m in HELDOUT_METRICS if any(m in r for r in rows))
    table, csv_rows = seed_table(rows, seed_rows, metrics)
    cmd = f"hapticgym sweep --config {args.config} --seeds {args.seeds}" + "".join(
        f" --set {s}" for s in args.set or []) + (
        f" --episodes {args.episodes}" if args.episodes else "")
    done_before = sum(st.get("steps_before", 0) >= st.get("num_timesteps", 0) > 0
                      for st in states)
    trained = f"trained in {t_train:.0f} s" + (
        f" by this call ({done_before} of {len(states)} runs were finished before it)"
        if done_before else "")
    eps = (f"{args.episodes} episode{'s' if args.episodes != 1 else ''} of the"
           if args.episodes else "the")
    atomic_write_text(out / "sweep.md", f"# Sweep of {name}\n\n`{cmd}`: {len(seeds)} seeds, "
                      f"{trained}, scored on {eps} held-out set of the config.\n\n" + table)
    write_csv(out / "sweep.csv", csv_rows,
              ["policy", *metrics, "return_vs_best", "return_vs_best_se"])
    plot_curves(run_dirs, out / "curves.png", f"{name}: evaluation curves")
    print(table)
    print(f"wrote {out / 'sweep.md'}, {out / 'sweep.csv'} and {out / 'curves.png'}")
    return 0
