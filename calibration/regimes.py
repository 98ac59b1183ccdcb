"""Where do simulation and measurement disagree? Residuals split by regime.

Regimes (boolean masks over samples, from the recorded inputs only):

- ``reversal``: from 10 ms before to 30 ms after a velocity sign change
  (ASSUMPTION: 30 ms covers a Dahl transient of a few mrad at the reversal speeds of the rig);
- ``current_step``: within 0.3 s after a step of the current command larger than 5 % of its
  range (ASSUMPTION: a few coil time constants of the load-cell paper's 1/beta = 0.2 s is longer; 0.3 s
  still catches the start of the transient);
- ``high_speed``: |omega| above 50 % of the recording's 99th-percentile speed;
- ``rest``: |omega| below two encoder counts per 10 ms;
- ``current_rising`` / ``current_falling``: the current command's 50 ms slope above / below
  +-1 % of its range per 50 ms (ramps and steps).

For each regime: its share of the samples, its share of the residual energy, and their ratio
(the *excess*: > 1 means the residual concentrates there). The residual's autocorrelation
(integrated time, lag where it falls below 1/e) and its cross-correlation with the inputs (peak
and lag) complete the picture.
"""

from __future__ import annotations

import numpy as np

from .fit import tau_int

REGIMES = ("reversal", "current_step", "high_speed", "rest", "current_rising",
           "current_falling")


def _dilate(mask: np.ndarray, before: int, after: int) -> np.ndarray:
    idx = np.flatnonzero(mask)
    out = np.zeros(len(mask), bool)
    for i in idx:
        out[max(0, i - before): i + after + 1] = True
    return out


def regime_masks(omega: np.ndarray, i_cmd: np.ndarray, dt: float, q: float) -> dict:
    n = len(omega)
    w = omega
    thr_rest = 2 * q / 0.01
    moving = np.abs(w) > thr_rest
    sgn = np.sign(np.where(moving, w, 0.0))
    # reversal: sign change between consecutive moving samples
    nz = np.flatnonzero(sgn)
    rev = np.zeros(n, bool)
    if nz.size > 1:
        ch = nz[1:][sgn[nz[1:]] != sgn[nz[:-1]]]
        rev[ch] = True
    span = max(float(np.ptp(i_cmd)), 1e-12)
    step = np.zeros(n, bool)
    step[1:] = np.abs(np.diff(i_cmd)) > 0.05 * span
    k50 = max(1, round(0.05 / dt))
    slope = np.zeros(n)
    slope[k50:] = i_cmd[k50:] - i_cmd[:-k50]
    w99 = float(np.percentile(np.abs(w), 99)) or 1.0
    return {
        "reversal": _dilate(rev, int(0.01 / dt), int(0.03 / dt)),
        "current_step": _dilate(step, 0, int(0.3 / dt)),
        "high_speed": np.abs(w) > 0.5 * w99,
        "rest": ~moving,
        "current_rising": slope > 0.01 * span,
        "current_falling": slope < -0.01 * span,
    }


def xcorr_peak(r: np.ndarray, u: np.ndarray, max_lag: int) -> tuple[float, int]:
    """Peak normalised cross-correlation of residual r with input u and its lag [samples]
    (positive lag: the residual follows the input)."""
    r = r - r.mean()
    u = u - u.mean()
    den = np.sqrt((r @ r) * (u @ u))
    if den == 0:
        return 0.0, 0
    best, lag = 0.0, 0
    for L in range(-max_lag, max_lag + 1, max(1, max_lag // 50)):
        c = (r[L:] @ u[: len(u) - L]) if L >= 0 else (r[:L] @ u[-L:])
        if abs(c) > abs(best):
            best, lag = c, L
    return float(best / den), int(lag)


def analyse(residual: np.ndarray, masks: dict, inputs: dict, dt: float) -> dict:
    """Regime energy shares, residual autocorrelation and input cross-correlation."""
    e = residual ** 2
    tot = float(e.sum()) or 1e-300
    regions = {}
    for name, m in masks.items():
        frac = float(m.mean())
        share = float(e[m].sum() / tot)
        regions[name] = {"time_share": frac, "energy_share": share,
                         "excess": share / frac if frac > 0 else 0.0,
                         "rms": float(np.sqrt(e[m].mean())) if m.any() else 0.0}
    r = residual - residual.mean()
    ti = tau_int(r)
    ac1 = float((r[1:] @ r[:-1]) / (r @ r)) if np.any(r) else 0.0
    # lag where the autocorrelation falls below 1/e
    m = 1 << int(np.ceil(np.log2(2 * len(r))))
    f = np.fft.rfft(r, m)
    ac = np.fft.irfft(f * np.conj(f), m)[: len(r)]
    ac = ac / ac[0] if ac[0] > 0 else ac
    below = np.flatnonzero(ac < np.exp(-1))
    corr_time = float((below[0] if below.size else len(r)) * dt)
    max_lag = round(0.3 / dt)
    xc = {}
    for name, u in inputs.items():
        c, lag = xcorr_peak(residual, u, max_lag)
        xc[name] = {"peak": c, "lag_s": lag * dt}
    blamed = max(regions, key=lambda k: regions[k]["excess"] if regions[k]["time_share"] > 0.005
                 else 0.0)
    return {"regions": regions, "blamed": blamed, "autocorr_lag1": ac1,
            "tau_int_samples": ti, "corr_time_s": corr_time, "cross_correlation": xc}
