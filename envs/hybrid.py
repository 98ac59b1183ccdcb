"""Gymnasium environment for the rotary hybrid (brake + motor) haptic device (docs/design.md).

One step is one control tick of the device preset; one episode is one scripted interaction
(approach, press, hold, release) of a randomized user with a virtual wall, spring, button or
wall of unknown stiffness. The agent is the torque partitioner: each tick it splits the desired
torque between the brake and the motor.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .interaction import Interaction, make_interaction
from .metrics import (
    REWARD_TERMS,
    approach_floor,
    brake_engaged,
    rendering_floor,
    reward_scales,
    termination_term,
    tick_terms,
    vibration_term,
)
from .presets import DevicePreset, load_preset
from .randomization import apply_factors, draw_factors, parse_randomization
from .spaces import ALL_OBS_FIELDS, command_scales, observation_fields
from .streams import spawn_stream
from .users import UserParams
from .validation import ConfigError, build, reject_unknown_kwargs
from .virtual import VirtualEnvironment, VirtualParams

# ASSUMPTION: the default UserParams torques (press 0.06-0.20 N·m, ...) are sized for the
# rossa_loadcell device (110 mN·m brake, Load-cell paper §III); on other presets the scripted user
# presses with the same share of the brake's rated torque.
USER_TORQUE_REFERENCE = 0.110  # N·m
_USER_TORQUE_KEYS = ("approach_torque", "press_torque", "pull_torque")
_STIFFNESS_KINDS = ("wall", "spring")
_CONTACT_PHASES = frozenset(("press", "hold", "release"))
_SENSORS = ("device", "light")
_KWARGS = ("preset", "virtual", "user", "sensors", "sensor_noise", "control_rate", "substeps",
           "reward_weights", "stiffness_range", "record_trace", "render_mode",
           "device_randomization")
_OPTIONS = ("stiffness", "user")
# Margins of the tau_d observation bound past the valid range: tau_d is computed from the
# measured state, which may pass the true state's limits a little before the episode ends (the
# encoder angle by a few counts, the filtered velocity by an overshoot).
TAU_D_ANGLE_MARGIN = 0.01  # rad, at least 6 encoder counts of every preset
TAU_D_SPEED_FACTOR = 1.01  # 1 % over max_speed


def default_stiffness_range(preset: DevicePreset) -> tuple[float, float]:
    """Per-episode wall/spring stiffness range [N·m/rad] for a preset.

    The preset's published walls when it has them (rossa_loadcell: 0.4 and 0.8 N·m/rad, Load-cell paper
    §III); the button's K1 to the hybrid transition stiffness (Dills et al.: 2 to 20 N/mm, Fig. 10 and
    §I.C) at the moment arm for dills_particle; otherwise (ASSUMPTION) the load-cell paper walls scaled
    by the brake's rated torque relative to 110 mN·m.
    """
    pub = preset.published or {}
    walls = pub.get("walls_N_m_per_rad")
    if walls:
        return float(min(walls)), float(max(walls))
    trans = pub.get("hybrid_transition_N_per_mm")
    if trans:
        r2 = preset.moment_arm ** 2
        return 2.0e3 * r2, float(min(trans)) * 1e3 * r2
    s = preset.brake.rated_torque / USER_TORQUE_REFERENCE
    return 0.4 * s, 0.8 * s


def _check_range(value: Any, where: str) -> tuple[float, float]:
    if (isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise ConfigError(f"{where}: expected [lo, hi] in N·m/rad with 0 < lo <= hi, got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        raise ConfigError(f"{where}: expected [lo, hi] in N·m/rad with 0 < lo <= hi, got {value!r}")
    return lo, hi


def _clip(x: float, bound: float) -> float:
    """The end of [-bound, bound] that a value x outside it is clipped to (NaN: -bound)."""
    return bound if x > 0.0 else -bound


class HybridEnv(gym.Env):
    """
    ## Description

    A 1-DOF rotary haptic device with a particle/MR **brake** and a DC **motor** in parallel on one
    shaft (docs/design.md, device physics), sampled by a controller at the preset's control rate (1-5 kHz) with
    zero-order hold. A scripted user's hand (a damped spring on the handle) approaches a virtual
    object, presses, holds and releases it (the force falls *before* the motion reverses, Load-cell
    paper). Each tick the virtual object gives a desired torque `tau_d`; the agent decides how much
    of it the brake and the motor render. The brake can only resist: it makes stiff, stable,
    cheap walls but sticks when the user wants out (stiction) and lags its command (coil
    dynamics); the motor renders any sign but costs energy and is limited in stiffness by
    sampled-data stability. pymunk integrates the rotor and the hand.

    ## Action Space

    `Box(-1, 1, (2,), float32)`, mapped by `hapticgym.envs.spaces.action_to_commands`:

    | Num | Action | Min | Max | Maps to                                                  |
    |-----|--------|-----|-----|----------------------------------------------------------|
    | 0   | brake  | -1  | 1   | brake torque request `(a + 1)/2 * rated_torque` [N·m] >= 0 |
    | 1   | motor  | -1  | 1   | output torque `a * max_output_torque` [N·m] (current drive) |
    |     |        |     |     | or armature voltage `a * max_voltage` [V] (voltage drive)  |

    The device physics decides what the brake actually does (coil lag, Karnopp stick, Dahl
    hysteresis). Out-of-range actions are clipped and flagged (`info["action_clipped"]`);
    NaN/inf actions raise `ValueError`.

    ## Observation Space

    `Box(float32)` of the fields `env.unwrapped.obs_fields` (SI units), those the preset's device
    measures (`hapticgym.envs.spaces.observation_fields`; `sensors="light"` keeps only encoder,
    currents and the last action). Values are clipped to the bounds below (a value at a bound
    means the simulation is leaving its valid range and the episode terminates).

    | Field         | Unit  | Measured by                         | Bound (±)                      |
    |---------------|-------|-------------------------------------|--------------------------------|
    | theta         | rad   | encoder (quantized)                 | mechanics.max_angle            |
    | omega         | rad/s | filtered backward difference        | mechanics.max_speed            |
    | tau_d         | N·m   | virtual object at measured theta    | largest tau_d in valid range   |
    | brake_torque  | N·m   | brake torque on the rotor (sensor)  | 2 capacity + offset + 6 sigma  |
    | user_torque   | N·m   | handle torque transducer (rossa_mr) | 10 (rated brake + peak motor)  |
    | brake_current | A     | coil current                        | 2 max(I_rated, V_max / R_coil) |
    | motor_current | A     | armature current                    | motor.max_current              |
    | last_brake    | -     | previous action                     | 1                              |
    | last_motor    | -     | previous action                     | 1                              |

    `brake_torque` only for presets with such a sensor (rossa_loadcell, dills_particle),
    `user_torque` only with a handle transducer (rossa_mr); neither with `sensors="light"`.

    Privileged ground truth is only in `info`: `tau_user` (true user intent torque), `tau_grip`
    (hand-handle torque), `tau_brake`, `tau_motor` (true actuator torques on the rotor, means
    over the tick), `tau_d` (the desired torque the action answered), `brake_cmd`, `motor_cmd`,
    `brake_capacity`, `theta`, `omega` (true state), `phase`, `contact`, `action_clipped`,
    the six reward terms, `termination_reason` (None or a string) and, on the last step,
    `episode_sums` (each term summed over the episode).

    ## Rewards

    `r = -(w_rendering rendering + w_stiction stiction + w_chatter chatter + w_energy energy
    + w_vibration vibration + w_termination termination)` with the per-tick terms of `hapticgym.envs.metrics` scaled by
    `metrics.reward_scales`:

    | Term      | Per tick                                          | Scale                   |
    |-----------|---------------------------------------------------|-------------------------|
    | rendering | `min(e^2 / (tau_d^2 + tau_0^2), 4)`, `e = tau_b + tau_m - tau_d`, `tau_0 = 0.25 rated_torque` (ASSUMPTION), free space included; before the episode's first tick with `tau_d != 0`, `tau_0 = 0.05 rated_torque` (`metrics.APPROACH_FLOOR`: a torque against the approaching hand) | `dt` |
    | stiction  | brake torque opposing `tau_d` (all of it if 0)    | `dt / rated_torque`     |
    | chatter   | 1 per brake engage/disengage transition           | 0.1 (ASSUMPTION)        |
    | energy    | motor + brake-coil copper loss `R i^2 dt` [J]     | `1 / P_ref`             |
    | vibration | `((tau_r - tau_r,prev) / rated_torque)^2`, `tau_r = tau_b + tau_m` | `T_v / dt`, `T_v` = 10 µs (ASSUMPTION) |
    | termination | on leaving the valid range only: the protocol's unrun time [s] | `metrics.termination_rate` |

    with `P_ref = R_m I_max^2 + R_coil I_rated^2` (both actuators at full current).
    So an error equal to the desired torque held for 1 s costs 1: episode sums are O(1).
    The error is relative, as the scored rendering error is: a wall rendered alpha times too
    stiff costs `(alpha - 1)^2` per second of a hold, one alpha times too soft
    `(1/alpha - 1)^2`. An absolute error would cost a too-stiff wall at most the user's force
    squared (the stiffer the wall, the shallower the handle and the smaller `tau_d = K x`), so
    it would pay for walls rendered stiffer than asked. `tau_0` keeps free space and the first
    and last ticks of a contact from being judged against a vanishing torque; the cap (twice
    the desired torque, `metrics.RENDERING_CAP`) keeps one broken-through or runaway episode
    from outweighing any number of good ones in a mean return.
    `termination_rate` is the worst per-second cost the actuators can cause while the episode
    runs, so ending an episode early (e.g. pushing the handle away before contact until it leaves
    the valid range) never scores better than finishing it. The vibration term charges
    `T_v ∫ (dtau_r/dt / rated_torque)^2 dt`, the same for a smooth oscillation at any control
    rate: a wall that oscillates inside the valid range (a split past its Z-width) costs more
    than it saves in rendering error.
    Weights default to 1 (`reward_weights={"energy": 0.1, ...}`).

    ## Starting State

    The handle rests 0.02 rad outside the virtual object's surface (`virtual.position`), hand and
    handle at rest, actuators off. Per episode, from the seeded `np_random`: the user (hand
    impedance x U(0.8, 1.25), approach/press/pull torques, ramp/hold/release durations: the
    ranges of `UserParams`, torques scaled to the preset's brake), the wall/spring stiffness
    log-uniform in `stiffness_range` (default `default_stiffness_range(preset)`; a fixed
    `virtual={"stiffness": K}` disables the draw) and, for `unknown_stiffness`, K log-uniform in
    `virtual.stiffness_range`. `reset(options={"stiffness": K, "user": {...}})` fixes them for
    one episode.

    ## Episode End

    * Truncation: the user's protocol ends (exit phase over; at most approach timeout + ramp +
      hold + release + exit time, <= 2.5 s with the default ranges; ~1.2 s typically, i.e.
      ~1200 steps at 1 kHz). The free-space variant lasts `user.duration` (2 s).
    * Termination: the true state leaves the valid range, `|theta| > mechanics.max_angle` or
      `|omega| > mechanics.max_speed` or non-finite (instability blow-up);
      `info["termination_reason"]` says which.

    ## Arguments

    | kwarg             | default            | meaning                                        |
    |-------------------|--------------------|------------------------------------------------|
    | `preset`          | per env id (*)     | preset name, YAML path or `DevicePreset`       |
    | `virtual`         | per env id (*)     | `VirtualParams` mapping: kind (wall, spring,   |
    |                   |                    | damper, button, unknown_stiffness, free),      |
    |                   |                    | stiffness, damping, position, button_*, ...    |
    | `user`            | per env id (*)     | `UserParams` mapping: protocol, ranges         |
    | `sensors`         | `"device"`         | `"device"` or `"light"` (encoder + currents)   |
    | `sensor_noise`    | `True`             | `False` zeroes the torque-sensor noise         |
    | `control_rate`    | preset             | controller rate override [Hz]                  |
    | `substeps`        | preset             | physics substeps per control tick              |
    | `reward_weights`  | all 1              | mapping term -> weight >= 0                    |
    | `stiffness_range` | preset             | `[lo, hi]` N·m/rad, wall and spring            |
    | `record_trace`    | `False`            | per-tick trace for `unwrapped.save_trace(png)` |
    | `render_mode`     | `None`             | `"rgb_array"`: handle, wall and torque bars    |
    | `device_randomization` | `None`        | `true` or factor -> `[lo, hi]`: a perturbed    |
    |                   |                    | device per episode (`hapticgym.envs.randomization`) |

    (*) Each env id is a subclass with its own `DEFAULT_PRESET`, `DEFAULT_VIRTUAL` and
    `DEFAULT_USER`; the `virtual` and `user` kwargs are merged over them key by key (so
    `gym.make("hapticgym/HybridButton-v0", virtual={"damping": 0.01})` is still a button).
    A bad value raises one `ConfigError` (a `ValueError`) naming the key and allowed range; an
    unknown kwarg raises Python's usual `TypeError` ("got an unexpected keyword argument")
    followed by the allowed names.

    ```python
    >>> import gymnasium as gym
    >>> import hapticgym.envs
    >>> env = gym.make("hapticgym/HybridWall-v0", preset="rossa_loadcell",
    ...                reward_weights={"energy": 0.1}, sensor_noise=False)
    >>> obs, info = env.reset(seed=0)
    >>> env.unwrapped.obs_fields[:4]
    ('theta', 'omega', 'tau_d', 'brake_torque')

    ```

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}
    DEFAULT_PRESET: str = "rossa_loadcell"
    DEFAULT_VIRTUAL: Mapping[str, Any] = {"kind": "wall"}
    DEFAULT_USER: Mapping[str, Any] = {}

    def __init__(self, preset: str | DevicePreset | None = None,
                 virtual: Mapping[str, Any] | None = None, user: Mapping[str, Any] | None = None,
                 sensors: str = "device", sensor_noise: bool = True,
                 control_rate: float | None = None, substeps: int | None = None,
                 reward_weights: Mapping[str, float] | None = None,
                 stiffness_range: tuple[float, float] | None = None, record_trace: bool = False,
                 render_mode: str | None = None, device_randomization: Any = None,
                 **unknown: Any):
        reject_unknown_kwargs(type(self).__name__, unknown, _KWARGS)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"HybridEnv: render_mode: must be None or 'rgb_array', "
                              f"got {render_mode!r}")
        if sensors not in _SENSORS:
            raise ConfigError(f"HybridEnv: sensors: must be one of 'device', 'light', "
                              f"got {sensors!r}")
        for name, flag in (("sensor_noise", sensor_noise), ("record_trace", record_trace)):
            if not isinstance(flag, bool):
                raise ConfigError(f"HybridEnv: {name}: expected true or false, got {flag!r}")
        self.render_mode = render_mode
        self.preset = self._build_preset(self.DEFAULT_PRESET if preset is None else preset,
                                         sensor_noise, control_rate, substeps)
        if not isinstance(virtual, (Mapping, type(None))):
            raise ConfigError(f"HybridEnv: virtual: expected a mapping, got {virtual!r}")
        if not isinstance(user, (Mapping, type(None))):
            raise ConfigError(f"HybridEnv: user: expected a mapping, got {user!r}")
        vmap = {**self.DEFAULT_VIRTUAL, **(virtual or {})}
        vparams = build(VirtualParams, vmap, "HybridEnv: virtual")
        self._vparams_in = vparams
        self.device_randomization = parse_randomization(device_randomization,
                                                        "HybridEnv: device_randomization")
        # the episode's physical device: the preset, or its randomized copy (reset)
        self.device_preset = self.preset
        self.device_factors: dict[str, float] = {}
        self.user_params = self._build_user({**self.DEFAULT_USER, **(user or {})},
                                            "HybridEnv: user")
        self.interaction: Interaction = make_interaction(self.preset, vparams, self.user_params)
        self.virtual_params = self.interaction.virtual_params
        kind = self.virtual_params.kind
        if stiffness_range is not None:
            self.stiffness_range: tuple[float, float] | None = _check_range(
                stiffness_range, "HybridEnv: stiffness_range")
        elif kind in _STIFFNESS_KINDS and "stiffness" not in vmap:
            self.stiffness_range = default_stiffness_range(self.preset)
        else:
            self.stiffness_range = None
        if self.stiffness_range is not None and kind not in _STIFFNESS_KINDS:
            raise ConfigError(f"HybridEnv: stiffness_range: only for virtual kind wall or spring, "
                              f"got kind {kind!r} (unknown_stiffness: virtual.stiffness_range)")
        self.reward_weights = self._build_weights(reward_weights)
        self.reward_scales = reward_scales(self.preset)
        self._scales = tuple(self.reward_scales[k] for k in REWARD_TERMS)
        self._weights = tuple(self.reward_weights[k] for k in REWARD_TERMS)
        self._rated_brake = self.preset.brake.rated_torque
        self._rendering_floor = rendering_floor(self.preset)
        self._approach_floor = approach_floor(self.preset)
        self._command_scales = command_scales(self.preset)
        self._max_angle = self.preset.mechanics.max_angle
        self._max_speed = self.preset.mechanics.max_speed
        self._min_angle, self._min_speed = -self._max_angle, -self._max_speed
        self.sensors_mode = sensors
        self.obs_fields: tuple[str, ...] = observation_fields(self.preset, sensors)
        self._has_bt = "brake_torque" in self.obs_fields
        self._has_ut = "user_torque" in self.obs_fields
        lo, hi = self._obs_bounds()
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        # (lower, upper) bound of each measured field (0 for a field this env does not observe;
        # the last action is clipped already), in ALL_OBS_FIELDS order
        self._measured_bounds = tuple(hi.tolist()[:-2])  # in observation order
        bound = dict(zip(self.obs_fields, self._measured_bounds))
        self._field_bounds = tuple(x for f in ALL_OBS_FIELDS[:7]
                                   for x in (-bound.get(f, 0.0), bound.get(f, 0.0)))
        self.record_trace = record_trace
        self._trace = None
        self._episode_stiffness = self.interaction.virtual.stiffness
        self._needs_reset = True

    # ------------------------------------------------------------------ configuration
    @staticmethod
    def _build_preset(preset, sensor_noise: bool, control_rate, substeps) -> DevicePreset:
        if isinstance(preset, DevicePreset):
            p = preset
        elif isinstance(preset, str):
            p = load_preset(preset)
        else:
            raise ConfigError(f"HybridEnv: preset: expected a preset name, YAML path or "
                              f"DevicePreset, got {preset!r}")
        over = {}
        if control_rate is not None:
            over["control_rate"] = control_rate
        if substeps is not None:
            over["substeps"] = substeps
        if over:
            checked = build(DevicePreset, over, "HybridEnv")  # ranges of DevicePreset
            p = dataclasses.replace(p, **{k: getattr(checked, k) for k in over})
        if not sensor_noise:
            p = dataclasses.replace(p, sensors=dataclasses.replace(
                p.sensors, torque_sensor_noise=0.0, user_torque_noise=0.0))
        return p

    def _build_user(self, user, where: str, base: UserParams | None = None) -> UserParams:
        if user is not None and not isinstance(user, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {user!r}")
        umap = dict(user or {})
        if base is not None:
            merged = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
            merged.update(umap)
            return build(UserParams, merged, where)
        s = self.preset.brake.rated_torque / USER_TORQUE_REFERENCE
        if s != 1.0:
            for k in _USER_TORQUE_KEYS:
                if k not in umap:
                    umap[k] = tuple(v * s for v in getattr(UserParams, k))
        return build(UserParams, umap, where)

    @staticmethod
    def _build_weights(weights) -> dict[str, float]:
        out = dict.fromkeys(REWARD_TERMS, 1.0)
        if weights is None:
            return out
        if not isinstance(weights, Mapping):
            raise ConfigError(f"HybridEnv: reward_weights: expected a mapping term -> weight, "
                              f"got {weights!r}")
        for k, v in weights.items():
            if k not in out:
                raise ConfigError(f"HybridEnv: reward_weights: unknown term {k!r}; allowed: "
                                  + ", ".join(REWARD_TERMS))
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"HybridEnv: reward_weights: {k}: must be a number in "
                                  f"[0, inf), got {v!r}")
            out[k] = float(v)
        return out

    def _tau_d_bound(self) -> float:
        """Largest |tau_d| [N·m] the virtual object asks for with |theta| <= max_angle,
        |omega| <= max_speed (the valid range), at the largest stiffness it can draw."""
        p, m = self.virtual_params, self.preset.mechanics
        depth = m.max_angle + abs(p.position) + TAU_D_ANGLE_MARGIN
        kmax = p.stiffness
        if self.stiffness_range is not None:
            kmax = max(kmax, self.stiffness_range[1])
        if p.kind == "unknown_stiffness":
            kmax = max(kmax, p.stiffness_range[1]) * (1.0 + p.hardening * depth * depth)
        damp = abs(p.damping) * m.max_speed * TAU_D_SPEED_FACTOR
        if p.kind in ("wall", "spring", "unknown_stiffness"):
            bound = kmax * depth + damp
        elif p.kind == "button":
            venv = VirtualEnvironment(p)
            bound = venv.button_force(depth * p.moment_arm) * p.moment_arm + damp
        else:
            bound = damp
        return max(bound, self.preset.brake.rated_torque)

    def _obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pr = self.preset
        b, mo, s, m = pr.brake, pr.motor, pr.sensors, pr.mechanics
        cap = b.rated_torque * (1.0 + b.magnetic_hysteresis_width) + b.drag_torque
        bounds = {
            "theta": m.max_angle,
            "omega": m.max_speed,
            "tau_d": self._tau_d_bound(),
            "brake_torque": 2.0 * cap + abs(s.torque_sensor_offset) + 6.0 * s.torque_sensor_noise,
            "user_torque": 10.0 * (b.rated_torque + mo.max_output_torque)
            + abs(s.user_torque_offset),
            "brake_current": 2.0 * max(b.rated_current, b.amp_max_voltage / b.coil_resistance),
            "motor_current": mo.max_current,
            "last_brake": 1.0,
            "last_motor": 1.0,
        }
        assert set(bounds) == set(ALL_OBS_FIELDS)
        hi = np.array([bounds[f] for f in self.obs_fields], dtype=np.float32)
        return -hi, hi

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        it = self.interaction
        stiffness = None
        user_params = self.user_params
        if options:
            if not isinstance(options, Mapping):
                raise ConfigError(f"reset options: expected a mapping, got {options!r}")
            bad = sorted(set(options) - set(_OPTIONS))
            if bad:
                raise ConfigError(f"reset options: unknown key {bad[0]!r}; allowed: "
                                  + ", ".join(_OPTIONS))
            if options.get("stiffness") is not None:
                k = options["stiffness"]
                if isinstance(k, bool) or not isinstance(k, (int, float)) or not (
                        math.isfinite(k) and k >= 0):
                    raise ConfigError(f"reset options: stiffness: must be a number in [0, inf) "
                                      f"N·m/rad, got {k!r}")
                if self.virtual_params.kind not in (*_STIFFNESS_KINDS, "unknown_stiffness"):
                    raise ConfigError(f"reset options: stiffness: the virtual "
                                      f"{self.virtual_params.kind!r} has no stiffness")
                stiffness = float(k)
            if options.get("user"):
                user_params = self._build_user(options["user"], "reset options: user",
                                               base=self.user_params)
        if self.device_randomization is not None:
            # its own stream: draws nothing from the scenario stream (users, stiffness)
            self.device_factors = draw_factors(spawn_stream(rng), self.device_randomization)
            self.device_preset = apply_factors(self.preset, self.device_factors)
            self._command_scales = command_scales(self.device_preset)
            self.interaction = it = make_interaction(self.device_preset, self._vparams_in,
                                                     self.user_params)
        if stiffness is None and self.stiffness_range is not None:
            lo, hi = self.stiffness_range
            stiffness = lo if lo == hi else math.exp(rng.uniform(math.log(lo), math.log(hi)))
        it.user_params = user_params
        it.reset(rng)
        if stiffness is not None:
            it.virtual.stiffness = stiffness
            it.tau_d = it.virtual.torque(it.device.sensors.theta, 0.0)
        self._episode_stiffness = it.virtual.stiffness
        dev = it.device
        self._dev, self._user, self._virtual = dev, it.user, it.virtual
        self._was_engaged = brake_engaged(dev.brake.capacity, self.preset.brake.rated_torque,
                                          dev.brake.drag)
        self._mc, self._bc = dev.motor_copper, dev.brake_copper
        self._sums = [0.0] * len(REWARD_TERMS)
        self._tau_r = 0.0  # the rendered torque of the last tick (vibration term)
        self._touched = False  # tau_d != 0 on some tick of this episode (approach floor)
        self._needs_reset = False
        self._trace = None
        if self.record_trace:
            from .trace import TraceRecorder
            self._trace = TraceRecorder()
        info = {"stiffness": self._episode_stiffness, "phase": it.user.phase,
                "max_duration": it.user.max_duration, "press_torque": it.user.press,
                "tau_d": it.tau_d}
        if self.device_randomization is not None:
            info["device_factors"] = dict(self.device_factors)
        return self._observation(-1.0, 0.0), dict(info)

    def _observation(self, a_b: float, a_m: float) -> np.ndarray:
        """The measured fields, clipped to the bounds (NaN -> lower bound), as float32
        (plain-float clipping, field by field: cheaper than numpy on 9 values)."""
        s, dev = self._dev.sensors, self._dev
        (l_th, b_th, l_om, b_om, l_td, b_td, l_bt, b_bt, l_ut, b_ut, l_ib, b_ib, l_im,
         b_im) = self._field_bounds
        th, om, td = s.theta, s.velocity, self.interaction.tau_d
        ib, im = dev.brake.current, dev.motor.current
        if not l_th <= th <= b_th:
            th = _clip(th, b_th)
        if not l_om <= om <= b_om:
            om = _clip(om, b_om)
        if not l_td <= td <= b_td:
            td = _clip(td, b_td)
        if not l_ib <= ib <= b_ib:
            ib = _clip(ib, b_ib)
        if not l_im <= im <= b_im:
            im = _clip(im, b_im)
        if self._has_bt:
            bt = s.brake_torque
            if not l_bt <= bt <= b_bt:
                bt = _clip(bt, b_bt)
            if self._has_ut:
                ut = s.user_torque
                if not l_ut <= ut <= b_ut:
                    ut = _clip(ut, b_ut)
                vals = [th, om, td, bt, ut, ib, im, a_b, a_m]
            else:
                vals = [th, om, td, bt, ib, im, a_b, a_m]
        elif self._has_ut:
            ut = s.user_torque
            if not l_ut <= ut <= b_ut:
                ut = _clip(ut, b_ut)
            vals = [th, om, td, ut, ib, im, a_b, a_m]
        else:
            vals = [th, om, td, ib, im, a_b, a_m]
        return np.array(vals, dtype=np.float32)

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("HybridEnv: call reset() before step() (and after an episode "
                               "ends)")
        if type(action) is np.ndarray and action.shape == (2,):
            a_b, a_m = action.tolist()
        else:
            arr = np.asarray(action, dtype=np.float64)
            if arr.shape != (2,):
                raise ValueError(f"HybridEnv: action must have shape (2,) = (brake, motor), "
                                 f"got shape {arr.shape}")
            a_b, a_m = arr.tolist()
        if not (a_b - a_b == 0.0 and a_m - a_m == 0.0):  # NaN or inf
            raise ValueError(f"HybridEnv: action must be finite, got {action!r}")
        clipped = False
        if a_b > 1.0 or a_b < -1.0:
            a_b = 1.0 if a_b > 1.0 else -1.0
            clipped = True
        if a_m > 1.0 or a_m < -1.0:
            a_m = 1.0 if a_m > 1.0 else -1.0
            clipped = True
        preset = self.preset
        brake_full, motor_full = self._command_scales  # spaces.action_to_commands
        brake_cmd, motor_cmd = 0.5 * (a_b + 1.0) * brake_full, a_m * motor_full
        it = self.interaction
        dev, user = self._dev, self._user
        tau_d = it.tau_d  # the desired torque this action answers
        it.tick(brake_cmd, motor_cmd)
        tau_b, tau_m = dev.tau_brake, dev.tau_motor
        brake = dev.brake
        s_r, s_s, s_c, s_e, _, s_v = self._scales
        w_r, w_s, w_c, w_e, w_t, w_v = self._weights
        mc, bc = dev.motor_copper, dev.brake_copper
        if tau_d != 0.0:
            self._touched = True
        rend, stic, engaged, chat, en = tick_terms(
            tau_b, tau_m, tau_d, brake.capacity, brake.drag, self._rated_brake,
            self._was_engaged, mc - self._mc, bc - self._bc,
            self._rendering_floor if self._touched else self._approach_floor)
        rend *= s_r
        stic *= s_s
        chat *= s_c
        en *= s_e
        tau_r = tau_b + tau_m
        vib = vibration_term(tau_r, self._tau_r, self._rated_brake) * s_v
        self._tau_r = tau_r
        self._was_engaged = engaged
        self._mc, self._bc = mc, bc
        reward = -(w_r * rend + w_s * stic + w_c * chat + w_e * en + w_v * vib)
        sums = self._sums
        sums[0] += rend
        sums[1] += stic
        sums[2] += chat
        sums[3] += en
        sums[5] += vib
        th, om = dev.tick_theta, dev.tick_omega
        reason = None
        if not (self._min_angle <= th <= self._max_angle):
            reason = "angle out of range" if th == th else "non-finite state"
        elif not (self._min_speed <= om <= self._max_speed):
            reason = "speed out of range" if om == om else "non-finite state"
        terminated = reason is not None
        truncated = user.done and not terminated
        term = 0.0
        if terminated:  # the unrun rest of the protocol, at the worst per-second cost
            term = termination_term(preset, user.max_duration - dev.t)
            reward -= w_t * term
            sums[4] += term
        phase = user.phase
        info = {"tau_user": user.force, "tau_grip": dev.tau_grip, "tau_brake": tau_b,
                "tau_motor": tau_m, "tau_d": tau_d, "brake_cmd": brake_cmd,
                "motor_cmd": motor_cmd, "brake_capacity": brake.capacity, "theta": th,
                "omega": om, "phase": phase,
                "contact": tau_d != 0.0 or phase in _CONTACT_PHASES,
                "rendering": rend, "stiction": stic, "chatter": chat, "energy": en,
                "termination": term, "vibration": vib, "action_clipped": clipped,
                "termination_reason": reason}
        if terminated or truncated:
            info["episode_sums"] = dict(zip(REWARD_TERMS, sums))
            self._needs_reset = True
        if self._trace is not None:
            self._trace.record(it, brake_cmd, motor_cmd, tau_d)
        return self._observation(a_b, a_m), reward, terminated, truncated, info

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("HybridEnv.render() called without render_mode; use "
                            "gym.make(..., render_mode='rgb_array')")
            return None
        from .render import draw_frame
        return draw_frame(self)

    def save_trace(self, path, title: str | None = None) -> None:
        """Write the PNG trace plot of the current/last episode (needs ``record_trace=True``)."""
        if self._trace is None:
            raise ConfigError("HybridEnv.save_trace: make the env with record_trace=True and "
                              "run an episode first")
        from .render import save_trace_png
        save_trace_png(self, path, title)

    @property
    def episode_stiffness(self) -> float:
        """Stiffness [N·m/rad] of the virtual object in this episode."""
        return self._episode_stiffness


class HybridWallEnv(HybridEnv):
    """``hapticgym/HybridWall-v0``: a unilateral virtual wall on the rossa_loadcell device
    (Load-cell paper: 110 mN·m particle brake, DC motor, drum load cell, 1 kHz), stiffness
    log-uniform in the paper's walls 0.4-0.8 N·m/rad. Spaces, reward, episode: :class:`HybridEnv`.
    """


class HybridSpringEnv(HybridEnv):
    """``hapticgym/HybridSpring-v0``: a bilateral spring about ``virtual.position`` on the
    rossa_loadcell device; the motor must pull back where the brake cannot (it only resists).
    Spaces, reward, episode: :class:`HybridEnv`."""

    DEFAULT_VIRTUAL = {"kind": "spring"}


class HybridButtonEnv(HybridEnv):
    """``hapticgym/HybridButton-v0``: the button of Dills et al. Fig. 10 (K1 = 2 N/mm, click at
    2 mm, Fr = 0.1, K2 = 40 N/mm bottoming at 3 mm) on that paper's dills_particle device (5 kHz,
    Dahl particle brake, brake-torque sensor, 3.5 in moment arm). Spaces, reward, episode:
    :class:`HybridEnv`."""

    DEFAULT_PRESET = "dills_particle"
    DEFAULT_VIRTUAL = {"kind": "button"}


class HybridUnknownStiffnessEnv(HybridEnv):
    """``hapticgym/HybridUnknownStiffness-v0``: a wall whose stiffness the controller is not told
    (log-uniform in ``virtual.stiffness_range``, default 0.2-2.0 N·m/rad; the setting of Dills
    et al. appendix B's online estimate). ``info["stiffness"]`` at reset is privileged. Spaces,
    reward, episode: :class:`HybridEnv`."""

    DEFAULT_VIRTUAL = {"kind": "unknown_stiffness"}


class HybridFreeSpaceEnv(HybridEnv):
    """``hapticgym/HybridFreeSpace-v0``: no virtual object (tau_d = 0), the user moves the handle
    sinusoidally (``free_space`` protocol, 2 s): every brake or motor torque is felt drag
    (transparency, docs/design.md, metrics). Spaces, reward, episode: :class:`HybridEnv`."""

    DEFAULT_VIRTUAL = {"kind": "free"}
    DEFAULT_USER = {"protocol": "free_space"}
