"""Observation/action design choices for learning, as Gymnasium wrappers (not env forks).

Applied by :func:`wrap_env` in this fixed order (innermost first), each optional:

| wrapper              | config key                | what it does |
|----------------------|---------------------------|--------------|
| `PartitionAction`    | `wrappers.action.mode`    | `brake_fraction`: a0 in [-1, 1] -> f = (a0+1)/2; brake request f·abs(tau_d), motor (1-f)·tau_d (+ a1·residual_scale·max motor torque if `motor: residual`, only while tau_d ≠ 0 if `motor: contact_residual`; or tau_d - measured brake torque if `measured_brake`); `brake_gate: feasible` zeroes the brake request every tick the measured brake torque cannot render tau_d (`baselines.base.brake_feasible`, Dills et al. §I.B); `brake_gate: outward` once the encoder says the handle has moved out by `release_distance` (`OutwardGate`). The device physics still decides what the brake does: a stuck brake at release is stiction the agent must learn to avoid. |
| `VibrationPenalty`   | `wrappers.vibration_penalty` | training reward only: minus w·((tau_r,t - tau_r,t-1)/rated brake torque)^2 per tick, from the privileged `info` torques, on top of the env's own vibration term (`hapticgym.envs.metrics.vibration_term`, 0.01 of it per tick at 1 kHz) |
| `PartitionAction`    | `wrappers.action.mode: baseline_residual` | residual RL on a published partitioner (`action.baseline`, e.g. `loadcell_deltaF`): env action = the baseline's action + `residual_scale`·a, clipped; a = 0 is the baseline. `residual_form: relative`: the baseline's brake request times (1 + `residual_scale`·a₀), its motor command times clip(1 + `residual_motor_scale`·a₁, 0, 1): the agent rescales the baseline's brake (at most by `residual_brake_max`; 1: only weakens it), only weakens its motor, never holds a brake the baseline released |
| `ActionRepeat`       | `wrappers.action_repeat`  | hold each agent action for k control ticks, rewards summed (shorter horizon) |
| `CurriculumWrapper`  | `wrappers.curriculum`     | draw the episode's wall stiffness from the soft end of the env's `stiffness_range`, widening (in log K) from `start_fraction` of the range to all of it over `steps` env steps |
| `ScaleObservation`   | `wrappers.scale_obs`      | divide each SI field by its device scale (torques by the larger actuator rating, currents by their limits, omega by 10 rad/s); clip to ±10 |
| `HistoryObservation` | `wrappers.history`        | concatenate the last n (scaled) observations, oldest first (the force drop before a release is visible in a history, the load-cell paper's δF) |

The same transforms drive :class:`AgentPolicy`, which turns a trained SB3 model back into a
policy on the *bare* env (``reset()``/``predict(obs)`` returning the env's action), so the
evaluation commands score agents and baselines through one code path.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from hapticgym.baselines import baseline_class
from hapticgym.baselines.base import brake_feasible
from hapticgym.envs.metrics import vibration_term
from hapticgym.envs.spaces import commands_to_action
from hapticgym.envs.validation import ConfigError

OMEGA_SCALE = 10.0  # rad/s, ASSUMPTION: handle speeds in the press/release protocol are O(1-10)
CLIP = 10.0


def _unwrapped_contract(env: gym.Env, what: str):
    u = env.unwrapped
    preset = getattr(u, "preset", None)
    fields = getattr(u, "obs_fields", None)
    if preset is None or fields is None:
        raise ConfigError(f"wrappers: {what}: needs a hapticgym env (with preset and obs_fields), "
                          f"got {type(u).__name__}")
    return preset, tuple(fields)


# --------------------------------------------------------------------------------- transforms
class OutwardGate:
    """Brake release from the encoder alone, for n devices (arrays [n], float64).

    In contact the handle's depth is x = -sgn(tau_d) theta [rad] (tau_d pushes it out). A play
    operator of width ``distance`` [rad] follows x: pushed in (x above its upper edge), the
    brake may hold; pulled out by more than ``distance`` below that edge, the gate closes until
    the handle has moved in by ``distance`` again. A held brake's presliding lets the handle
    move out before the brake slips, so the pull that ends a hold shows in the angle. A new
    contact (sgn(tau_d) changes) restarts the operator at the handle; out of contact the gate is
    open (the request f |tau_d| is zero there anyway). Every operation is exact or a single
    float64 rounding, so the exports give the same decisions."""

    def __init__(self, n: int, distance: float):
        self.d = float(distance)
        self.sgn = np.zeros(n)
        self.p = np.zeros(n)
        self.inward = np.zeros(n, dtype=bool)

    def reset(self, mask=None) -> None:
        m = slice(None) if mask is None else mask
        self.sgn[m] = 0.0
        self.p[m] = 0.0
        self.inward[m] = False

    def __call__(self, theta, tau_d) -> np.ndarray:
        """Whether the brake may hold now (bool [n])."""
        s = np.sign(tau_d)
        x = -s * theta
        new = s != self.sgn
        p = np.where(new, x, self.p)
        inward = self.inward | new
        deeper = x > p
        out = x < p - self.d
        self.p = np.where(deeper, x, np.where(out, x + self.d, p))
        self.inward = deeper | (inward & ~out)
        self.sgn = s
        return self.inward | (s == 0.0)


class Partition:
    """Agent action -> env action for the brake-fraction parameterization."""

    def __init__(self, fields: tuple[str, ...], preset, params):
        if preset.motor.drive != "current":
            raise ConfigError("wrappers: action: brake_fraction needs a current-driven motor "
                              f"(preset {preset.name} drives it by voltage)")
        if "tau_d" not in fields:
            raise ConfigError("wrappers: action: brake_fraction needs tau_d in the observation")
        if params.measured_brake and "brake_torque" not in fields:
            raise ConfigError("wrappers: action: measured_brake needs the brake_torque sensor "
                              f"(preset {preset.name}, fields {', '.join(fields)})")
        self.i_tau = fields.index("tau_d")
        if params.brake_gate == "feasible" and "brake_torque" not in fields:
            raise ConfigError("wrappers: action: brake_gate feasible needs the brake_torque "
                              f"sensor (preset {preset.name}, fields {', '.join(fields)})")
        self.i_brake = fields.index("brake_torque") if params.measured_brake else -1
        self.i_gate = fields.index("brake_torque") if params.brake_gate == "feasible" else -1
        self.i_omega = fields.index("omega")
        self.i_theta = fields.index("theta")
        self.outward = (OutwardGate(1, params.release_distance)
                        if params.brake_gate == "outward" else None)
        self.p = params
        self.preset = preset
        self.to_action = commands_to_action
        self.tm = preset.motor.max_output_torque

    def reset(self) -> None:
        if self.outward is not None:
            self.outward.reset()

    def __call__(self, a: np.ndarray, raw_obs: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(a, dtype=np.float64).reshape(-1), -1.0, 1.0)
        tau_d = float(raw_obs[self.i_tau])
        f = 0.5 * (a[0] + 1.0)
        brake = f * abs(tau_d)
        if self.i_gate >= 0 and not brake_feasible(float(raw_obs[self.i_gate]), tau_d,
                                                   float(raw_obs[self.i_omega])):
            brake = 0.0
        if self.outward is not None and not self.outward(
                np.array([float(raw_obs[self.i_theta])]), np.array([tau_d]))[0]:
            brake = 0.0
        if self.i_brake >= 0:
            motor = tau_d - float(raw_obs[self.i_brake])
        else:
            motor = (1.0 - f) * tau_d
        if self.p.motor == "residual" or (self.p.motor == "contact_residual" and tau_d != 0.0):
            motor += float(a[1]) * self.p.residual_scale * self.tm
        ab, am = self.to_action(brake, motor, self.preset)
        return np.array([ab, am], dtype=np.float32)


class BaselineResidual:
    """Agent action -> env action as a residual on a published partitioner: the baseline's own
    env action (with its internal state, e.g. the delta-F window) changed by the agent's action
    (:func:`residual_on_baseline`). A zero agent action is the baseline itself."""

    def __init__(self, fields: tuple[str, ...], preset, params):
        self.base = baseline_class(params.baseline)(preset, fields)
        self.scale = params.residual_scale
        self.form = params.residual_form
        self.motor_scale = params.residual_motor_scale
        self.brake_max = params.residual_brake_max

    def reset(self) -> None:
        self.base.reset()

    def __call__(self, a: np.ndarray, raw_obs: np.ndarray) -> np.ndarray:
        b, _ = self.base.predict(np.asarray(raw_obs))
        return residual_on_baseline(b, a, self.scale, self.form, self.motor_scale,
                                    self.brake_max)


def residual_on_baseline(base_action, a, scale: float, form: str = "absolute",
                         motor_scale: float | None = None,
                         brake_max: float | None = None) -> np.ndarray:
    """Env action(s) ``(..., 2)`` [brake, motor] in [-1, 1] from a baseline's env action(s) and
    the agent's action(s) ``a`` (clipped to [-1, 1]); the single and the batched path use it.
    ``motor_scale`` (None: ``scale``) is the motor's scale; ``brake_max`` (None: no bound but
    ``1 + scale``) the largest factor on the brake request in the relative form.

    ``absolute``: ``base + scale * a``. ``relative``: each of the baseline's commands is
    rescaled: the brake request u = (base0 + 1)/2 (a share of the rated torque) becomes
    ``u * (1 + scale * a0)`` and the motor command ``base1 * clip(1 + motor_scale * a1, 0, 1)``:
    the agent may strengthen or weaken the (passive) brake, and only weaken the (active) motor,
    so it cannot make the device more active than the baseline. Where the baseline releases the
    brake it stays released, and where it asks no torque of an actuator the agent adds none.
    """
    base = np.asarray(base_action, dtype=np.float64)
    a = np.clip(np.asarray(a, dtype=np.float64).reshape(base.shape), -1.0, 1.0)
    sm = scale if motor_scale is None else motor_scale
    out = np.empty_like(base)
    if form == "relative":
        f0 = 1.0 + scale * a[..., 0]
        if brake_max is not None:  # e.g. 1: the agent may only weaken the brake
            f0 = np.minimum(f0, brake_max)
        u = np.clip(0.5 * (base[..., 0] + 1.0) * f0, 0.0, 1.0)
        out[..., 0] = 2.0 * u - 1.0
        out[..., 1] = base[..., 1] * np.clip(1.0 + sm * a[..., 1], 0.0, 1.0)
    else:
        out[..., 0] = base[..., 0] + scale * a[..., 0]
        out[..., 1] = base[..., 1] + sm * a[..., 1]
    return np.clip(out, -1.0, 1.0).astype(np.float32)


def make_partition(fields: tuple[str, ...], preset, params):
    """The action transform of ``wrappers.action`` (None for raw actions)."""
    if params.mode == "brake_fraction":
        return Partition(fields, preset, params)
    if params.mode == "baseline_residual":
        return BaselineResidual(fields, preset, params)
    return None


def obs_scales(fields: tuple[str, ...], preset) -> np.ndarray:
    """Device scale of each observation field (SI units of the field)."""
    t = max(preset.brake.rated_torque, preset.motor.max_output_torque)
    table = {"theta": 1.0, "omega": OMEGA_SCALE, "tau_d": t, "brake_torque": t, "user_torque": t,
             "brake_current": preset.brake.rated_current, "motor_current": preset.motor.max_current,
             "last_brake": 1.0, "last_motor": 1.0}
    return np.array([table.get(f, 1.0) for f in fields], dtype=np.float64)


class History:
    def __init__(self, n: int):
        self.n = n
        self.buf: deque = deque(maxlen=n)

    def reset(self, obs: np.ndarray) -> np.ndarray:
        self.buf.clear()
        for _ in range(self.n):
            self.buf.append(obs)
        return self.get()

    def push(self, obs: np.ndarray) -> np.ndarray:
        self.buf.append(obs)
        return self.get()

    def get(self) -> np.ndarray:
        return np.concatenate(list(self.buf)).astype(np.float32)


# ----------------------------------------------------------------------------------- wrappers
class PartitionAction(gym.Wrapper):
    """Brake-fraction or baseline-residual action parameterization (see module table).
    Action: Box[-1, 1]^2."""

    def __init__(self, env: gym.Env, params):
        super().__init__(env)
        preset, fields = _unwrapped_contract(env, "action")
        self.partition = make_partition(fields, preset, params)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._obs = None

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        self.partition.reset()
        self._obs = obs
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(self.partition(action, self._obs))
        self._obs = obs
        return obs, r, term, trunc, info


class VibrationPenalty(gym.Wrapper):
    """Reward shaping: r - weight * :func:`~hapticgym.envs.metrics.vibration_term` each tick
    (``info["vibration_penalty"]``), on top of the env's own vibration term."""

    def __init__(self, env: gym.Env, weight: float):
        super().__init__(env)
        preset, _ = _unwrapped_contract(env, "vibration_penalty")
        self.weight = float(weight)
        self.rated = preset.brake.rated_torque
        self._prev = 0.0

    def reset(self, **kw):
        self._prev = 0.0
        return self.env.reset(**kw)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        tau_r = float(info["tau_brake"]) + float(info["tau_motor"])
        v = vibration_term(tau_r, self._prev, self.rated)
        self._prev = tau_r
        info["vibration_penalty"] = v
        return obs, float(r) - self.weight * v, term, trunc, info


class ActionRepeat(gym.Wrapper):
    """Hold each action for ``k`` ticks; the reward is the sum, info the last tick's."""

    def __init__(self, env: gym.Env, k: int):
        super().__init__(env)
        self.k = int(k)

    def step(self, action):
        total = 0.0
        for _ in range(self.k):
            obs, r, term, trunc, info = self.env.step(action)
            total += float(r)
            if term or trunc:
                break
        return obs, total, term, trunc, info


class ScaleObservation(gym.ObservationWrapper):
    """Divide each field by its device scale and clip to ±10 (fixed, not running statistics)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        preset, fields = _unwrapped_contract(env, "scale_obs")
        self.scale = obs_scales(fields, preset)
        n = len(fields)
        self.observation_space = gym.spaces.Box(-CLIP, CLIP, (n,), np.float32)

    def observation(self, obs):
        return scale(obs, self.scale)


def scale(obs: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(obs, dtype=np.float64) / s, -CLIP, CLIP).astype(np.float32)


class HistoryObservation(gym.Wrapper):
    """Concatenate the last ``n`` observations (oldest first); filled with the first at reset."""

    def __init__(self, env: gym.Env, n: int):
        super().__init__(env)
        self.hist = History(n)
        sp = env.observation_space
        self.observation_space = gym.spaces.Box(np.tile(sp.low, n), np.tile(sp.high, n),
                                                (sp.shape[0] * n,), np.float32)

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        return self.hist.reset(np.asarray(obs, dtype=np.float32)), info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return self.hist.push(np.asarray(obs, dtype=np.float32)), r, term, trunc, info


class CurriculumWrapper(gym.Wrapper):
    """Widen the per-episode wall/spring stiffness from the easy end of the env's range.

    The env draws K log-uniform in ``env.unwrapped.stiffness_range`` = [lo, hi]; this wrapper
    instead draws K log-uniform in [lo, lo·(hi/lo)^g] with g = start + (1 - start)·min(1, s /
    steps) at env step s (counted per env instance) and passes it as
    ``reset(options={"stiffness": K})``. Soft walls first: the motor alone renders them, so
    the agent first learns to render, then where the brake must take over."""

    def __init__(self, env: gym.Env, params):
        super().__init__(env)
        rng = getattr(env.unwrapped, "stiffness_range", None)
        if rng is None:
            raise ConfigError("wrappers: curriculum: needs an env with a per-episode stiffness "
                              "range (virtual kind wall or spring without a fixed stiffness)")
        self.p = params
        self.lo, self.hi = float(rng[0]), float(rng[1])
        self.steps = 0
        self._rng = np.random.default_rng()

    def current_range(self) -> tuple[float, float]:
        g = self.p.start_fraction + (1 - self.p.start_fraction) * min(
            1.0, self.steps / max(self.p.steps, 1))
        return self.lo, self.lo * (self.hi / self.lo) ** g

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        lo, hi = self.current_range()
        options = dict(options or {})
        options.setdefault("stiffness", math.exp(self._rng.uniform(math.log(lo), math.log(hi))))
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.steps += 1
        return self.env.step(action)


def wrap_env(env: gym.Env, wp) -> gym.Env:
    """Apply the configured wrappers (``WrapperParams``) in the documented order."""
    if wp.action.mode in ("brake_fraction", "baseline_residual"):
        env = PartitionAction(env, wp.action)
    elif wp.action.measured_brake or wp.action.motor != "complement":
        raise ConfigError("wrappers: action: motor/measured_brake apply to mode brake_fraction")
    if wp.vibration_penalty > 0:
        env = VibrationPenalty(env, wp.vibration_penalty)
    if wp.curriculum.steps > 0:
        env = CurriculumWrapper(env, wp.curriculum)
    if wp.action_repeat > 1:
        env = ActionRepeat(env, wp.action_repeat)
    if wp.scale_obs:
        env = ScaleObservation(env)
    if wp.history > 1:
        env = HistoryObservation(env, wp.history)
    return env


# ---------------------------------------------------------------------------- agent as policy
class AgentPolicy:
    """A trained SB3 model + its wrappers as a policy on the bare env.

    ``predict(obs)`` takes the env's raw observation and returns the env's action, mirroring
    :func:`wrap_env` exactly (same transforms; decisions every ``action_repeat`` ticks), so
    evaluation code treats agents like the baselines. Call ``reset()`` at each episode start
    (or pass ``episode_start=True``)."""

    def __init__(self, model, wp, fields: tuple[str, ...], preset, name: str = "agent",
                 env_fields: tuple[str, ...] | None = None):
        self.model = model
        self.name = name
        self.wp = wp
        self.trained_preset = preset  # the device its fixed transforms are built for
        self.device_note = None  # set by load_agent when the env's device differs
        self.fields = tuple(fields) if fields is not None else None  # None: a foreign env
        # an env that measures more (device sensors) than the agent was trained on (light):
        # the agent sees only its own fields
        self.select = None
        if env_fields is not None and tuple(env_fields) != tuple(fields):
            missing = [f for f in fields if f not in env_fields]
            if missing:
                raise ConfigError(f"{name}: the env does not measure {', '.join(missing)} "
                                  f"(trained on {', '.join(fields)})")
            self.select = np.array([list(env_fields).index(f) for f in fields])
        self.partition = make_partition(fields, preset, wp.action)
        self.scale = obs_scales(fields, preset) if wp.scale_obs else None
        self.hist = History(wp.history) if wp.history > 1 else None
        self.recurrent = hasattr(model, "policy") and "Recurrent" in type(model.policy).__name__
        self.reset()

    def reset(self) -> None:
        if self.partition is not None:
            self.partition.reset()
        self._started = False
        self._tick = 0
        self._agent_action = None
        self._state = None

    def _agent_obs(self, obs: np.ndarray, first: bool) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        if self.scale is not None:
            o = scale(o, self.scale)
        if self.hist is not None:
            o = self.hist.reset(o) if first else self.hist.push(o)
        return o

    def predict(self, observation, state: Any = None, episode_start=None,
                deterministic: bool = True):
        obs = np.asarray(observation).reshape(-1)
        if self.select is not None:
            obs = obs[self.select]
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        first = not self._started
        if first or self._tick % self.wp.action_repeat == 0:
            o = self._agent_obs(obs, first)
            if self.recurrent:
                a, self._state = self.model.predict(o, state=self._state,
                                                    episode_start=np.array([first]),
                                                    deterministic=deterministic)
            else:
                a, _ = self.model.predict(o, deterministic=deterministic)
            self._agent_action = np.asarray(a, dtype=np.float32).reshape(-1)
            self._started = True
        self._tick += 1
        a = self._agent_action
        if self.partition is not None:
            a = self.partition(a, obs)
        return np.asarray(a, dtype=np.float32), state
