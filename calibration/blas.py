"""One BLAS thread while the workflow runs.

The fits are many small, tall problems (a Jacobian of ~15 000 x 8: its SVD, products and
dot products of residuals), run in two processes at once. A multi-threaded OpenBLAS gains
nothing on them and, with a thread per core in every process, its threads wait for cores:
on a 2-core machine a 20 s recording took 3x as long with OpenBLAS's default threads as with
one (``benchmarks/bench_calibration.py``, docs/calibration.md "Timing").

:func:`single_thread` sets every loaded OpenBLAS (numpy's and scipy's wheels each bring one)
to one thread through its own ``set_num_threads`` and restores the count afterwards. Where no
OpenBLAS is found (another BLAS, another platform) it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import os

# (get, set) symbol pairs: the scipy-openblas wheels (64-bit and 32-bit integer builds), then
# a plain OpenBLAS
_SYMBOLS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
            ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
            ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
            ("openblas_get_num_threads", "openblas_set_num_threads"))


def _openblas() -> list[tuple]:
    """(get, set) functions of every OpenBLAS mapped into this process (Linux: from
    /proc/self/maps; elsewhere none)."""
    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({f for f in (ln.split()[-1] for ln in fh if ".so" in ln)
                            if "openblas" in os.path.basename(f).lower()})
    except OSError:
        return []
    out = []
    for path in paths:
        if not os.path.exists(path):
            continue
        try:
            lib = ctypes.CDLL(path)  # already loaded: the same library
        except OSError:
            continue
        for get, set_ in _SYMBOLS:
            if hasattr(lib, get) and hasattr(lib, set_):
                g, s = getattr(lib, get), getattr(lib, set_)
                g.restype, s.argtypes = ctypes.c_int, [ctypes.c_int]
                out.append((g, s))
                break
    return out


@contextlib.contextmanager
def single_thread():
    """Run the body with one OpenBLAS thread (processes forked inside inherit it)."""
    libs = _openblas()
    before = [g() for g, _ in libs]
    for _, s in libs:
        s(1)
    try:
        yield
    finally:
        for (_, s), n in zip(libs, before):
            s(n)
