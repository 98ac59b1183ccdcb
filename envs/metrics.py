"""Metrics (DESIGN §4): one definition each, used by every evaluation and by the env's reward.

Notation: tau_d desired torque, tau_b and tau_m the actual brake and motor torques on the rotor,
tau_r = tau_b + tau_m. Per-tick terms are defined here first; episode metrics are built from
the same functions.
"""

from __future__ import annotations

# ----------------------------------------------------------------------------- per-tick terms
ENGAGE_FRACTION = 0.05  # brake counts as engaged when its capacity exceeds 5 % of rated torque


def rendering_term(tau_r: float, tau_d: float) -> float:
    """Squared rendering error (tau_r - tau_d)^2 [N²·m²] (counted during contact)."""
    e = tau_r - tau_d
    return e * e


def stiction_term(tau_b: float, tau_d: float) -> float:
    """Brake torque opposing the desired torque, max(0, -sgn(tau_d) tau_b) [N·m]; with
    tau_d = 0 any brake torque is unwanted, |tau_b|."""
    if tau_d > 0.0:
        return -tau_b if tau_b < 0.0 else 0.0
    if tau_d < 0.0:
        return tau_b if tau_b > 0.0 else 0.0
    return -tau_b if tau_b < 0.0 else tau_b


def brake_engaged(capacity: float, rated_torque: float, drag: float = 0.0) -> bool:
    """Brake engaged: current-dependent capacity above ENGAGE_FRACTION of rated torque."""
    return capacity - drag > ENGAGE_FRACTION * rated_torque


def chatter_term(engaged: bool, was_engaged: bool) -> float:
    """1 for an engage/disengage transition of the brake this tick, else 0."""
    return 1.0 if engaged != was_engaged else 0.0


# ------------------------------------------------------------------ energy and reward scaling
REWARD_TERMS = ("rendering", "stiction", "chatter", "energy")

# ASSUMPTION: one engage/disengage transition of the brake costs as much as 0.1 s of rendering
# error equal to the rated brake torque (so ~10 transitions in one press are "O(1)-bad").
CHATTER_COST = 0.1


def energy_term(motor_copper: float, brake_copper: float) -> float:
    """Electrical energy dissipated over a tick [J]: motor armature plus brake coil I²R losses."""
    return motor_copper + brake_copper


def reference_power(preset) -> float:
    """Both actuators at full current [W]: R_m I_max² + R_coil I_rated² (energy normaliser)."""
    m, b = preset.motor, preset.brake
    return m.resistance * m.max_current ** 2 + b.coil_resistance * b.rated_current ** 2


def reward_scales(preset) -> dict[str, float]:
    """Factors that turn the per-tick terms into O(1)-per-episode reward terms.

    rendering (tau_r - tau_d)² and stiction |tau_b| are normalised by the rated brake torque and
    integrated over the tick (x dt), so an error equal to the rated torque held for 1 s costs 1;
    chatter counts transitions at :data:`CHATTER_COST` each; energy [J] is divided by
    :func:`reference_power` x 1 s.
    """
    tn = preset.brake.rated_torque
    dt = preset.dt
    return {"rendering": dt / (tn * tn), "stiction": dt / tn, "chatter": CHATTER_COST,
            "energy": 1.0 / reference_power(preset)}


def episode_sums(steps) -> dict[str, float]:
    """Sum each reward term over an iterable of per-step mappings (e.g. the env's infos)."""
    out = dict.fromkeys(REWARD_TERMS, 0.0)
    for s in steps:
        for k in REWARD_TERMS:
            out[k] += s[k]
    return out
