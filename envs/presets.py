"""Device presets: ``configs/devices/*.yaml`` loaded into typed, validated parameter objects.

A preset names every part's parameters; every number in the YAML cites a seed (file and
equation/figure/table) or says it is an assumption and why. Errors name the file and key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

from .device.brake import BrakeParams
from .device.mechanics import MechanicsParams
from .device.motor import MotorParams
from .device.sensors import SensorParams
from .effects import EFFECTS, check_effects
from .users import HandParams
from .validation import ConfigError, build, param


@dataclass(frozen=True)
class DevicePreset:
    name: str = param("custom")
    description: str = param("")
    control_rate: float = param(1000.0, "Hz", 100.0, 100000.0, "controller sample rate")
    substeps: int = param(2, "", 1, 1000, "physics substeps per control tick")
    computational_delay: bool = param(False, src="one sample of computational delay")
    moment_arm: float = param(0.05, "m", 0.0, 10.0, "handle radius / finger moment arm",
                              lo_open=True)
    mechanics: MechanicsParams = field(default_factory=MechanicsParams)
    brake: BrakeParams = field(default_factory=BrakeParams)
    motor: MotorParams = field(default_factory=MotorParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    hand: HandParams = field(default_factory=HandParams)
    published: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        return 1.0 / self.control_rate

    @property
    def effects(self) -> frozenset[str]:
        """All named effects switched on in this preset."""
        return frozenset(self.brake.effects + self.motor.effects + self.mechanics.effects
                         + self.sensors.effects)

    def with_effects(self, names) -> "DevicePreset":
        """The same preset with exactly the named effects switched on (each in its own part)."""
        names = check_effects(names, f"preset {self.name}: effects")
        parts = {}
        for part in ("brake", "motor", "mechanics", "sensor"):
            chosen = tuple(sorted(n for n in names if EFFECTS[n].part == part))
            key = "sensors" if part == "sensor" else part
            parts[key] = dataclasses.replace(getattr(self, key), effects=chosen)
        return dataclasses.replace(self, **parts)


PRESET_NAMES = ("dills_particle", "rossa_loadcell", "rossa_mr", "ge_cam")


def _devices_dir() -> Path:
    return Path(str(resources.files("hapticgym.configs") / "devices"))


def preset_from_mapping(data: Mapping[str, Any], where: str) -> DevicePreset:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping at top level")
    data = dict(data)
    published = data.pop("published", {}) or {}
    data.pop("cam", None)  # geometry of the wearable device, read by the cam env
    data.pop("servo", None)
    preset = build(DevicePreset, data, where)
    return dataclasses.replace(preset, published=dict(published))


def load_yaml(path: Path) -> dict:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" (line {mark.line + 1})" if mark else ""
        raise ConfigError(f"{path}: not valid YAML{line}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at top level")
    return data


@lru_cache(maxsize=None)
def _load_cached(path_str: str) -> DevicePreset:
    path = Path(path_str)
    return preset_from_mapping(load_yaml(path), str(path))


def load_preset(name_or_path: str | Path) -> DevicePreset:
    """A preset by name (``configs/devices/NAME.yaml``) or by path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml"):
        if not p.exists():
            raise ConfigError(f"{p}: no such preset file")
        return _load_cached(str(p.resolve()))
    path = _devices_dir() / f"{name_or_path}.yaml"
    if not path.exists():
        known = sorted(q.stem for q in _devices_dir().glob("*.yaml"))
        raise ConfigError(f"preset {name_or_path!r}: unknown; known presets: " + ", ".join(known))
    return _load_cached(str(path))


def load_raw(name: str) -> dict:
    """The raw YAML mapping of a named preset (for sections other parts read, e.g. ``cam``)."""
    return load_yaml(_devices_dir() / f"{name}.yaml")
