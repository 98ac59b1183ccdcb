"""``hapticgym leaderboard``: every baseline (and optionally trained agents) on the standard
scenario set -- each preset whose sensors it needs, wall/spring/button/free space (/chirp), a
fixed set of seeded users -- into ``results/leaderboard.md`` (partitioner x metric per preset,
best in bold, ``—`` where a partitioner cannot run), CSV and PNG plots."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import nullcontext
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from hapticgym.baselines import BASELINES, supports
from hapticgym.envs.errors import ConfigError, UsageError
from hapticgym.envs.evaluation import (
    METRICS,
    SCALE,
    chirp_band,
    episode_metrics,
    make_env,
    run_episode,
)
from hapticgym.envs.presets import PRESET_NAMES, load_preset, load_yaml
from tqdm import tqdm

from . import zoo
from .atomic import atomic_write, atomic_write_text
from .cmd_evaluate import fmt, load_policy
from .factories import eval_env_kwargs, make_bare_env
from .rundir import load_run_config

# leaderboard columns: metric -> (header, source scenarios)
COLUMNS = ("rendering_error", "stiction_impulse", "release_delay", "stuck", "chatter_rate",
           "hf_share", "motor_dissipation", "energy", "transparency", "bandwidth", "breakthrough",
           "diverged")
PRESS = ("press_hold_release", "hold")


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("leaderboard", help="score every baseline on the standard scenarios",
                       description=__doc__)
    p.add_argument("--quick", action="store_true",
                   help="short version (2 users, no chirp): a few minutes at most")
    p.add_argument("--scenarios", default="standard",
                   help="scenario set: name in configs/scenarios or a YAML path (default "
                        "%(default)s; 'heldout' for held-out users)")
    p.add_argument("--include-agents", nargs="*", default=[], metavar="RUN_DIR",
                   help="training run directories (best_model.zip + config.yaml), zoo:NAME, or "
                        "zoo (every zoo model) to rank too")
    p.add_argument("--baselines", default=None, help="comma list (default: all)")
    p.add_argument("--presets", default=None, help="comma list (default: the set's presets)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: CPU "
                   "count): one job (single) or one preset and scenario (batched) at a time "
                   "each")
    p.add_argument("--engine", choices=("auto", "batched", "single"), default="auto",
                   help="batched: the baselines' episodes of a preset's scenarios in one "
                        "vector env (docs/batched.md); single: one env per job; the same "
                        "results either way. auto (default): batched for the full set, single "
                        "for --quick (2 users: too few to share a step's fixed cost)")
    p.add_argument("--out", default="results", help="output folder (default %(default)s)")
    return p


# ------------------------------------------------------------------------------ scenario set
@dataclass(frozen=True)
class Scenario:
    name: str
    virtual: dict
    user: dict
    full_only: bool = False
    chirp_amplitude: float | None = None


@dataclass(frozen=True)
class ScenarioSet:
    name: str
    presets: tuple[str, ...]
    seeds: tuple[int, ...]
    quick: int
    scenarios: tuple[Scenario, ...] = field(default_factory=tuple)


def load_scenarios(name_or_path: str, quick: bool) -> ScenarioSet:
    """Read and check a scenario set (``configs/scenarios/NAME.yaml`` or a path)."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = Path(str(resources.files("hapticgym.configs") / "scenarios")) / f"{name_or_path}.yaml"
    if not p.exists():
        raise ConfigError(f"scenario set {name_or_path!r}: no such file {p}")
    d = load_yaml(p)
    allowed = {"name", "presets", "users", "scenarios"}
    bad = sorted(set(d) - allowed)
    if bad:
        raise ConfigError(f"{p}: unknown key {bad[0]!r}; allowed: {', '.join(sorted(allowed))}")
    presets = tuple(d.get("presets") or PRESET_NAMES)
    for pr in presets:
        if pr not in PRESET_NAMES:
            raise ConfigError(f"{p}: presets: unknown {pr!r}; known: {', '.join(PRESET_NAMES)}")
    users = d.get("users") or {}
    seeds = users.get("seeds")
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) for s in seeds):
        raise ConfigError(f"{p}: users.seeds: expected a non-empty list of integers")
    nq = users.get("quick", 2)
    if not isinstance(nq, int) or nq < 1:
        raise ConfigError(f"{p}: users.quick: expected an integer >= 1, got {nq!r}")
    scs = []
    for sname, s in (d.get("scenarios") or {}).items():
        if not isinstance(s, dict):
            raise ConfigError(f"{p}: scenarios.{sname}: expected a mapping")
        okeys = {"virtual", "user", "quick_user", "full_only", "chirp_amplitude"}
        bad = sorted(set(s) - okeys)
        if bad:
            raise ConfigError(f"{p}: scenarios.{sname}: unknown key {bad[0]!r}; allowed: "
                              + ", ".join(sorted(okeys)))
        user = dict(s.get("user") or {})
        if quick:
            user.update(s.get("quick_user") or {})
        amp = s.get("chirp_amplitude")
        if amp is not None and not (isinstance(amp, (int, float)) and 0 < amp <= 1):
            raise ConfigError(f"{p}: scenarios.{sname}.chirp_amplitude: expected a fraction of "
                              f"the rated brake torque in (0, 1], got {amp!r}")
        sc = Scenario(str(sname), dict(s.get("virtual") or {}), user, bool(s.get("full_only")),
                      float(amp) if amp is not None else None)
        if quick and sc.full_only:
            continue
        scs.append(sc)
    if not scs:
        raise ConfigError(f"{p}: scenarios: none defined")
    seeds_t = tuple(seeds[:nq]) if quick else tuple(seeds)
    return ScenarioSet(str(d.get("name", p.stem)), presets, seeds_t, nq, tuple(scs))


# ------------------------------------------------------------------------------------ jobs
@dataclass(frozen=True)
class BoardJob:
    """One partitioner x preset x scenario over the users (picklable)."""

    partitioner: str      # baseline name, or "agent:<run dir>"
    preset: str
    scenario: Scenario
    seeds: tuple[int, ...]
    env_kwargs: tuple = ()  # agents: the run's env kwargs (sensors etc.)


def scenario_env_kwargs(job: BoardJob) -> dict:
    kw = dict(job.env_kwargs)
    sc = job.scenario
    kw.pop("stiffness_range", None) if sc.virtual.get("kind") not in ("wall", "spring") else None
    user = dict(sc.user)
    if sc.chirp_amplitude is not None:
        a = sc.chirp_amplitude * load_preset(job.preset).brake.rated_torque
        user["amplitude"] = (a, a)
    kw.update(preset=job.preset, virtual=dict(sc.virtual), user=user)
    return kw


def _board_result(job: BoardJob, episodes, preset, band) -> dict:
    """The result of a job from its recorded episodes (one per seed, in seed order)."""
    from hapticgym.envs.evaluation import episode_metrics

    rows, trace = [], None
    for s, ep in zip(job.seeds, episodes):
        m = episode_metrics(ep, preset, band)
        m.update(seed=s)
        rows.append(m)
        if trace is None and job.scenario.name == "wall":
            trace = {k: ep.data[k] for k in ("t", "theta", "tau_d", "tau_brake", "tau_motor",
                                              "tau_user", "phase")}
    return {"partitioner": job.partitioner, "preset": job.preset,
            "scenario": job.scenario.name, "rows": rows, "trace": trace}


_PER_ENV = ("virtual", "user", "stiffness_range")  # the scenario keys a vector env sets per env


def run_board_jobs_batched(jobs: list[BoardJob]) -> list[dict]:
    """Baseline jobs of one preset on the batched engine: every partitioner's users in every
    scenario of the jobs in one vector env (scenarios of one user protocol side by side,
    :func:`~hapticgym.envs.evaluation.run_variants_batched`); the same results as
    :func:`run_board_job`, job by job. Jobs that do not form a partitioner x scenario grid
    run one scenario at a time."""
    from hapticgym.envs.evaluation import chirp_band, run_variants_batched
    from hapticgym.envs.hybrid import HybridEnv
    from hapticgym.envs.presets import load_preset

    names = list(dict.fromkeys(j.scenario.name for j in jobs))
    parts = list(dict.fromkeys(j.partitioner for j in jobs))
    cell = {(j.partitioner, j.scenario.name): j for j in jobs}
    kws = [scenario_env_kwargs(cell.get((parts[0], s)) or jobs[0]) for s in names]
    shared = [{k: v for k, v in kw.items() if k not in _PER_ENV} for kw in kws]
    if len(names) > 1 and (len(cell) != len(jobs) or len(jobs) != len(parts) * len(names)
                           or any(sh != shared[0] for sh in shared)):
        out = {}
        for s in names:
            sub = [j for j in jobs if j.scenario.name == s]
            out.update(zip((id(j) for j in sub), run_board_jobs_batched(sub)))
        return [out[id(j)] for j in jobs]
    variants = [{k: kw[k] for k in _PER_ENV if k in kw} for kw in kws]
    per_part = run_variants_batched(shared[0], variants, [(p, {}) for p in parts],
                                    list(jobs[0].seeds))
    preset = load_preset(jobs[0].preset)
    bands = [chirp_band(HybridEnv(**kw).user_params) for kw in kws]
    res = {(p, s): _board_result(cell[(p, s)], per_part[a][b], preset, bands[b])
           for a, p in enumerate(parts) for b, s in enumerate(names)}
    return [res[(j.partitioner, j.scenario.name)] for j in jobs]


def batched_groups(jobs: list[BoardJob]) -> list[list[int]]:
    """The baseline jobs (indices into ``jobs``) that share one vector env on the batched
    engine. A group steps as long as its longest episode, and a step's fixed cost is about that
    of 400 devices' own work (docs/batched.md): a preset's scenarios go together, longest
    first, each joining the group before it if its episodes are at least half as long (so the
    5 kHz chirp of dills_particle runs alone). The costliest groups first (control ticks of
    the longest episode times 1 + envs / 400), so the workers finish about together."""
    from hapticgym.envs.hybrid import HybridEnv

    ticks: dict[tuple[str, str], float] = {}  # (preset, scenario) -> longest episode [ticks]
    cells: dict[str, dict[str, list[int]]] = {}  # preset -> scenario -> jobs
    for i, j in enumerate(jobs):
        if j.partitioner not in BASELINES:  # an agent (a run directory or zoo:NAME)
            continue
        key = (j.preset, j.scenario.name)
        if key not in ticks:
            env = HybridEnv(**scenario_env_kwargs(j))
            longest = max(env.reset(seed=s)[1]["max_duration"] for s in j.seeds)
            ticks[key] = longest * env.preset.control_rate
            env.close()
        cells.setdefault(j.preset, {}).setdefault(j.scenario.name, []).append(i)
    groups: list[tuple[float, list[int]]] = []  # (longest [ticks], jobs)
    for preset, by_sc in cells.items():
        mine: list[tuple[float, list[int]]] = []
        for name in sorted(by_sc, key=lambda sc: -ticks[(preset, sc)]):
            if not mine or ticks[(preset, name)] < 0.5 * mine[-1][0]:
                mine.append((ticks[(preset, name)], []))
            mine[-1][1].extend(by_sc[name])
        groups += mine

    def cost(g: tuple[float, list[int]]) -> float:
        return g[0] * (1.0 + sum(len(jobs[i].seeds) for i in g[1]) / 400.0)

    return [idx for _, idx in sorted(groups, key=lambda g: -cost(g))]


def _run_one(job: BoardJob) -> list[dict]:
    return [run_board_job(job)]


def run_board_job(job: BoardJob) -> dict:
    """Metrics rows of one job, plus the first wall episode's trace (for the release plot)."""
    env = make_env(**scenario_env_kwargs(job))
    spec = job.partitioner.split(":", 1)[1] if job.partitioner.startswith("agent:") \
        else job.partitioner
    policy = load_policy(spec, env)
    base = env.unwrapped
    band = chirp_band(base.user_params)
    rows, trace = [], None
    for s in job.seeds:
        ep = run_episode(env, policy, seed=s)
        m = episode_metrics(ep, base.preset, band)
        m.update(seed=s)
        rows.append(m)
        if trace is None and job.scenario.name == "wall":
            trace = {k: ep.data[k] for k in ("t", "theta", "tau_d", "tau_brake", "tau_motor",
                                              "tau_user", "phase")}
    env.close()
    return {"partitioner": job.partitioner, "preset": job.preset,
            "scenario": job.scenario.name, "rows": rows, "trace": trace}


# ---------------------------------------------------------------------------------- tables
def aggregate(results: list[dict]) -> dict[tuple[str, str], dict[str, float]]:
    """(partitioner, preset) -> metric means over every episode that has the metric."""
    acc: dict[tuple[str, str], dict[str, list]] = {}
    for r in results:
        d = acc.setdefault((r["partitioner"], r["preset"]), {})
        for row in r["rows"]:
            for k, v in row.items():
                if k != "seed":
                    d.setdefault(k, []).append(v)
    out = {}
    for key, d in acc.items():
        out[key] = {}
        for k, vs in d.items():
            a = np.asarray(vs, dtype=float)
            a = a[np.isfinite(a)]
            out[key][k] = float(a.mean()) if a.size else float("nan")
    return out


def best_of(values: dict[str, float], better: str) -> set[str]:
    vals = {k: v for k, v in values.items() if v is not None and math.isfinite(v)}
    if not vals:
        return set()
    target = max(vals.values()) if better == "high" else min(vals.values())
    return {k for k, v in vals.items() if math.isclose(v, target, rel_tol=1e-9, abs_tol=1e-15)}


def markdown(board, partitioners, presets, sset: ScenarioSet, quick: bool,
             supported: dict, notes: dict | None = None) -> str:
    """The leaderboard page; ``notes[(partitioner, preset)]``: an agent on another device than
    the one it was trained on, marked † in its row and explained under the table."""
    notes = notes or {}
    cols = [c for c in COLUMNS if any(c in board.get((p, pr), {}) for p in partitioners
                                      for pr in presets)]
    lines = [f"# hapticgym leaderboard ({sset.name}{', quick' if quick else ''})", "",
             (f"Scenarios: {', '.join(s.name for s in sset.scenarios)}; users (seeds): "
             f"{', '.join(map(str, sset.seeds))}. Means over every episode that has the metric "
             f"(press scenarios: wall, spring, button; transparency: free space; bandwidth: "
             f"chirp). **Bold**: best in the column; `—`: the partitioner cannot run on this "
             f"device (a sensor it needs is missing; for an agent, also another control rate or "
             f"motor drive) or the metric does not apply; †: an agent on another device than "
             f"it was trained on. "
             f"`release_delay` averages the released episodes; `stuck` is the share of "
             f"episodes in which the handle never left the object."), ""]
    for pr in presets:
        lines += [f"## {pr}", ""]
        head = "| partitioner | " + " | ".join(
            f"{c} [{METRICS.get(c, ('share', ''))[0]}]" for c in cols) + " |"
        lines += [head, "|" + "---|" * (len(cols) + 1)]
        best = {}
        for c in cols:
            better = METRICS.get(c, ("", "low"))[1]
            best[c] = best_of({p: board.get((p, pr), {}).get(c) for p in partitioners
                               if supported.get((p, pr))}, better)
        for p in partitioners:
            cells = []
            for c in cols:
                if not supported.get((p, pr)):
                    cells.append("—")
                    continue
                v = board.get((p, pr), {}).get(c)
                s = fmt(c, v) if v is not None else "—"
                cells.append(f"**{s}**" if p in best[c] and s != "—" else s)
            mark = " †" if (p, pr) in notes and supported.get((p, pr)) else ""
            lines.append(f"| {p}{mark} | " + " | ".join(cells) + " |")
        lines.append("")
        for p in partitioners:
            if (p, pr) in notes and supported.get((p, pr)):
                lines += [f"† {p}: {notes[(p, pr)]}.", ""]
    lines += ["Units: " + ", ".join(f"{c}: {METRICS[c][0]}" + (
        f" (x{SCALE[c]:g} of SI)" if c in SCALE else "") for c in cols if c in METRICS), ""]
    return "\n".join(lines)


def write_csv(path: Path, results: list[dict]) -> None:
    """One row per episode: partitioner, preset, scenario, then every metric."""
    keys = []
    for r in results:
        for row in r["rows"]:
            keys.extend(k for k in row if k not in keys)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["partitioner", "preset", "scenario"] + keys)
    for r in results:
        for row in r["rows"]:
            w.writerow([r["partitioner"], r["preset"], r["scenario"]]
                       + [("" if row.get(k) is None else f"{row.get(k):.6g}") for k in keys])
    atomic_write_text(path, buf.getvalue())


# ----------------------------------------------------------------------------------- plots
def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=100, format="png"))
    plt.close(fig)


def plot_bars(path: Path, board, partitioners, presets, supported) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [c for c in COLUMNS if any(np.isfinite(board.get((p, pr), {}).get(c, np.nan))
                                      for p in partitioners for pr in presets)]
    n = len(cols)
    ncol = 3
    nrow = max(1, math.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 3.2 * nrow), squeeze=False)
    x = np.arange(len(partitioners))
    w = 0.8 / max(1, len(presets))
    for ax, c in zip(axes.flat, cols):
        for j, pr in enumerate(presets):
            v = [board.get((p, pr), {}).get(c, np.nan) * SCALE.get(c, 1.0)
                 if supported.get((p, pr)) else np.nan for p in partitioners]
            ax.bar(x + (j - (len(presets) - 1) / 2) * w, v, w, label=pr)
        ax.set_title(f"{c} [{METRICS.get(c, ('share',))[0]}]", fontsize=9)
        ax.set_xticks(x)
        ax.set_xticklabels(partitioners, rotation=40, ha="right", fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)


def plot_release(path: Path, results: list[dict], preset: str) -> None:
    """Time traces of one wall release per partitioner (the same seeded user)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = [(r["partitioner"], r["trace"]) for r in results
          if r["preset"] == preset and r["trace"] is not None]
    if not tr:
        return
    fig, axes = plt.subplots(len(tr), 1, figsize=(8, 1.9 * len(tr)), sharex=False,
                             squeeze=False)
    for ax, (name, d) in zip(axes[:, 0], tr):
        rel = np.flatnonzero(d["phase"] >= 2)  # from the hold on
        if rel.size == 0:
            rel = np.arange(d["t"].size)
        s = slice(int(rel[0]), int(d["t"].size))
        t = d["t"][s]
        ax.plot(t, d["tau_d"][s], "k--", lw=1, label="τ_d")
        ax.plot(t, d["tau_brake"][s], lw=1, label="τ_b")
        ax.plot(t, d["tau_motor"][s], lw=1, label="τ_m")
        ax.plot(t, -d["tau_user"][s], ":", lw=1, label="−user")
        ax.set_ylabel("N·m", fontsize=7)
        ax2 = ax.twinx()
        ax2.plot(t, d["theta"][s], color="tab:gray", lw=0.8)
        ax2.set_ylabel("θ [rad]", fontsize=7, color="tab:gray")
        ax.set_title(name, fontsize=8, loc="left")
    axes[0, 0].legend(fontsize=6, ncol=4, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"wall release, {preset} (hold -> release -> exit)", fontsize=9)
    fig.tight_layout()
    _save(fig, path)


# ------------------------------------------------------------------------------------- run
def _expand_agents(items: list[str]) -> list[str]:
    """``zoo`` -> every ``zoo:NAME``; the rest unchanged."""
    out: list[str] = []
    for it in items:
        out += [f"{zoo.PREFIX}{n}" for n in zoo.zoo_names()] if it == "zoo" else [it]
    return out


def _agent_info(run_dir: str) -> tuple[str, str, dict, Path]:
    """(label, training preset name, env kwargs, model zip) of a training run directory or
    ``zoo:NAME``."""
    label = run_dir if zoo.is_zoo(run_dir) else None
    d = Path(zoo.resolve(run_dir))
    if not (d / "best_model.zip").exists():
        raise ConfigError(f"{d}: no best_model.zip (not a finished training run directory)")
    cfg = load_run_config(d)
    kw = dict(eval_env_kwargs(cfg))
    env = make_bare_env(cfg.env.id, kw)
    preset = env.unwrapped.preset.name
    spec_kwargs = dict(env.spec.kwargs) if env.spec is not None else {}
    env.close()
    merged = {**spec_kwargs, **kw}
    # the agent sees the same scenario env as the baselines (same noise, users, objects);
    # only the observation-field selection it was trained with is kept
    merged = {k: v for k, v in merged.items() if k in ("sensors",)}
    return label or f"agent:{d}", preset, merged, d / "best_model.zip"


def agent_on_preset(zip_path: Path, preset: str, kw: dict) -> tuple[bool, str | None]:
    """(can run, device note) of an agent on a preset: it runs wherever the env measures its
    fields at its control rate and motor drive (:func:`~hapticgym.agents.loading.
    check_compatible`); on another device than its own the note says which."""
    from .loading import load_agent

    env = make_env(preset=preset, **kw)
    try:
        return True, load_agent(zip_path, env).device_note
    except ConfigError:
        return False, None
    finally:
        env.close()


def run(args) -> int:
    if args.workers is None:
        args.workers = os.cpu_count() or 1
    if args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    sset = load_scenarios(args.scenarios, args.quick)
    names = list(BASELINES)
    if args.baselines:
        names = [n.strip() for n in args.baselines.split(",") if n.strip()]
        bad = [n for n in names if n not in BASELINES]
        if bad:
            raise UsageError(f"--baselines: unknown {bad[0]!r}; known: {', '.join(BASELINES)}")
    presets = list(sset.presets)
    if args.presets:
        presets = [p.strip() for p in args.presets.split(",") if p.strip()]
        bad = [p for p in presets if p not in sset.presets]
        if bad:
            raise UsageError(f"--presets: {bad[0]!r} is not in scenario set {sset.name} "
                             f"({', '.join(sset.presets)})")
    agents = [_agent_info(d) for d in _expand_agents(args.include_agents)]
    partitioners = names + [a[0] for a in agents]
    supported = {}
    notes: dict[tuple[str, str], str] = {}  # agents on another device than their own
    jobs = []
    for pr in presets:
        preset = load_preset(pr)
        for n in names:
            supported[(n, pr)] = supports(n, preset)
            if supported[(n, pr)]:
                jobs += [BoardJob(n, pr, sc, sset.seeds) for sc in sset.scenarios]
        for label, apreset, kw, zip_path in agents:
            ok, note = agent_on_preset(zip_path, pr, kw) if apreset != pr else (True, None)
            supported[(label, pr)] = ok
            if note:
                notes[(label, pr)] = note
            if ok:
                jobs += [BoardJob(label, pr, sc, sset.seeds, tuple(sorted(kw.items())))
                         for sc in sset.scenarios]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    engine = args.engine if args.engine != "auto" else ("single" if args.quick else "batched")
    if engine == "batched":
        order = batched_groups(jobs)
        grouped = {i for idx in order for i in idx}
        units = [(idx, run_board_jobs_batched, [jobs[i] for i in idx]) for idx in order]
        units += [([i], _run_one, j) for i, j in enumerate(jobs) if i not in grouped]
    else:
        units = [([i], _run_one, j) for i, j in enumerate(jobs)]
    by_index: dict[int, dict] = {}
    left = {pr: sum(j.preset == pr for j in jobs) for pr in presets}
    plots = []  # a preset's release plot starts as soon as its jobs are in, beside the rest
    with (ProcessPoolExecutor(max_workers=args.workers) if args.workers > 1
          else nullcontext()) as ex:
        with tqdm(total=len(jobs), desc="leaderboard", unit="job") as bar:
            if ex is None:  # one after the other, here
                finished = ((idx, fn(arg)) for idx, fn, arg in units)
            else:
                futures = {ex.submit(fn, arg): idx for idx, fn, arg in units}
                finished = ((futures[f], f.result()) for f in as_completed(futures))
            for idx, rs in finished:
                for i, r in zip(idx, rs):
                    by_index[i] = r
                    left[jobs[i].preset] -= 1
                    if left[jobs[i].preset] == 0:
                        pr = jobs[i].preset
                        mine = [by_index[k] for k, j in enumerate(jobs) if j.preset == pr]
                        path = out / f"leaderboard_release_{pr}.png"
                        if ex is None:
                            plot_release(path, mine, pr)
                        else:
                            plots.append(ex.submit(plot_release, path, mine, pr))
                bar.update(len(idx))
        results = [by_index[i] for i in range(len(jobs))]
        board = aggregate(results)
        md = markdown(board, partitioners, presets, sset, args.quick, supported, notes)
        atomic_write_text(out / "leaderboard.md", md)
        write_csv(out / "leaderboard.csv", results)
        summary = {f"{p}|{pr}": board.get((p, pr)) for p in partitioners for pr in presets
                   if supported.get((p, pr))}
        atomic_write_text(out / "leaderboard.json", json.dumps(summary, indent=1,
                                                                default=float))
        plot_bars(out / "leaderboard_bars.png", board, partitioners, presets, supported)
        for f in plots:
            f.result()
    print(md)
    print(f"wrote {out / 'leaderboard.md'}, {out / 'leaderboard.csv'}, "
          f"{out / 'leaderboard_bars.png'}, {out}/leaderboard_release_*.png")
    return 0
