"""The rotor integrator: velocity Verlet with pymunk drifting the angles (HybridDevice.tick).

Exact for zero-order-held torques, symplectic for the springs (grip, Dahl strain): an undamped
rotor-hand oscillator keeps its energy, a Dahl brake at rest after a kick comes to rest at every
substep count, and the tick's mean brake torque is what the torque sensor sees.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.device.motor import DCMotor
from hapticgym.envs.presets import load_preset
from hapticgym.envs.users import HandParams
from physics_helpers import bare_device


@pytest.mark.parametrize("substeps", [1, 4])
def test_constant_torque_is_integrated_exactly(substeps):
    """A held torque on a free rotor: theta = tau t^2 / (2 J) to rounding, at any substep count
    (explicit Euler is 1/N short after N substeps: 0.5 % here at one substep)."""
    dev = bare_device(1000.0, 0.0, inertia=1e-4, substeps=substeps)
    # no back-EMF: the current loop then holds the motor exactly at zero torque
    dev.motor = DCMotor(dataclasses.replace(dev.motor.p, back_emf_constant=0.0))
    dev.reset(0.0, np.random.default_rng(0))
    tau, n = 0.01, 200
    for _ in range(n):
        dev.tick(0.0, 0.0, external=tau)
    t = n * dev.dt
    assert dev.theta == pytest.approx(tau * t * t / (2 * 1e-4), rel=1e-9)
    assert dev.omega == pytest.approx(tau * t / 1e-4, rel=1e-9)


@pytest.mark.parametrize("rate", [500.0, 1000.0])
def test_undamped_rotor_hand_oscillator_keeps_its_energy(rate):
    """Rotor and hand on the grip spring, nothing else: energy drift < 0.1 % over 1e5 substeps
    (explicit Euler gains (1 + w^2 h^2) per substep: +10 % over 1e5 substeps at w h = 1e-3)."""
    hand = HandParams(inertia=2e-4, grip_stiffness=2.0, grip_damping=0.0, arm_damping=0.0,
                      arm_stiffness=0.0)
    dev = bare_device(rate, 0.0, inertia=1e-4, substeps=10, hand=hand)
    dev.reset(0.0, np.random.default_rng(0), hand=hand)
    dev.mech.rotor.angular_velocity = 1.0
    e0 = dev.kinetic_energy() + dev.grip_energy()
    energies = []
    for _ in range(10**5 // dev.substeps):
        dev.tick(0.0, 0.0)
        energies.append(dev.kinetic_energy() + dev.grip_energy())
    drift = max(abs(e - e0) for e in energies) / e0
    assert drift < 1e-3, drift
    # it did oscillate: the grip spring carried energy back and forth
    assert min(energies) > 0 and dev.grip_energy() >= 0


@pytest.mark.parametrize("substeps", [1, 2, 4, 16])
@pytest.mark.parametrize("with_hand", [False, True])
def test_dahl_brake_after_a_kick_comes_to_rest(substeps, with_hand):
    """dills_particle with its Dahl brake at 0.5 N·m, grip damping 0, a 0.05 rad/s kick and no
    input: the kinetic energy decays to zero (an explicit update sustained |w| ~ 0.1-1 rad/s)."""
    p = dataclasses.replace(load_preset("dills_particle"), substeps=substeps)
    hand = p.hand if with_hand else HandParams(inertia=1e-6, grip_stiffness=0.0,
                                               grip_damping=0.0, arm_damping=0.0,
                                               arm_stiffness=0.0)
    hand = dataclasses.replace(hand, grip_damping=0.0)
    dev = HybridDevice(p, hand)
    dev.reset(0.0, np.random.default_rng(0), hand=hand)
    for _ in range(5000):  # coil settles at 0.5 N·m
        dev.tick(0.5, 0.0)
    dev.mech.rotor.angular_velocity = 0.05
    ke0 = dev.kinetic_energy()
    window = []
    for k in range(10000):  # 2 s
        dev.tick(0.5, 0.0)
        window.append(dev.kinetic_energy())
    assert max(window[-1000:]) < 1e-3 * ke0, max(window[-1000:]) / ke0
    assert max(window[-1000:]) <= max(window[4000:5000])  # decaying, not sustained
    # the brake stored at most its strain-energy bound and returned no more than that
    assert dev.work_brake <= dev.brake.strain_energy_bound()


def test_dahl_presliding_holds_a_load_below_capacity_elastically():
    """Dahl presliding is elastic: a load below capacity is held at the strain the Dahl law gives
    (alpha = 1: theta = (tau_c / sigma) ln(1 / (1 - tau / tau_c))), with no creep; released, the
    rotor springs back by at most the presliding range."""
    p = load_preset("dills_particle").with_effects(["dahl_hysteresis", "torque_saturation"])
    p = dataclasses.replace(p, mechanics=dataclasses.replace(p.mechanics, viscous_damping=0.01,
                                                             effects=("viscous_damping",)))
    hand = HandParams(inertia=1e-6, grip_stiffness=0.0, grip_damping=0.0, arm_damping=0.0,
                      arm_stiffness=0.0)
    dev = HybridDevice(p, hand)
    dev.reset(0.0, np.random.default_rng(0), hand=hand)
    for _ in range(100):
        dev.tick(0.5, 0.0)
    cap, sigma = dev.brake.capacity, p.brake.dahl_stiffness
    load = 0.6 * cap
    for k in range(10000):  # quasi-static ramp over 2 s (a step would overshoot into slip)
        dev.tick(0.5, 0.0, external=load * min(1.0, k / 5000))
    held = dev.theta
    expected = cap / sigma * math.log(1.0 / (1.0 - load / cap))
    assert held == pytest.approx(expected, rel=0.03)  # the ramp excites a little ratcheting
    for _ in range(5000):
        dev.tick(0.5, 0.0, external=load)
    assert abs(dev.theta - held) < 1e-9 * cap / sigma  # no creep
    for _ in range(10000):
        dev.tick(0.5, 0.0)
    assert 0.0 <= dev.theta < held  # springs back only part of the way, stays strained
    assert held - dev.theta <= 2.0 * cap / sigma


def test_torque_sensor_sees_the_tick_mean_of_the_brake_torque():
    """The brake-torque sensor is fed the mean of the brake torque over the tick's half kicks
    (``tau_brake``), not the last substep's value."""
    p = dataclasses.replace(load_preset("dills_particle"), substeps=8)
    p = dataclasses.replace(p, sensors=dataclasses.replace(
        p.sensors, torque_sensor_noise=0.0, effects=()))
    dev = HybridDevice(p)
    dev.reset(0.0, np.random.default_rng(0))
    seen = []
    for k in range(400):
        dev.tick(0.5 if k > 50 else 0.0, 0.0, external=0.3 * math.sin(2 * math.pi * 40 * k * dev.dt))
        seen.append((dev.sensors.brake_torque, dev.tau_brake))
    # no filter, no noise, no offset: the mean itself
    assert all(m == pytest.approx(t, rel=1e-12, abs=1e-15) for m, t in seen)
    assert any(abs(t) > 0.01 for _, t in seen)
