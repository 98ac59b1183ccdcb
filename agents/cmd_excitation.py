"""``hapticgym excitation``: write a brake-rig excitation CSV (prescribed angle and coil current
command) that makes every named effect identifiable — reversals at several amplitudes, current
steps up and down, a current triangle, a speed sweep and rests (see
:mod:`hapticgym.calibration.excitation`). Play ``theta`` with the rig's drive motor and
``brake_current_cmd`` on the brake amplifier, record ``tau_brake``, then run ``hapticgym
calibrate``. With ``--simulate`` the file also holds the simulator's measurement of it
(``tau_brake``, encoder-quantised ``theta``), optionally with ``--effects`` switched on.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from hapticgym.calibration.data import Recording, write_csv
from hapticgym.calibration.excitation import brake_excitation, simulate_brake_measurement
from hapticgym.envs.effects import check_effects
from hapticgym.envs.errors import UsageError
from hapticgym.envs.presets import load_preset


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("excitation", help="write a brake-rig excitation CSV (optionally with a "
                       "simulated measurement)", description=__doc__)
    p.add_argument("--preset", default="rossa_loadcell",
                   help="device preset: rated current and rate (default %(default)s)")
    p.add_argument("--duration", type=float, default=20.0, help="seconds (default %(default)s)")
    p.add_argument("--max-speed", type=float, default=15.0,
                   help="speed-sweep peak [rad/s] (default %(default)s)")
    p.add_argument("--simulate", action="store_true",
                   help="add the simulated measurement (tau_brake)")
    p.add_argument("--effects", default=None,
                   help="effects of the simulated brake (default: the preset's own set)")
    p.add_argument("--noise", type=float, default=None,
                   help="torque-sensor noise std [N·m] (default: the preset's, or 1 %% of rated)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/excitation.csv", help="CSV path "
                   "(default %(default)s)")
    return p


def run(args) -> int:
    if not 4.0 <= args.duration <= 3600.0:
        raise UsageError(f"--duration: must be in [4, 3600] s, got {args.duration:g}")
    if not 0.0 < args.max_speed <= 1e4:
        raise UsageError(f"--max-speed: must be in (0, 1e4] rad/s, got {args.max_speed:g}")
    if args.noise is not None and not 0.0 <= args.noise < 10.0:
        raise UsageError(f"--noise: must be in [0, 10) N·m, got {args.noise:g}")
    preset = load_preset(args.preset)
    exc = brake_excitation(args.duration, preset.control_rate, preset.brake.rated_current,
                           args.max_speed, seed=args.seed)
    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise UsageError(f"--out: expected a .csv path, got {out}")
    out.parent.mkdir(parents=True, exist_ok=True)
    if args.simulate:
        effects = (check_effects(args.effects, "--effects") if args.effects is not None
                   else preset.effects)
        rec = simulate_brake_measurement(preset, effects, {}, seed=args.seed, noise=args.noise,
                                         excitation=exc)
    else:
        t, theta, i_cmd = exc
        rec = Recording("brake", {"t": t, "theta": theta, "brake_current_cmd": i_cmd}, t[1] - t[0])
    write_csv(out, rec)
    n = len(rec["t"])
    print(f"wrote {out}: {n} samples at {preset.control_rate:g} Hz "
          f"({n / preset.control_rate:.1f} s), max current {np.max(rec['brake_current_cmd']):.3g} A"
          + (", with simulated tau_brake" if args.simulate else ""))
    return 0
