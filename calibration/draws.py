"""Random draws shared by the calibration's case generators."""

from __future__ import annotations

import math

import numpy as np


def log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A draw from ``[lo, hi]`` uniform in ``log`` (both > 0): as likely in [1, 2] as in
    [10, 20]."""
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
