"""Writing a calibration's results: ``report.json``, ``report.md`` and PNG plots (atomically:
every file is written to a temporary name and renamed, so a failed run leaves nothing half
written). matplotlib is imported inside the plotting function."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

UNITS = {
    "brake.rated_torque": "N·m", "brake.qs_a1": "", "brake.qs_a2": "",
    "brake.drag_torque": "N·m", "brake.drag_breakaway": "N·m",
    "brake.drag_stribeck_speed": "rad/s", "brake.dahl_stiffness": "N·m/rad", "brake.dahl_alpha": "",
    "brake.dahl_stiffness_exponent": "", "brake.backlash_release": "",
    "mechanics.inertia": "kg·m²",
    "brake.coil_time_constant": "s", "brake.magnetic_hysteresis_width": "of rated torque",
    "brake.magnetic_hysteresis_current_width": "of rated current",
    "brake.backlash": "rad", "brake.transport_delay": "s",
    "mechanics.viscous_damping": "N·m·s/rad", "sensors.torque_sensor_offset": "N·m",
    "sensors.torque_sensor_bandwidth": "Hz", "sensors.torque_sensor_delay": "s",
    "sensors.encoder_delay": "s", "sensors.encoder_backlash": "rad",
    "sensors.user_torque_offset": "N·m",
}


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def misfit_lines(rep: dict) -> list[str]:
    """The structural-misfit statement (first in the summary and the report), or none."""
    st = rep.get("structural")
    if not st or not st["misfit"]:
        return []
    out = [f"STRUCTURAL MISFIT: the final model stays at {st['gap_over_floor']:.1f}x the noise "
           f"floor (limit {st['ratio_limit']:g}x)"
           + (", and parameters sit on their bounds" if st["bounds_hit"] else "")
           + ": the model is being bent, not fitted; the named effects are uncertain."]
    if st["regimes"]:
        out.append("  residual concentrates near: " + ", ".join(
            f"{r['regime']} (excess {r['excess']:.1f})" for r in st["regimes"]))
    for tag, hits in (("final", st["bounds_hit"]), ("base", st["bounds_hit_base"])):
        if hits:
            out.append(f"  bounds hit ({tag} fit): " + ", ".join(
                f"{h['parameter']} = {h['value']:.4g} at its {h['bound']} bound {h['limit']:.4g}"
                for h in hits))
    return out


def generalized_line(rep: dict) -> str:
    """Whether the generalised base forms were tried (and why), or nothing."""
    g = rep.get("generalized")
    if not g or not g["candidates"]:
        return ""
    names = ", ".join(g["candidates"])
    if not g["tried"]:
        return f"generalised base forms ({names}) not tried: the library fit is not bent"
    rnd = rep["rounds"][g["round"] - 1] if g["round"] and g["round"] <= len(rep["rounds"]) \
        else []
    res = "; ".join(f"{t['effect']} {'accepted' if t['accepted'] else 'rejected'} (held-out "
                    f"NRMSE {t['gap']:.4f})" for t in rnd)
    return (f"generalised base forms tried (round {g['round']}: the library fit stayed at "
            f"{g['gap_over_floor']:.1f}x the noise floor or on a bound): {res or names}")


def resolution_lines(rep: dict) -> list[str]:
    """One line per named effect at the recording's resolution limit."""
    out = []
    for r in rep.get("at_resolution_limit", []):
        name = r["parameter"].split(".", 1)[1]
        value = f"{r['value']:.4g} {UNITS.get(r['parameter'], '')}".strip()
        what = f"{r['effect']} ({value})" if name == r["effect"] else \
            f"{r['effect']} ({name} = {value})"
        out.append(f"{what} is at this recording's resolution limit (the smallest size it "
                   f"resolves is {r['floor']:.3g}): it may stand for the sampling phase, the "
                   "encoder's counts or the base model's misfit; confirm it on a faster or "
                   "finer recording")
    return out


def summary(rep: dict) -> str:
    found = ", ".join(rep["missing_effects"]) or "no missing effect"
    lines = misfit_lines(rep) + [f"calibrate ({rep['rig']} rig, preset {rep['preset']}, {rep['samples']} samples): "
             f"{found}",
             f"  held-out NRMSE {rep['gap_before']:.4f} -> {rep['gap_after']:.4f} "
             f"(noise floor ~{rep['noise_floor']:.4f}); largest residual excess near "
             f"{rep['regions']['blamed']}"]
    for s in rep["steps"]:
        ps = ", ".join(f"{k.split('.', 1)[1]}={v['value']:.4g}" for k, v in
                       s["significance"].items())
        if s.get("removed"):  # dBIC of adding it back: not below the threshold
            lines.append(f"  - {s['effect']} removed (no longer needed): {s['gap_before']:.4f}"
                         f" -> {s['gap_after']:.4f}, dBIC of keeping it {s['delta_bic']:.0f}")
            continue
        if s.get("replaces"):
            lines.append(f"  ~ {s['effect']} replaces {s['replaces']}: {s['gap_before']:.4f} -> "
                         f"{s['gap_after']:.4f}, dBIC {s['delta_bic']:.0f} against the model "
                         f"without {s['replaces']}, {ps}")
            continue
        lines.append(f"  + {s['effect']}: {s['gap_before']:.4f} -> {s['gap_after']:.4f}, "
                     f"dBIC {s['delta_bic']:.0f} (N_eff {s['n_eff']:.0f}), {ps}")
    lines += ["  " + x for x in resolution_lines(rep)]
    gl = generalized_line(rep)
    if gl:
        lines.append("  " + gl)
    for h in rep.get("hard_pairs", []):
        if "verdict" in h:
            lines.append(f"  {h['pair'][0]} vs {h['pair'][1]}: {h['verdict']}")
    return "\n".join(lines)


def markdown(rep: dict) -> str:
    out = [f"# Calibration report — {rep['rig']} rig, preset `{rep['preset']}`", "",
           f"Data: `{rep['data']}` ({rep['samples']} samples, dt = {rep['dt']:g} s). "
           f"Base effects: {', '.join(rep['base_effects']) or '(none: ideal Coulomb brake)'}. "
           f"Candidates: {', '.join(rep['candidates'])}.", "",
           *([f"> {x.strip()}" for x in misfit_lines(rep)] + [""] if misfit_lines(rep) else []),
           "## Result", "",
           f"**Missing effects (in the order found): "
           f"{', '.join(rep['missing_effects']) or 'none'}**", "",
           f"Held-out NRMSE: {rep['gap_before']:.4f} before, {rep['gap_after']:.4f} after "
           f"(noise floor estimate {rep['noise_floor']:.4f}); held out: "
           f"{rep['heldout']['rule']} ({100 * rep['heldout']['fraction']:.0f} %).", ""]
    if rep["steps"]:
        out += ["| step | effect | NRMSE before | NRMSE after | dBIC | N_eff | parameter | t |",
                "|---|---|---|---|---|---|---|---|"]
        for i, s in enumerate(rep["steps"], 1):
            for k, v in s["significance"].items():
                name = f"{s['effect']} (removed)" if s.get("removed") else \
                    f"{s['effect']} (replaces {s['replaces']})" if s.get("replaces") else \
                    s["effect"]
                out.append(f"| {i} | {name} | {s['gap_before']:.4f} | "
                           f"{s['gap_after']:.4f} | {s['delta_bic']:.0f} | {s['n_eff']:.0f} | "
                           f"{k} = {v['value']:.4g} {UNITS.get(k, '')} | {v['t']:.1f} |")
        if rep.get("removed_effects"):
            out.append("")
            out.append("A *removed* step is backward elimination: an effect found earlier that "
                       "no longer passes the acceptance test once the later ones are in (its "
                       "dBIC is that of adding it back). A *replaces* step is a swap: an early "
                       "choice replaced on the final model by a contender that fits better "
                       "beside the later effects (its dBIC against the model without the "
                       "replaced one).")
        out.append("")
    if rep.get("at_resolution_limit"):
        out += ["## At the resolution limit", ""] + \
            [f"- {x}." for x in resolution_lines(rep)] + [""]
    out += ["## Fitted parameters", "", "| parameter | base fit | final fit | unit |",
            "|---|---|---|---|"]
    for k, v in rep["parameters"].items():
        b = rep["parameters_base"].get(k)
        out.append(f"| {k} | {'' if b is None else f'{b:.5g}'} | {v:.5g} | {UNITS.get(k, '')} |")
    out += ["", "## Where the base model disagrees", "",
            "| regime | time share | residual-energy share | excess | after: share |",
            "|---|---|---|---|---|"]
    for name, r in rep["regions"]["regions"].items():
        a = rep["regions_after"]["regions"][name]
        out.append(f"| {name} | {r['time_share']:.3f} | {r['energy_share']:.3f} | "
                   f"{r['excess']:.2f} | {a['energy_share']:.3f} |")
    g = rep["regions"]
    out += ["", f"Blamed regime (largest excess): **{g['blamed']}**. Residual lag-1 "
            f"autocorrelation {g['autocorr_lag1']:.3f}, integrated autocorrelation time "
            f"{g['tau_int_samples']:.1f} samples, correlation time {g['corr_time_s']:.4f} s.", "",
            "| input | peak cross-correlation with residual | lag [s] |", "|---|---|---|"]
    for k, v in g["cross_correlation"].items():
        out.append(f"| {k} | {v['peak']:.3f} | {v['lag_s']:.3f} |")
    c = rep["criteria"]
    out += ["", "## Candidates tried", "",
            f"A candidate is accepted when the held-out MSE falls by >= "
            f"{100 * c['heldout_margin']:.0f} %, dBIC < -{c['bic_threshold']:g} with the "
            f"effective sample size N_eff = N / tau_int, and its parameter is >= "
            f"{c['t_min']:g} standard errors from zero and above the data's resolution floor.",
            ""]
    for i, rnd in enumerate(rep["rounds"], 1):
        out += [f"Round {i}:", "", "| candidate | held-out NRMSE | MSE drop | dBIC | t | "
                "size / floor | accepted |", "|---|---|---|---|---|---|---|"]
        for t in rnd:
            sig = list(t["significance"].values())
            ts = ", ".join(f"{s['t']:.1f}" for s in sig)
            sz = ", ".join(f"{s['size']:.3g}/{s['floor']:.3g}" for s in sig)
            out.append(f"| {t['effect']} | {t['gap']:.4f} | {100 * t['heldout_mse_drop']:.1f} % "
                       f"| {t['delta_bic']:.0f} | {ts} | {sz} | "
                       f"{'yes' if t['accepted'] else 'no'} |")
        out.append("")
    if rep.get("placements"):
        out += ["## Placements tried", "", "| kind | effect | where | status |",
                "|---|---|---|---|"]
        for kind, rows in rep["placements"].items():
            for r in rows:
                out.append(f"| {kind} | {r['effect']} | {r['where']} | {r['status']} |")
        out.append("")
    gl = generalized_line(rep)
    if gl:
        out += ["## Generalised base forms", "", gl[0].upper() + gl[1:] + ".", ""]
    out += ["## Pairs that are hard to tell apart", ""]
    for h in rep["hard_pairs"]:
        v = f" — **{h['verdict']}**" if "verdict" in h else ""
        out.append(f"- **{h['pair'][0]} vs {h['pair'][1]}**{v}: {h['why']}.")
    out += ["", "Record with `hapticgym excitation` (reversals at several amplitudes, current "
            "steps up and down, a current triangle, a speed sweep, rests) so that every pair is "
            "separated. Slow (sine-like) reversals are dated by an encoder only to within their "
            "flat top; prefer crisp reversals.", "",
            "Plots: `fit_before_after.png` (measured vs simulated, before/after), "
            "`residual.png` (residual against time, blamed regime shaded).", ""]
    return "\n".join(out)


def plot(path_dir: Path, rep: dict, t, measured, before, after, blamed_mask) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ylabel = "tau_brake [N·m]" if rep["rig"] == "brake" else "theta [rad]"
    files = []
    fig, ax = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    ax[0].plot(t, measured, lw=0.8, label="measured")
    ax[0].plot(t, before, lw=0.8, label="simulated, base model")
    ax[0].set_ylabel(ylabel)
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].set_title(f"before: held-out NRMSE {rep['gap_before']:.4f}")
    ax[1].plot(t, measured, lw=0.8, label="measured")
    name = " + ".join(rep["missing_effects"]) or "no effect added"
    ax[1].plot(t, after, lw=0.8, label=f"simulated, + {name}")
    ax[1].set_ylabel(ylabel)
    ax[1].set_xlabel("t [s]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[1].set_title(f"after: held-out NRMSE {rep['gap_after']:.4f}")
    fig.tight_layout()
    files.append(_save(fig, path_dir / "fit_before_after.png"))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(11, 3.5))
    ax.plot(t, before - measured, lw=0.6, label="residual, base model")
    ax.plot(t, after - measured, lw=0.6, label="residual, final model")
    ylo, yhi = ax.get_ylim()
    ax.fill_between(t, ylo, yhi, where=blamed_mask, color="orange", alpha=0.25, lw=0,
                    label=f"blamed regime: {rep['regions']['blamed']}")
    ax.set_ylim(ylo, yhi)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("simulated - measured")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    files.append(_save(fig, path_dir / "residual.png"))
    plt.close(fig)
    return files


def _save(fig, path: Path) -> Path:
    tmp = path.with_name("." + path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, path)
    return path


def write(out_dir: str | Path, rep: dict, cal=None) -> list[Path]:
    """Write report.json, report.md and (with the :class:`Calibration` object) the PNGs."""
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    files = []
    if cal is not None:
        y, before, after = cal.predictions()
        blamed = cal.masks[rep["regions"]["blamed"]]
        files += plot(d, rep, cal.rec["t"], y, before, after, blamed)
    _atomic_write(d / "report.md", markdown(rep).encode())
    files.append(d / "report.md")
    _atomic_write(d / "report.json", json.dumps(_jsonable(rep), indent=2).encode())
    files.append(d / "report.json")
    return files
