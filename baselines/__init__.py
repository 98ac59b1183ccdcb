"""The published partitioners as policies (docs/design.md, baselines), one module per paper.

``make_baseline(name, env_or_preset, **params)`` builds one; ``BASELINES`` lists the names.
Every baseline has ``reset()`` and SB3-style ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)``, and declares the measured fields it ``requires``
(``supports(preset)`` tells whether a device can run it).
"""

from __future__ import annotations

from hapticgym.envs.errors import ConfigError
from hapticgym.envs.presets import DevicePreset, load_preset
from hapticgym.envs.spaces import observation_fields

from .base import Partitioner
from .dills_model_based import DillsModelBased
from .loadcell_deltaF import LoadCellDeltaF
from .rossa2013_bounding import EnergyStiffnessBounding
from .rossa2014_powerflow import PowerFlow, PowerFlowDetection, PowerFlowMeasurement
from .simple import BrakeOnly, ConstantRatio, MotorOnly

_CLASSES: dict[str, type[Partitioner]] = {c.name: c for c in (
    MotorOnly, BrakeOnly, ConstantRatio, PowerFlow, PowerFlowMeasurement, PowerFlowDetection,
    LoadCellDeltaF, DillsModelBased, EnergyStiffnessBounding)}

BASELINES: tuple[str, ...] = tuple(_CLASSES)


def baseline_class(name: str) -> type[Partitioner]:
    try:
        return _CLASSES[name]
    except KeyError:
        raise ConfigError(f"baseline {name!r}: unknown; known: {', '.join(BASELINES)}") from None


def _preset_and_fields(env_or_preset):
    """(preset, observation fields) from an env (wrapped or not), a preset or a preset name."""
    if isinstance(env_or_preset, str):
        p = load_preset(env_or_preset)
        return p, observation_fields(p)
    if isinstance(env_or_preset, DevicePreset):
        return env_or_preset, observation_fields(env_or_preset)
    env = getattr(env_or_preset, "unwrapped", env_or_preset)
    p = env.preset
    return p, tuple(getattr(env, "obs_fields", observation_fields(p)))


def make_baseline(name: str, env_or_preset, **params) -> Partitioner:
    """A baseline policy for an env, a :class:`DevicePreset` or a preset name."""
    cls = baseline_class(name)
    preset, fields = _preset_and_fields(env_or_preset)
    try:
        return cls(preset, fields, **params)
    except TypeError as exc:
        raise ConfigError(f"baseline {name}: bad parameters {sorted(params)}: {exc}") from None


def supports(name: str, preset, sensors: str = "device") -> bool:
    return baseline_class(name).supports(preset, sensors)


__all__ = ["BASELINES", "Partitioner", "baseline_class", "make_baseline", "supports"]
