"""Can *this* recording tell the hard pairs apart? Which separating segments it contains.

Every pair of effects the workflow finds hard to tell apart (``workflow.HARD_PAIRS``) is
separated by a kind of excitation segment (docs/calibration.md, "Effects that are hard to tell
apart"). This module looks for those segments in the recording's inputs alone — the
de-quantized angle's velocity, the encoder quantum and the current command — and says per pair
"separable here" or "not separable: record X". A user with a poor excitation is then told what
to add instead of getting a confident name.

The thresholds are ASSUMPTIONS on what counts as a segment, in the data's own units:

- a *rest* is a run of at least 50 ms with |omega| below two counts per 10 ms; *zero current*
  is a command below 2 % of the recording's largest;
- a *reversal* is a sign change of the velocity between moving samples; its *amplitude* is the
  angle travelled between it and the previous reversal; *several amplitudes* means at least two
  reversals in each of two amplitude groups a factor 3 apart; *small* means 2 encoder counts up
  to 20 counts or 15 mrad, whichever is larger (within a dead band's size on a fine encoder);
- a *slow reversal at low current* (device rig) turns at a mean speed below 0.3 rad/s over
  +-50 ms with a current below 40 % of the largest;
- a *current step* is a change of the command of more than 5 % of its range in one sample;
  *several sizes* means steps up and down whose sizes span a factor 1.5;
- a reversal at *steady current* has no current change above 1 % of the range per 50 ms from
  50 ms before to 100 ms after it, at a current above 5 % of the largest;
- a *held level* is a current command constant (within 1 % of the range) for at least 1 s
  after a step of more than 5 % of the range, above 10 % of the largest; hysteresis and a lag
  are told apart by two levels reached from below and two from above (a lag has settled on
  them, a hysteresis branch stays);
- a *slow current triangle* is a monotone rising and a monotone falling ramp, each at least
  0.5 s long and over at least 30 % of the current range;
- a *speed sweep* has moving speeds whose 90th percentile is at least 4 times the 10th.
"""

from __future__ import annotations

import numpy as np

MIN_REST = 0.05  # [s] shortest rest that counts
# [rad] a reversal this small is within the size of a rig's dead band (the calibration's
# generators draw 2-25 mrad): on a fine encoder, where 20 counts are a fraction of a mrad, a
# small reversal is one of 2 counts up to this
SMALL_REVERSAL = 0.015
# [s] a held current level: five times the slowest coil lag (0.2 s, Load-cell paper beta = 5)
MIN_HOLD = 1.0


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the True runs of a boolean mask."""
    m = np.concatenate([[False], mask, [False]])
    d = np.flatnonzero(np.diff(m.astype(int)))
    return list(zip(d[::2], d[1::2]))


def segments(theta: np.ndarray, omega: np.ndarray, i_cmd: np.ndarray, dt: float,
             q: float) -> dict:
    """What the recording contains: counts and sizes of the separating segments."""
    n = len(omega)
    imax = float(np.max(np.abs(i_cmd))) or 1e-12
    span = float(np.ptp(i_cmd)) or 1e-12
    rest = np.abs(omega) <= 2 * q / 0.01
    rest_runs = [(a, b) for a, b in _runs(rest) if (b - a) * dt >= MIN_REST]
    zero_i = np.abs(i_cmd) <= 0.02 * imax
    zero_rest = sum(int(np.sum(zero_i[a:b])) for a, b in rest_runs) * dt
    moving = ~rest
    sgn = np.sign(np.where(moving, omega, 0.0))
    nz = np.flatnonzero(sgn)
    rev = nz[1:][sgn[nz[1:]] != sgn[nz[:-1]]] if nz.size > 1 else np.array([], int)
    amps = np.abs(np.diff(theta[np.concatenate([[nz[0]] if nz.size else [], rev]).astype(int)]))
    amps = amps[amps > 0]
    small = int(np.sum((amps >= 2 * q) & (amps <= max(20 * q, SMALL_REVERSAL))))
    srt = np.sort(amps)
    # two reversals in each of two groups a factor 3 apart: the second largest amplitude at
    # least 3 times the second smallest
    several_amps = bool(srt.size >= 4 and srt[-2] >= 3 * srt[1])
    k50 = max(1, round(0.05 / dt))
    slow_low = 0
    for r in rev:
        a, b = max(0, r - k50), min(n, r + k50)
        if np.mean(np.abs(omega[a:b])) < 0.3 and np.mean(np.abs(i_cmd[a:b])) < 0.4 * imax:
            slow_low += 1
    # reversals at a steady, non-zero current (no ramp or step within +-50 ms)
    slope50 = np.zeros(n)
    slope50[k50:] = np.abs(i_cmd[k50:] - i_cmd[:-k50])
    steady_rev = 0
    for r in rev:
        a, b = max(0, r - k50), min(n, r + 2 * k50)
        if np.max(slope50[a:b]) <= 0.01 * span and np.mean(np.abs(i_cmd[a:b])) > 0.05 * imax:
            steady_rev += 1
    di = np.diff(i_cmd)
    steps = np.flatnonzero(np.abs(di) > 0.05 * span)
    up = di[steps][di[steps] > 0]
    down = -di[steps][di[steps] < 0]
    sizes = np.abs(di[steps])
    several_sizes = bool(up.size and down.size and sizes.max() >= 1.5 * sizes.min())
    at_rest = int(np.sum(rest[steps])) if steps.size else 0
    in_motion = int(np.sum(~rest[steps])) if steps.size else 0
    step_speeds = np.abs(omega[steps[~rest[steps]]]) if steps.size else np.array([])
    speeds_vary = bool(step_speeds.size >= 2 and step_speeds.max() >= 2 * step_speeds.min())
    # slow current ramps: monotone runs of the 50 ms slope, excluding the steps themselves
    slope = np.zeros(n)
    slope[k50:] = i_cmd[k50:] - i_cmd[:-k50]
    ramp_ok = {}
    for s, name in ((1, "rising"), (-1, "falling")):
        m = s * slope > 0.002 * span
        best = 0.0
        for a, b in _runs(m):
            if (b - a) * dt >= 0.5:
                seg = i_cmd[max(a - k50, 0):b]
                if np.sum(np.abs(np.diff(seg)) > 0.05 * span) == 0:
                    best = max(best, float(np.ptp(seg)) / span)
        ramp_ok[name] = best >= 0.3
    # current levels held >= MIN_HOLD, reached by a step up or by a step down: a lag has
    # settled on them, a hysteresis branch has not (rate independent)
    held = {1: 0, -1: 0}
    for a, b in _runs(np.abs(np.diff(i_cmd)) <= 0.01 * span):
        if (b - a) * dt >= MIN_HOLD and a > 0 and abs(i_cmd[a]) > 0.1 * imax:
            jump = i_cmd[a] - i_cmd[a - 1]  # the step into the level
            if abs(jump) > 0.05 * span:
                held[1 if jump > 0 else -1] += 1
    w = np.abs(omega[moving])
    sweep = float(np.percentile(w, 90) / max(np.percentile(w, 10), 1e-12)) if w.size > 10 \
        else 0.0
    both_dirs = bool(np.mean(omega[moving] > 0) > 0.1 and np.mean(omega[moving] < 0) > 0.1) \
        if w.size else False
    return {"zero_current_rest_s": zero_rest, "reversals": int(rev.size),
            "both_directions": both_dirs, "several_amplitudes": several_amps,
            "small_reversals": small, "slow_low_current_reversals": slow_low,
            "current_steps": int(steps.size), "steps_up_and_down_several_sizes": several_sizes,
            "steps_at_rest": at_rest, "steps_in_motion": in_motion,
            "reversals_at_steady_current": steady_rev, "steps_at_several_speeds": speeds_vary,
            "slow_current_triangle": bool(ramp_ok["rising"] and ramp_ok["falling"]),
            "held_levels_from_below": held[1], "held_levels_from_above": held[-1],
            "speed_ratio_p90_p10": sweep}


def _separates(key: frozenset, seg: dict, rig: str) -> bool:
    """Whether the segments ``seg`` (:func:`segments`) hold what separates the pair ``key``."""
    if key == {"coulomb_drag", "sensor_offset"}:
        return (seg["both_directions"] and seg["reversals"] >= 2) or \
            seg["zero_current_rest_s"] >= 0.2
    if key == {"coulomb_drag", "dahl_hysteresis"}:
        return seg["several_amplitudes"]
    if key == {"dahl_hysteresis", "backlash"}:  # the device rig's inverse dynamics smooths
        # over 20 ms: there the band shows where the shaft crosses it slowly at low current
        if rig == "device":
            return seg["slow_low_current_reversals"] >= 3
        return seg["small_reversals"] >= 3
    if key == {"electrical_lag", "transport_delay"}:
        return seg["steps_up_and_down_several_sizes"]
    if key == {"electrical_lag", "dahl_hysteresis"}:
        return seg["current_steps"] >= 2 and (seg["steps_at_rest"] >= 1
                                              or seg["steps_at_several_speeds"])
    if key == {"magnetic_hysteresis", "electrical_lag"}:
        return seg["slow_current_triangle"] or (seg["held_levels_from_below"] >= 2
                                                and seg["held_levels_from_above"] >= 2)
    if key == {"viscous_damping", "coulomb_drag"}:
        return seg["speed_ratio_p90_p10"] >= 4.0
    if key in ({"transport_delay", "torque_sensor_delay"}, {"backlash", "encoder_backlash"}):
        return seg["reversals_at_steady_current"] >= 3
    if key == {"encoder_delay", "torque_sensor_delay"}:
        return seg["steps_in_motion"] >= 2
    return False


# what a recording must contain to separate each hard pair (:func:`_separates` tests it)
_REQUIRED = {
    frozenset(("coulomb_drag", "sensor_offset")):
        "motion in both directions with reversals, or rests at zero current",
    frozenset(("coulomb_drag", "dahl_hysteresis")):
        "reversals at several amplitudes (a factor 3 apart)",
    frozenset(("dahl_hysteresis", "backlash")):
        "small reversals (2 encoder counts up to 20 counts or 15 mrad)",
    frozenset(("electrical_lag", "transport_delay")): "current steps up and down of several sizes",
    frozenset(("electrical_lag", "dahl_hysteresis")): "current steps at several speeds and at rest",
    frozenset(("magnetic_hysteresis", "electrical_lag")):
        "a slow current triangle (rising and falling ramps of >= 0.5 s), or current levels "
        "held >= 1 s, two reached from below and two from above",
    frozenset(("viscous_damping", "coulomb_drag")):
        "a speed sweep (sliding speeds over a factor 4 or more)",
    frozenset(("transport_delay", "torque_sensor_delay")):
        "reversals at a steady, non-zero brake current",
    frozenset(("backlash", "encoder_backlash")): "reversals at a steady, non-zero brake current",
    frozenset(("encoder_delay", "torque_sensor_delay")): "current steps while the shaft moves",
}
_REQUIRED_DEVICE = {frozenset(("dahl_hysteresis", "backlash")):
                    "slow reversals (< 0.3 rad/s) at low brake current"}


def requirement(a: str, b: str, rig: str) -> str:
    """What a recording must contain to separate effects ``a`` and ``b`` on ``rig``."""
    key = frozenset((a, b))
    if rig == "device" and key in _REQUIRED_DEVICE:
        return _REQUIRED_DEVICE[key]
    return _REQUIRED.get(key, "(no separating segment known)")


def verdicts(seg: dict, pairs, rig: str) -> list[dict]:
    """Per hard pair: ``separable`` (bool) and ``verdict`` ("separable here" or
    "not separable: record ...")."""
    out = []
    for a, b, why in pairs:
        ok = bool(_separates(frozenset((a, b)), seg, rig))
        out.append({"pair": [a, b], "why": why, "separable": ok,
                    "verdict": "separable here" if ok
                    else f"not separable: record {requirement(a, b, rig)}"})
    return out


def not_separable(hard_pairs: list[dict]) -> str:
    """A report's pairs its recording cannot separate, as one field of a matrix row:
    ``a~b;c~d`` ("" when every pair is separable)."""
    return ";".join(f"{h['pair'][0]}~{h['pair'][1]}" for h in hard_pairs if not h["separable"])


def verdict_table(rows: list[dict], pairs, rig: str) -> str:
    """Markdown: per hard pair, in how many of the matrix's recordings (``rows``, each with
    its :func:`not_separable` field) the pair is separable, and what the others lack."""
    rows = [r for r in rows if "not_separable" in r]
    if not rows:
        return ""
    out = ["| pair | separable in | the others lack |", "|---|---|---|"]
    for a, b, _ in pairs:
        miss = sum(f"{a}~{b}" in r["not_separable"].split(";") for r in rows)
        out.append(f"| {a} vs {b} | {len(rows) - miss}/{len(rows)} | "
                   f"{requirement(a, b, rig) if miss else '—'} |")
    return "\n".join(out)
