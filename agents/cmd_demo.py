"""``hapticgym demo``: the default device presses into and releases a virtual wall."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from hapticgym.envs.errors import UsageError
from hapticgym.envs.interaction import make_interaction
from hapticgym.envs.presets import load_preset
from hapticgym.envs.trace import TraceRecorder, plot_trace, write_csv


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("demo", help="short wall press-and-release on the default device",
                       description=__doc__)
    p.add_argument("--preset", default="rossa_loadcell", help="device preset (default %(default)s)")
    p.add_argument("--stiffness", type=float, default=0.4,
                   help="wall stiffness [N·m/rad] (default %(default)s, Load-cell paper Fig. 6)")
    p.add_argument("--ratio", type=float, default=0.7,
                   help="brake share c of the constant-ratio partitioner (default %(default)s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/demo", help="output folder (default %(default)s)")
    return p


def run(args) -> int:
    if not 0.0 <= args.ratio <= 1.0:
        raise UsageError(f"--ratio: must be in [0, 1], got {args.ratio:g}")
    if not args.stiffness > 0:
        raise UsageError(f"--stiffness: must be > 0 N·m/rad, got {args.stiffness:g}")
    preset = load_preset(args.preset)
    it = make_interaction(preset, {"kind": "wall", "stiffness": args.stiffness, "position": 0.1},
                          {"protocol": "press_hold_release"})
    it.reset(np.random.default_rng(args.seed))
    rec = TraceRecorder()
    c = args.ratio
    while not it.done:
        tau_d = it.tau_d
        w = it.device.sensors.velocity
        if tau_d * w < 0.0:  # dissipative (P = -tau_d * w > 0): brake takes c |tau_d|
            brake, motor = c * abs(tau_d), (1.0 - c) * tau_d
        else:
            brake, motor = 0.0, tau_d
        it.tick(brake, motor)
        rec.record(it, brake, motor, tau_d)
    d = rec.arrays()
    contact = d["tau_d"] != 0
    tau_r = d["tau_brake"] + d["tau_motor"]
    err = np.sqrt(np.mean((tau_r - d["tau_d"])[contact] ** 2)) / max(
        np.sqrt(np.mean(d["tau_d"][contact] ** 2)), 1e-12)
    ab, am = np.abs(d["tau_brake"][contact]).sum(), np.abs(d["tau_motor"][contact]).sum()
    share = ab / max(ab + am, 1e-12)
    arm = preset.moment_arm
    out = Path(args.out)
    write_csv(out / "trace.csv", d)
    plot_trace(out / "trace.png", d, f"{preset.name}: wall K = {args.stiffness:g} N·m/rad, "
               f"constant ratio c = {c:g}")
    print(f"hapticgym demo — preset {preset.name}, wall K = {args.stiffness:g} N·m/rad, "
          f"constant-ratio partitioner c = {c:g}, seed {args.seed}")
    print(f"{'quantity':<34}{'value':>12}")
    print(f"{'max rendered torque [N·m]':<34}{np.max(np.abs(tau_r)):>12.4f}")
    print(f"{'max force at handle radius [N]':<34}{np.max(np.abs(tau_r)) / arm:>12.3f}")
    print(f"{'rendering error (RMS, rel.)':<34}{err:>12.3f}")
    print(f"{'brake share of |torque|':<34}{share:>12.3f}")
    print(f"{'motor share of |torque|':<34}{1 - share:>12.3f}")
    print(f"wrote {out / 'trace.csv'} and {out / 'trace.png'}")
    return 0
