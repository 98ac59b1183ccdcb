"""Sampled-data stability of the active-only virtual wall against the published bounds.

Colgate & Schenkel (1997): a ZOH virtual wall K, B on a device with physical damping b is passive
iff b > K T / 2 + |B|. For a purely inertial device (no hand) of inertia J with J >> b T, the
stability boundary of the isolated loop coincides with it at B = 0 (the exact discrete root locus
crosses the unit circle at K = 2b/T to < 0.1 %). The device integrates the zero-order-held
torques exactly (velocity Verlet, see :meth:`HybridDevice.tick`), so the boundary does not depend
on the number of physics substeps: the tests hold it to 2 % at 1, 2, 4 and 10 substeps. A hand's
damping adds to b.

Abbott & Okamura (2005): with encoder quantum Delta and Coulomb friction f_c the rendered spring's
quantization force error (up to K Delta / 2) is held by friction iff K <= 2 f_c / Delta.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hapticgym.envs.users import HandParams
from physics_helpers import bare_device, max_stable_stiffness

J = 0.01  # kg·m²: J >> b T, where the passivity bound is tight for the isolated loop


@pytest.mark.slow  # a stiffness search per case
@pytest.mark.parametrize("substeps", [1, 2, 4, 10])
@pytest.mark.parametrize("rate", [500.0, 1000.0])
@pytest.mark.parametrize("b", [0.005, 0.02])
def test_colgate_schenkel_bound_active_wall_at_any_substep_count(rate, b, substeps):
    bound = 2.0 * b * rate  # K_max from b > K T / 2 (B = 0)
    k_max = max_stable_stiffness(lambda: bare_device(rate, b, inertia=J, substeps=substeps),
                                 0.5 * bound, 2.0 * bound, iters=10, seconds=4.0)
    assert k_max == pytest.approx(bound, rel=0.02), (k_max, bound)


@pytest.mark.slow  # a stiffness search per case
def test_virtual_damping_enters_bound_with_hand_damping_adding_to_b():
    """A hand rigidly gripping the handle contributes its damping to b: the boundary moves to
    2 (b + b_hand) / T."""
    rate, b, b_hand = 1000.0, 0.005, 0.01
    hand = HandParams(inertia=1e-3, grip_stiffness=500.0, grip_damping=1.0, arm_damping=b_hand,
                      arm_stiffness=0.0)
    bound = 2.0 * (b + b_hand) * rate
    k_max = max_stable_stiffness(lambda: bare_device(rate, b, inertia=J, substeps=4, hand=hand),
                                 0.3 * bound, 3.0 * bound, iters=9, seconds=4.0, hand_b=b_hand)
    assert k_max == pytest.approx(bound, rel=0.05), (k_max, bound)
    # and without the hand's damping the same device is clearly less stable
    assert k_max > 1.6 * 2.0 * b * rate


def _code_changes(K: float, fc: float, cpr: int) -> float:
    """Quantized virtual wall, a constant push placing the continuous equilibrium midway between
    two codes (the worst case: the net force at either code is K Delta / 2). Returns the
    number of encoder-code changes in the last half of the run (0: at rest)."""
    q = 2 * math.pi / cpr
    dev = bare_device(5000.0, 0.0, inertia=1e-3, substeps=4, counts_per_rev=cpr, drag=fc)
    depth = 200.5 * q
    dev.reset(depth, np.random.default_rng(0))
    push = K * depth
    n = 4000
    codes = np.empty(n)
    for k in range(n):
        x = dev.sensors.theta
        dev.tick(0.0, -K * x if x > 0 else 0.0, external=push)
        codes[k] = round(dev.sensors.theta / q)
    return int(np.count_nonzero(np.diff(codes[n // 2:])))


def test_abbott_okamura_quantization_bound():
    cpr, fc = 512, 0.01
    bound = 2.0 * fc / (2 * math.pi / cpr)
    # below the bound friction finds a resting code: the motion dies out
    assert _code_changes(0.8 * bound, fc, cpr) == 0
    # above it no code can hold the rotor: sustained hunting across a code boundary
    assert _code_changes(1.3 * bound, fc, cpr) > 100
