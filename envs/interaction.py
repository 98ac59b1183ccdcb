"""One interaction: a device preset x a virtual environment x a user over one simulation.

This is the junction (as in panda-gym's robot x task) that the Gymnasium envs, the demo, the
metrics and the Z-width sweeps all drive: each control tick the controller sees the measurement,
the virtual environment gives the desired torque tau_d, a partitioner gives the brake and motor
commands, and :meth:`Interaction.tick` advances the device with the user's intent.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .device.device import _GET_ANGLE, HybridDevice
from .presets import DevicePreset
from .streams import spawn_stream
from .users import User, UserParams
from .validation import build
from .virtual import VirtualEnvironment, VirtualParams


class Interaction:
    """Device + virtual environment + user. ``reset(rng)``, then ``tick(brake, motor)``."""

    def __init__(self, preset: DevicePreset, virtual: VirtualParams, user: UserParams):
        self.preset = preset
        self.virtual_params = virtual
        self.user_params = user
        self.virtual = VirtualEnvironment(virtual)
        self.device = HybridDevice(preset)
        self.user: User | None = None
        self.tau_d = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        """New episode: the virtual object and the user from ``rng``, the sensor noise from an
        independent stream spawned from it (:func:`~hapticgym.envs.streams.spawn_stream`)."""
        self.virtual.reset(rng)
        self.user = User(self.user_params, self.preset.hand, rng, self.virtual_params.position)
        theta0 = self.user.start_angle
        self.device.reset(theta0, spawn_stream(rng), hand=self.user.hand)
        self.tau_d = self.virtual.torque(self.device.sensors.theta, 0.0)

    @property
    def t(self) -> float:
        return self.device.t

    @property
    def done(self) -> bool:
        return self.user.done

    def tick(self, brake_cmd: float, motor_cmd: float) -> None:
        """Apply one tick of commands (brake torque request >= 0 [N·m], motor command)."""
        dev, user = self.device, self.user
        user.update(dev.t, _GET_ANGLE(dev._rb))  # the rotor angle, without the property
        dev.tick(brake_cmd, motor_cmd, user.force, user.ref, user.ref_vel, user.k, user.b,
                 user.external)
        s = dev.sensors
        self.tau_d = self.virtual.torque(s.theta, s.velocity)


def make_interaction(preset: DevicePreset, virtual: dict | VirtualParams | None = None,
                     user: dict | UserParams | None = None) -> Interaction:
    """Build an interaction from parameter objects or plain mappings (validated)."""
    if not isinstance(virtual, VirtualParams):
        virtual = build(VirtualParams, virtual or {}, "virtual")
    if not isinstance(user, UserParams):
        user = build(UserParams, user or {}, "user")
    if virtual.moment_arm != preset.moment_arm:
        virtual = dataclasses.replace(virtual, moment_arm=preset.moment_arm)
    return Interaction(preset, virtual, user)
