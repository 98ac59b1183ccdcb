"""Evaluation protocol: run a policy on a hapticgym env for N seeded episodes, record the
per-tick trace and compute the episode metrics of :mod:`hapticgym.envs.metrics`.

A policy is anything with SB3's ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)`` (the baselines of :mod:`hapticgym.baselines` and SB3
models alike); ``reset()`` is called at each episode start when the policy has one. Which
metrics an episode gets depends on its user protocol: press-and-release episodes (wall, spring,
button) get rendering, stiction, release and chatter metrics; free-space episodes get
transparency; chirp episodes get the bandwidth against the ideal virtual spring.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import metrics as M
from .trace import FIELDS, TraceRecorder

# metric name -> (unit, better: "low" | "high" | "zero")
METRICS: dict[str, tuple[str, str]] = {
    "rendering_error": ("-", "low"),
    "stiction_impulse": ("mN·m·s", "low"),
    "stiction_peak": ("mN·m", "low"),
    "release_delay": ("ms", "low"),
    "stuck": ("share", "low"),
    "chatter_rate": ("1/s", "low"),
    "hf_share": ("%", "low"),
    "approach_torque": ("mN·m", "low"),
    "motor_dissipation": ("share", "low"),
    "energy": ("J", "low"),
    "transparency": ("N", "low"),
    "bandwidth": ("Hz", "high"),
    "breakthrough": ("share", "low"),
    "diverged": ("share", "low"),
}
# display scale from SI to the unit above
SCALE = {"stiction_impulse": 1e3, "stiction_peak": 1e3, "release_delay": 1e3, "hf_share": 100.0,
         "approach_torque": 1e3}


def make_env(env_id: str | None = None, **kwargs):
    """A hapticgym env by registered id (``gym.make``) or from HybridEnv kwargs."""
    import gymnasium as gym

    from . import register_envs

    register_envs()
    if env_id is not None:
        return gym.make(env_id, **kwargs)
    from .hybrid import HybridEnv
    return HybridEnv(**kwargs)


@dataclass
class Episode:
    """One recorded episode: per-tick arrays (trace FIELDS + ``phase`` codes), the energy
    bookkeeping and how it ended."""

    data: dict[str, np.ndarray]
    energy: dict[str, float]
    protocol: str
    stiffness: float
    terminated: bool
    reason: str | None
    seed: int | None
    info: dict[str, Any] = field(default_factory=dict)
    surface: float | None = None  # the virtual object's surface angle [rad]


PHASE_CODE = {"approach": 0, "press": 1, "hold": 2, "release": 3, "exit": 4, "free": 5,
              "drive": 6}


def run_episode(env, policy, seed: int | None = None, options: Mapping | None = None,
                max_steps: int | None = None) -> Episode:
    """Run one episode of ``policy`` on ``env`` and record it."""
    base = env.unwrapped
    obs, info = env.reset(seed=seed, options=dict(options) if options else None)
    if hasattr(policy, "reset"):
        policy.reset()
    it = base.interaction
    rec = TraceRecorder()
    phases: list[int] = []
    state = None
    start = True
    terminated = truncated = False
    n = 0
    step_info: dict = {}
    while not (terminated or truncated):
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]),
                                       deterministic=True)
        start = False
        obs, _r, terminated, truncated, step_info = env.step(np.asarray(action).reshape(-1))
        rec.record(it, step_info["brake_cmd"], step_info["motor_cmd"], step_info["tau_d"])
        phases.append(PHASE_CODE.get(step_info["phase"], -1))
        n += 1
        if max_steps is not None and n >= max_steps:
            break
    data = rec.arrays() if rec.rows else {k: np.zeros(0) for k in FIELDS}
    data["phase"] = np.asarray(phases, dtype=float)
    return Episode(data=data, energy=M.energy(it.device), protocol=base.user_params.protocol,
                   stiffness=float(getattr(base, "episode_stiffness", it.virtual.stiffness)),
                   terminated=bool(terminated), reason=step_info.get("termination_reason"),
                   seed=seed, info=dict(info), surface=float(base.virtual_params.position))


def chirp_band(user_params) -> tuple[float, float] | None:
    """Frequency band [Hz] the bandwidth is judged over for a chirp user: from 4x the chirp's
    start (at least 1 Hz, the Welch resolution of 1 s segments) to its end."""
    if user_params.protocol != "chirp":
        return None
    return max(4.0 * user_params.chirp_f0, 1.0), user_params.chirp_f1


def episode_metrics(ep: Episode, preset, chirp_band: tuple[float, float] | None = None
                    ) -> dict[str, float]:
    """The metrics that apply to this episode's protocol (SI units, see :data:`METRICS`)."""
    d = ep.data
    dt = preset.dt
    out: dict[str, float] = {"energy": ep.energy["energy_J"]}
    out["breakthrough"], out["diverged"] = outcome(ep, preset)
    if d["t"].size == 0:
        return out
    tau_b, tau_m, tau_d = d["tau_brake"], d["tau_motor"], d["tau_d"]
    tau_r = tau_b + tau_m
    if ep.protocol == "press_hold_release" or ep.protocol == "hold":
        contact = tau_d != 0.0
        out["rendering_error"] = M.rendering_error(tau_r, tau_d, contact)
        out["stiction_impulse"], out["stiction_peak"] = M.stiction(tau_b, tau_d, dt, contact)
        b = preset.brake
        drag = b.drag_torque if "coulomb_drag" in b.effects else 0.0
        out["chatter_rate"] = M.chatter_rate(d["brake_capacity"], b.rated_torque, drag, dt,
                                             contact)
        out["hf_share"] = M.high_frequency_share(tau_r, dt, contact)
        out["approach_torque"] = M.approach_torque(tau_r, contact)
        out["motor_dissipation"] = M.motor_dissipation_share(tau_m, tau_b, d["omega"], dt)
        if ep.protocol == "press_hold_release":
            rel = d["phase"] >= PHASE_CODE["release"]
            rd = M.release_delay(d["t"], d["theta"], tau_d, d["tau_user"], rel, ep.surface)
            out["release_delay"] = rd
            out["stuck"] = 1.0 if (math.isnan(rd) and rel.any() and contact.any()) else 0.0
    elif ep.protocol == "free_space":
        skip = round(0.1 / dt)  # ASSUMPTION: skip the first 0.1 s (start-up transient)
        _, force = M.transparency(tau_r, preset.moment_arm, skip)
        out["transparency"] = force
    elif ep.protocol == "chirp":
        f, H = M.impedance(d["theta"], -tau_r, dt)
        lo, hi = chirp_band if chirp_band else (1.0, 100.0)
        out["bandwidth"] = M.bandwidth(f, H, ep.stiffness, lo, hi)
    return out


HOLD_SETTLE = 0.15  # s of hold treated as transient by the oscillation test (as in Z-width)
# ASSUMPTION: a handle pushed through moves out steadily; one that reversed within the last
# 20 ms before leaving the valid range was oscillating (diverging), whatever the push
BREAKTHROUGH_WINDOW = 0.02  # s
# ASSUMPTION: an oscillation that keeps at least 80 % of its early-hold amplitude in the late
# half is sustained or growing; a decaying grip transient of a lightly damped hand is not
SUSTAINED = 0.8
# ASSUMPTION: an oscillation crosses its trend line at least six times (three periods) in the
# late half of the hold; a slow drift there (a brake released mid-hold) does not
MIN_CROSSINGS = 6


def outcome(ep: Episode, preset) -> tuple[float, float]:
    """(breakthrough, diverged) flags of an episode, 1.0 or 0.0.

    - ``breakthrough``: the handle left the valid range under the user's push (the push points
      the way the handle left the object's surface, and the way it moved, without reversing, over
      the last 20 ms): a press the actuators, as commanded, did not hold. A passive device can
      end only this way.
    - ``diverged``: the valid range left in any other way (no push behind it, or against it),
      or, in a hold, a sustained or growing oscillation: above the Z-width test's threshold
      (:func:`hapticgym.envs.zwidth.hold_oscillation`) in the late half of the hold and at least
      80 % of the early half's amplitude, crossing its trend at least six times.
    """
    d = ep.data
    if ep.terminated:
        if d["t"].size:
            th, push = d["theta"][-1], d["tau_user"][-1]
            tail = d["omega"][-max(1, round(BREAKTHROUGH_WINDOW / preset.dt)):]
            if push * (th - ep.surface) > 0.0 and np.all(push * tail >= 0.0):
                return 1.0, 0.0
        return 0.0, 1.0
    if ep.protocol in ("press_hold_release", "hold") and d["t"].size:
        from .zwidth import hold_oscillation

        hold = np.flatnonzero(d["phase"] == PHASE_CODE["hold"])
        q = preset.sensors.counts_per_rev
        judged = hold_oscillation(d["theta"], hold, round(HOLD_SETTLE / preset.dt),
                                  2 * math.pi / q if q else 0.0, ep.surface)
        if judged is not None:
            early, late, threshold, _ = judged
            if late > threshold and late >= SUSTAINED * early and \
                    _mean_crossings(d["theta"][hold[len(hold) // 2:]]) >= MIN_CROSSINGS:
                return 0.0, 1.0
    return 0.0, 0.0


def _mean_crossings(x: np.ndarray) -> int:
    """How often the linearly detrended ``x`` changes sign."""
    if x.size < 3:
        return 0
    k = np.arange(x.size, dtype=float)
    r = x - np.polyval(np.polyfit(k, x, 1), k)
    return int(np.count_nonzero(np.diff(np.signbit(r))))


def summarize(rows: list[dict[str, float]]) -> dict[str, float]:
    """Mean of each metric over episodes (NaN-aware; ``release_delay`` over released
    episodes only, ``stuck`` is the share of episodes that never released)."""
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in keys)
    out = {}
    for k in keys:
        v = np.array([r.get(k, np.nan) for r in rows], dtype=float)
        v = v[np.isfinite(v)]
        out[k] = float(v.mean()) if v.size else float("nan")
    return out


def evaluate(policy, env, episodes: int = 5, seed: int = 0, options: Mapping | None = None,
             keep: bool = False) -> tuple[list[dict[str, float]], list[Episode]]:
    """Run ``episodes`` episodes with seeds ``seed, seed + 1, ...``; returns the per-episode
    metrics (and the recorded episodes when ``keep``)."""
    base = env.unwrapped
    band = chirp_band(base.user_params)
    rows, eps = [], []
    for i in range(episodes):
        ep = run_episode(env, policy, seed=seed + i, options=options)
        m = episode_metrics(ep, base.preset, band)
        m["seed"] = seed + i
        rows.append(m)
        if keep:
            eps.append(ep)
    return rows, eps


def run_episodes_batched(env_kwargs: Mapping, policies: list, seeds: list[int]
                         ) -> list[list[Episode]]:
    """One episode per (policy, seed) on the batched engine (docs/batched.md): all of them in
    one vector env of ``HybridEnv(**env_kwargs)`` sub-envs, each policy a batched policy over
    its seeds' sub-envs. ``policies`` are ``(baseline name, params)`` pairs; returns, per
    policy, the episodes in seed order, the same as :func:`run_episode` gives them one by one
    (the engine and the batched baselines equal the single ones)."""
    return [eps[0] for eps in run_variants_batched(env_kwargs, [{}], policies, seeds)]


def run_variants_batched(env_kwargs: Mapping, variants: list[Mapping], policies: list,
                         seeds: list[int]) -> list[list[list[Episode]]]:
    """:func:`run_episodes_batched` for several scenarios side by side in one vector env:
    ``variants`` are per-env overrides of ``env_kwargs`` (:class:`HybridVectorEnv`'s
    ``per_env`` keys: virtual, user, stiffness_range, reward_weights). Returns, per policy and variant, the episodes in seed order. A bigger batch spreads
    the fixed cost of a step over more episodes; each episode stays what it is alone."""
    from ..baselines.batched import make_batched_baseline
    from .batched.env import HybridVectorEnv
    from .users import PHASES

    # PHASE_CODE of the env's phase indices (its info["phase"] is PHASES[env.u_phase]; an env
    # in its autoreset step, phase None in the info, is past its episode and not recorded)
    codes = np.array([PHASE_CODE.get(p, -1) for p in PHASES], dtype=float)
    ns, nv = len(seeds), len(variants)
    n = len(policies) * nv * ns  # env (j * nv + v) * ns + c: policy j, variant v, seed c
    per_env = [dict(v) for _ in policies for v in variants for _ in seeds]
    env = HybridVectorEnv(num_envs=n, per_env=per_env, **env_kwargs)
    obs, info0 = env.reset(seed=[s for _ in policies for _ in variants for s in seeds])
    ns = nv * ns  # each policy's envs: its variants' seeds
    batched = [make_batched_baseline(name, env, ns, **dict(params)) for name, params in policies]
    dev = env.device
    rows: list[np.ndarray] = []
    phases: list[np.ndarray] = []
    active = np.ones(n, dtype=bool)
    length = np.zeros(n, dtype=np.intp)
    terminated = np.zeros(n, dtype=bool)
    reasons: list = [None] * n
    energy = [None] * n
    start = np.ones(ns, dtype=bool)
    acts = np.empty((n, 2), dtype=np.float32)
    while np.count_nonzero(active):
        for j, p in enumerate(batched):
            acts[j * ns:(j + 1) * ns] = p.predict(obs[j * ns:(j + 1) * ns], episode_start=start,
                                                 deterministic=True)[0]
        start = np.zeros(ns, dtype=bool)
        obs, _r, te, tr, info = env.step(acts)
        tau_d = info["tau_d"]
        contact = np.where(info["contact"], 1.0, 0.0)
        rows.append(np.array([dev.t, dev.th, dev.s_theta, dev.w, dev.s_velocity, tau_d,
                              dev.tau_brake, dev.tau_motor, env.u_force, dev.tau_grip,
                              info["brake_cmd"], info["motor_cmd"], dev.capacity, dev.current,
                              dev.m_current, dev.brake_torque, contact]))
        phases.append(codes[env.u_phase])
        length[active] += 1
        done = active & (te | tr)
        for i in np.flatnonzero(done).tolist():
            reasons[i] = info["termination_reason"][i]
            energy[i] = {"motor_drive_J": float(dev.motor_electrical[i]),
                         "motor_copper_J": float(dev.motor_copper[i]),
                         "brake_copper_J": float(dev.brake_copper[i]),
                         "energy_J": float(dev.motor_copper[i] + dev.brake_copper[i])}
        terminated |= active & te
        active &= ~done
    data = np.array(rows)  # [steps, field, env]
    ph = np.array(phases)
    keys = tuple(k for k in info0 if not k.startswith("_"))
    out: list[list[list[Episode]]] = []
    for j in range(len(policies)):
        per_variant = []
        for v in range(nv):
            eps = []
            for c, s in enumerate(seeds):
                i = (j * nv + v) * len(seeds) + c
                L = length[i]
                d = {k: data[:L, f, i].copy() for f, k in enumerate(FIELDS)}
                d["phase"] = ph[:L, i].copy()
                protocol = env._templates[i].user_params.protocol
                eps.append(Episode(data=d, energy=energy[i], protocol=protocol,
                                   stiffness=float(info0["stiffness"][i]),
                                   terminated=bool(terminated[i]), reason=reasons[i], seed=s,
                                   info={k: info0[k][i] for k in keys},
                                   surface=float(env._vpos[i])))
            per_variant.append(eps)
        out.append(per_variant)
    return out
