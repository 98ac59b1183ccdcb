"""``hapticgym cam-curve``: Ge et al.'s force–angle curve and the servo step responses.

Writes to ``--out``: ``force_angle.csv`` and ``force_angle.png`` (quasi-static short-end force
vs cam angle from the pymunk cam–forearm geometry, with the paper's measured points), and
``step_response.png`` (1 rad step of the single position loop and of the dual loop, angle and
motor current), plus ``summary.json`` with the measured numbers beside the paper's.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from hapticgym.envs.cam_forearm import CamForearmEnv
from hapticgym.envs.errors import UsageError
from hapticgym.envs.trace import write_csv
from hapticgym.envs.wrappers import servo_step_response

from .atomic import atomic_write_text

PAPER_POINTS = ((59.4, 11.57, "inner"), (60.1, 11.86, "outer"), (90.7, 32.37, "front"))


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("cam-curve", help="force-angle curve and servo step responses (Ge et al.)",
                       description=__doc__)
    p.add_argument("--out", default="results/cam_curve", help="output folder (default %(default)s)")
    p.add_argument("--scale-mm", type=float, default=None,
                   help="geometry scale [mm/unit] (default: the preset's, 0 = tangent blend)")
    p.add_argument("--stiffness", type=float, default=None,
                   help="tissue stiffness k [N/mm] (default E·A/L = 10.9; the paper prints 11.2)")
    p.add_argument("--step", type=float, default=1.0,
                   help="step amplitude [rad] (default %(default)s, Ge et al. §2.3)")
    p.add_argument("--duration", type=float, default=3.0, help="step test length [s]")
    return p


def compute(scale_mm=None, stiffness=None, step=1.0, duration=3.0) -> dict:
    """All numbers of the command (also used by the tests)."""
    cam = {}
    if scale_mm is not None:
        cam["scale_mm"] = scale_mm
    if stiffness is not None:
        cam["stiffness_override"] = stiffness * 1e3
    env = CamForearmEnv(cam=cam)
    g = env.device.geom
    alpha_deg = np.round(np.arange(0.0, 150.0 + 1e-9, 0.1), 1)
    al = np.radians(alpha_deg)
    depth = np.array([g.depth(a) for a in al])
    fn = g.k * depth
    force = fn * math.sqrt(1.0 + g.mu ** 2)
    i_peak = int(np.argmax(force))
    at = {f"{d:g}": float(np.interp(d, alpha_deg, force)) for d, _, _ in PAPER_POINTS}
    first = float(alpha_deg[np.nonzero(force > 0)[0][0]])
    load = env.cam_params.nominal_load_torque
    steps = {}
    for mode in ("position", "dual"):
        e = CamForearmEnv(cam=cam, contact=False, load_torque=load, duration=duration)
        steps[mode] = servo_step_response(e, step, mode=mode)
    return {"alpha_deg": alpha_deg, "depth_mm": depth, "normal_force": fn, "force": force,
            "first_contact_deg": first, "peak_force": float(force[i_peak]),
            "peak_angle_deg": float(alpha_deg[i_peak]), "force_at": at,
            "scale_mm_per_unit": env.cam_params.scale, "k_N_per_mm": g.k,
            "tip_mm": g.tip_mm, "base_mm": g.r_base, "steps": steps, "step": step,
            "k_theta_60": g.stiffness_at(math.radians(60.0)),
            "k_theta_90": g.stiffness_at(math.radians(90.0))}


def run(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.scale_mm is not None and not 0 <= args.scale_mm <= 100:
        raise UsageError(f"--scale-mm: must be in [0, 100] mm/unit, got {args.scale_mm:g}")
    if args.stiffness is not None and not 0 < args.stiffness <= 1e6:
        raise UsageError(f"--stiffness: must be in (0, 1e6] N/mm, got {args.stiffness:g}")
    if not 0 < args.step <= 1.6:
        raise UsageError(f"--step: must be in (0, 1.6] rad, got {args.step:g}")
    if not 0.5 <= args.duration <= 60:
        raise UsageError(f"--duration: must be in [0.5, 60] s, got {args.duration:g}")
    r = compute(args.scale_mm, args.stiffness, args.step, args.duration)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "force_angle.csv", {"alpha_deg": r["alpha_deg"], "depth_mm": r["depth_mm"],
                                        "normal_force_N": r["normal_force"],
                                        "force_N": r["force"]})
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(r["alpha_deg"], r["force"], label="simulated (pymunk geometry, eq. 2-4)")
    for d, f, side in PAPER_POINTS:
        ax.plot(d, f, "o", color="C3")
        ax.annotate(f"paper {side} {f:g} N", (d, f), textcoords="offset points", xytext=(4, 4),
                    fontsize=8)
    ax.axvline(38.0, color="grey", ls=":", lw=1)
    ax.set(xlabel="cam angle α [deg]", ylabel="feedback force F [N]",
           title=f"ge_cam short end: k = {r['k_N_per_mm']:.2f} N/mm, "
                 f"scale {r['scale_mm_per_unit']:.3f} mm/unit")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "force_angle.png", dpi=120)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    for mode, label in (("position", "single loop (position PID)"),
                        ("dual", "dual loop (PID + current PI)")):
        s = r["steps"][mode]
        a1.plot(s["t"], s["theta"], label=f"{label}: OS {s['overshoot_pct']:.1f} %, "
                                          f"ts {s['settling_s']:.2f} s")
        a2.plot(s["t"], s["current"], label=f"{label}: peak {s['peak_current']:.2f} A")
    a1.axhline(r["step"], color="grey", ls=":", lw=1)
    a1.set(ylabel="angle [rad]", title=f"{r['step']:g} rad step, nominal load 0.15 N·cm")
    a2.set(xlabel="time [s]", ylabel="motor current [A]")
    a1.legend(fontsize=8)
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "step_response.png", dpi=120)
    plt.close(fig)

    summary = {k: r[k] for k in ("first_contact_deg", "peak_force", "peak_angle_deg", "force_at",
                                 "scale_mm_per_unit", "k_N_per_mm", "tip_mm", "base_mm",
                                 "k_theta_60", "k_theta_90")}
    summary["steps"] = {m: {k: v for k, v in s.items() if not isinstance(v, np.ndarray)}
                        for m, s in r["steps"].items()}
    summary["paper"] = {"first_contact_deg": 38.0, "force_at": {"59.4": 11.57, "60.1": 11.86,
                                                                "90.7": 32.37},
                        "single_loop": "overshoot < 6.3 %, settling within 2 s",
                        "dual_loop": "settling within 0.5 s, negligible overshoot"}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2))

    print(f"hapticgym cam-curve — ge_cam, scale {r['scale_mm_per_unit']:.4f} mm/unit, "
          f"k = {r['k_N_per_mm']:.3f} N/mm, base {r['base_mm']:.2f} mm, tip {r['tip_mm']:.2f} mm")
    print(f"{'quantity':<36}{'simulated':>12}{'paper':>12}")
    print(f"{'first contact [deg]':<36}{r['first_contact_deg']:>12.1f}{38.0:>12.1f}")
    for d, f, side in PAPER_POINTS:
        print(f"{f'force at {d:g} deg ({side}) [N]':<36}{r['force_at'][f'{d:g}']:>12.2f}{f:>12.2f}")
    print(f"{'peak force [N] at [deg]':<36}{r['peak_force']:>7.2f} @ {r['peak_angle_deg']:.1f}"
          f"{'32.37 @ 90.7':>14}")
    for mode, paper in (("position", "< 6.3 %, < 2 s"), ("dual", "~0 %, < 0.5 s")):
        s = r["steps"][mode]
        print(f"{f'{mode} loop: overshoot, settling':<36}{s['overshoot_pct']:>6.2f} %, "
              f"{s['settling_s']:.3f} s   {paper}")
        print(f"{f'{mode} loop: peak current [A]':<36}{s['peak_current']:>12.3f}")
    print(f"wrote {out}/force_angle.csv, force_angle.png, step_response.png, summary.json")
    return 0
