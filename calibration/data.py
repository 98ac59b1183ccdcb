"""Recordings for the calibration workflow: the CSV formats, loading and validation.

CSV format (stable): a header row, then one row per sample, columns in SI units, rows in
increasing time, a constant sample period (jitter up to 10 % of the median period accepted);
extra columns are ignored, column order is free.

Brake rig (``--rig brake``; prescribed motion, Dills et al. Fig. 3 and 12):

======================  =======  =============================================================
column                  unit     meaning
======================  =======  =============================================================
``t``                   s        sample time
``theta``               rad      output-shaft angle, as measured (encoder)
``brake_current_cmd``   A        coil current command sent to the brake amplifier
``tau_brake``           N·m      measured brake torque
======================  =======  =============================================================

Device rig (``--rig device``; the device driven by a known external torque, Dills et al. Fig. 8):

======================  =======  =============================================================
``t``                   s        sample time
``tau_ext``             N·m      external torque applied at the handle
``motor_cmd``           N·m      motor torque command (output shaft)
``brake_current_cmd``   A        coil current command sent to the brake amplifier
``theta``               rad      output-shaft angle, as measured (encoder)
======================  =======  =============================================================

Sign conventions: ``tau_brake`` is the brake's friction torque as measured on its housing/drum,
positive when it resists positive rotation (the torque on the shaft is ``-tau_brake``); this is
``Brake.friction`` of the simulator. ``tau_ext`` and ``motor_cmd`` are torques on the shaft,
positive towards +theta.

Errors (missing column, unparsable value, NaN/inf, non-increasing time, uneven sampling, too
few samples, not a CSV) raise :class:`ConfigError` with one line naming the row or column.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from hapticgym.envs.validation import ConfigError

COLUMNS: dict[str, tuple[str, ...]] = {
    "brake": ("t", "theta", "brake_current_cmd", "tau_brake"),
    "device": ("t", "tau_ext", "motor_cmd", "brake_current_cmd", "theta"),
}
MIN_SAMPLES = 500  # ASSUMPTION: 0.5 s at 1 kHz; fewer cannot hold a held-out segment


@dataclass
class Recording:
    """One validated recording: ``columns[name]`` float arrays of equal length, period dt [s]."""

    rig: str
    columns: dict[str, np.ndarray]
    dt: float
    source: str = ""

    @property
    def n(self) -> int:
        return len(self.columns["t"])

    def __getitem__(self, key: str) -> np.ndarray:
        return self.columns[key]


def from_arrays(rig: str, source: str = "<arrays>", **cols) -> Recording:
    """Validate arrays (same checks as the CSV loader) into a :class:`Recording`."""
    if rig not in COLUMNS:
        raise ConfigError(f"rig {rig!r}: unknown; allowed: brake, device")
    missing = [c for c in COLUMNS[rig] if c not in cols]
    if missing:
        raise ConfigError(f"{source}: missing column {missing[0]!r} (rig {rig} needs "
                          + ", ".join(COLUMNS[rig]) + ")")
    arrays = {c: np.asarray(cols[c], dtype=float) for c in COLUMNS[rig]}
    n = len(arrays["t"])
    for c, a in arrays.items():
        if a.ndim != 1 or len(a) != n:
            raise ConfigError(f"{source}: column {c!r}: length {len(a)} differs from t ({n})")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ConfigError(f"{source}: row {bad[0] + 2}: column {c!r} is NaN or infinite")
    return _finish(rig, arrays, source)


def _finish(rig: str, arrays: dict[str, np.ndarray], source: str) -> Recording:
    t = arrays["t"]
    n = len(t)
    if n < MIN_SAMPLES:
        raise ConfigError(f"{source}: too few samples: {n} (need at least {MIN_SAMPLES})")
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        raise ConfigError(f"{source}: row {bad[0] + 3}: time t does not increase "
                          f"({t[bad[0]]:g} -> {t[bad[0] + 1]:g})")
    dt = float(np.median(d))
    off = np.flatnonzero(np.abs(d - dt) > 0.1 * dt)
    if off.size:
        raise ConfigError(f"{source}: row {off[0] + 3}: uneven sampling (step {d[off[0]]:g} s, "
                          f"median {dt:g} s; resample to a constant period)")
    if np.any(arrays["brake_current_cmd"] < 0):
        r = int(np.flatnonzero(arrays["brake_current_cmd"] < 0)[0])
        raise ConfigError(f"{source}: row {r + 2}: column 'brake_current_cmd' is negative "
                          f"({arrays['brake_current_cmd'][r]:g} A; a brake coil current is >= 0)")
    return Recording(rig, arrays, dt, source)


def load_csv(path: str | Path, rig: str) -> Recording:
    """Read and validate a recording CSV (format in the module docstring)."""
    if rig not in COLUMNS:
        raise ConfigError(f"rig {rig!r}: unknown; allowed: brake, device")
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        if isinstance(exc, UnicodeDecodeError):
            raise ConfigError(f"{path}: not a CSV (not a text file)") from None
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise ConfigError(f"{path}: empty file, expected a CSV with a header row")
    header = [h.strip() for h in next(csv.reader([lines[0]]))]
    if len(header) < 2:
        raise ConfigError(f"{path}: not a CSV: header row has no commas ({lines[0][:40]!r})")
    need = COLUMNS[rig]
    missing = [c for c in need if c not in header]
    if missing:
        raise ConfigError(f"{path}: missing column {missing[0]!r} (rig {rig} needs "
                          + ", ".join(need) + "; header has " + ", ".join(header[:8]) + ")")
    idx = {c: header.index(c) for c in need}
    rows = [r for r in csv.reader(lines[1:])]
    out = {c: np.empty(len(rows)) for c in need}
    k = 0
    for lineno, row in enumerate(rows, start=2):
        if not row or all(not x.strip() for x in row):
            continue
        if len(row) != len(header):
            raise ConfigError(f"{path}: row {lineno}: {len(row)} fields, header has "
                              f"{len(header)}")
        for c, j in idx.items():
            s = row[j].strip()
            try:
                v = float(s)
            except ValueError:
                raise ConfigError(f"{path}: row {lineno}: column {c!r}: not a number "
                                  f"({s[:20]!r})") from None
            if not np.isfinite(v):
                raise ConfigError(f"{path}: row {lineno}: column {c!r} is NaN or infinite")
            out[c][k] = v
        k += 1
    arrays = {c: a[:k] for c, a in out.items()}
    return _finish(rig, arrays, str(path))


def write_csv(path: str | Path, rec: Recording, extra: dict[str, np.ndarray] | None = None) -> None:
    """Write a recording in the CSV format (atomically: temp file, then rename)."""
    path = Path(path)
    cols = dict(rec.columns)
    if extra:
        cols.update(extra)
    names = list(cols)
    data = np.column_stack([cols[c] for c in names])
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.9g")
    tmp.replace(path)
