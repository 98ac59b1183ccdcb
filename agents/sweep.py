"""Training sweeps on Ray: one independent task per seed, each an ordinary run directory.

A sweep of config ``CFG`` over seeds ``S`` writes ``OUT/<config name>_s<seed>/`` for each seed
(the layout of :mod:`hapticgym.agents.rundir`). A task resumes its run from the last checkpoint
when one exists and skips a finished run, so calling the same sweep again after a killed job
continues it instead of starting over. Ray runs a local instance that the sweep starts and stops
itself, or joins an existing cluster by address (``ray.init(address=...)``); the tasks import
the package on the workers, so a cluster needs hapticgym installed on every node.

Importing this module imports neither Ray nor torch; :func:`run_sweep` does.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from hapticgym.envs.errors import ConfigError, UsageError

from .atomic import atomic_write_text


@dataclass(frozen=True)
class SweepJob:
    """One training run of a sweep (picklable: Ray ships it to a worker)."""

    config: str                       # agent config YAML path
    seed: int
    run_dir: str
    overrides: dict = field(default_factory=dict)  # 'section.key' -> value


def parse_seeds(text: str) -> list[int]:
    """``"0-4"``, ``"0,2,5"`` or a mix (``"0-2,7"``) -> sorted distinct seeds in [0, 2^31)."""
    seeds: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                seeds.update(range(lo, hi + 1))
            else:
                seeds.add(int(part))
        except ValueError:
            raise UsageError(f"--seeds: expected ranges like 0-4 or lists like 0,2,5, got "
                             f"{text!r}") from None
    if not seeds or min(seeds) < 0 or max(seeds) >= 2**31:
        raise UsageError(f"--seeds: seeds must lie in [0, 2^31), got {text!r}")
    return sorted(seeds)


def parse_sets(items: list[str] | None) -> dict:
    """``["train.total_timesteps=2048", "wrappers.action.brake_gate=feasible"]`` -> overrides
    (YAML values)."""
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or key.count(".") < 1 or not all(key.split(".")):
            raise UsageError(f"--set: expected section.key[.key...]=value, got {item!r}")
        if key == "train.seed":
            raise UsageError("--set: train.seed is set per job by --seeds")
        out[key] = yaml.safe_load(value)
    return out


def check_wrappers_on_env(cfg) -> None:
    """The action wrapper of ``cfg`` built on one env of ``cfg.env`` (its checks: the sensors
    it needs, the motor drive), so a config the device cannot run fails before Ray starts."""
    from .factories import env_contract, make_bare_env
    from .wrappers import make_partition

    env = make_bare_env(cfg.env.id, cfg.env.kwargs)
    try:
        fields, preset = env_contract(env)
        if fields is not None and preset is not None:
            make_partition(fields, preset, cfg.wrappers.action)
    finally:
        env.close()


def make_jobs(config: str, seeds: list[int], out: Path, overrides: dict) -> list[SweepJob]:
    """The jobs of a sweep (the config is validated here, before anything runs)."""
    from .config import load_config

    cfg = load_config(config, overrides)  # a bad config or --set fails before Ray starts
    check_wrappers_on_env(cfg)
    name = Path(config).stem
    return [SweepJob(str(config), s, str(out / f"{name}_s{s}"), dict(overrides)) for s in seeds]


def run_job(job: SweepJob) -> dict:
    """Train one job to its configured total: resume from the run's last checkpoint when there
    is one, return at once when it is finished. Returns the run's final state (and
    ``steps_before``, the steps it had when the call began)."""
    from .config import load_config
    from .rundir import read_state
    from .train import train

    cfg = load_config(job.config, {**job.overrides, "train.seed": job.seed})
    run_dir = Path(job.run_dir)
    state = read_state(run_dir)
    resume = bool(state.get("checkpoint") or state.get("finished"))
    before = int(state.get("num_timesteps", 0)) if resume else 0
    state = train(cfg, run_dir, resume=resume, progress_bar=False)
    return {"seed": job.seed, "run_dir": job.run_dir, "resumed": resume,
            "steps_before": before, **state}


def run_sweep(jobs: list[SweepJob], address: str | None = None, num_cpus: int | None = None,
              cpus_per_job: float = 1.0, progress=None) -> list[dict]:
    """Run the jobs as Ray tasks; returns their final states in job order.

    Without ``address`` a local Ray instance is started with ``num_cpus`` (default: all) and
    shut down at the end; with one, the sweep joins that cluster and leaves it running."""
    import ray

    started = not ray.is_initialized()
    if started:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                     configure_logging=False)
    try:
        task = ray.remote(num_cpus=cpus_per_job, max_retries=0)(run_job)
        refs = [task.remote(j) for j in jobs]
        results: dict = {}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    results[refs.index(ref)] = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:  # the job's own one-line error
                    cause = getattr(exc, "cause", None)
                    if isinstance(cause, (ConfigError, UsageError)):
                        raise cause from None
                    raise
                if progress:
                    progress(results[refs.index(ref)])
        return [results[i] for i in range(len(refs))]
    finally:
        if started:
            ray.shutdown()


# ----------------------------------------------------------------------- the sweep's results
def seed_table(rows: list[dict], seed_rows: dict[int, str], metrics: tuple[str, ...]
               ) -> tuple[str, list[dict]]:
    """Markdown and CSV rows: mean ± std over the seeds' rows per metric, the per-seed rows, and
    every other row (the baselines) beside; with per-episode ``returns`` in the rows, each
    seed's return against the best baseline's on the same episodes (paired, ± standard error;
    :func:`~.heldout.paired_return_difference`) in a last column and a sentence below.
    ``seed_rows`` maps seed -> policy name in ``rows``."""
    from hapticgym.envs.evaluation import SCALE

    from .heldout import diff_cell, paired_columns, paired_return_difference, paired_summary

    by_name = {r["policy"]: r for r in rows}
    agents = [by_name[n] for n in seed_rows.values() if n in by_name]
    best, diffs = paired_return_difference(rows)
    mean = {"policy": f"mean ± std over {len(agents)} seeds"}
    csv_rows = []
    for m in metrics:
        v = np.array([float(r.get(m, math.nan)) for r in agents], dtype=float)
        v = v[np.isfinite(v)]
        mean[m] = (float(v.mean()), float(v.std())) if v.size else (math.nan, math.nan)
    scale = {m: SCALE.get(m, 1.0) for m in metrics}
    seed_diffs = [diffs[n][0] for n in seed_rows.values() if n in diffs]

    def cell(x: float) -> str:
        return "—" if not math.isfinite(x) else f"{x:.4g}"

    extra = [f"Δ return vs {best}"] if diffs else []
    head = "| policy | " + " | ".join([*metrics, *extra]) + " |"
    lines = [head, "|" + "---|" * (len(metrics) + len(extra) + 1)]
    mean_extra = [f"{np.mean(seed_diffs):+.4f} ± {np.std(seed_diffs):.4f}"] if extra else []
    lines.append(f"| **{mean['policy']}** | " + " | ".join([
        f"{cell(mean[m][0] * scale[m])} ± {cell(mean[m][1] * scale[m])}" for m in metrics]
        + mean_extra) + " |")
    csv_rows.append({"policy": "mean", **{m: mean[m][0] for m in metrics}})
    csv_rows.append({"policy": "std", **{m: mean[m][1] for m in metrics}})
    for seed, name in seed_rows.items():
        r = by_name.get(name, {})
        d = diffs.get(name)
        lines.append(f"| seed {seed} | " + " | ".join(
            [cell(float(r.get(m, math.nan)) * scale[m]) for m in metrics]
            + ([diff_cell(d)] if extra else [])) + " |")
        csv_rows.append({"policy": f"seed {seed}", **{m: r.get(m, math.nan) for m in metrics},
                         **paired_columns(d)})
    agent_names = set(seed_rows.values())
    for r in rows:
        if r["policy"] not in agent_names:
            lines.append(f"| {r['policy']} | " + " | ".join(
                [cell(float(r.get(m, math.nan)) * scale[m]) for m in metrics]
                + (["—"] if extra else [])) + " |")
            csv_rows.append({"policy": r["policy"], **{m: r.get(m, math.nan) for m in metrics}})
    summary = paired_summary(best, {n: diffs[n] for n in seed_rows.values() if n in diffs})
    return "\n".join(lines) + "\n" + ("\n" + summary if summary else ""), csv_rows


def write_csv(path: Path, rows: list[dict], fields: list[str]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def plot_curves(run_dirs: dict[int, Path], path: Path, title: str) -> None:
    """PNG of every seed's evaluation curve (domain score against training steps)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for seed, run in run_dirs.items():
        f = Path(run) / "evaluations.csv"
        if not f.exists():
            continue
        with open(f, newline="") as fh:
            rows = list(csv.DictReader(fh))
        x = [float(r["timesteps"]) for r in rows]
        y = [float(r["score"]) for r in rows]
        ax.plot(x, y, marker=".", label=f"seed {seed}")
    ax.set_xlabel("training steps")
    ax.set_ylabel("domain score (evaluation episodes' return)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
