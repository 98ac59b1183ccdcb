"""Small rigs for the physics validation tests (built from the simulator's own parts)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.presets import load_preset
from hapticgym.envs.users import HandParams


def bare_device(rate: float, damping: float, *, substeps: int = 20, counts_per_rev: int = 0,
                drag: float = 0.0, inertia: float = 1e-4, delay: bool = False,
                hand: HandParams | None = None, backlash: float = 0.0) -> HybridDevice:
    """rossa_loadcell with only viscous damping b (and optional drag / quantization), a fast
    ideal-ish current amplifier, no velocity filter, and no hand unless given."""
    p = load_preset("rossa_loadcell")
    effects = (["viscous_damping"] + (["coulomb_drag"] if drag > 0 else [])
               + (["backlash"] if backlash > 0 else []))
    p = p.with_effects(effects)
    p = dataclasses.replace(
        p, control_rate=rate, substeps=substeps, computational_delay=delay,
        mechanics=dataclasses.replace(p.mechanics, inertia=inertia, viscous_damping=damping,
                                      max_angle=1e3, max_speed=1e5),
        brake=dataclasses.replace(p.brake, drag_torque=drag, backlash=backlash),
        motor=dataclasses.replace(p.motor, max_current=1e3, max_voltage=1e4,
                                  inductance=1e-6, current_kp=50.0, current_ki=1e6),
        sensors=dataclasses.replace(p.sensors, counts_per_rev=counts_per_rev,
                                    velocity_cutoff=0.0, torque_sensor_noise=0.0))
    hand = hand or HandParams(inertia=1e-6, grip_stiffness=0.0, grip_damping=0.0,
                              arm_damping=0.0, arm_stiffness=0.0)
    dev = HybridDevice(p, hand)
    return dev


def wall_oscillation(dev: HybridDevice, K: float, B: float = 0.0, *, depth: float = 0.1,
                     seconds: float = 3.0, hand_b: float = 0.0) -> float:
    """X
    external torque ``push`` holds the rotor in contact, an initial velocity ``kick`` excites it.
    Returns the ratio of the oscillation amplitude (about equilibrium) in the last fifth of the
    run to that in the second fifth: < 1 decaying, >= 1 sustained or growing."""
    push = K * depth
    kick = 0.1 * depth * math.sqrt(K / dev.mech.rotor.moment)
    dev.reset(depth, np.random.default_rng(0))
    dev.mech.rotor.angular_velocity = kick
    dev.mech.hand.angular_velocity = kick
    n = int(seconds / dev.dt)
    x_eq = depth
    dev_x = np.empty(n)
    s = dev.sensors
    for k in range(n):
        x = s.theta
        tau_d = -K * x - B * s.velocity if x > 0 else 0.0
        dev.tick(0.0, tau_d, external=push, hand_b=hand_b)
        dev_x[k] = dev.theta - x_eq
        if not math.isfinite(dev_x[k]) or abs(dev_x[k]) > 1e3:
            return math.inf
    fifth = n // 5
    early = np.max(np.abs(dev_x[fifth:2 * fifth]))
    late = np.max(np.abs(dev_x[4 * fifth:]))
    return late / max(early, 1e-15)


def max_stable_stiffness(make_dev, lo: float, hi: float, B: float = 0.0, iters: int = 14,
                         **kw) -> float:
    """Bisection (log scale) on K for the largest stiffness whose oscillation decays."""
    for _ in range(iters):
        mid = math.sqrt(lo * hi)
        if wall_oscillation(make_dev(), mid, B, **kw) < 1.0:
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)
