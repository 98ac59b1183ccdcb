"""Benchmark: a 20 s recording at 1 kHz calibrated end to end (target: <= 30 s on
2 CPU cores), through the CLI path (CSV on disk -> ``hapticgym calibrate``).

    .venv/bin/python benchmarks/bench_calibration.py [--rig brake|device] [--hidden EFFECT]
        [--workers 2] [--out results/bench_calibration]

The recording is simulated by the project's simulator (preset rossa_loadcell, base effects
torque_saturation + sensor_lowpass, one effect hidden) and written as CSV; the timing covers
loading, the base fit, every candidate of the library tried in turn (rounds until none passes),
the report and the plots.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", choices=("brake", "device"), default="brake")
    ap.add_argument("--hidden", default="dahl_hysteresis")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", default="results/bench_calibration")
    a = ap.parse_args(argv)
    from hapticgym.agents.cli import main as cli
    from hapticgym.calibration.confusion import make_case
    from hapticgym.calibration.data import write_csv

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    hidden = tuple(h for h in a.hidden.split(",") if h)
    rec, _, base, _, _ = make_case(a.rig, hidden, 0, a.duration, "rossa_loadcell")
    csv_path = out / f"{a.rig}.csv"
    write_csv(csv_path, rec)
    t0 = time.perf_counter()
    rc = cli(["calibrate", "--data", str(csv_path), "--rig", a.rig, "--preset", "rossa_loadcell",
              "--base-effects", ",".join(base), "--out", str(out / "report"),
              "--workers", str(a.workers)])
    dt = time.perf_counter() - t0
    print(f"bench_calibration: {a.rig} rig, {rec.n} samples ({rec.n * rec.dt:.1f} s at "
          f"{1 / rec.dt:.0f} Hz), hidden {'+'.join(hidden) or 'none'}, {a.workers} workers: "
          f"{dt:.1f} s wall (target 30 s: {'met' if dt <= 30.0 else 'NOT met'})")
    return rc


if __name__ == "__main__":
    sys.exit(main())
