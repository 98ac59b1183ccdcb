"""Gymnasium environments for the wearable cam–forearm device of Ge et al.

``hapticgym/CamForearm-v0``: the SG90 servo turns a cam whose short end presses into the
forearm's soft tissue; the agent drives the armature voltage and must render the target force
of a scripted virtual-training scenario (collisions on the inner, outer and front side of the
arm, Ge et al. §3.2 and Fig. 27). ``hapticgym/CamForearmHybrid-v0`` adds a brake on the cam shaft
(none of the papers has one): e.g. the brake holds a steady press while the motor handles the
transients. Wrap either in :class:`hapticgym.envs.wrappers.ServoDualLoop` to command a target
angle or force through the paper's position/current cascade.
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .device.cam import CamDevice, CamParams, load_cam_params, long_end_force
from .presets import DevicePreset, load_preset
from .spaces import action_to_commands
from .streams import spawn_stream
from .validation import ConfigError, build, param, reject_unknown_kwargs

# Target forces of the paper's virtual collisions (Ge et al. §3.2): inner 11.57 N at 59.4 deg,
# outer 11.86 N at 60.1 deg, front 32.37 N at 90.7 deg. A scenario keeps their *ratios* to the
# front collision and scales them to the force this device can render (its peak force).
SIDE_FRACTION = {"inner": 11.57 / 32.37, "outer": 11.86 / 32.37, "front": 1.0}
SIDES = tuple(SIDE_FRACTION)
_KWARGS = ("preset", "cam", "scenario", "schedule", "reward_weights", "contact", "load_torque",
           "substeps", "start_noise", "tail", "duration", "render_mode")


@dataclass(frozen=True)
class ScenarioParams:
    """A virtual-training episode: a scripted schedule of collisions (randomised per reset)."""

    n_collisions: int = param(3, "", 1, 100, "collisions per episode")
    sides: tuple[str, ...] = param(SIDES, src="sides drawn from (inner, outer, front)")
    intensity_min: float = param(0.6, "", 0.0, 1.0, "collision intensity drawn in [min, max]")
    intensity_max: float = param(1.0, "", 0.0, 1.0, "collision intensity drawn in [min, max]",
                                 lo_open=True)
    front_fraction: float = param(0.95, "", 0.0, 1.0,
                                  "front-collision target as a fraction of the peak force "
                                  "(the peak itself is a turning point, dF/dα = 0)", lo_open=True)
    lead_in: float = param(0.2, "s", 0.0, 10.0, "free time before the first collision")
    gap_min: float = param(0.3, "s", 0.0, 10.0, "pause between collisions")
    gap_max: float = param(0.6, "s", 0.0, 10.0, "pause between collisions")
    hold_min: float = param(0.3, "s", 0.0, 10.0, "contact duration", lo_open=True)
    hold_max: float = param(0.6, "s", 0.0, 10.0, "contact duration", lo_open=True)
    rise_time: float = param(0.03, "s", 0.0, 1.0, "ASSUMPTION: target onset ramp (raised cosine)")
    release_time: float = param(0.05, "s", 0.0, 1.0, "ASSUMPTION: target release ramp")

    def check(self, where: str) -> None:
        for s in self.sides:
            if s not in SIDE_FRACTION:
                raise ConfigError(f"{where}: sides: unknown side {s!r}; allowed: "
                                  + ", ".join(SIDES))
        if not self.sides:
            raise ConfigError(f"{where}: sides: need at least one side")
        for lo, hi in (("intensity_min", "intensity_max"), ("gap_min", "gap_max"),
                       ("hold_min", "hold_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ConfigError(f"{where}: {lo}: must be <= {hi}, got {getattr(self, lo):g} > "
                                  f"{getattr(self, hi):g}")


@dataclass(frozen=True)
class RewardWeights:
    """reward = −(tracking · e² + overshoot · o² + energy · P / 1 W), e = (F − F_d)/10 N,
    o = max(0, F − F_d)/10 N (pressing harder than asked: the paper's safety concern)."""

    tracking: float = param(1.0, "", 0.0, 1e6, "weight of the squared force error")
    overshoot: float = param(2.0, "", 0.0, 1e6, "extra weight of the squared excess force")
    energy: float = param(0.01, "", 0.0, 1e6, "weight of the electrical power drawn")


FORCE_SCALE = 10.0  # [N] normalisation of the force terms
POWER_SCALE = 1.0   # [W] normalisation of the energy term


@dataclass(frozen=True)
class Collision:
    side: str
    intensity: float
    start: float   # [s]
    hold: float    # [s] time at the full target
    target: float  # [N]


class CamForearmEnv(gym.Env):
    """
    ## Description

    The wearable force-feedback device of Ge et al.: an SG90 micro servo (DC motor,
    20:1 gears) turns a cam below the forearm. The cam's short end (a parabolic lobe, eq. 1)
    presses into the soft tissue of the forearm (ellipse a = 20, b = 15, scaled to mm) once it
    passes 38°; the tissue is a compliant contact F_N = k (l_θ − l₀), k = E·A/L (eq. 2-3), with
    Coulomb friction μ = 0.25 (eq. 4), evaluated every physics substep from a table of pymunk
    penetration queries (:class:`~hapticgym.envs.device.cam.ContactTable`); the contact's
    reaction torque loads the motor (eq. 6-7). An episode is a
    virtual-training scenario (§3.2, Fig. 27): a scripted schedule of collisions on the inner,
    outer or front side of the arm, each asking the device to render a target force for a while.
    The long end of the cam acts on the side of the arm through the strap (eq. 5); it has no
    geometric contact here, and its eq. 5 force for the applied voltage is reported in ``info``.

    Measured against the paper (``hapticgym cam-curve``): first contact at 38° as stated; the
    force at 59.4° / 60.1° / 90.7° is 8.1 / 8.5 / 21.2 N against the paper's 11.57 / 11.86 /
    32.37 N (the shape matches, the magnitude is ~30 % lower: the lobe tip reaches only
    1.89 mm past the 11 mm base circle in this geometry; see :mod:`~hapticgym.envs.device.cam`).

    ## Action Space

    | variant | shape | index | name  | maps to |
    |---------|-------|-------|-------|---------|
    | CamForearm-v0 | (1,) | 0 | motor | armature voltage a · max_voltage (4.8 V) |
    | CamForearmHybrid-v0 | (2,) | 0 | brake | brake torque request (a + 1)/2 · rated_torque [N·m] |
    | CamForearmHybrid-v0 | (2,) | 1 | motor | armature voltage a · max_voltage [V] |

    float32 Box in [-1, 1]; out-of-range actions are clipped (``info["action_clipped"]``),
    NaN/inf raise ``ValueError``. :class:`~hapticgym.envs.wrappers.ServoDualLoop` turns this
    into a target angle or force command.

    ## Observation Space

    float32 Box, fields listed in ``env.unwrapped.obs_fields`` (SI units):

    | field | unit | meaning |
    |-------|------|---------|
    | theta | rad | cam (servo) angle, quantized by the preset's encoder |
    | omega | rad/s | velocity estimate |
    | force_d | N | target force of the current collision (0 between collisions) |
    | brake_current | A | brake coil current (hybrid only) |
    | motor_current | A | armature current |
    | last_brake | - | previous brake action (hybrid only) |
    | last_motor | - | previous motor action |

    The device has no force sensor (the paper measured force only on a test rig): the rendered
    force, normal force, penetration and true angle are in ``info``.

    ## Rewards

    ``r = −(w_t e² + w_o o² + w_e P / 1 W)`` with e = (F − F_d)/10 N, o = max(0, F − F_d)/10 N
    (overshoot: pressing harder than intended) and P the electrical power drawn (motor v·i when
    positive, plus brake coil R i²). Weights: ``reward_weights`` (default 1, 2, 0.01). Each
    term is in ``info["terms"]`` per step and summed in ``info["episode_terms"]``.

    ## Starting State

    Cam at rest at 0 rad (the short end 38° before first contact) ± ``start_noise``.

    ## Episode End

    Truncation when the collision schedule is over (``episode_length`` [s] after the last
    release). Termination if the simulation leaves its valid range (|θ| > max_angle, |ω| >
    max_speed, non-finite state), reason in ``info["termination_reason"]`` (None otherwise).

    ## Arguments

    | kwarg | default | meaning |
    |-------|---------|---------|
    | preset | "ge_cam" | device preset name or YAML path (motor must be voltage-driven) |
    | cam | None | overrides of the ``cam:`` section (mapping), e.g. ``{"scale_mm": 1.0}`` |
    | scenario | None | overrides of :class:`ScenarioParams` (mapping) |
    | schedule | None | fixed list of collisions ``{side, intensity, start, hold}`` (no randomisation) |
    | reward_weights | None | overrides of :class:`RewardWeights` |
    | contact | True | False removes the forearm (free-space servo tests) |
    | load_torque | 0.0 | constant load torque on the shaft [N·m] (Ge et al.: 1.5e-3 nominal) |
    | substeps | None | physics substeps per tick (default: preset) |
    | start_noise | 0.0 | uniform noise on the start angle [rad] |
    | tail | 0.3 | time after the last collision [s] |
    | duration | None | fixed episode length [s] instead (e.g. servo step tests) |
    | render_mode | None | ``"rgb_array"``: forearm, cam and force bars as uint8 frames |

    A bad value raises one ``ConfigError`` naming the key and allowed range; an unknown kwarg
    raises Python's usual ``TypeError`` ("got an unexpected keyword argument") followed by the
    allowed names.

    ``gym.make("hapticgym/CamForearm-v0", scenario={"n_collisions": 5})``; ``reset(options=
    {"schedule": [...]})`` fixes one episode's collisions.

    ## Version History

    * v0: initial version (Ge et al. geometry, tangent-blend scale, k = E·A/L = 10.9 N/mm).
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 50}
    with_brake = False

    def __init__(self, preset: str | DevicePreset = "ge_cam", cam: dict | None = None,
                 scenario: dict | None = None, schedule: list | None = None,
                 reward_weights: dict | None = None, contact: bool = True,
                 load_torque: float = 0.0, substeps: int | None = None,
                 start_noise: float = 0.0, tail: float = 0.3, duration: float | None = None,
                 render_mode: str | None = None, **unknown):
        reject_unknown_kwargs(type(self).__name__, unknown, _KWARGS)
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode: must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.preset = preset if isinstance(preset, DevicePreset) else load_preset(preset)
        base = self._preset_cam_params(preset)
        if cam:
            from .validation import as_mapping
            merged = as_mapping(base)
            merged.update(cam)
            base = build(CamParams, merged, "cam")
        self.cam_params = base
        self.scenario = build(ScenarioParams, scenario or {}, "scenario")
        self.weights = build(RewardWeights, reward_weights or {}, "reward_weights")
        if not (isinstance(load_torque, (int, float)) and 0.0 <= load_torque <= 10.0):
            raise ConfigError(f"load_torque: must be in [0, 10] N·m, got {load_torque!r}")
        if not (isinstance(start_noise, (int, float)) and 0.0 <= start_noise <= 0.5):
            raise ConfigError(f"start_noise: must be in [0, 0.5] rad, got {start_noise!r}")
        if not (isinstance(tail, (int, float)) and 0.0 <= tail <= 10.0):
            raise ConfigError(f"tail: must be in [0, 10] s, got {tail!r}")
        if duration is not None and not (isinstance(duration, (int, float))
                                         and 0.0 < duration <= 1e4):
            raise ConfigError(f"duration: must be in (0, 1e4] s, got {duration!r}")
        self.duration = None if duration is None else float(duration)
        if substeps is not None and not (isinstance(substeps, int) and 1 <= substeps <= 1000):
            raise ConfigError(f"substeps: must be an integer in [1, 1000], got {substeps!r}")
        self.fixed_schedule = self._check_schedule(schedule, "schedule") if schedule else None
        self.device = CamDevice(self.preset, self.cam_params, brake=self.with_brake,
                                contact=contact, load_torque=float(load_torque),
                                substeps=substeps)
        self.dt = self.preset.dt
        self.start_noise, self.tail = float(start_noise), float(tail)
        g = self.device.geom
        self.peak_force = g.static_force(g.peak_angle)
        self.servo_angle_range = (0.0, g.peak_angle)  # for target-angle wrappers [rad]
        self.force_range = (0.0, self.peak_force * self.scenario.front_fraction)
        self._build_force_table()

        m = self.preset.mechanics
        self.action_fields = ("brake", "motor") if self.with_brake else ("motor",)
        self.obs_fields = (("theta", "omega", "force_d", "brake_current", "motor_current",
                            "last_brake", "last_motor") if self.with_brake else
                           ("theta", "omega", "force_d", "motor_current", "last_motor"))
        imax = self.preset.motor.max_current
        bounds = {"theta": m.max_angle, "omega": m.max_speed, "force_d": 100.0,
                  "motor_current": imax, "brake_current": 2.0 * self.preset.brake.rated_current,
                  "last_brake": 1.0, "last_motor": 1.0}
        hi = np.array([bounds[f] for f in self.obs_fields], dtype=np.float32)
        lo = -hi
        lo[self.obs_fields.index("force_d")] = 0.0
        if self.with_brake:
            lo[self.obs_fields.index("brake_current")] = 0.0
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (len(self.action_fields),), dtype=np.float32)
        self.schedule: list[Collision] = []
        self.last_action = np.zeros(len(self.action_fields))

    @staticmethod
    def _preset_cam_params(preset) -> CamParams:
        """The ``cam:`` section of the preset's YAML (defaults = Ge et al. if it has none)."""
        from pathlib import Path

        from .device.cam import build_cam_params
        from .presets import PRESET_NAMES, load_yaml

        if isinstance(preset, DevicePreset):
            name = preset.name
            return load_cam_params(name) if name in PRESET_NAMES else load_cam_params("ge_cam")
        if Path(str(preset)).suffix in (".yaml", ".yml"):
            raw = load_yaml(Path(preset)).get("cam")
            return build_cam_params(raw, f"{preset}: cam") if raw else load_cam_params("ge_cam")
        return load_cam_params(str(preset))

    # ------------------------------------------------------------- scenario
    def _build_force_table(self) -> None:
        """Quasi-static force–angle curve on [first contact, peak] (monotone) for the inverse."""
        g = self.device.geom
        a0 = math.radians(self.cam_params.first_contact_deg)
        al = np.linspace(a0, g.peak_angle, 400)
        f = np.maximum.accumulate(g.force_curve(al))
        self._table_alpha, self._table_force = al, f
        g.set_angle(0.0)

    def angle_for_force(self, force: float) -> float:
        """Servo angle [rad] whose quasi-static (sliding) contact force equals ``force`` [N]:
        the model inversion the paper uses to turn a virtual force into a phase shift (§3.2)."""
        f = min(max(force, 0.0), self._table_force[-1])
        if f <= 0.0:
            return float(self._table_alpha[0])
        return float(np.interp(f, self._table_force, self._table_alpha))

    def _check_schedule(self, sched, where: str) -> list[dict]:
        if not isinstance(sched, (list, tuple)) or not sched:
            raise ConfigError(f"{where}: expected a non-empty list of collisions")
        out = []
        for i, c in enumerate(sched):
            if not isinstance(c, dict) or set(c) - {"side", "intensity", "start", "hold"}:
                raise ConfigError(f"{where}[{i}]: expected a mapping with keys side, intensity, "
                                  f"start, hold; got {c!r}")
            side = c.get("side", "front")
            if side not in SIDE_FRACTION:
                raise ConfigError(f"{where}[{i}]: side: must be one of {', '.join(SIDES)}, "
                                  f"got {side!r}")
            vals = {}
            for key, lo, hi, dflt in (("intensity", 0.0, 1.0, 1.0), ("start", 0.0, 1e3, None),
                                      ("hold", 1e-3, 1e3, 0.5)):
                v = c.get(key, dflt)
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                    raise ConfigError(f"{where}[{i}]: {key}: must be a number in [{lo:g}, "
                                      f"{hi:g}], got {v!r}")
                vals[key] = float(v)
            out.append({"side": side, **vals})
        return out

    def _make_schedule(self, fixed: list[dict] | None) -> list[Collision]:
        sc = self.scenario
        fmax = self.peak_force * sc.front_fraction
        if fixed:
            return [Collision(c["side"], c["intensity"], c["start"], c["hold"],
                              c["intensity"] * SIDE_FRACTION[c["side"]] * fmax) for c in fixed]
        rng = self.np_random
        t = sc.lead_in
        out = []
        for _ in range(sc.n_collisions):
            side = sc.sides[int(rng.integers(len(sc.sides)))]
            u = float(rng.uniform(sc.intensity_min, sc.intensity_max))
            hold = float(rng.uniform(sc.hold_min, sc.hold_max))
            out.append(Collision(side, u, t, hold, u * SIDE_FRACTION[side] * fmax))
            t += sc.rise_time + hold + sc.release_time + float(rng.uniform(sc.gap_min, sc.gap_max))
        return out

    def target_force(self, t: float) -> float:
        """Target force [N] at time t: raised-cosine onset, hold, raised-cosine release."""
        sc = self.scenario
        for c in self.schedule:
            t0 = c.start
            t1 = t0 + sc.rise_time
            t2 = t1 + c.hold
            t3 = t2 + sc.release_time
            if t < t0 or t > t3:
                continue
            if t < t1:
                return c.target * 0.5 * (1.0 - math.cos(math.pi * (t - t0) / sc.rise_time))
            if t <= t2:
                return c.target
            return c.target * 0.5 * (1.0 + math.cos(math.pi * (t - t2) / sc.release_time))
        return 0.0

    def _active_side(self, t: float) -> str:
        sc = self.scenario
        for c in self.schedule:
            if c.start <= t <= c.start + sc.rise_time + c.hold + sc.release_time:
                return c.side
        return "none"

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        fixed = self.fixed_schedule
        if options and "schedule" in options:
            fixed = self._check_schedule(options["schedule"], "options: schedule")
        self.schedule = self._make_schedule(fixed)
        sc = self.scenario
        last = max(c.start + sc.rise_time + c.hold + sc.release_time for c in self.schedule)
        self.t_end = last + self.tail if self.duration is None else self.duration
        alpha0 = (float(self.np_random.uniform(-self.start_noise, self.start_noise))
                  if self.start_noise > 0 else 0.0)
        self.device.reset(alpha0, spawn_stream(self.np_random))  # sensor-noise stream
        self.last_action = np.zeros(len(self.action_fields))
        self.force_d = self.target_force(0.0)
        self.episode_terms = {"tracking": 0.0, "overshoot": 0.0, "energy": 0.0}
        self._energy_prev = 0.0
        return self._obs(), self._info({"tracking": 0.0, "overshoot": 0.0, "energy": 0.0}, False)

    def step(self, action):
        n = len(self.action_fields)
        if type(action) is np.ndarray and action.shape == (n,) and action.dtype.kind == "f":
            a = action.tolist()  # the usual case: Python floats from here on
        else:
            arr = np.asarray(action, dtype=np.float64).reshape(-1)
            if arr.shape != (n,):
                raise ValueError(f"action: expected shape ({n},), got {np.shape(action)}")
            a = arr.tolist()
        clipped = False
        for x in a:
            if not math.isfinite(x):
                raise ValueError(f"action: must be finite, got {a}")
            if x > 1.0 or x < -1.0:
                clipped = True
        if clipped:
            a = [-1.0 if x < -1.0 else (1.0 if x > 1.0 else x) for x in a]
        if self.with_brake:
            brake_cmd, voltage = action_to_commands(a[0], a[1], self.preset)
        else:
            brake_cmd, voltage = 0.0, a[0] * self.preset.motor.max_voltage
        dev = self.device
        dev.tick(brake_cmd, voltage)
        self.last_action = a
        self.force_d = self.target_force(dev.t)

        energy = dev.motor_electrical + dev.brake_copper
        power = max(energy - self._energy_prev, 0.0) / self.dt
        self._energy_prev = energy
        e = (dev.force - self.force_d) / FORCE_SCALE
        o = max(dev.force - self.force_d, 0.0) / FORCE_SCALE
        w = self.weights
        tr, ov, en = w.tracking * e * e, w.overshoot * o * o, w.energy * power / POWER_SCALE
        terms = {"tracking": tr, "overshoot": ov, "energy": en}
        ep = self.episode_terms
        ep["tracking"] += tr
        ep["overshoot"] += ov
        ep["energy"] += en
        reward = -(tr + ov + en)

        m = self.preset.mechanics
        reason = ""
        alpha, omega = dev.alpha, dev.omega
        if not (math.isfinite(alpha) and math.isfinite(omega)):
            reason = "non-finite state"
        elif abs(alpha) > m.max_angle:
            reason = f"|theta| > max_angle {m.max_angle:g} rad"
        elif abs(omega) > m.max_speed:
            reason = f"|omega| > max_speed {m.max_speed:g} rad/s"
        terminated = bool(reason)
        truncated = bool(not terminated and dev.t >= self.t_end - 1e-9)
        info = self._info(terms, clipped)
        info["termination_reason"] = reason or None
        return self._obs(), reward, terminated, truncated, info

    def render(self):
        """uint8 RGB frame: forearm cross-section (skin), the cam at its angle (grey, short lobe
        dark), and bars of the target (black) and rendered (blue) force."""
        if self.render_mode != "rgb_array":
            return None
        return draw_cam_frame(self)

    # --------------------------------------------------------------- helpers
    def _obs(self) -> np.ndarray:
        dev = self.device
        s = dev.sensors
        vals = {"theta": s.theta, "omega": s.velocity, "force_d": self.force_d,
                "motor_current": dev.motor.current,
                "brake_current": dev.brake.current if dev.brake is not None else 0.0,
                "last_brake": float(self.last_action[0]) if self.with_brake else 0.0,
                "last_motor": float(self.last_action[-1])}
        get, lo, hi = self._obs_layout
        return np.array([b if v < b else (c if v > c else v) for v, b, c in zip(get(vals), lo, hi)],
                        dtype=np.float32)

    @functools.cached_property
    def _obs_layout(self):
        """The fields' getter and the observation space's bounds as floats (the observation is
        clipped to them)."""
        return (operator.itemgetter(*self.obs_fields), self.observation_space.low.tolist(),
                self.observation_space.high.tolist())

    def _info(self, terms: dict, clipped: bool) -> dict:
        dev = self.device
        return {
            "t": dev.t, "alpha": dev.alpha, "omega": dev.omega, "force": dev.force,
            "force_d": self.force_d, "normal_force": dev.normal_force, "depth_mm": dev.depth,
            "side": self._active_side(dev.t), "voltage": dev.motor.voltage,
            "motor_current": dev.motor.current, "tau_contact": dev.tau_contact,
            "tau_brake": dev.tau_brake,
            "long_end_force_eq5": long_end_force(dev.motor.voltage, self.cam_params.long_end),
            "terms": dict(terms), "episode_terms": dict(self.episode_terms),
            "action_clipped": clipped, "termination_reason": None,
            "energy": {"motor_electrical": dev.motor_electrical,
                       "motor_copper": dev.motor_copper, "brake_copper": dev.brake_copper},
        }


class CamForearmHybridEnv(CamForearmEnv):
    """
    ## Description

    :class:`CamForearmEnv` with a brake on the cam shaft (the preset's ``brake:`` section, an
    ASSUMPTION: none of the papers has one). The brake can only resist rotation (Karnopp stick
    on the shaft): e.g. it holds a steady press against the tissue's push-back while the motor
    handles the transients, saving the motor's holding current.

    ## Action Space

    float32 Box (2,) in [-1, 1]: ``[brake, motor]`` as in :mod:`hapticgym.envs.spaces`, brake
    torque request (a + 1)/2 · rated_torque [N·m] and armature voltage a · max_voltage [V].

    ## Observation Space, Rewards, Starting State, Episode End, Arguments

    As :class:`CamForearmEnv`, with ``brake_current`` and ``last_brake`` in the observation and
    the brake coil's R i² in the energy term.

    ## Version History

    * v0: initial version.
    """

    with_brake = True


_FRAME = 200  # px
_VIEW = (-32.0, 32.0, -30.0, 42.0)  # mm: x0, x1, y0, y1


def _convex_mask(px, py, verts) -> np.ndarray:
    """Pixels inside a convex polygon given counter-clockwise (x, y) vertices."""
    inside = np.ones(px.shape, dtype=bool)
    n = len(verts)
    for i in range(n):
        (x0, y0), (x1, y1) = verts[i], verts[(i + 1) % n]
        inside &= (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0) >= 0.0
    return inside


def draw_cam_frame(env: CamForearmEnv) -> np.ndarray:
    """One frame of :class:`CamForearmEnv` (numpy only)."""
    g = env.device.geom
    x0, x1, y0, y1 = _VIEW
    w = _FRAME
    hgt = round(w * (y1 - y0) / (x1 - x0))
    xs = np.linspace(x0, x1, w)
    ys = np.linspace(y1, y0, hgt)
    px, py = np.meshgrid(xs, ys)
    img = np.full((hgt + 24, w, 3), 255, dtype=np.uint8)
    frame = img[:hgt]
    a_mm, b_mm = g.p.ellipse_a * g.p.scale, g.p.ellipse_b * g.p.scale
    cy = g.forearm_center[1]
    frame[(px / a_mm) ** 2 + ((py - cy) / b_mm) ** 2 <= 1.0] = (236, 188, 160)
    beta = g.body.angle
    c, s = math.cos(beta), math.sin(beta)
    for shape, color in ((g.long_lobe, (150, 150, 150)), (g.short_lobe, (70, 70, 70))):
        vs = shape.get_vertices()
        vs = [*vs[::6], vs[-1]]  # a subset of a convex polygon's vertices is convex
        verts = [(c * v.x - s * v.y, s * v.x + c * v.y) for v in vs]
        frame[_convex_mask(px, py, verts)] = color
    frame[px * px + py * py <= g.r_base ** 2] = (150, 150, 150)
    scale = max(env.peak_force, 1e-9)
    for row, value, color in ((hgt + 4, env.force_d, (0, 0, 0)),
                              (hgt + 14, env.device.force, (30, 90, 220))):
        n = round(min(max(value / scale, 0.0), 1.0) * (w - 1))
        img[row:row + 6, :n] = color
    return img


__all__ = ["CamForearmEnv", "CamForearmHybridEnv", "RewardWeights", "ScenarioParams"]
