"""``hapticgym calibrate``: find where the simulator and a recording disagree, name the missing
physical effect(s), add them, and show the held-out gap shrink.

The recording is a CSV (format: :mod:`hapticgym.calibration.data`): brake rig
``t, theta, brake_current_cmd, tau_brake``; device rig
``t, tau_ext, motor_cmd, brake_current_cmd, theta``. Writes ``DIR/report.json``,
``DIR/report.md``, ``DIR/fit_before_after.png`` and ``DIR/residual.png``; prints a summary.
"""

from __future__ import annotations

import argparse

from hapticgym.envs.errors import UsageError
from hapticgym.envs.presets import load_preset


def _names(text: str | None):
    if text is None:
        return None
    return [n.strip() for n in text.split(",") if n.strip()]


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("calibrate", help="name the physical effects a recording shows that the "
                       "model lacks", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="recording CSV")
    p.add_argument("--rig", required=True, choices=("brake", "device"),
                   help="brake: prescribed-motion brake rig; device: device driven by a known "
                   "external torque")
    p.add_argument("--preset", required=True, help="device preset name or YAML path")
    p.add_argument("--base-effects", default=None,
                   help="comma-separated effects of the starting model (default: the preset's "
                   "own set; '' for none = ideal Coulomb brake)")
    p.add_argument("--candidates", default=None,
                   help="comma-separated candidate effects (default: the library coulomb_drag, "
                   "viscous_damping, dahl_hysteresis, electrical_lag, magnetic_hysteresis, "
                   "backlash, transport_delay, sensor_offset; sensor_lowpass also allowed)")
    p.add_argument("--out", default="results/calibration", help="output folder "
                   "(default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="selects the held-out blocks")
    p.add_argument("--workers", type=int, default=2, help="processes for the candidate fits "
                   "(default %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--write-preset", default=None, metavar="FILE.yaml",
                   help="also write the calibrated device preset (the base preset with the "
                   "fitted parameters and effects), loadable as --preset FILE.yaml")
    return p


def run(args) -> int:
    # the workflow's fits import scipy.optimize (~0.3 s): only when calibrating
    from hapticgym.calibration import report
    from hapticgym.calibration.data import load_csv
    from hapticgym.calibration.workflow import Calibration

    if args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    if args.write_preset is not None and not args.write_preset.endswith((".yaml", ".yml")):
        raise UsageError(f"--write-preset {args.write_preset}: the file name must end in .yaml "
                         "or .yml")
    preset = load_preset(args.preset)
    rec = load_csv(args.data, args.rig)
    cal = Calibration(rec, preset, base_effects=_names(args.base_effects),
                      candidates=_names(args.candidates), seed=args.seed,
                      workers=args.workers, progress=not args.no_progress)
    rep = cal.run()
    report.write(args.out, rep, cal)
    print(report.summary(rep))
    if args.write_preset is not None:
        from hapticgym.calibration.preset_out import calibrated_preset, rig_only_forms, write_preset

        write_preset(args.write_preset, cal, rep, args.preset)
        print(f"  wrote the calibrated preset {args.write_preset} (use --preset "
              f"{args.write_preset})")
        forms = rig_only_forms(calibrated_preset(cal))
        if forms:
            print(f"  note: the preset holds {', '.join(forms)}, a form the brake rig's "
                  "prescribed motion models and the envs refuse; set it to its default (0 / 1) "
                  "to simulate the device")
    print(f"  wrote {args.out}/report.json, report.md, fit_before_after.png, residual.png "
          f"({rep['seconds']:.1f} s, {rep['simulations']} simulations)")
    return 0
