"""The policy interface every baseline partitioner honours (SB3-style ``predict``).

A baseline turns one controller observation (the fields of
:func:`hapticgym.envs.spaces.observation_fields`, SI units) into a brake torque request [N·m,
>= 0] and a motor output torque [N·m] in :meth:`Partitioner.partition`; :meth:`predict` maps those
to the env's action in [-1, 1]^2 with :func:`~hapticgym.envs.spaces.commands_to_action`, so
evaluation code treats baselines and SB3 models alike. Each baseline declares the measured
fields it needs (``requires``): a preset whose device lacks one cannot run it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
from hapticgym.envs.errors import ConfigError
from hapticgym.envs.spaces import commands_to_action, observation_fields

# [rad] the encoder count a controller works with on an ideal encoder (counts_per_rev = 0):
# a micro-radian, finer than any real encoder's count
IDEAL_ENCODER_QUANTUM = 1e-6

ALWAYS = ("theta", "omega", "tau_d")  # encoder, velocity estimate, virtual-environment torque


def sgn(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def power(tau_d: float, omega: float) -> float:
    """Interaction power P = -tau_d * omega [W] (Load-cell paper eq. 2, Rossa, Lozada & Micaelli eq. 2): P > 0 means
    the device must dissipate (the user moves against the desired torque)."""
    return -tau_d * omega


def brake_feasible(brake_torque, tau_d, omega):
    """Whether a brake can render ``tau_d`` [N·m] now (Dills et al. §I.B, "physically feasible
    given the brake's current state"): its torque ``brake_torque`` [N·m, the sign convention of
    tau_d] has tau_d's sign, or it is zero and the user moves against tau_d (interaction power
    P > 0, :func:`power`; ``omega`` [rad/s]). Scalars or arrays; sign tests only, so float32
    and float64 inputs give the same answer."""
    same = ((brake_torque > 0.0) & (tau_d > 0.0)) | ((brake_torque < 0.0) & (tau_d < 0.0))
    against = ((tau_d > 0.0) & (omega < 0.0)) | ((tau_d < 0.0) & (omega > 0.0))  # P > 0
    return same | ((brake_torque == 0.0) & against)


class Partitioner(ABC):
    """Base class. Subclasses set ``name``, ``requires``, ``paper`` and implement
    :meth:`partition` (and :meth:`_reset` for internal state)."""

    name = "partitioner"
    paper = ""
    requires: tuple[str, ...] = ()

    def __init__(self, preset, obs_fields: Sequence[str] | None = None):
        self.preset = preset
        self.dt = preset.dt
        self.obs_fields = tuple(obs_fields) if obs_fields is not None else observation_fields(
            preset)
        missing = [f for f in ALWAYS + tuple(self.requires) if f not in self.obs_fields]
        if missing:
            raise ConfigError(f"baseline {self.name}: preset {preset.name} does not measure "
                              f"{', '.join(missing)}")
        if preset.motor.drive != "current":
            raise ConfigError(f"baseline {self.name}: preset {preset.name}: needs a "
                              f"current-driven (torque-commanded) motor, got drive "
                              f"{preset.motor.drive!r}")
        self._index = {f: i for i, f in enumerate(self.obs_fields)}
        self.reset()

    # ------------------------------------------------------------------ interface
    @classmethod
    def supports(cls, preset, sensors: str = "device") -> bool:
        """True when the preset's device measures every field this baseline needs."""
        fields = observation_fields(preset, sensors)
        return (all(f in fields for f in ALWAYS + tuple(cls.requires))
                and preset.motor.drive == "current")

    def reset(self) -> None:
        """Clear the controller's internal state (start of an episode)."""
        self.last = (0.0, 0.0)
        self._reset()

    def _reset(self) -> None:
        pass

    @abstractmethod
    def partition(self, o: dict[str, float]) -> tuple[float, float]:
        """(brake torque request [N·m] >= 0, motor output torque [N·m]) for one observation."""

    def obs_dict(self, obs) -> dict[str, float]:
        if isinstance(obs, dict):
            return {k: float(np.asarray(v).reshape(-1)[0]) for k, v in obs.items()}
        a = np.asarray(obs, dtype=float).reshape(-1)
        return {f: float(a[i]) for f, i in self._index.items()}

    def predict(self, observation, state: Any = None, episode_start=None,
                deterministic: bool = True):
        """SB3-style: (action float32 [2], state). A batch of one observation is accepted and
        answered with a batch of one action; ``episode_start`` true resets the state."""
        obs = np.asarray(observation) if not isinstance(observation, dict) else observation
        batched = not isinstance(obs, dict) and obs.ndim == 2
        if batched and obs.shape[0] != 1:
            raise ValueError(f"{self.name}: one environment at a time (got a batch of "
                             f"{obs.shape[0]}); baselines keep per-episode controller state")
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.reset()
        brake, motor = self.partition(self.obs_dict(obs))
        self.last = (brake, motor)
        a = np.asarray(commands_to_action(max(brake, 0.0), motor, self.preset), dtype=np.float32)
        return (a[None, :] if batched else a), state

    def params(self) -> dict[str, Any]:
        """The baseline's parameters (for reports)."""
        return {}

    def __repr__(self) -> str:
        ps = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in self.params().items())
        return f"{self.name}({ps})"
