"""The partition action and the controller observation, shared by the envs and the baselines.

Action (float32 Box in [-1, 1]^2), mapped to the actuators' physical ranges:

| index | name  | maps to |
|-------|-------|---------|
| 0     | brake | brake torque request (a + 1)/2 * rated_torque  [N·m], always >= 0: a brake can only resist |
| 1     | motor | motor output torque a * max_output_torque [N·m] (current drive) or voltage a * max_voltage [V] |

Observation fields (SI units) in this order; fields the preset's device cannot measure are
left out of the observation (see :func:`observation_fields`).
"""

from __future__ import annotations

from .presets import DevicePreset  # noqa: F401  (type reference for readers)

ALL_OBS_FIELDS = (
    "theta",          # encoder angle, quantized [rad]
    "omega",          # velocity estimate [rad/s]
    "tau_d",          # desired torque from the virtual environment [N·m]
    "brake_torque",   # brake-torque sensor / drum load cell, torque on the rotor [N·m]
    "user_torque",    # series user-torque transducer at the handle [N·m]
    "brake_current",  # coil current [A]
    "motor_current",  # armature current [A]
    "last_brake",     # previous brake action [-1, 1]
    "last_motor",     # previous motor action [-1, 1]
)


def observation_fields(preset, sensors: str = "device") -> tuple[str, ...]:
    """Fields measured by the preset's device. ``sensors="light"``: encoder and currents only."""
    s = preset.sensors
    out = []
    for f in ALL_OBS_FIELDS:
        if f == "brake_torque" and (s.torque_sensor == "none" or sensors == "light"):
            continue
        if f == "user_torque" and (not s.user_torque_sensor or sensors == "light"):
            continue
        out.append(f)
    return tuple(out)


def command_scales(preset) -> tuple[float, float]:
    """(brake torque request at a_brake = +1 [N·m], motor command at a_motor = +1: output
    torque [N·m] for a current drive, voltage [V] for a voltage drive)."""
    m = preset.motor
    return preset.brake.rated_torque, (m.max_output_torque if m.drive == "current"
                                       else m.max_voltage)


def action_to_commands(a_brake: float, a_motor: float, preset) -> tuple[float, float]:
    """Map a clipped action pair to (brake torque request [N·m], motor command):
    ``0.5 (a_brake + 1)`` and ``a_motor`` times :func:`command_scales`."""
    brake_full, motor_full = command_scales(preset)
    return 0.5 * (a_brake + 1.0) * brake_full, a_motor * motor_full


def commands_to_action(brake: float, motor: float, preset) -> tuple[float, float]:
    """Inverse of :func:`action_to_commands`, clipped to [-1, 1] (for baselines)."""
    a_b = 2.0 * brake / preset.brake.rated_torque - 1.0
    m = preset.motor
    a_m = motor / (m.max_output_torque if m.drive == "current" else m.max_voltage)
    return min(max(a_b, -1.0), 1.0), min(max(a_m, -1.0), 1.0)
