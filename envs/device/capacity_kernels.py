"""Two per-tick brake laws replayed along a recording (:meth:`Brake.capacity_series`,
:meth:`Brake.prescribed_series`): the magnetic-hysteresis branch state and the Stribeck drag's
breakaway excess. Each is a loop in the order of the per-tick law (the branch state depends on
the last tick's; the excess is the same float expression as :meth:`Brake.stribeck_excess`), so
the replay gives the per-tick values bit for bit. Compiled with numba like
:mod:`.dahl_kernel`, the same code interpreted where numba cannot be imported. The env's
per-tick path does not use them.
"""

from __future__ import annotations

import math

import numpy as np

from .dahl_kernel import HAS_NUMBA, _jit


@_jit
def _branch_state(x, width, out):
    lam = 1.0
    prev = 0.0
    for j in range(len(x)):
        dx = x[j] - prev
        if dx != 0.0:
            s = 1.0 if dx > 0 else -1.0
            lam = s + (lam - s) * math.exp(-abs(dx) / width)
        out[j] = lam
        prev = x[j]
    return out


@_jit
def _stribeck(w, T, ws, out):
    for k in range(len(w)):
        r = w[k] / ws
        out[k] = T * math.exp(-(r * r))
    return out


def branch_state(x, width: float) -> np.ndarray:
    """Magnetic hysteresis branch state lambda (-1 falling ... +1 rising) after each tick, from
    the reset state (lambda = 1, x = 0), for flux fractions ``x`` (-) and the transition width
    ``width`` (-): ``lam' = s + (lam - s) exp(-|dx| / width)``, s the sign of the step dx
    (unchanged where dx = 0); as in :meth:`Brake.update_electrical`."""
    x = np.asarray(x, dtype=np.float64)
    if HAS_NUMBA:
        return _branch_state(x, float(width), np.empty(x.size))
    return np.asarray(_branch_state(x.tolist(), float(width), [0.0] * x.size))


def stribeck_excess(w, breakaway: float, speed: float) -> np.ndarray:
    """The Stribeck drag's breakaway excess [N·m] at shaft speeds ``w`` [rad/s]:
    ``breakaway * exp(-(w / speed)^2)``, as :meth:`Brake.stribeck_excess` per tick."""
    w = np.asarray(w, dtype=np.float64)
    if HAS_NUMBA:
        return _stribeck(w, float(breakaway), float(speed), np.empty(w.size))
    return np.asarray(_stribeck(w.tolist(), float(breakaway), float(speed), [0.0] * w.size))
