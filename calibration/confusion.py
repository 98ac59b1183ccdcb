"""Proof of the workflow: hide effects from the base model in simulated recordings and count
what the workflow names (confusion matrix hidden effect x named effect).

``python -m hapticgym.calibration.confusion --out results/confusion [--seeds 5] [--duration 20]
[--rig brake|device|both] [--workers 2]`` writes ``confusion.json``, ``confusion.md`` (the
matrix as a Markdown table, rows: hidden, columns: first named effect or ``none``) and
``cases.csv`` (one row per case, resumable: finished cases are read back and skipped).

Cases: every library effect hidden alone, nothing hidden, and pairs hidden together, over
``--seeds`` seeds; each seed draws the hidden effect's size, the base model's parameters
(torque level, quasi-static curve shape, sensor bandwidth, noise) and the excitation's jitter.
The hidden effects' *forms* also differ from the fitting model where the simulator allows it:
Dahl's shape parameter alpha is drawn in [0.6, 1.6] (the fit uses alpha = 1), the magnetic
hysteresis transition width in [0.05, 0.25] (the fit uses the preset's), half of the coil lags
carry an eddy-current flux lag of 0.2-0.8 of the coil's time constant, and the data are
generated with 4 substeps per sample (the fit uses 1). Sizes are ASSUMPTIONS chosen to be
visible above the drawn noise (gap before >= ~2x the noise floor), e.g. a drag of 3-10 % of the
rated torque, a backlash of 2-6 mrad (at least 6 encoder counts), a delay of 5-30 ms.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from hapticgym.envs.presets import DevicePreset, load_preset
from tqdm import tqdm

from .draws import log_uniform
from .excitation import (
    simulate_brake_measurement,
    simulate_device_measurement,
    simulate_torque_driven_measurement,
)
from .separability import not_separable, verdict_table
from .workflow import GENERALIZED, LIBRARY, UNOBSERVABLE, Calibration, rig_hard_pairs

BRAKE_BASE = ("torque_saturation", "sensor_lowpass")
DEVICE_BASE = ("torque_saturation",)
PAIRS = (("coulomb_drag", "dahl_hysteresis"), ("electrical_lag", "sensor_offset"),
         ("viscous_damping", "backlash"), ("magnetic_hysteresis", "transport_delay"))
# Case seed = seed * SEED_STRIDE + the character-code sum of the hidden names: a prime (the
# 1000th) above any hidden set's sum (< 4000), so successive seeds never share a case seed.
SEED_STRIDE = 7919


def case_values(preset: DevicePreset, hidden, rng: np.random.Generator, rig: str) -> dict:
    """Drawn parameter values of the generator (true model) for one case."""
    T = preset.brake.rated_torque * rng.uniform(0.8, 1.2)
    shape = [(1.0, 0.0, 0.0), (0.3, 1.2, -0.5), (0.6, 0.6, -0.2)][int(rng.integers(3))]
    q = preset.sensors.quantum
    v = {"brake.rated_torque": T, "brake.qs_a1": shape[0], "brake.qs_a2": shape[1],
         "sensors.torque_sensor_bandwidth": log_uniform(rng, 80.0, 300.0),
         "brake.coil_time_constant": 0.0, "brake.drag_torque": 0.0,
         "mechanics.viscous_damping": 0.0, "brake.backlash": 0.0, "brake.transport_delay": 0.0,
         "sensors.torque_sensor_offset": 0.0, "brake.magnetic_hysteresis_width": 0.0,
         "brake.eddy_ratio": 0.0}
    v["brake.dahl_stiffness"] = preset.brake.dahl_stiffness
    extra: dict = {}
    for h in hidden:
        if h == "coulomb_drag":
            v["brake.drag_torque"] = T * rng.uniform(0.03, 0.1)
        elif h == "viscous_damping":
            v["mechanics.viscous_damping"] = T / 15.0 * rng.uniform(0.08, 0.2)
        elif h == "dahl_hysteresis":
            v["brake.dahl_stiffness"] = T / log_uniform(rng, 0.004, 0.015)
            extra["dahl_alpha"] = float(rng.uniform(0.6, 1.6))
        elif h == "electrical_lag":
            v["brake.coil_time_constant"] = log_uniform(rng, 0.01, 0.08)
            # an eddy-current flux lag behind the coil in half of the cases (ASSUMPTION: up
            # to 0.8 of the coil's time constant; the fit's shape reaches 1)
            v["brake.eddy_ratio"] = float(rng.uniform(0.2, 0.8)) if rng.random() < 0.5 else 0.0
        elif h == "magnetic_hysteresis":
            v["brake.magnetic_hysteresis_width"] = rng.uniform(0.05, 0.1)
            extra["magnetic_hysteresis_current_width"] = float(rng.uniform(0.05, 0.25))
        elif h == "backlash":
            v["brake.backlash"] = max(6 * q, 2e-3) * rng.uniform(1.0, 3.0)
        elif h == "transport_delay":
            v["brake.transport_delay"] = int(rng.integers(5, 31)) * preset.dt
        elif h == "sensor_offset":
            v["sensors.torque_sensor_offset"] = T * rng.uniform(0.02, 0.06) * rng.choice([-1, 1])
        elif h == "torque_sensor_delay":  # ASSUMPTION: a few ms of converter/bus latency
            v["sensors.torque_sensor_delay"] = int(rng.integers(3, 16)) * preset.dt
        elif h == "encoder_delay":
            v["sensors.encoder_delay"] = int(rng.integers(3, 16)) * preset.dt
        elif h == "encoder_backlash":
            v["sensors.encoder_backlash"] = max(6 * q, 2e-3) * rng.uniform(1.0, 3.0)
        elif h == "coil_saturation":  # a base form the fitting cubic cannot follow
            # (ASSUMPTION: a flux flat from a third of the rated current on; below k ~ 4 the
            # cubic's free coefficients absorb it to within the noise)
            v["brake.coil_saturation"] = float(rng.uniform(6.0, 9.0))
        elif h == "drag_stribeck":  # a breakaway drag the constant drag cannot follow
            # (ASSUMPTION: a breakaway 1.5-3 times the Coulomb drag, decaying over 0.4-1.2
            # rad/s, within the excitation's constant speeds of 0.3-2 rad/s)
            v["brake.drag_breakaway"] = v["brake.drag_torque"] * rng.uniform(1.5, 3.0) \
                if v["brake.drag_torque"] > 0 else T * rng.uniform(0.05, 0.1)
            v["brake.drag_stribeck_speed"] = float(rng.uniform(0.4, 1.2))
        elif h == "external_torque_offset":
            v["sensors.user_torque_offset"] = T * rng.uniform(0.02, 0.06) * rng.choice([-1, 1])
    if rig == "device":  # a heavier drag on the device rig: the angle integrates the torques
        v["mechanics.viscous_damping"] *= 3.0
    v["_extra"] = extra
    return v


def make_case(rig: str, hidden, seed: int, duration: float, preset_name: str | None = None,
              excitation: str = "shipped"):
    """(recording, generator preset, base effects, true values) of one simulated case.
    ``excitation``: ``shipped`` (the project's excitation for the rig) or, on the device rig,
    ``torque`` (a torque-driven rig: chirp to 15 Hz, pushes, random steps, free motion,
    :func:`~.excitation.simulate_torque_driven_measurement`)."""
    if excitation not in ("shipped", "torque") or (excitation == "torque" and rig != "device"):
        raise ValueError(f"make_case: excitation {excitation!r} on the {rig} rig; known: "
                         "shipped, torque (device rig)")
    rng = np.random.default_rng(seed * SEED_STRIDE + sum(map(ord, "|".join(hidden))))
    name = preset_name or ("rossa_loadcell" if seed % 2 == 0 else "dills_particle")
    preset = load_preset(name)
    # ASSUMPTION: the rig logs at 1 kHz whatever the device's own control rate
    preset = dataclasses.replace(preset, control_rate=1000.0, substeps=2)
    vals = case_values(preset, hidden, rng, rig)
    extra = vals.pop("_extra")
    gen = dataclasses.replace(preset, brake=dataclasses.replace(preset.brake, **extra))
    noise = preset.brake.rated_torque * float(rng.uniform(0.005, 0.015))
    if rig == "brake":
        base = BRAKE_BASE
        rec = simulate_brake_measurement(gen, base + tuple(hidden), vals, duration=duration,
                                         seed=seed, noise=noise)
    else:
        base = DEVICE_BASE
        sim = simulate_torque_driven_measurement if excitation == "torque" \
            else simulate_device_measurement
        rec = sim(gen, base + tuple(hidden), vals, duration=duration, seed=seed)
    return rec, preset, base, vals, gen


def oracle_gap(cal: Calibration, gen: DevicePreset, effects, vals: dict) -> float:
    """Held-out NRMSE of the *true* model through the fitting path (same inputs, same
    dequantised angle, one step per sample): the floor a perfect fit reaches on this recording,
    noise plus what encoder quantisation and sampling leave."""
    m = type(cal.model)(gen, cal.rec)
    r = m.simulate(effects, vals) - m.measured
    return float(np.sqrt(np.mean(r[cal.ho] ** 2)) / cal.norm_ho)


def run_case(rig: str, hidden, seed: int, duration: float, workers: int = 1,
             preset_name: str | None = None, excitation: str = "shipped") -> dict:
    t0 = time.perf_counter()
    rec, preset, base, vals, gen = make_case(rig, hidden, seed, duration, preset_name,
                                             excitation)
    cal = Calibration(rec, preset, base_effects=base, workers=workers, progress=False)
    rep = cal.run()
    floor = oracle_gap(cal, gen, tuple(base) + tuple(hidden), vals)
    return {"rig": rig, "preset": preset.name, "hidden": "+".join(hidden) or "none",
            "seed": seed, "named": "+".join(rep["missing_effects"]) or "none",
            "gap_before": rep["gap_before"], "gap_after": rep["gap_after"],
            "noise_floor": rep["noise_floor"], "oracle_gap": floor,
            "seconds": time.perf_counter() - t0, "not_separable": not_separable(rep["hard_pairs"])}


def cases(rig: str, seeds: int) -> list[tuple]:
    lib = [e for e in LIBRARY if e not in UNOBSERVABLE[rig]]
    hidden = [()] + [(e,) for e in lib] + [p for p in PAIRS
                                            if not set(p) & UNOBSERVABLE[rig]]
    return [(rig, h, s) for h in hidden for s in range(seeds)]


def correct(row: dict) -> bool:
    """Right answer: the named set equals the hidden set (order free)."""
    return set(row["named"].split("+")) == set(row["hidden"].split("+"))


def matrix_md(rows: list[dict], rig: str) -> str:
    rows = [r for r in rows if r["rig"] == rig]
    hid = list(dict.fromkeys(r["hidden"] for r in rows))
    named_cols = ["none"] + [e for e in LIBRARY + ("sensor_lowpass",) + GENERALIZED
                             if any(e in r["named"].split("+") for r in rows)]
    head = "| hidden \\ named | " + " | ".join(named_cols) + " | correct |"
    out = [f"{rig} rig ({len(rows)} cases):", "", head,
           "|---" * (len(named_cols) + 2) + "|"]
    for h in hid:
        rs = [r for r in rows if r["hidden"] == h]
        cnt = []
        for c in named_cols:
            if c == "none":
                k = sum(r["named"] == "none" for r in rs)
            else:
                k = sum(c in r["named"].split("+") for r in rs)
            cnt.append(str(k) if k else "·")
        ok = sum(correct(r) for r in rs)
        out.append(f"| {h} | " + " | ".join(cnt) + f" | {ok}/{len(rs)} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hapticgym.calibration.confusion",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/confusion")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--device-seeds", type=int, default=None,
                    help="seeds on the device rig (default: --seeds)")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rig", choices=("brake", "device", "both"), default="both")
    ap.add_argument("--workers", type=int, default=2, help="cases run in parallel processes")
    ap.add_argument("--excitation", choices=("shipped", "torque"), default="shipped",
                    help="device rig: the shipped excitation, or a torque-driven rig (chirp to "
                         "15 Hz, pushes, random steps, free motion)")
    ap.add_argument("--summarize-only", action="store_true",
                    help="no new cases: tabulate those in cases.csv")
    a = ap.parse_args(argv)
    if a.excitation == "torque" and a.rig != "device":
        ap.error("--excitation torque: device rig only (add --rig device)")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "cases.csv"
    done: list[dict] = []
    if path.exists():
        with open(path) as fh:
            done = [dict(r) for r in csv.DictReader(fh)]
        for r in done:
            for k in ("gap_before", "gap_after", "noise_floor", "oracle_gap", "seconds"):
                r[k] = float(r[k]) if r.get(k) not in (None, "") else float("nan")
            r["seed"] = int(r["seed"])
    key = {(r["rig"], r["hidden"], r["seed"]) for r in done}
    rigs = ("brake", "device") if a.rig == "both" else (a.rig,)
    nseeds = {"brake": a.seeds, "device": a.device_seeds or a.seeds}
    todo = [c for rg in rigs for c in cases(rg, nseeds[rg])
            if (c[0], "+".join(c[1]) or "none", c[2]) not in key and not a.summarize_only]
    fields = ["rig", "preset", "hidden", "seed", "named", "gap_before", "gap_after",
              "noise_floor", "oracle_gap", "seconds", "not_separable"]
    new = not path.exists()
    if not new:  # a file written before a column was added keeps its own columns
        with open(path) as fh:
            fields = next(csv.reader(fh), fields)
    with open(path, "a", newline="") as fh, ProcessPoolExecutor(max(1, a.workers)) as ex:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        if new:
            w.writeheader()
        futs = [ex.submit(run_case, rg, h, s, a.duration, 1, None, a.excitation)
                for rg, h, s in todo]
        for f in tqdm(futs, desc="confusion", file=sys.stderr):
            row = f.result()
            w.writerow(row)
            fh.flush()
            done.append(row)
    rows = [r for r in done if r["rig"] in rigs and r["seed"] < nseeds[r["rig"]]]
    summary = {}
    for rg in rigs:
        rs = [r for r in rows if r["rig"] == rg]
        single = [r for r in rs if "+" not in r["hidden"] and r["hidden"] != "none"]
        none = [r for r in rs if r["hidden"] == "none"]
        pairs = [r for r in rs if "+" in r["hidden"]]
        summary[rg] = {
            "cases": len(rs),
            "single_correct": sum(map(correct, single)) / max(len(single), 1),
            "none_correct": sum(map(correct, none)) / max(len(none), 1),
            "pairs_correct": sum(map(correct, pairs)) / max(len(pairs), 1),
            "gap_halved": float(np.mean([r["gap_after"] <= 0.5 * r["gap_before"]
                                         for r in rs if r["hidden"] != "none"] or [0])),
            "gap_after_over_floor_median": float(np.median(
                [r["gap_after"] / r["noise_floor"] for r in rs])),
            "gap_after_over_oracle_median": float(np.nanmedian(
                [r["gap_after"] / r["oracle_gap"] for r in rs] or [np.nan])),
            "seconds_mean": float(np.mean([r["seconds"] for r in rs])),
        }
    md = ["# Calibration confusion matrix", "",
          f"`python -m hapticgym.calibration.confusion --out {a.out} --seeds {a.seeds} "
          f"--duration {a.duration:g} --rig {a.rig}"
          + (f" --device-seeds {a.device_seeds}" if a.device_seeds else "")
          + (f" --excitation {a.excitation}" if a.excitation != "shipped" else "") + "`", ""]
    for rg in rigs:
        s = summary[rg]
        md += [matrix_md(rows, rg), "",
               f"single effect named correctly: {100 * s['single_correct']:.0f} %; nothing "
               f"hidden -> none: {100 * s['none_correct']:.0f} %; pairs both found: "
               f"{100 * s['pairs_correct']:.0f} %; gap halved: {100 * s['gap_halved']:.0f} %; "
               f"median gap after / noise floor: {s['gap_after_over_floor_median']:.2f}, "
               f"/ true-model gap: {s['gap_after_over_oracle_median']:.2f}; "
               f"{s['seconds_mean']:.1f} s per case (1 process each, {a.workers} in "
               "parallel).", ""]
        table = verdict_table([r for r in rows if r["rig"] == rg], rig_hard_pairs(rg), rg)
        if table:
            md += ["Pairs hard to tell apart: in how many of these recordings the report "
                   "says \"separable here\".", "", table, ""]
    (out / "confusion.md").write_text("\n".join(md))
    (out / "confusion.json").write_text(json.dumps({"summary": summary, "cases": rows},
                                                   indent=2))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
