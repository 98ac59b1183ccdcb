"""The hybrid envs as Gymnasium native vector envs: N episodes stepped at once on one
:class:`~.device.BatchedDevice` (docs/batched.md).

``gym.make_vec("hapticgym/HybridWall-v0", num_envs=N, vectorization_mode="vector_entry_point",
**kwargs)`` builds one; the kwargs are :class:`~hapticgym.envs.hybrid.HybridEnv`'s. Each
sub-env has its own :class:`numpy.random.Generator` (seeded as :class:`SyncVectorEnv` seeds its
envs: ``reset(seed=s)`` gives env i the seed ``s + i``, or a list gives one seed each) and
draws its episodes (user, stiffness, virtual object, noise stream) exactly as the single env
does, in scalar Python at reset; the per-tick laws run over arrays. Autoreset is Gymnasium's
``NEXT_STEP`` mode (or ``DISABLED``: ``autoreset_mode="Disabled"``, the caller resets ended
envs with ``reset(options={"reset_mask": mask})``). Observations, rewards, terminations, truncations and infos equal those of N
single envs with the same seeds and actions (tests/test_batched.py), infos batched as
:class:`SyncVectorEnv` batches them (a value array and a ``_key`` mask per key).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import hybrid as _hybrid
from ..hybrid import _CONTACT_PHASES, _KWARGS, _OPTIONS, _STIFFNESS_KINDS, HybridEnv
from ..metrics import (
    ENGAGE_FRACTION,
    RENDERING_CAP,
    REWARD_TERMS,
    approach_floor,
    rendering_floor,
    termination_rate,
    vibration_term,
)
from ..spaces import action_to_commands
from ..streams import spawn_stream
from ..users import PHASES, User
from ..validation import ConfigError
from .device import BatchedDevice, exact

_count = np.count_nonzero  # a mask's any() at a sixth of its cost on small arrays (device.py)

_PER_ENV = ("virtual", "user", "stiffness_range", "reward_weights")
_PHASE = {p: k for k, p in enumerate(PHASES)}
_PHASE_OBJ = np.array(PHASES, dtype=object)
_REASONS = np.array([None, "angle out of range", "speed out of range", "non-finite state"],
                    dtype=object)
_CONTACT_CODES = np.array([p in _CONTACT_PHASES for p in PHASES])
_RESET_KEYS = ("stiffness", "phase", "max_duration", "press_torque", "tau_d")


class HybridVectorEnv(VectorEnv):
    """``num_envs`` copies of :attr:`ENV_CLASS` (a :class:`HybridEnv` subclass) on one batched
    device. Keyword arguments are the single env's; ``per_env`` (a list of ``num_envs``
    mappings with keys ``virtual``, ``user``, ``stiffness_range``, ``reward_weights``) overrides
    them env by env. Every env must share the preset and the sensors; the virtual objects may
    differ in kind (envs of one kind share its shape parameters) and the users in protocol."""

    ENV_CLASS: type[HybridEnv] = HybridEnv
    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, per_env: Sequence[Mapping[str, Any]] | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"{type(self).__name__}: num_envs: expected an integer >= 1, "
                              f"got {num_envs!r}")
        unknown = sorted(set(kwargs) - set(_KWARGS))
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown kwarg {unknown[0]!r}; allowed: "
                            + ", ".join(("per_env",) + _KWARGS))
        if kwargs.get("record_trace") or kwargs.get("render_mode") is not None:
            raise ConfigError(f"{type(self).__name__}: record_trace and render_mode are not "
                              f"available on the batched engine (use the single env)")
        if kwargs.get("device_randomization") not in (None, False):
            raise ConfigError(f"{type(self).__name__}: device_randomization is not available "
                              f"on the batched engine (one device model per batch; use the "
                              f"single env)")
        try:
            mode = AutoresetMode(autoreset_mode) if isinstance(autoreset_mode, str) \
                else autoreset_mode
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED):
            raise ConfigError(f"{type(self).__name__}: autoreset_mode: must be NEXT_STEP or "
                              f"DISABLED (reset ended envs with options['reset_mask']), got "
                              f"{autoreset_mode!r}")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode  # as Gymnasium's SyncVectorEnv exposes it
        self._auto = mode == AutoresetMode.NEXT_STEP
        n = self.num_envs = num_envs
        self.render_mode = None
        if per_env is not None:
            if isinstance(per_env, (str, bytes, Mapping)) or len(per_env) != n:
                raise ConfigError(f"{type(self).__name__}: per_env: expected a list of "
                                  f"num_envs = {n} mappings")
            for i, m in enumerate(per_env):
                if not isinstance(m, Mapping):
                    raise ConfigError(f"{type(self).__name__}: per_env[{i}]: expected a mapping, "
                                      f"got {m!r}")
                bad = sorted(set(m) - set(_PER_ENV))
                if bad:
                    raise TypeError(f"{type(self).__name__}: per_env[{i}]: unknown key "
                                    f"{bad[0]!r}; allowed: " + ", ".join(_PER_ENV))
        # one validated single env per distinct configuration (all checks are the single env's)
        cache: dict[str, HybridEnv] = {}
        self._templates: list[HybridEnv] = []
        for i in range(n):
            over = dict(per_env[i]) if per_env is not None else {}
            key = repr(sorted(over.items()))
            if key not in cache:
                cache[key] = self.ENV_CLASS(**{**kwargs, **over})
            self._templates.append(cache[key])
        base = self._templates[0]
        kind_params = {}  # virtual kind -> the parameters of its first env
        for env in cache.values():
            if env.obs_fields != base.obs_fields:
                raise ConfigError(f"{type(self).__name__}: per_env: every env must share "
                                  f"the sensors ({base.obs_fields!r} vs {env.obs_fields!r})")
            vp = env.virtual_params
            vb = kind_params.setdefault(vp.kind, vp)
            for f in ("button_k1", "button_fr", "button_k2", "button_m", "button_n",
                      "moment_arm", "clip_pull"):
                if getattr(vp, f) != getattr(vb, f):
                    raise ConfigError(f"{type(self).__name__}: per_env: every env of virtual "
                                      f"kind {vp.kind!r} must share virtual.{f}")
        self.preset = base.preset
        self.obs_fields = base.obs_fields
        self.single_action_space = base.action_space
        self.action_space = batch_space(self.single_action_space, n)
        hi = np.max([t.observation_space.high for t in cache.values()], axis=0)
        from gymnasium import spaces
        self.single_observation_space = spaces.Box(-hi, hi, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        # per-env constants
        tps = self._templates
        self._bounds_nk = np.array([t._measured_bounds for t in tps])  # [n, k]
        self._neg_bounds_nk = -self._bounds_nk
        self._weights = np.array([t._weights for t in tps]).T  # [terms, n]
        self._scales = base._scales
        self._termination_rate = termination_rate(base.preset)
        self._rendering_floor_sq = rendering_floor(base.preset) ** 2
        self._approach_floor_sq = approach_floor(base.preset) ** 2
        vps = [t.virtual_params for t in tps]
        # one law per virtual kind: (kind, its envs [n] bool, its parameters), in env order
        kinds = np.array([v.kind for v in vps], dtype=object)
        self._vgroups = [(k, kinds == k, kind_params[k]) for k in dict.fromkeys(kinds.tolist())]
        self._vpos = np.array([v.position for v in vps])
        self._vdamp = np.array([v.damping for v in vps])
        self._vhard = np.array([v.hardening for v in vps])
        self._stiffness = np.array([t.interaction.virtual.stiffness for t in tps])
        # one law per user protocol: (protocol, its envs [n] bool), in env order
        prots = np.array([t.user_params.protocol for t in tps], dtype=object)
        self._ugroups = [(q, prots == q) for q in dict.fromkeys(prots.tolist())]
        self._timeout = np.array([t.user_params.approach_timeout for t in tps])
        self._duration = np.array([t.user_params.duration for t in tps])
        self._chirp_f0 = np.array([t.user_params.chirp_f0 for t in tps])
        self._chirp_f1 = np.array([t.user_params.chirp_f1 for t in tps])
        pr = self.preset
        self._rated = pr.brake.rated_torque
        m = pr.motor
        self._motor_scale = m.max_output_torque if m.drive == "current" else m.max_voltage
        self._max_angle, self._max_speed = pr.mechanics.max_angle, pr.mechanics.max_speed
        self._has_bt, self._has_ut = base._has_bt, base._has_ut
        self.device = BatchedDevice(pr, n)
        self._quantize = base.interaction.device.sensors.quantize  # the scalar encoder
        self._engage = ENGAGE_FRACTION * self._rated
        z = np.zeros
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._episode_stiffness = self._stiffness.copy()
        self._tau_d = z(n)
        self._was_engaged = np.zeros(n, dtype=bool)
        self._mc, self._bc = z(n), z(n)
        self._sums = z((len(REWARD_TERMS), n))
        self._tau_r = z(n)  # the rendered torque of the last tick (vibration term)
        self._touched = np.zeros(n, dtype=bool)  # tau_d != 0 on some tick of the episode
        # the users' per-episode draws and per-tick intent
        for name in ("u_approach", "u_press", "u_pull", "u_t1", "u_t2", "u_t3", "u_t4",
                     "u_release", "u_amp", "u_freq", "u_wall", "u_force", "u_ref", "u_ref_vel",
                     "u_k", "u_b", "u_ext", "u_arm_k", "u_max_duration"):
            setattr(self, name, z(n))
        self.u_contact = np.full(n, np.nan)
        self.u_phase = np.zeros(n, dtype=np.intp)
        self.u_done = np.zeros(n, dtype=bool)
        self._autoreset = np.zeros(n, dtype=bool)
        self._needs_reset = True
        self._obs = z((n, len(self.obs_fields)), dtype=np.float32)

    # ------------------------------------------------------------------ episodes
    def _reset_envs(self, idx: list[int], options: Mapping | None) -> None:
        """Draw and start the episodes of envs ``idx`` (the single env's reset, env by env)."""
        n = self.num_envs
        stiff_opt: list[float | None] = [None] * n
        user_opt = None
        if options:
            if not isinstance(options, Mapping):
                raise ConfigError(f"reset options: expected a mapping, got {options!r}")
            bad = sorted(set(options) - set(_OPTIONS) - {"reset_mask"})
            if bad:
                raise ConfigError(f"reset options: unknown key {bad[0]!r}; allowed: "
                                  + ", ".join(_OPTIONS + ("reset_mask",)))
            k = options.get("stiffness")
            if k is not None:
                ks = list(k) if isinstance(k, (list, tuple, np.ndarray)) else [k] * n
                if len(ks) != n:
                    raise ConfigError(f"reset options: stiffness: expected a number or "
                                      f"{n} numbers, got {len(ks)}")
                for v in ks:
                    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or \
                            not (math.isfinite(v) and v >= 0):
                        raise ConfigError(f"reset options: stiffness: must be a number in "
                                          f"[0, inf) N·m/rad, got {v!r}")
                for kind, _, _ in self._vgroups:
                    if kind not in (*_STIFFNESS_KINDS, "unknown_stiffness"):
                        raise ConfigError(f"reset options: stiffness: the virtual "
                                          f"{kind!r} has no stiffness")
                stiff_opt = [float(v) for v in ks]
            user_opt = options.get("user") or None
        hand0 = self.preset.hand
        theta0, inertia, kg, bg, noise = [], [], [], [], []
        for i in idx:
            rng = self._rngs[i]
            if rng is None:
                rng = self._rngs[i] = seeding.np_random()[0]
            tpl = self._templates[i]
            up = tpl.user_params if user_opt is None else tpl._build_user(
                user_opt, "reset options: user", base=tpl.user_params)
            if up.protocol != tpl.user_params.protocol:
                raise ConfigError(f"reset options: user: protocol: the batched env {i} runs "
                                  f"{tpl.user_params.protocol!r}, got {up.protocol!r}")
            stiffness = stiff_opt[i]
            if stiffness is None and tpl.stiffness_range is not None:
                lo, hi = tpl.stiffness_range
                stiffness = lo if lo == hi else math.exp(rng.uniform(math.log(lo), math.log(hi)))
            venv = tpl.interaction.virtual  # the template's law; its stiffness is set per env
            venv.stiffness = self._stiffness[i]
            venv.reset(rng)
            user = User(up, hand0, rng, tpl.virtual_params.position)
            th0 = user.start_angle
            noise.append(spawn_stream(rng))
            th_q = self._quantize(th0)
            tau_d = venv.torque(th_q, 0.0)
            if stiffness is not None:
                venv.stiffness = stiffness
                tau_d = venv.torque(th_q, 0.0)
            self._stiffness[i] = self._episode_stiffness[i] = venv.stiffness
            self._tau_d[i] = tau_d
            hp = user.hand
            theta0.append(th0)
            inertia.append(hp.inertia)
            kg.append(hp.grip_stiffness)
            bg.append(hp.grip_damping)
            self.u_approach[i], self.u_press[i], self.u_pull[i] = \
                user.approach, user.press, user.pull
            self.u_t1[i] = user.ramp
            self.u_t2[i] = t2 = user.ramp + user.hold_t
            self.u_t3[i] = t3 = t2 + user.release
            self.u_t4[i] = t3 + user.exit_t
            self.u_release[i] = user.release
            self.u_amp[i], self.u_freq[i], self.u_wall[i] = user.amplitude, user.frequency, \
                user.wall
            self.u_contact[i] = np.nan
            self.u_phase[i] = _PHASE[user.phase]
            self.u_done[i] = False
            self.u_force[i] = self.u_ref[i] = self.u_ref_vel[i] = self.u_k[i] = 0.0
            self.u_ext[i] = 0.0
            self.u_b[i] = hp.arm_damping
            self.u_arm_k[i] = hp.arm_stiffness
            self.u_max_duration[i] = user.max_duration
            self._timeout[i] = up.approach_timeout
            self._duration[i] = up.duration
            self._chirp_f0[i], self._chirp_f1[i] = up.chirp_f0, up.chirp_f1
        ia = np.array(idx, dtype=np.intp)
        dev = self.device
        dev.reset(ia, np.array(theta0), np.array(inertia), np.array(kg), np.array(bg), noise)
        self._was_engaged[ia] = (dev.capacity[ia] - dev.drag) > self._engage
        self._mc[ia], self._bc[ia] = dev.motor_copper[ia], dev.brake_copper[ia]
        self._sums[:, ia] = 0.0
        self._tau_r[ia] = 0.0
        self._touched[ia] = False

    def _reset_info(self, mask: np.ndarray) -> dict[str, Any]:
        info: dict[str, Any] = {}
        vals = {"stiffness": self._episode_stiffness, "phase": _PHASE_OBJ[self.u_phase],
                "max_duration": self.u_max_duration, "press_torque": self.u_press,
                "tau_d": self._tau_d}
        for k in _RESET_KEYS:
            v = vals[k]
            a = np.full(self.num_envs, None, dtype=object) if v.dtype == object \
                else np.zeros(self.num_envs, dtype=v.dtype)
            a[mask] = v[mask]
            info[k], info["_" + k] = a, mask.copy()
        return info

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: Mapping[str, Any] | None = None):
        """Reset every env (or those in ``options["reset_mask"]``); ``seed`` an int (env i
        gets ``seed + i``) or one seed (or None) per env."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset: expected {n} seeds, got {len(seeds)}")
        mask = np.ones(n, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"reset options: reset_mask: expected a bool array of shape "
                                 f"({n},)")
        idx = np.flatnonzero(mask).tolist()
        for i in idx:
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_envs(idx, options)
        self._autoreset[mask] = False
        self._needs_reset = False
        obs = self._observation(np.full(n, -1.0), np.zeros(n))
        self._obs[mask] = obs[mask]
        return self._obs.copy(), self._reset_info(mask)

    # ------------------------------------------------------------------ per tick
    def _user_update(self, t: np.ndarray, theta: np.ndarray) -> None:
        """:meth:`User.update` over arrays, each env by its user's protocol (the laws are
        elementwise; with several protocols each one's results are kept at its envs, in new
        arrays, so the arrays a step returned stay as they were)."""
        (prot, _), *others = self._ugroups
        if not others:
            for name, v in self._protocol_update(prot, t, theta).items():
                setattr(self, name, v)
            return
        new = {}
        for prot, mask in self._ugroups:
            for name, v in self._protocol_update(prot, t, theta).items():
                if name not in new:
                    new[name] = getattr(self, name).copy()
                np.copyto(new[name], v, where=mask)
        for name, v in new.items():
            setattr(self, name, v)

    def _protocol_update(self, prot: str, t: np.ndarray, theta: np.ndarray) -> dict:
        """The user state (attribute name -> array) of every env as if its user ran ``prot``."""
        if prot == "press_hold_release":
            ct = self.u_contact
            none = np.isnan(ct)
            ct = np.where(none & ((theta > self.u_wall) | (t >= self._timeout)), t, ct)
            none = np.isnan(ct)
            tc = t - ct
            t1, t2, t3 = self.u_t1, self.u_t2, self.u_t3
            a, p = self.u_approach, self.u_press
            phase = np.where(none, 0, np.where(tc < t1, 1, np.where(tc < t2, 2, np.where(
                tc < t3, 3, 4))))
            f = np.where(phase == 0, a, np.where(phase == 2, p, -self.u_pull))
            pm = phase == 1
            if _count(pm):
                f = np.where(pm, a + (p - a) * tc / t1, f)
            rm = phase == 3
            if _count(rm):
                f = np.where(rm, p - (p + self.u_pull) * (tc - t2) / self.u_release, f)
            return {"u_contact": ct, "u_done": self.u_done | ((phase == 4) & (tc >= self.u_t4)),
                    "u_phase": phase, "u_force": f}
        if prot == "hold":
            return {"u_force": self.u_press.copy(), "u_done": t >= self._duration}
        if prot == "free_space":
            w = 2 * math.pi * self.u_freq
            wt = w * t
            return {"u_ref": self.u_amp * exact(math.sin, wt, np.sin),
                    "u_ref_vel": self.u_amp * w * exact(math.cos, wt, np.cos),
                    "u_k": self.u_arm_k.copy(), "u_done": t >= self._duration}
        # chirp
        f0, f1, T = self._chirp_f0, self._chirp_f1, self._duration
        ph = 2 * math.pi * (f0 * t + 0.5 * (f1 - f0) / T * t * t)
        return {"u_ext": self.u_amp * exact(math.sin, ph, np.sin), "u_done": t >= self._duration}

    def _virtual_torque(self, theta: np.ndarray, omega) -> np.ndarray:
        """:meth:`VirtualEnvironment.torque` over arrays [N·m], each env by its object's kind
        (every law is elementwise: an env's torque does not depend on the others')."""
        (kind, _, p), *others = self._vgroups
        tau = self._kind_torque(kind, p, theta, omega)
        for kind, mask, p in others:
            np.copyto(tau, self._kind_torque(kind, p, theta, omega), where=mask)
        return tau

    def _kind_torque(self, kind: str, p, theta: np.ndarray, omega) -> np.ndarray:
        """The torque [N·m] of every env as if its object were of ``kind`` (parameters ``p``);
        a new array."""
        x = theta - self._vpos
        if kind in ("wall", "unknown_stiffness"):
            k = self._stiffness
            if kind == "unknown_stiffness":
                hard = self._vhard > 0
                if _count(hard):
                    k = np.where(hard, k * (1.0 + self._vhard * x * x), k)
            tau = -k * x - self._vdamp * omega
            if p.clip_pull:
                tau = np.where(tau > 0.0, 0.0, tau)
            return np.where(x <= 0.0, 0.0, tau)
        if kind == "spring":
            return -self._stiffness * x - self._vdamp * omega
        if kind == "damper":
            return -self._vdamp * omega
        if kind == "button":
            r = p.moment_arm
            xb = x * r
            peak = p.button_k1 * p.button_m
            frac = (xb - p.button_m) / (p.button_n - p.button_m)
            f = np.where(xb <= 0.0, 0.0, np.where(
                xb <= p.button_m, p.button_k1 * xb, np.where(
                    xb <= p.button_n, peak * (1.0 - (1.0 - p.button_fr) * frac),
                    peak * p.button_fr + p.button_k2 * (xb - p.button_n))))
            tau = -f * r - self._vdamp * omega
            return np.where(tau < 0.0, tau, 0.0)
        return np.zeros(self.num_envs)

    def _observation(self, a_b: np.ndarray, a_m: np.ndarray) -> np.ndarray:
        dev = self.device
        cols = [dev.s_theta, dev.s_velocity, self._tau_d]
        if self._has_bt:
            cols.append(dev.brake_torque)
        if self._has_ut:
            cols.append(dev.user_torque)
        cols.append(dev.current)
        cols.append(dev.m_current)
        n, k = self.num_envs, len(cols)
        v = np.empty((n, k))
        for j, c in enumerate(cols):
            v[:, j] = c
        b, nb = self._bounds_nk, self._neg_bounds_nk
        np.maximum(v, nb, out=v)  # the single env's clip (np.clip's min/max); NaN stays NaN
        np.minimum(v, b, out=v)
        nan = np.isnan(v)
        if _count(nan):  # NaN -> the lower bound
            v[nan] = nb[nan]
        out = np.empty((n, k + 2), dtype=np.float32)
        out[:, :k] = v
        out[:, k] = a_b
        out[:, k + 1] = a_m
        return out

    def step(self, actions):
        if self._needs_reset:
            raise RuntimeError(f"{type(self).__name__}: call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, 2):
            raise ValueError(f"{type(self).__name__}: actions must have shape ({n}, 2) = "
                             f"(num_envs, (brake, motor)), got shape {a.shape}")
        ar = self._autoreset
        any_ar = bool(_count(ar))
        if _count(~np.isfinite(a)):
            bad = ~(np.isfinite(a).all(axis=1) | ar)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(f"{type(self).__name__}: action must be finite, got {a[i]!r} "
                                 f"(env {i})")
        with np.errstate(all="ignore"):  # envs waiting for their autoreset may hold inf/NaN
            if any_ar:
                a = np.where(ar[:, None], 0.0, a)
            out = np.abs(a) > 1.0  # a > 1 or a < -1
            clipped = out[:, 0] | out[:, 1]
            a = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's result
            a_b, a_m = a[:, 0], a[:, 1]
            brake_cmd, motor_cmd = action_to_commands(a_b, a_m, self.preset)
            dev = self.device
            tau_d = self._tau_d
            self._user_update(dev.t, dev.th)
            dev.tick(brake_cmd, motor_cmd, self.u_force, self.u_ref, self.u_ref_vel, self.u_k,
                     self.u_b, self.u_ext)
            self._tau_d = self._virtual_torque(dev.s_theta, dev.s_velocity)
            tau_b, tau_m = dev.tau_brake, dev.tau_motor
            s_r, s_s, s_c, s_e, _, s_v = self._scales
            w_r, w_s, w_c, w_e, w_t, w_v = self._weights
            tau_r = tau_b + tau_m
            e = tau_r - tau_d
            self._touched |= tau_d != 0.0
            floor_sq = np.where(self._touched, self._rendering_floor_sq, self._approach_floor_sq)
            rend = np.minimum(e * e / (tau_d * tau_d + floor_sq),
                              RENDERING_CAP * RENDERING_CAP) * s_r
            stic = np.where(tau_d > 0.0, np.where(tau_b < 0.0, -tau_b, 0.0), np.where(
                tau_d < 0.0, np.where(tau_b > 0.0, tau_b, 0.0),
                np.where(tau_b < 0.0, -tau_b, tau_b))) * s_s
            cap = dev.capacity
            engaged = cap - dev.drag > self._engage
            chat = np.where(engaged != self._was_engaged, 1.0, 0.0) * s_c
            self._was_engaged = engaged
            mc, bc = dev.motor_copper, dev.brake_copper
            en = (mc - self._mc + (bc - self._bc)) * s_e
            self._mc, self._bc = mc, bc
            vib = vibration_term(tau_r, self._tau_r, self._rated) * s_v
            self._tau_r = tau_r
            reward = -(w_r * rend + w_s * stic + w_c * chat + w_e * en + w_v * vib)
            sums = self._sums
            sums[0] += rend
            sums[1] += stic
            sums[2] += chat
            sums[3] += en
            sums[5] += vib
            th, om = dev.th, dev.w
            ma, ms = self._max_angle, self._max_speed
            bad_a = ~(np.abs(th) <= ma)  # not -ma <= th <= ma (True for NaN)
            bad_w = ~(np.abs(om) <= ms)
            if _count(bad_a | bad_w):
                reason = np.where(bad_a, np.where(th == th, 1, 3),
                                  np.where(bad_w, np.where(om == om, 2, 3), 0))
                terminated = reason != 0
                # metrics.termination_term over arrays: the unrun protocol at the worst rate
                left = self.u_max_duration - dev.t
                term = np.where(terminated, self._termination_rate
                                * np.where(left > 0.0, left, 0.0), 0.0)
            else:
                reason = np.zeros(n, dtype=np.intp)
                terminated = np.zeros(n, dtype=bool)
                term = np.zeros(n)
            truncated = self.u_done & ~terminated
            reward = reward - w_t * term
            sums[4] += term
            phase = self.u_phase
            obs = self._observation(a_b, a_m)
        live = ~ar
        info: dict[str, Any] = {}
        step_info = (("tau_user", self.u_force), ("tau_grip", dev.tau_grip),
                     ("tau_brake", tau_b), ("tau_motor", tau_m), ("tau_d", tau_d),
                     ("brake_cmd", brake_cmd), ("motor_cmd", motor_cmd),
                     ("brake_capacity", cap), ("theta", th), ("omega", om),
                     ("phase", _PHASE_OBJ[phase]),
                     ("contact", (tau_d != 0.0) | _CONTACT_CODES[phase]),
                     ("rendering", rend), ("stiction", stic), ("chatter", chat),
                     ("energy", en), ("termination", term), ("vibration", vib),
                     ("action_clipped", clipped),
                     ("termination_reason", _REASONS[reason]))
        for k, v in step_info if _count(ar) != n else ():  # keys of the envs that stepped
            if any_ar:
                v = v.copy()
                v[ar] = None if v.dtype == object else 0
            info[k], info["_" + k] = v, live
        done = (terminated | truncated) & live
        if _count(done):
            es = {}
            for j, k in enumerate(REWARD_TERMS):
                es[k] = np.where(done, sums[j], 0.0)
                es["_" + k] = done
            info["episode_sums"], info["_episode_sums"] = es, done
        if any_ar:
            idx = np.flatnonzero(ar).tolist()
            self._reset_envs(idx, None)
            r_obs = self._observation(np.full(n, -1.0), np.zeros(n))
            obs[ar] = r_obs[ar]
            reward = np.where(ar, 0.0, reward)
            terminated = terminated & live
            truncated = truncated & live
            rinfo = self._reset_info(ar)
            for k in _RESET_KEYS:
                if k in info:  # in both: the step's value where live, the reset's where reset
                    info[k] = np.where(ar, rinfo[k], info[k])
                    info["_" + k] = np.ones(n, dtype=bool)
                else:
                    info[k], info["_" + k] = rinfo[k], rinfo["_" + k]
        if self._auto:
            self._autoreset = terminated | truncated
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, info

    @property
    def episode_stiffness(self) -> np.ndarray:
        """Stiffness [N·m/rad] of each env's virtual object in its current episode."""
        return self._episode_stiffness.copy()


def _subclass(env_cls: type[HybridEnv]) -> type[HybridVectorEnv]:
    name = env_cls.__name__.replace("Env", "VectorEnv")
    return type(name, (HybridVectorEnv,), {"ENV_CLASS": env_cls, "__doc__": (
        f"Batched :class:`~hapticgym.envs.hybrid.{env_cls.__name__}` "
        f"(:class:`HybridVectorEnv`).")})


HybridWallVectorEnv = _subclass(_hybrid.HybridWallEnv)
HybridSpringVectorEnv = _subclass(_hybrid.HybridSpringEnv)
HybridButtonVectorEnv = _subclass(_hybrid.HybridButtonEnv)
HybridUnknownStiffnessVectorEnv = _subclass(_hybrid.HybridUnknownStiffnessEnv)
HybridFreeSpaceVectorEnv = _subclass(_hybrid.HybridFreeSpaceEnv)
