"""``hapticgym zwidth``: sweep the virtual wall K (log) x B grid for one policy on one preset
in parallel processes; writes the stable/unstable map (CSV) and a PNG (log K vs B with the
Colgate-Schenkel passivity line b > K T/2 + |B| of the active-only device)."""

from __future__ import annotations

import argparse
import csv
import io
import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from hapticgym.baselines import baseline_class, make_baseline
from hapticgym.envs.errors import ConfigError, UsageError
from hapticgym.envs.evaluation import make_env
from hapticgym.envs.hybrid import default_stiffness_range
from hapticgym.envs.presets import load_preset
from hapticgym.envs.zwidth import (
    TESTS,
    colgate_bound,
    grid_jobs,
    max_stable_k,
    quantization_bound,
    run_jobs,
    run_jobs_batched,
    stability_map,
)
from tqdm import tqdm

from . import zoo
from .atomic import atomic_write, atomic_write_text
from .cmd_evaluate import parse_policy_spec


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("zwidth", help="Z-width sweep (K x B stability map) of a policy",
                       description=__doc__)
    p.add_argument("--policy", required=True, help="baseline name, NAME:key=value,..., a "
                   "training run directory or zoo:NAME")
    p.add_argument("--preset", default=None, help="device preset (default: the agent's own, "
                   "dills_particle for a baseline)")
    p.add_argument("--k-min", type=float, default=None,
                   help="lowest K [N/mm at the preset's moment arm] (default: reference/10)")
    p.add_argument("--k-max", type=float, default=None,
                   help="highest K [N/mm] (default: reference x 10)")
    p.add_argument("--nk", type=int, default=9, help="K grid points, log-spaced (default 9)")
    p.add_argument("--b-max", type=float, default=None,
                   help="largest |B| [N·m·s/rad] (default: 10 x the device's viscous damping)")
    p.add_argument("--nb", type=int, default=5, help="B grid points in [-b_max, b_max] (odd: "
                   "includes B = 0; default 5)")
    p.add_argument("--tests", default="press_hold,tap", help="stability tests (default "
                   "%(default)s)")
    p.add_argument("--hold", type=float, default=0.4, help="hold time per test [s] (default 0.4)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="processes (default: CPU count): "
                   "one test each (single) or a share of the grid in one vector env each "
                   "(batched)")
    p.add_argument("--engine", choices=("batched", "single"), default="batched",
                   help="batched: the grid's tests in --workers vector envs "
                        "(docs/batched.md); single: one env per test in --workers processes "
                        "(the same results; default %(default)s)")
    p.add_argument("--no-active", action="store_true",
                   help="skip the active-only (motor_only) reference sweep at B = 0")
    p.add_argument("--out", default=None, help="output folder (default results/zwidth/...)")
    return p


def k_grid(preset, k_min: float | None, k_max: float | None, nk: int):
    """Log-spaced K grid [N·m/rad] from limits in N/mm at the moment arm."""
    r2 = preset.moment_arm ** 2
    ref = default_stiffness_range(preset)[1]
    lo = k_min * 1e3 * r2 if k_min is not None else ref / 10.0
    hi = k_max * 1e3 * r2 if k_max is not None else ref * 10.0
    return [float(k) for k in np.geomspace(lo, hi, nk)] if nk > 1 else [float(lo)]


def _key(job) -> str:
    return json.dumps([job.policy, list(job.params), job.preset, repr(job.stiffness),
                       repr(job.damping), job.test, job.seed, job.hold_time])


def sweep(policy: str, params: dict, preset_name: str, ks, bs, tests, seed: int, hold: float,
          workers: int | None, desc: str, cache: Path | None = None,
          factory=make_baseline, engine: str = "batched") -> list[dict]:
    """Run the grid; with ``cache`` (a JSON-lines file) finished tests are appended as they
    complete and reused by a rerun (resume after an interruption)."""
    return sweep_grids([(policy, params, bs, factory)], preset_name, ks, tests, seed, hold,
                       workers, desc, cache, engine)[0]


_SHARED_JOBS: list = []  # the jobs a forked batched worker runs a share of


def _run_share(share: list[int]) -> list[dict]:
    return run_jobs_batched([_SHARED_JOBS[i] for i in share])


def sweep_grids(grids, preset_name: str, ks, tests, seed: int, hold: float,
                workers: int | None, desc: str, cache: Path | None = None,
                engine: str = "batched") -> list[list[dict]]:
    """:func:`sweep` of several ``(policy, params, damping grid, factory)`` at once (on the
    batched engine in one vector env); one result list per grid."""
    per = [grid_jobs(policy, preset_name, ks, bs, tests, seed=seed, params=params,
                     factory=factory, hold_time=hold) for policy, params, bs, factory in grids]
    jobs = [j for js in per for j in js]
    done: dict[str, dict] = {}
    if cache is not None and cache.exists():
        for line in cache.read_text().splitlines():
            try:
                rec = json.loads(line)
                done[rec["key"]] = rec["result"]
            except (ValueError, KeyError):
                continue  # a line cut by an interruption
    todo = [j for j in jobs if _key(j) not in done]

    def save(i: int, r: dict) -> None:
        done[_key(todo[i])] = r
        if cache is not None:
            with open(cache, "a") as f:
                f.write(json.dumps({"key": _key(todo[i]), "result": r}) + "\n")

    with tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc=desc, unit="test") as bar:
        if todo and engine == "batched":
            n_proc = min(workers or os.cpu_count() or 1, len(todo))
            if n_proc <= 1:
                run_jobs_batched(todo, progress=bar.update, on_result=save)
            else:  # interleaved shares (each mixes stiff and soft walls), one vector env each
                # forked workers read the jobs from the module (a policy factory may be a
                # closure, which cannot be pickled)
                global _SHARED_JOBS
                _SHARED_JOBS = todo
                shares = [list(range(k, len(todo), n_proc)) for k in range(n_proc)]
                ctx = multiprocessing.get_context("fork")
                with ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx) as ex:
                    for share, rs in zip(shares, ex.map(_run_share, shares)):
                        for i, r in zip(share, rs):
                            save(i, r)
                        bar.update(len(share))
                _SHARED_JOBS = []
        elif todo:
            run_jobs(todo, max_workers=workers, progress=bar.update, on_result=save)
    return [[done[_key(j)] for j in js] for js in per]


def plot_map(path: Path, preset, results_map: dict, ks, bs, title: str,
             active_k: float | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r2 = preset.moment_arm ** 2
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for want, marker, color in ((True, "o", "tab:green"), (False, "x", "tab:red")):
        pts = [(b, k) for (k, b), ok in results_map.items() if ok == want]
        if pts:  # one scatter per kind (one per point costs seconds on a 20 x 21 grid)
            ax.scatter([b for b, _ in pts], [k for _, k in pts], marker=marker, color=color,
                       s=40)
    low = min(min(ks), colgate_bound(preset, 0.0) or min(ks)) / 3.0
    bb = np.linspace(min(bs), max(bs), 401)
    kc = np.array([colgate_bound(preset, x) for x in bb])
    good = kc >= low
    if good.any():
        ax.plot(bb[good], kc[good], "k--", label="Colgate-Schenkel b > KT/2 + |B| (active)")
    if active_k:
        ax.axhline(active_k, color="tab:blue", ls=":", label="max stable K, motor_only (B=0)")
    ax.set_yscale("log")
    ax.set_xlabel("virtual damping B [N·m·s/rad]")
    ax.set_ylabel("virtual stiffness K [N·m/rad]")
    sec = ax.secondary_yaxis("right", functions=(lambda k: k / r2 / 1e3, lambda n: n * r2 * 1e3))
    sec.set_ylabel("K [N/mm at the moment arm]")
    ax.scatter([], [], marker="o", color="tab:green", label="stable")
    ax.scatter([], [], marker="x", color="tab:red", label="unstable")
    ax.set_ylim(low, max(ks) * 1.5)
    ax.legend(loc="best", fontsize=7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def _agent(spec: str, preset_arg: str | None):
    """(model zip path, preset name or YAML path, label, device note) of a run directory /
    zoo:NAME policy, or None. ``--preset`` may name another device than the agent's own: only a
    mismatch of observation fields, motor drive or control rate is refused
    (:func:`hapticgym.agents.loading.check_compatible`); another device is reported."""
    if not (zoo.is_zoo(spec) or Path(spec).is_dir() or spec.endswith(".zip")):
        return None
    path = Path(zoo.resolve(spec))
    run_dir, zip_path = (path, path / "best_model.zip") if path.is_dir() else (path.parent, path)
    if not zip_path.exists():
        raise ConfigError(f"--policy: {zip_path}: no such model file")
    from .factories import env_contract, eval_env_kwargs, make_bare_env
    from .loading import load_agent
    from .rundir import load_run_config

    cfg = load_run_config(run_dir)
    if preset_arg is None:
        env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
        _, own = env_contract(env)
        env.close()
        own_spec = cfg.env.kwargs.get("preset")
        preset_arg = own_spec if isinstance(own_spec, str) else own.name
    # load once here: a mismatch (fields, drive, control rate, wrappers, model spaces) fails
    # before any job runs
    zenv = make_env("hapticgym/HybridWall-v0", preset=preset_arg)
    agent = load_agent(zip_path, zenv)
    zenv.close()
    label = spec.replace("/", "_").strip("_") if not zoo.is_zoo(spec) else spec
    return str(zip_path), preset_arg, label, agent.device_note


def run(args) -> int:
    agent = _agent(args.policy, args.preset)
    if agent is None:
        name, params = parse_policy_spec(args.policy)
        cls = baseline_class(name)
        preset = load_preset(args.preset or "dills_particle")
        if not cls.supports(preset):
            raise UsageError(f"--policy {name}: preset {preset.name} lacks the sensors it needs "
                             f"({', '.join(cls.requires)})")
        factory, label = make_baseline, name
    else:
        import torch

        from .loading import agent_factory

        torch.set_num_threads(1)
        name, params = agent[0], {}
        preset = load_preset(agent[1])
        factory, label = agent_factory, agent[2]
    note = agent[3] if agent is not None else None
    preset_spec = agent[1] if agent is not None else (args.preset or "dills_particle")
    tests = [t.strip() for t in args.tests.split(",") if t.strip()]
    bad = [t for t in tests if t not in TESTS]
    if bad or not tests:
        raise UsageError(f"--tests: must be a comma list of {', '.join(TESTS)}, got {args.tests!r}")
    if args.nk < 1 or args.nb < 1:
        raise UsageError("--nk/--nb: must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    if args.hold <= 0.2:
        raise UsageError(f"--hold: must exceed the 0.15 s transient (> 0.2 s), got {args.hold:g}")
    ks = k_grid(preset, args.k_min, args.k_max, args.nk)
    if ks[0] <= 0 or ks[-1] < ks[0]:
        raise UsageError("--k-min/--k-max: need 0 < k_min <= k_max")
    m = preset.mechanics
    bmax = args.b_max if args.b_max is not None else 10.0 * m.viscous_damping
    if bmax < 0:
        raise UsageError(f"--b-max: must be >= 0, got {bmax:g}")
    bs = [float(b) for b in np.linspace(-bmax, bmax, args.nb)] if args.nb > 1 else [0.0]
    if args.nb % 2 == 1:
        bs[args.nb // 2] = 0.0
    tag = label.replace(":", "_").replace(",", "_").replace("=", "")
    out = Path(args.out) if args.out else Path("results/zwidth") / f"{tag}__{preset.name}"
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "tests.jsonl"  # finished tests; a rerun resumes from here
    reference = not args.no_active and name != "motor_only"
    grids = [(name, params, bs, factory)] + (
        [("motor_only", {}, [0.0], make_baseline)] if reference else [])
    out_grids = sweep_grids(grids, preset_spec, ks, tests, args.seed, args.hold, args.workers,
                            f"zwidth {label} on {preset.name}"
                            + (" and motor_only (B = 0)" if reference else ""), cache,
                            args.engine)
    results = out_grids[0]
    smap = stability_map(results)
    kmax = max_stable_k(smap, 0.0) if 0.0 in bs else float("nan")
    active = None
    if reference:
        active = max_stable_k(stability_map(out_grids[1]), 0.0)
    elif name == "motor_only":
        active = kmax
    r2 = preset.moment_arm ** 2
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["K_N_m_per_rad", "K_N_per_mm", "B_N_m_s_per_rad", "test", "stable",
                "amplitude_rad", "threshold_rad", "reason"])
    for r in results:
        w.writerow([f"{r['K']:.6g}", f"{r['K'] / r2 / 1e3:.6g}", f"{r['B']:.6g}", r["test"],
                    int(r["stable"]), f"{r['amplitude']:.4g}", f"{r.get('threshold', 0):.4g}",
                    r.get("reason", "")])
    atomic_write_text(out / "map.csv", buf.getvalue())
    summary = {"policy": args.policy, "preset": preset.name, "device_note": note, "tests": tests,
               "max_stable_K_B0_N_m_per_rad": kmax, "max_stable_K_B0_N_per_mm": kmax / r2 / 1e3,
               "active_only_max_K_N_per_mm": (active / r2 / 1e3) if active else None,
               "ratio_to_active_only": (kmax / active) if active else None,
               "stable_points": int(sum(smap.values())), "grid_points": len(smap),
               "colgate_bound_B0_N_per_mm": colgate_bound(preset, 0.0) / r2 / 1e3,
               "quantization_bound_N_per_mm": quantization_bound(preset) / r2 / 1e3}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2))
    plot_map(out / "map.png", preset, smap, ks, bs,
             f"{label} on {preset.name}: max stable K(B=0) = {kmax / r2 / 1e3:.3g} N/mm", active)
    print(f"hapticgym zwidth — {label} on {preset.name}, {len(ks)} K x {len(bs)} B x "
          f"{len(tests)} tests")
    if note:
        print(f"  device: {note}")
    print(f"  max stable K at B = 0: {kmax:.4g} N·m/rad = {kmax / r2 / 1e3:.4g} N/mm")
    if active:
        print(f"  active only (motor_only): {active / r2 / 1e3:.4g} N/mm; ratio "
              f"{kmax / active:.3g}")
    print(f"  stable grid points: {summary['stable_points']} / {summary['grid_points']}")
    print(f"  Colgate-Schenkel bound (B = 0, device b only): "
          f"{summary['colgate_bound_B0_N_per_mm']:.3g} N/mm; quantization bound 2 f_c/Delta: "
          f"{summary['quantization_bound_N_per_mm']:.3g} N/mm")
    print(f"wrote {out / 'map.csv'}, {out / 'map.png'}, {out / 'summary.json'}")
    return 0
