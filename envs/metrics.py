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
