"""Held-out scoring of trained runs against the baselines: the ``heldout`` section of the first
run's config (env kwargs, episodes, seed) and the max stable K at B = 0, into a Markdown table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hapticgym.baselines import BASELINES, baseline_class, make_baseline, supports
from hapticgym.envs import zwidth as Z
from hapticgym.envs.evaluation import SCALE, summarize

from .factories import env_contract, make_bare_env
from .loading import agent_factory, load_agent
from .rundir import load_run_config
from .scoring import evaluate_agent

HELDOUT_METRICS = ("return", "rendering_error", "stiction_impulse", "stiction_peak",
                   "release_delay", "stuck", "chatter_rate", "hf_share", "approach_torque",
                   "vibration", "energy",
                   "breakthrough", "diverged", "max_stable_k")
ZWIDTH_GRID = (5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0)  # N·m/rad, log-spaced, B = 0
# the held-out tables' units, after SCALE (hapticgym.envs.evaluation)
UNITS = {"stiction_impulse": "mN·m·s", "stiction_peak": "mN·m", "release_delay": "ms",
         "hf_share": "%", "approach_torque": "mN·m", "energy": "J", "max_stable_k": "N·m/rad"}


def score_heldout(run_dirs: list[Path], episodes: int | None = None,
                  zwidth_grid: tuple[float, ...] = ZWIDTH_GRID, baselines: bool = True,
                  progress=None) -> list[dict]:
    """Score each run's ``best_model.zip`` and every applicable baseline on the FIRST run's
    held-out set (``heldout`` section: env kwargs over ``env.kwargs``, seeds from
    ``heldout.seed``), plus max stable K at B = 0 on ``zwidth_grid`` with the preset's
    Z-width protocol (:mod:`hapticgym.envs.zwidth`). One row per policy (episode means)."""
    run_dirs = [Path(r) for r in run_dirs]
    cfg = load_run_config(run_dirs[0])
    kwargs = {**cfg.env.kwargs, **cfg.heldout.env_kwargs}
    # every policy runs on the device with its own sensors: a sensor-light agent reads only its
    # own fields (AgentPolicy), each baseline the sensors its paper's device has (the load cell
    # for loadcell_deltaF), so a light run is scored beside every baseline of the device
    kwargs.pop("sensors", None)
    n = episodes or cfg.heldout.episodes
    env = make_bare_env(cfg.env.id, kwargs)
    _, preset = env_contract(env)
    names = [b for b in BASELINES if supports(b, preset, "device")] if baselines else []
    rows = []
    entries = [(b, None) for b in names] + [(None, r) for r in run_dirs]
    for b, r in entries:
        if b is not None:
            policy = make_baseline(b, env)
            label, zname, factory = b, b, make_baseline
        else:
            policy = load_agent(r / "best_model.zip", env)
            label, zname, factory = f"agent:{r.name}", str(r / "best_model.zip"), agent_factory
        ep_rows = evaluate_agent(policy, env, n, cfg.heldout.seed)
        row = {"policy": label, **summarize(ep_rows), "returns": [r["return"] for r in ep_rows]}
        if zwidth_grid:
            # the Z-width env has the device's sensors; a sensor-light agent reads only its own
            jobs = Z.grid_jobs(zname, preset.name, zwidth_grid, (0.0,), factory=factory)
            smap = Z.stability_map(Z.run_jobs(jobs, max_workers=1))
            row["max_stable_k"] = Z.max_stable_k(smap, 0.0)
        rows.append(row)
        if progress:
            progress(label, row)
    env.close()
    return rows


HELDOUT_DEVICE_SEED = 20160  # the held-out devices' own seed (fixed: the same set for every run)


def heldout_devices(preset, ranges=None, n: int = 8, seed: int = HELDOUT_DEVICE_SEED) -> list:
    """``n`` copies of ``preset`` with every randomized factor outside its training range
    (:func:`hapticgym.envs.randomization.heldout_factors`; ``ranges``: the training
    ``device_randomization`` ranges, default theirs), named ``<preset>_heldout<i>``. A device
    randomized agent is scored on these as well as on the nominal preset."""
    from hapticgym.envs.randomization import DEFAULT_RANGES, apply_factors, heldout_factors

    rng = np.random.default_rng(seed)
    ranges = dict(DEFAULT_RANGES if ranges is None else ranges)
    return [apply_factors(preset, heldout_factors(rng, ranges), f"{preset.name}_heldout{i}")
            for i in range(n)]


def score_heldout_devices(run_dirs: list[Path], n_devices: int = 8, episodes: int | None = None,
                          baselines: bool = True) -> list[dict]:
    """Each run and every applicable baseline on the first run's held-out users, on each
    held-out device (:func:`heldout_devices` of the training preset and ranges): one row per
    policy and device, episode means, plus ``device`` and the factors."""
    from hapticgym.envs.randomization import parse_randomization

    run_dirs = [Path(r) for r in run_dirs]
    cfg = load_run_config(run_dirs[0])
    kwargs = {**cfg.env.kwargs, **cfg.heldout.env_kwargs}
    ranges = parse_randomization(cfg.env.kwargs.get("device_randomization"))
    kwargs.pop("device_randomization", None)
    kwargs.pop("sensors", None)  # every policy with its own sensors, as in score_heldout
    n = episodes or cfg.heldout.episodes
    env0 = make_bare_env(cfg.env.id, kwargs)
    _, nominal = env_contract(env0)
    env0.close()
    rows = []
    for dev in heldout_devices(nominal, ranges, n_devices):
        env = make_bare_env(cfg.env.id, {**kwargs, "preset": dev})
        names = [b for b in BASELINES if supports(b, nominal, "device")] if baselines else []
        for b in names:
            # a baseline knows the nominal device only, like the agents
            policy = baseline_class(b)(nominal, env.unwrapped.obs_fields)
            ep = evaluate_agent(policy, env, n, cfg.heldout.seed)
            rows.append({"policy": b, "device": dev.name, **summarize(ep),
                         "returns": [e["return"] for e in ep]})
        for r in run_dirs:
            ep = evaluate_agent(load_agent(r / "best_model.zip", env), env, n, cfg.heldout.seed)
            rows.append({"policy": f"agent:{r.name}", "device": dev.name, **summarize(ep),
                         "returns": [e["return"] for e in ep]})
        env.close()
    return rows


def device_table(rows: list[dict]) -> tuple[str, list[dict]]:
    """Markdown table of :func:`score_heldout_devices` rows: per policy, the mean ± std over
    the devices of each metric, the device where its return is lowest, and each agent's return
    against the baseline best over the devices, paired over every device's episodes
    (:func:`paired_return_difference` on the device-episode pairs). Returns the table and the
    aggregated rows (``<metric>`` the mean, ``<metric>_std``, ``return_vs_best[_se]``)."""
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    devices = list(dict.fromkeys(r["device"] for r in rows))
    by = {(r["policy"], r["device"]): r for r in rows}
    pooled = [{"policy": p, "return": float(np.mean([by[(p, d)]["return"] for d in devices])),
               "returns": [x for d in devices for x in by[(p, d)].get("returns", [])]}
              for p in policies if all((p, d) in by for d in devices)]
    best_base, diffs = paired_return_difference(pooled)
    cols = [c for c in HELDOUT_METRICS if c != "max_stable_k" and any(c in r for r in rows)]
    agg = []
    for p in policies:
        mine = [r for r in rows if r["policy"] == p]
        a = {"policy": p, "devices": len(mine)}
        for c in cols:
            v = np.array([r.get(c, np.nan) for r in mine], dtype=float)
            v = v[~np.isnan(v)]  # a metric a device has no episode for (no release) is left out
            a[c], a[c + "_std"] = (float(v.mean()), float(v.std())) if v.size else (np.nan, np.nan)
        worst = min(mine, key=lambda r: r.get("return", np.inf))
        a["worst_device"], a["worst_return"] = worst["device"], worst.get("return", np.nan)
        a.update(paired_columns(diffs.get(p)))
        agg.append(a)
    extra = f" Δ return vs {best_base} |" if diffs else ""
    head = ("| policy | " + " | ".join(c + (f" [{UNITS[c]}]" if c in UNITS else "")
                                       for c in cols) + " | worst device (return) |" + extra)
    lines = [head, "|" + "---|" * (len(cols) + 2 + bool(diffs))]
    for a in agg:
        cells = [f"{a[c] * SCALE.get(c, 1.0):.4g} ± {a[c + '_std'] * SCALE.get(c, 1.0):.2g}"
                 for c in cols]
        lines.append(f"| {a['policy']} | " + " | ".join(cells)
                     + f" | {a['worst_device']} ({a['worst_return']:.4g}) |"
                     + (f" {diff_cell(diffs.get(a['policy']))} |" if diffs else ""))
    summary = paired_summary(best_base, diffs, f"held-out episodes of the {len(devices)} devices")
    return "\n".join(lines) + "\n" + ("\n" + summary if summary else ""), agg


def is_agent(policy: str) -> bool:
    """A scored row of a trained run (``agent:<run>``), not a baseline."""
    return policy.startswith("agent:")


def paired_return_difference(rows: list[dict]) -> tuple[str | None, dict[str, tuple]]:
    """Each agent's return against the best baseline's on the same held-out episodes (rows
    with ``returns``, one per episode in seed order, as :func:`score_heldout` gives them).

    Returns the best baseline's name (highest mean return; None without baselines) and, per
    agent row, ``(mean, standard error, episodes)`` of its per-episode return minus the
    baseline's. The episodes are the same users, so the pairing removes their spread: an
    agent whose mean is above the baseline's by less than about two standard errors is not
    distinguishable from it on this set."""
    bases = [r for r in rows if not is_agent(r["policy"]) and r.get("returns")]
    if not bases:
        return None, {}
    best = max(bases, key=lambda r: float(np.mean(r["returns"])))
    ref = np.asarray(best["returns"], dtype=float)
    out = {}
    for r in rows:
        if is_agent(r["policy"]) and len(r.get("returns", ())) == ref.size:
            d = np.asarray(r["returns"], dtype=float) - ref
            se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan")
            out[r["policy"]] = (float(d.mean()), se, int(d.size))
    return best["policy"], out


def paired_summary(best: str | None, diffs: dict[str, tuple],
                   episodes: str = "held-out episodes") -> str:
    """One sentence on :func:`paired_return_difference`: how many agents are above the best
    baseline, and how many by more than two standard errors (``episodes``: what the pairs
    are, after their count)."""
    if best is None or not diffs:
        return ""
    n = len(diffs)
    above = sum(m > 0.0 for m, _, _ in diffs.values())
    clear = sum(m > 2.0 * se for m, se, _ in diffs.values())
    eps = next(iter(diffs.values()))[2]
    return (f"Δ return: an agent's return minus {best}'s on the same {eps} {episodes}, "
            f"mean ± standard error. Above {best}: {above} of {n}; by more than two "
            f"standard errors: {clear} of {n}.\n")


def heldout_table(rows: list[dict]) -> str:
    """Markdown table, best value per column in bold (higher is better for return and
    max_stable_k, lower otherwise), and each agent's paired return difference to the best
    baseline (:func:`paired_return_difference`) in a last column."""
    cols = [c for c in HELDOUT_METRICS if any(c in r for r in rows)]
    best_base, diffs = paired_return_difference(rows)
    best = {}
    for c in cols:
        vals = [r.get(c, float("nan")) for r in rows]
        fin = [v for v in vals if not np.isnan(v)]
        if fin:
            best[c] = max(fin) if c in ("return", "max_stable_k") else min(fin)
    extra = [f"Δ return vs {best_base}"] if diffs else []
    head = "| policy | " + " | ".join([c + (f" [{UNITS[c]}]" if c in UNITS else "")
                                       for c in cols] + extra) + " |"
    lines = [head, "|" + "---|" * (len(cols) + len(extra) + 1)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, float("nan"))
            if np.isnan(v):
                cells.append("—")
                continue
            s = f"{v * SCALE.get(c, 1.0):.4g}"
            cells.append(f"**{s}**" if v == best.get(c) else s)
        if extra:
            cells.append(diff_cell(diffs.get(r["policy"])))
        lines.append(f"| {r['policy']} | " + " | ".join(cells) + " |")
    summary = paired_summary(best_base, diffs)
    return "\n".join(lines) + "\n" + ("\n" + summary if summary else "")


def diff_cell(d: tuple | None) -> str:
    """``+0.0074 ± 0.0031`` for a (mean, standard error, n) difference (no standard error
    from one episode), ``—`` for none."""
    if d is None:
        return "—"
    return f"{d[0]:+.4f} ± {d[1]:.4f}" if np.isfinite(d[1]) else f"{d[0]:+.4f}"


def paired_columns(d: tuple | None) -> dict[str, float]:
    """The CSV columns of a (mean, standard error, n) difference: ``return_vs_best`` and
    ``return_vs_best_se`` (none for a row without one)."""
    return {} if d is None else {"return_vs_best": d[0], "return_vs_best_se": d[1]}


def with_paired_columns(rows: list[dict]) -> list[dict]:
    """``rows`` with :func:`paired_columns` on the agent rows (for the CSV files)."""
    _, diffs = paired_return_difference(rows)
    return [{**r, **paired_columns(diffs.get(r["policy"]))} for r in rows]
