"""Domain randomization over the device: a perturbed copy of the preset per episode.

``HybridEnv(device_randomization={...})`` redraws, at every reset, the physical device the
episode runs on: each factor below is drawn log-uniform in its range and multiplies the
preset's parameters. The controller-facing preset (``env.unwrapped.preset``: observation
bounds, reward scales, the baselines' and wrappers' device model) stays the nominal one; the
drawn device (``env.unwrapped.device_preset``) drives the physics and the action-to-command map
(an action is a fraction of the *physical* device's rating, so on a 20 % weaker brake the same
action gives 20 % less torque). The draws come from their own stream, spawned from the env's
seeded generator (:func:`hapticgym.envs.streams.spawn_stream`): they draw nothing from the
scenario stream, so users and stiffness stay those of the same seed without randomization.

:func:`heldout_factors` draws devices with every factor *outside* its training range, for
scoring a randomized agent on devices it has not seen (``hapticgym.agents.heldout``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .errors import ConfigError

# factor -> the (part, field) pairs it multiplies
FACTORS: dict[str, tuple[tuple[str, str], ...]] = {
    "brake_torque": (("brake", "rated_torque"),),
    "coil_time_constant": (("brake", "coil_time_constant"),),
    "inertia": (("mechanics", "inertia"),),
    "sensor_noise": (("sensors", "torque_sensor_noise"), ("sensors", "user_torque_noise")),
    "hand_impedance": (("hand", "grip_stiffness"), ("hand", "grip_damping"),
                       ("hand", "arm_stiffness"), ("hand", "arm_damping")),
}
# Default ranges (the robustness study: brake torque and coil time constant ±20 %, rotor inertia ±20 %, sensor
# noise x0.5-2). ASSUMPTION: hand impedance x0.8-1.25, the spread of the users' own hand scale
# (envs/users.py, van Beek et al. 2015 ranges), applied on top of it.
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "brake_torque": (0.8, 1.2),
    "coil_time_constant": (0.8, 1.2),
    "inertia": (0.8, 1.2),
    "sensor_noise": (0.5, 2.0),
    "hand_impedance": (0.8, 1.25),
}


def parse_randomization(value: Any, where: str = "device_randomization"
                        ) -> dict[str, tuple[float, float]] | None:
    """None/False: off; True: the default ranges; a mapping factor -> [lo, hi] (0 < lo <= hi)
    over the defaults (``{factor: null}`` switches one off)."""
    if value is None or value is False:
        return None
    if value is True:
        return dict(DEFAULT_RANGES)
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected true, false or a mapping factor -> [lo, hi], got "
                          f"{value!r}")
    out = dict(DEFAULT_RANGES)
    for k, v in value.items():
        if k not in FACTORS:
            raise ConfigError(f"{where}: unknown factor {k!r}; allowed: {', '.join(FACTORS)}")
        if v is None:
            out.pop(k)
            continue
        ok = (not isinstance(v, (str, bytes)) and hasattr(v, "__len__") and len(v) == 2
              and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v))
        if not ok or not (math.isfinite(v[0]) and math.isfinite(v[1]) and 0 < v[0] <= v[1]):
            raise ConfigError(f"{where}: {k}: expected [lo, hi] factors with 0 < lo <= hi, "
                              f"got {v!r}")
        out[k] = (float(v[0]), float(v[1]))
    return out


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return lo if lo == hi else math.exp(rng.uniform(math.log(lo), math.log(hi)))


def draw_factors(rng: np.random.Generator, ranges: Mapping[str, tuple[float, float]]
                 ) -> dict[str, float]:
    """One factor per randomized quantity, log-uniform in its range (fixed key order)."""
    return {k: _log_uniform(rng, *ranges[k]) for k in FACTORS if k in ranges}


def heldout_factors(rng: np.random.Generator, ranges: Mapping[str, tuple[float, float]],
                    band: float = 0.5) -> dict[str, float]:
    """Factors with *every* one outside its training range: below lo or above hi (side drawn
    at random), log-uniform in a band of ``band`` x the range's log-width beyond that end
    (ASSUMPTION: half the range's width, far enough to be unseen, near enough to be the same
    kind of device). A range of zero width gets a band of log(1.1)."""
    out = {}
    for k in FACTORS:
        if k not in ranges:
            continue
        lo, hi = ranges[k]
        w = band * (math.log(hi / lo) if hi > lo else math.log(1.1) / band)
        u = rng.uniform(0.0, w)
        if rng.random() < 0.5:
            f = math.exp(math.log(lo) - w + u)  # in [lo e^-w, lo)
            f = min(f, math.nextafter(lo, 0.0))
        else:
            f = math.exp(math.log(hi) + w - u)  # in (hi, hi e^w]
            f = max(f, math.nextafter(hi, math.inf))
        out[k] = f
    return out


def apply_factors(preset, factors: Mapping[str, float], name: str | None = None):
    """A copy of ``preset`` with each factor multiplying its fields (FACTORS)."""
    parts: dict[str, dict[str, float]] = {}
    for k, f in factors.items():
        for part, field in FACTORS[k]:
            parts.setdefault(part, {})[field] = getattr(getattr(preset, part), field) * f
    changes = {part: dataclasses.replace(getattr(preset, part), **kv)
               for part, kv in parts.items()}
    if name is not None:
        changes["name"] = name
    return dataclasses.replace(preset, **changes)
