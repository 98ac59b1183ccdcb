"""The Dahl brake replayed along a recorded motion, tick by tick (:meth:`Brake.prescribed_series`).

One loop in the order of the per-tick laws: :meth:`Brake._dahl` (behind a backlash dead band
:meth:`Brake._dahl_play` and :meth:`Brake._keep_strain`), then :meth:`Brake.hold` where the shaft
is stuck. The calibration replays a recording thousands of times, and the Dahl state cannot be
written over arrays (each tick's friction depends on the last), so the loop is compiled with
numba (a dependency; about ten times faster than interpreted, compiled once and cached) and
runs as plain Python where numba cannot be imported: the same code either way. The env's
per-tick path does not use it.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is optional: the same function runs interpreted without it
    from numba import njit as _njit
except ImportError:  # pragma: no cover - exercised where numba is not installed
    _njit = None


def _jit(fn):
    return _njit(cache=True, nogil=True)(fn) if _njit is not None else fn


HAS_NUMBA = _njit is not None


@_jit
def _unload_length(f, c, sig_c, a):
    """:meth:`Brake._dahl_unload_length` [rad] of a friction of magnitude ``f`` at capacity
    ``c`` with presliding stiffness ``sig_c``."""
    w0 = 1.0 + min(f, c) / c
    if a == 1.0:
        D = math.log(w0)
    else:
        D = (w0 ** (1.0 - a) - 1.0) / (1.0 - a)
    return D * c / sig_c


@_jit
def dahl_replay(th, cap, sig, stuck, held, arrived, a, half, backlash, keeps, kr, tol):
    """Friction [N·m] of a Dahl brake along ``th`` [rad] from the reset state at ``th[0]``.

    ``cap`` [N·m] and ``sig`` [N·m/rad] are each tick's capacity and presliding stiffness;
    ``a`` the Dahl exponent alpha; with ``backlash`` a dead band of half-width ``half`` [rad]
    (``keeps``: the rotor keeps ``kr`` of its strain inside it); where ``stuck[k]`` the tick
    ends with a hold of ``held[k]`` [N·m] (``arrived[k]``: the sign of the motion that
    arrived, ``tol`` [rad] the edge tolerance of :meth:`Brake.hold`). Arrays for the compiled
    function; interpreted, lists are faster (:func:`replay_inputs`)."""
    n = len(th)
    out = np.empty(n)
    f = 0.0
    tb = th[0]     # brake-rotor angle behind the dead band [rad]
    kept = -1.0    # strain a free rotor keeps (<0: none yet)
    for k in range(n):
        x = th[k]
        c = cap[k]
        step = True
        if backlash:  # Brake._dahl_play
            gap = x - tb
            d = 0.0
            if gap > half:
                d = gap - half
                kept = -1.0
            elif gap < -half:
                d = gap + half
                kept = -1.0
            elif f == 0.0:
                step = False
            elif not c > 0.0:
                f = 0.0
                step = False
            elif keeps:  # Brake._keep_strain
                step = False
                if kept < 0.0:
                    kept = kr * min(abs(f), c)
                if abs(f) <= kept:
                    f = c if f > c else (-c if f < -c else f)
                else:
                    s = -1.0 if f > 0.0 else 1.0
                    d = gap + s * half
                    free = _unload_length(abs(f), c, sig[k], a) - \
                        _unload_length(kept, c, sig[k], a)
                    if d * s >= free:
                        tb += s * free
                        f = -s * kept
                    else:
                        step = True
            else:
                s = -1.0 if f > 0.0 else 1.0
                d = gap + s * half
                if d * s > 0.0:
                    free = _unload_length(abs(f), c, sig[k], a)
                    if d * s >= free:
                        tb += s * free
                        f = 0.0
                        step = False
        else:  # the rotor is the shaft
            d = x - tb
            tb = x
        if step:  # Brake._dahl(d)
            if c <= 0.0:
                f = 0.0
            else:
                if d != 0.0:
                    s = 1.0 if d > 0 else -1.0
                    w0 = 1.0 - f * s / c
                    if w0 < 0.0:
                        w0 = 0.0
                    dd = sig[k] * abs(d) / c
                    if a == 1.0:
                        w = w0 * math.exp(-dd)
                    elif a > 1.0:
                        w = (w0 ** (1.0 - a) + (a - 1.0) * dd) ** (1.0 / (1.0 - a)) \
                            if w0 > 0 else 0.0
                    else:
                        base = w0 ** (1.0 - a) - (1.0 - a) * dd
                        w = base ** (1.0 / (1.0 - a)) if base > 0 else 0.0
                    f = s * c * (1.0 - w)
                if f > c:
                    f = c
                elif f < -c:
                    f = -c
            if backlash:
                tb += d
        if stuck[k]:  # Brake.hold, the push within the capacity
            fr = held[k]
            if backlash and fr != 0.0:
                gap = x - tb
                if arrived[k] * fr < 0.0:
                    fr = 0.0
                elif fr > 0.0:
                    if gap < half - tol - 1e-12:
                        fr = 0.0
                    else:
                        tb = x - half
                elif gap > -half + tol + 1e-12:
                    fr = 0.0
                else:
                    tb = x + half
            f = fr
        out[k] = f
    return out


def replay_inputs(*arrays):
    """The per-tick inputs of :func:`dahl_replay` as it runs fastest: float64 / bool arrays
    for the compiled function, lists for the interpreted one."""
    if HAS_NUMBA:
        return arrays
    return tuple(a.tolist() for a in arrays)
