"""Score the calibration workflow on the independent generators, recordings this project's
simulator did not produce: the brake rig (:mod:`hapticgym.calibration.independent_models`) and
the torque-driven device rig (:mod:`hapticgym.calibration.independent_device`). The runner uses
the workflow exactly as a user would (``from_arrays`` -> ``load_preset`` ->
``Calibration(...).run()``).

``python -m hapticgym.calibration.independent --rig brake|device --out results/independent
--seeds 3 --workers 2`` writes ``cases.csv`` (one row per case; resumable: finished cases are
skipped), ``cases/*.json`` (each case's drawn truth and the workflow's report: regions, candidate table) and
``independent.md`` (the confusion matrix, rows hidden, columns named). ``--diagnose
exact_angle,first_order_sensor,stiff_bristle`` swaps parts of the base model for the fitting
model's forms (same draws), to measure what each difference costs.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from hapticgym.envs.presets import load_preset

from . import independent_device as device_gen
from . import independent_models as brake_gen
from .confusion import correct, matrix_md
from .data import from_arrays
from .independent_models import DIAGNOSES, PRESET
from .separability import not_separable, verdict_table
from .workflow import Calibration, rig_hard_pairs

GENERATORS = {"brake": brake_gen, "device": device_gen}


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


def run_case(hidden, seed: int, duration: float = 20.0, preset_name: str = PRESET,
             out_dir: str | None = None, diagnose=(), rig: str = "brake") -> dict:
    """Generate one case and score it with the workflow, exactly as a user would."""
    t0 = time.perf_counter()
    gen = GENERATORS[rig]
    if rig == "brake":
        cols, v = gen.make_case(hidden, seed, duration, preset_name, diagnose)
    else:
        cols, v = gen.make_case(hidden, seed, duration, preset_name)
    rec = from_arrays(rig, f"<independent {rig} {'+'.join(hidden) or 'none'} seed {seed}>",
                      **cols)
    rep = Calibration(rec, load_preset(preset_name), base_effects=gen.BASE, workers=1,
                      progress=False).run()
    name = "+".join(hidden) or "none"
    row = {"rig": rig, "preset": preset_name, "hidden": name, "seed": seed,
           "named": "+".join(rep["missing_effects"]) or "none",
           "gap_before": rep["gap_before"], "gap_after": rep["gap_after"],
           "noise_floor": rep["noise_floor"], "T_ratio": v["T"] / load_preset(
               preset_name).brake.rated_torque, "cpr": v["cpr"], "fc": v["fc"],
           "noise_pct": 100 * v["noise"] / v["T"], "seconds": time.perf_counter() - t0,
           "not_separable": not_separable(rep["hard_pairs"])}
    if out_dir is not None:
        d = Path(out_dir) / "cases"
        d.mkdir(parents=True, exist_ok=True)
        keep = {k: rep[k] for k in ("missing_effects", "gap_before", "gap_after",
                                    "noise_floor", "parameters", "parameters_base", "steps",
                                    "rounds", "regions", "regions_after")}
        (d / f"{name}_s{seed}.json").write_text(json.dumps({"truth": v, "report": keep},
                                                           indent=1, default=_jsonable))
    return row


def cases(seeds: int, rig: str = "brake") -> list[tuple]:
    gen = GENERATORS[rig]
    hid = [()] + [(e,) for e in gen.EFFECTS] + list(gen.PAIRS)
    return [(h, s) for h in hid for s in range(seeds)]


FIELDS = ["rig", "preset", "hidden", "seed", "named", "gap_before", "gap_after", "noise_floor",
          "T_ratio", "cpr", "fc", "noise_pct", "seconds", "not_separable"]


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as fh:
        rows = [dict(r) for r in csv.DictReader(fh)]
    for r in rows:
        for k in ("gap_before", "gap_after", "noise_floor", "T_ratio", "fc", "noise_pct",
                  "seconds"):
            r[k] = float(r[k])
        r["seed"] = int(r["seed"])
        r["cpr"] = int(r["cpr"])
    return rows


def summary_md(rows: list[dict], cmd: str, rig: str = "brake") -> str:
    gen = GENERATORS[rig]
    order = ["none"] + list(gen.EFFECTS) + ["+".join(p) for p in gen.PAIRS]
    rows = sorted(rows, key=lambda r: (order.index(r["hidden"]) if r["hidden"] in order
                                       else 99, r["seed"]))
    single = [r for r in rows if r["hidden"] in gen.EFFECTS]
    none = [r for r in rows if r["hidden"] == "none"]
    pairs = [r for r in rows if "+" in r["hidden"]]
    hid = [r for r in rows if r["hidden"] != "none"]

    def pct(rs):
        return f"{sum(map(correct, rs))}/{len(rs)}"

    table = verdict_table(rows, rig_hard_pairs(rig), rig)

    md = [f"# Calibration workflow on independently generated {rig}-rig recordings", "",
          f"`{cmd}`", "",
          f"Generator: `{gen.__name__}` (own physics, own excitation; see its docstring). "
          "Workflow: `Calibration(rec, load_preset('" + PRESET + "'), base_effects="
          + str(gen.BASE) + ", workers=1).run()`.", "",
          matrix_md(rows, rig), "",
          f"single effect named correctly: {pct(single)}; nothing hidden -> none: "
          f"{pct(none)}; pairs both found: {pct(pairs)}; gap halved: "
          f"{sum(r['gap_after'] <= 0.5 * r['gap_before'] for r in hid)}/{len(hid)}; "
          f"median gap after / noise floor: "
          f"{np.median([r['gap_after'] / r['noise_floor'] for r in rows]):.2f}; "
          f"{np.mean([r['seconds'] for r in rows]):.0f} s per case (one process each).", "",
          *([("Pairs hard to tell apart: in how many of these recordings the report says "
              '"separable here".'), "", table, ""] if table else []),
          "| hidden | seed | named | gap before | gap after | noise floor | T/T_preset | CPR | "
          "fc [Hz] | noise % | s |", "|---" * 11 + "|"]
    for r in rows:
        md.append(f"| {r['hidden']} | {r['seed']} | {r['named']} | {r['gap_before']:.3f} | "
                  f"{r['gap_after']:.3f} | {r['noise_floor']:.3f} | {r['T_ratio']:.2f} | "
                  f"{r['cpr']} | {r['fc']:.0f} | {r['noise_pct']:.2f} | {r['seconds']:.0f} |")
    return "\n".join(md) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hapticgym.calibration.independent",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--rig", choices=tuple(GENERATORS), default="brake")
    ap.add_argument("--out", default=None, help="default results/independent (brake rig), "
                    "results/independent_device (device rig)")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--workers", type=int, default=2, help="cases run in parallel processes")
    ap.add_argument("--only", default=None, help="comma list of hidden sets (e.g. none,backlash)")
    ap.add_argument("--exact-angle", action="store_true", help="same as --diagnose exact_angle")
    ap.add_argument("--diagnose", default="",
                    help="comma list of base-model swaps (same draws): "
                    + "; ".join(f"{k}: {d}" for k, d in DIAGNOSES.items()))
    a = ap.parse_args(argv)
    diagnose = tuple(x for x in a.diagnose.split(",") if x)
    if a.exact_angle and "exact_angle" not in diagnose:
        diagnose += ("exact_angle",)
    bad = [x for x in diagnose if x not in DIAGNOSES]
    if bad:
        print(f"--diagnose: unknown {', '.join(bad)}; known: {', '.join(DIAGNOSES)}",
              file=sys.stderr)
        return 2
    if diagnose and a.rig != "brake":
        print("--diagnose: only for --rig brake", file=sys.stderr)
        return 2
    if a.out is None:
        a.out = "results/independent" + ("" if a.rig == "brake" else f"_{a.rig}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "cases.csv"
    done = read_rows(path)
    key = {(r["hidden"], r["seed"]) for r in done}
    todo = [(h, s) for h, s in cases(a.seeds, a.rig) if ("+".join(h) or "none", s) not in key]
    if a.only:
        keep = set(a.only.split(","))
        todo = [(h, s) for h, s in todo if ("+".join(h) or "none") in keep]
    new = not path.exists()
    fields = FIELDS
    if not new:  # a file written before a column was added keeps its own columns
        with open(path) as fh:
            fields = next(csv.reader(fh), FIELDS)
    with open(path, "a", newline="") as fh, ProcessPoolExecutor(max(1, a.workers)) as ex:
        wr = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        if new:
            wr.writeheader()
        futs = {ex.submit(run_case, h, s, a.duration, PRESET, str(out), diagnose, a.rig): (h, s)
                for h, s in todo}
        for k, f in enumerate(as_completed(futs), 1):
            row = f.result()
            wr.writerow(row)
            fh.flush()
            done.append(row)
            print(f"[{k}/{len(todo)}] {row['hidden']} seed {row['seed']}: named {row['named']} "
                  f"({row['seconds']:.0f} s)", file=sys.stderr, flush=True)
    rows = [r for r in done if r["seed"] < a.seeds and r["rig"] == a.rig]
    cmd = (f"python -m hapticgym.calibration.independent --rig {a.rig} --out {a.out} "
           f"--seeds {a.seeds} "
           f"--duration {a.duration:g} --workers {a.workers}"
           + (f" --diagnose {','.join(diagnose)}" if diagnose else ""))
    md = summary_md(rows, cmd, a.rig)
    (out / "independent.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
