"""Action wrappers. :class:`ServoDualLoop`: the phase-shift–torque cascade of Ge et al. §2.3.

The agent commands a target angle (the cam's "phase shift") or a target force; the wrapper runs,
once per env step (one control tick), a position PID (Kp 9.7, Ki 38.7, Kd 0.05, Ge et al. §2.3)
and — in ``mode="dual"`` — a current PI (Kp 2.6, Ki 0.8) inside it, and sends the resulting
armature voltage to the env. ``mode="position"`` is the paper's single loop: the PID's output is
the voltage itself. This is the standard cascade (high-bandwidth current inner loop, position
outer loop), which Ge et al. also describes; its other sentence ("current-regulated outer loop …
position inner loop") is a slip (docs/references.md, misprints).

Interface the wrapped env must offer (``env.unwrapped``) — nothing else is used:

| attribute | meaning |
|-----------|---------|
| ``preset`` | a :class:`~hapticgym.envs.presets.DevicePreset` with ``motor.drive == "voltage"`` |
| ``obs_fields`` | names of the observation entries (SI units, :mod:`hapticgym.envs.spaces`); must contain ``"theta"`` and (dual mode) ``"motor_current"`` |
| ``action_space`` | Box in [-1, 1]: shape (1,) = ``[motor]`` or (2,) = ``[brake, motor]`` (index 1, as :mod:`~hapticgym.envs.spaces`); the motor entry maps to ``a · motor.max_voltage`` |
| ``dt`` (optional) | control period of one step [s]; default ``preset.dt`` |
| ``servo_angle_range`` (optional) | (lo, hi) [rad] that the target action [-1, 1] spans; default ``angle_range`` kwarg |
| ``angle_for_force(F)``, ``force_range`` (only for ``target="force"``) | the device's force-to-angle model inversion (Ge et al. §3.2) |

Put ``ServoDualLoop`` directly on the env (observation wrappers such as NormalizeObservation
outside it): it reads SI measurements. The wrapper's action: ``[target]`` for a motor-only env, ``[brake, target]`` for a hybrid env
(the brake entry passes through unchanged). ``target`` in [-1, 1] spans the angle (or force)
range linearly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .validation import ConfigError, build, param, reject_unknown_kwargs


@dataclass(frozen=True)
class ServoLoopParams:
    """Gains and limits of the cascade (Ge et al. §2.3 unless marked)."""

    pos_kp: float = param(9.7, "V/rad | A/rad", 0.0, 1e6, "position PID Kp (Ge et al. §2.3)")
    pos_ki: float = param(38.7, "V/(rad·s) | A/(rad·s)", 0.0, 1e7, "position PID Ki")
    pos_kd: float = param(0.05, "V·s/rad | A·s/rad", 0.0, 1e4, "position PID Kd")
    # ASSUMPTION: the paper's PID block settings are not printed; Simulink's default derivative
    # filter coefficient N = 100 rad/s (15.9 Hz). 0 = raw difference of the quantized angle.
    derivative_cutoff: float = param(100.0 / (2.0 * math.pi), "Hz", 0.0, 1e5,
                                     "first-order filter on the derivative")
    derivative_on: str = param("measurement", choices=("measurement", "error"),
                               src="derivative of the measured angle avoids set-point kicks")
    cur_kp: float = param(2.6, "V/A", 0.0, 1e6, "current PI Kp (Ge et al. §2.3)")
    cur_ki: float = param(0.8, "V/(A·s)", 0.0, 1e9, "current PI Ki (Ge et al. §2.3)")
    current_limit: float = param(0.0, "A", 0.0, 1e3,
                                 "limit of the current reference; 0 = preset motor.max_current")
    voltage_limit: float = param(0.0, "V", 0.0, 1e4, "0 = preset motor.max_voltage")
    anti_windup: str = param("clamp", choices=("clamp", "back_calculation", "none"),
                             src="clamp: integrate only while the output is not saturated in the "
                                 "direction of the error")
    back_calculation_gain: float = param(1.0, "1/s per unit", 0.0, 1e6,
                                         "tracking gain of back-calculation anti-windup")


_GAINS = tuple(f.name for f in dataclasses.fields(ServoLoopParams))


class _PI:
    """Discrete PI(D) with output limit and anti-windup; ``update(e, dt, d_term)``."""

    def __init__(self, kp: float, ki: float, limit: float, anti_windup: str, kb: float):
        self.kp, self.ki, self.limit, self.aw, self.kb = kp, ki, limit, anti_windup, kb
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def update(self, e: float, dt: float, extra: float = 0.0) -> float:
        u_free = self.kp * e + self.integral + extra
        lim = self.limit
        u = min(max(u_free, -lim), lim)
        if self.aw == "clamp":
            if u == u_free or (u_free > lim and e < 0) or (u_free < -lim and e > 0):
                self.integral += self.ki * e * dt
        elif self.aw == "back_calculation":
            self.integral += (self.ki * e + self.kb * (u - u_free)) * dt
        else:
            self.integral += self.ki * e * dt
        return u


class ServoDualLoop(gym.ActionWrapper):
    """Ge et al.'s position/current cascade as an action wrapper (see the module docstring).

    Args:
        env: an env offering the interface in the module docstring (e.g.
            ``hapticgym/CamForearm-v0``, or a hybrid env on a voltage-driven preset).
        mode: ``"dual"`` (position PID → current reference → current PI → voltage) or
            ``"position"`` (single loop: position PID → voltage).
        target: ``"angle"`` (phase shift, rad) or ``"force"`` (N, through the env's
            ``angle_for_force``).
        angle_range: (lo, hi) [rad] spanned by the target action; default the env's
            ``servo_angle_range``, else ±``preset.mechanics.max_angle``.
        **gains: overrides of :class:`ServoLoopParams` (another name raises ``TypeError``).

    ``info["servo"]`` carries the reference angle, current reference and voltage of the step.
    """

    def __init__(self, env: gym.Env, mode: str = "dual", target: str = "angle",
                 angle_range: tuple[float, float] | None = None, **gains):
        reject_unknown_kwargs("ServoDualLoop", {k: v for k, v in gains.items() if k not in _GAINS},
                              ("env", "mode", "target", "angle_range") + _GAINS)
        super().__init__(env)
        if mode not in ("dual", "position"):
            raise ConfigError(f"ServoDualLoop: mode: must be 'dual' or 'position', got {mode!r}")
        if target not in ("angle", "force"):
            raise ConfigError(f"ServoDualLoop: target: must be 'angle' or 'force', got {target!r}")
        u = env.unwrapped
        preset = getattr(u, "preset", None)
        if preset is None or getattr(preset.motor, "drive", None) != "voltage":
            drive = getattr(getattr(preset, "motor", None), "drive", None)
            raise ConfigError(f"ServoDualLoop: env.unwrapped.preset.motor.drive must be "
                              f"'voltage', got {drive!r}")
        fields = tuple(getattr(u, "obs_fields", ()))
        if "theta" not in fields:
            raise ConfigError(f"ServoDualLoop: env.unwrapped.obs_fields must contain 'theta', "
                              f"got {fields}")
        if mode == "dual" and "motor_current" not in fields:
            raise ConfigError("ServoDualLoop: mode 'dual' needs 'motor_current' in "
                              f"env.unwrapped.obs_fields, got {fields}")
        shape = env.action_space.shape
        if shape not in ((1,), (2,)):
            raise ConfigError(f"ServoDualLoop: env action space must have shape (1,) [motor] or "
                              f"(2,) [brake, motor], got {shape}")
        if target == "force" and not hasattr(u, "angle_for_force"):
            raise ConfigError("ServoDualLoop: target 'force' needs env.unwrapped.angle_for_force")
        self.p = build(ServoLoopParams, gains, "ServoDualLoop")
        self.mode, self.target = mode, target
        self.i_theta = fields.index("theta")
        self.i_current = fields.index("motor_current") if "motor_current" in fields else None
        self.has_brake = shape == (2,)
        self.dt = float(getattr(u, "dt", preset.dt))
        m = preset.motor
        self.vmax = self.p.voltage_limit or m.max_voltage
        self.imax = self.p.current_limit or m.max_current
        if angle_range is None:
            angle_range = getattr(u, "servo_angle_range", None)
        if angle_range is None:
            a = preset.mechanics.max_angle
            angle_range = (-a, a)
        lo, hi = (float(v) for v in angle_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise ConfigError(f"ServoDualLoop: angle_range: need finite lo < hi, got {angle_range}")
        self.angle_range = (lo, hi)
        self.force_range = tuple(getattr(u, "force_range", (0.0, 1.0)))
        p = self.p
        out_lim = self.imax if mode == "dual" else self.vmax
        self.pos = _PI(p.pos_kp, p.pos_ki, out_lim, p.anti_windup, p.back_calculation_gain)
        self.cur = _PI(p.cur_kp, p.cur_ki, self.vmax, p.anti_windup, p.back_calculation_gain)
        self.d_alpha = (1.0 - math.exp(-2 * math.pi * p.derivative_cutoff * self.dt)
                        if p.derivative_cutoff > 0 else 1.0)
        n = 2 if self.has_brake else 1
        self.action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        self._obs = None
        self._reset_state()

    # ------------------------------------------------------------- mapping
    def target_to_action(self, value: float) -> float:
        """Target angle [rad] (or force [N]) to the wrapper's target action in [-1, 1]."""
        lo, hi = self.angle_range if self.target == "angle" else self.force_range
        return float(np.clip(2.0 * (value - lo) / (hi - lo) - 1.0, -1.0, 1.0))

    def reference_angle(self, a: float) -> float:
        """The reference angle [rad] for a target action a in [-1, 1]."""
        a = min(max(float(a), -1.0), 1.0)
        lo, hi = self.angle_range if self.target == "angle" else self.force_range
        value = lo + 0.5 * (a + 1.0) * (hi - lo)
        if self.target == "force":
            return float(self.env.unwrapped.angle_for_force(value))
        return value

    # ---------------------------------------------------------------- loop
    def _reset_state(self) -> None:
        self.pos.reset()
        self.cur.reset()
        self.d_state = 0.0
        self.prev_theta = None
        self.prev_error = None
        self.theta_ref = 0.0
        self.i_ref = 0.0
        self.voltage = 0.0

    def control(self, theta_ref: float, theta: float, current: float | None) -> float:
        """One control tick of the cascade; returns the armature voltage [V]."""
        dt, p = self.dt, self.p
        e = theta_ref - theta
        if p.derivative_on == "measurement":
            raw = 0.0 if self.prev_theta is None else -(theta - self.prev_theta) / dt
        else:
            raw = 0.0 if self.prev_error is None else (e - self.prev_error) / dt
        self.prev_theta, self.prev_error = theta, e
        self.d_state += self.d_alpha * (raw - self.d_state)
        u = self.pos.update(e, dt, p.pos_kd * self.d_state)
        if self.mode == "position":
            self.i_ref = float("nan")
            v = u
        else:
            self.i_ref = u
            v = self.cur.update(u - current, dt)
        self.theta_ref, self.voltage = theta_ref, v
        return v

    def action(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action: must be finite, got {a.tolist()}")
        obs = self._obs
        theta = float(obs[self.i_theta])
        current = float(obs[self.i_current]) if self.i_current is not None else None
        v = self.control(self.reference_angle(a[-1]), theta, current)
        a_motor = v / self.env.unwrapped.preset.motor.max_voltage  # env: a * max_voltage
        if self.has_brake:
            return np.array([np.clip(a[0], -1.0, 1.0), a_motor], dtype=np.float32)
        return np.array([a_motor], dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        self._reset_state()
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(self.action(action))
        self._obs = obs
        info = dict(info)
        info["servo"] = {"theta_ref": self.theta_ref, "i_ref": self.i_ref, "voltage": self.voltage}
        return obs, reward, terminated, truncated, info


def step_metrics(t: np.ndarray, y: np.ndarray, target: float, start: float = 0.0,
                 band: float = 0.02) -> dict:
    """Overshoot [%], settling time [s] into ±band of the step, final error of a step response."""
    step = target - start
    over = (np.max((y - start) * np.sign(step)) - abs(step)) / abs(step) * 100.0
    outside = np.nonzero(np.abs(y - target) > band * abs(step))[0]
    settle = float(t[outside[-1]]) if len(outside) else 0.0
    if len(outside) and outside[-1] == len(y) - 1:
        settle = float("inf")
    return {"overshoot_pct": float(max(over, 0.0)), "settling_s": settle,
            "final_error": float(y[-1] - target)}


def servo_step_response(env: gym.Env, target: float, mode: str = "dual", seed: int = 0,
                        **loop_kwargs) -> dict:
    """Drive ``ServoDualLoop(env, mode)`` with a constant target angle [rad] until the episode
    ends; returns arrays t, theta (true angle from ``info["alpha"]`` or the observation),
    current, voltage, and :func:`step_metrics` plus the peak |current|."""
    w = ServoDualLoop(env, mode=mode, **loop_kwargs)
    obs, _ = w.reset(seed=seed)
    theta0 = float(obs[w.i_theta])
    a = np.array([w.target_to_action(target)] if not w.has_brake
                 else [-1.0, w.target_to_action(target)], dtype=np.float32)
    rows = []
    done = False
    while not done:
        obs, _, term, trunc, info = w.step(a)
        done = term or trunc
        th = info.get("alpha", float(obs[w.i_theta]))
        cur = info.get("motor_current", float(obs[w.i_current]) if w.i_current is not None
                       else float("nan"))
        rows.append((info.get("t", len(rows) * w.dt + w.dt), th, cur, w.voltage))
    t, th, cur, v = (np.array(c) for c in zip(*rows))
    out = {"t": t, "theta": th, "current": cur, "voltage": v}
    out.update(step_metrics(t, th, target, theta0))
    out["peak_current"] = float(np.max(np.abs(cur)))
    return out
