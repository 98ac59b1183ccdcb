"""Z-width protocol (docs/design.md, metrics): the range of virtual wall stiffness K x damping B a policy
renders stably on a device preset.

The standard stability test is two scripted interactions with the preset's hand impedance:

- ``press_hold``: approach gently, press with a constant torque, hold;
- ``tap``: hit the wall with a strong approach torque, then rest on it with a light touch.

A grid point is **stable** when neither test diverges (the env terminates on leaving the valid
range) and the handle shows no sustained or growing oscillation after the transient: in the
late half of the hold window (the first ``settle`` seconds of hold are the transient) the
peak-to-peak of the linearly detrended handle angle stays below ``max(4 encoder counts,
2 % of the depth)`` (ASSUMPTION: "no discernible vibration", Dills et al. §III.A).

Reported: the stable/unstable map, the max stable K at B = 0 (the largest K whose grid points up
to it are all stable), and its ratio to the active-only device (``motor_only``). The
Colgate-Schenkel passivity bound for the active device, b > K T / 2 + |B| (Colgate & Schenkel
1997), gives K_max = 2 (b - |B|) / T with b the device's physical viscous damping; the
quantization bound K <= 2 f_c / Delta (Abbott & Okamura 2005) uses the Coulomb drag f_c and the
encoder quantum Delta.

Jobs are independent, picklable :class:`ZWidthJob` objects run by any executor
(``concurrent.futures.ProcessPoolExecutor`` by default), so a distributed engine can run the same
list. The policy is built inside the worker by ``job.factory(name, env, **params)``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .evaluation import make_env
from .presets import load_preset

TESTS = ("press_hold", "tap")


@dataclass(frozen=True)
class ZWidthJob:
    """One grid point x one stability test (picklable)."""

    policy: str
    preset: str
    stiffness: float        # K [N·m/rad]
    damping: float          # B [N·m·s/rad]
    test: str = "press_hold"
    seed: int = 0
    params: tuple = ()      # policy parameters as sorted (key, value) pairs
    factory: Callable | None = None
    hold_time: float = 0.4  # s
    settle: float = 0.15    # s of hold treated as transient
    press_fraction: float = 0.4  # press torque / min(rated brake, peak motor torque)
    sensor_noise: bool = True
    extra: dict = field(default_factory=dict, compare=False, hash=False)


def user_for(test: str, preset, press_fraction: float, hold_time: float) -> dict:
    """UserParams mapping of a stability test (fixed values: lo = hi)."""
    ref = min(preset.brake.rated_torque, preset.motor.max_output_torque)
    press = press_fraction * ref
    if test == "press_hold":
        # ASSUMPTION: a gentle approach (10 % of the press), 50 ms ramp to the press torque
        approach, ramp = 0.1 * press, 0.05
    elif test == "tap":
        # ASSUMPTION: a tap arrives with the full press torque and then rests lightly (25 %)
        approach, ramp, press = press, 0.005, 0.25 * press
    else:
        raise ConfigError(f"zwidth: test: must be one of {', '.join(TESTS)}, got {test!r}")
    return {"protocol": "press_hold_release", "approach_torque": (approach, approach),
            "press_torque": (press, press), "pull_torque": (0.0, 0.0), "ramp_time": (ramp, ramp),
            "hold_time": (hold_time, hold_time), "release_time": (0.05, 0.05),
            "exit_time": (0.0, 0.0), "hand_scale": (1.0, 1.0),
            "hand_frequency_scale": (1.0, 1.0), "hand_damping_ratio_scale": (1.0, 1.0),
            "approach_timeout": 1.0}


def oscillation(theta: np.ndarray) -> float:
    """Peak-to-peak [rad] of the linearly detrended signal."""
    if theta.size < 3:
        return 0.0
    x = np.arange(theta.size, dtype=float)
    c = np.polyfit(x, theta, 1)
    r = theta - np.polyval(c, x)
    return float(r.max() - r.min())


def run_job(job: ZWidthJob) -> dict:
    """Run one stability test; returns the job's grid point, ``stable`` and diagnostics."""
    preset = load_preset(job.preset)
    env = make_env(preset=preset, sensor_noise=job.sensor_noise,
                   virtual={"kind": "wall", "stiffness": job.stiffness, "damping": job.damping},
                   user=user_for(job.test, preset, job.press_fraction, job.hold_time))
    if job.factory is None:
        raise ConfigError("zwidth: job.factory: a policy factory is required")
    policy = job.factory(job.policy, env, **dict(job.params))
    base = env.unwrapped
    obs, _ = env.reset(seed=job.seed)
    if hasattr(policy, "reset"):
        policy.reset()
    it = base.interaction
    rotor = it.device.mech.rotor
    th_list, ph_list = [], []
    terminated = truncated = False
    start = True
    reason = None
    while not (terminated or truncated):
        a, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, _r, terminated, truncated, info = env.step(np.asarray(a).reshape(-1))
        ph = info["phase"]
        th_list.append(rotor.angle)
        ph_list.append(ph)
        reason = info.get("termination_reason")
        if ph in ("release", "exit"):
            break
    return judge(job, preset, np.asarray(th_list), ph_list, terminated, reason,
                 base.virtual_params.position)


def judge(job: ZWidthJob, preset, theta: np.ndarray, phases, terminated: bool, reason,
          surface: float) -> dict:
    """The result of one test from its recorded true handle angles [rad] and phases (one per
    step up to the hold's end), whether the env terminated and why; ``surface`` [rad]."""
    hold = np.flatnonzero(np.asarray([p == "hold" for p in phases]))
    dt = preset.dt
    q = preset.sensors.quantum
    out = {"policy": job.policy, "preset": job.preset, "K": job.stiffness, "B": job.damping,
           "test": job.test, "seed": job.seed}
    if terminated:
        out.update(stable=False, amplitude=float("inf"), growth=float("inf"),
                   reason=reason or "terminated")
        return out
    judged = hold_oscillation(theta, hold, round(job.settle / dt), q, surface)
    if judged is None:
        out.update(stable=False, amplitude=float("nan"), growth=float("nan"),
                   reason="no contact/hold reached")
        return out
    a_early, a_late, thr, depth = judged
    stable = a_late <= thr
    out.update(stable=bool(stable), amplitude=a_late, growth=a_late / max(a_early, 1e-15),
               threshold=thr, depth=depth,
               reason="" if stable else "sustained or growing oscillation")
    return out


def _group_key(job: ZWidthJob):
    return (job.preset, job.seed, job.sensor_noise)


def _policy_key(job: ZWidthJob):
    return (job.policy, job.params, job.factory)


def run_jobs_batched(jobs: list[ZWidthJob], progress: Callable[[int], None] | None = None,
                     on_result: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Run the jobs on the batched engine (docs/batched.md): the jobs of one preset, seed and
    sensor noise share one vector env (one sub-env each), the jobs of one policy one batched
    policy (:func:`hapticgym.baselines.batched.make_batched_baseline`); the same results as
    :func:`run_job`, job by job (the engine and the batched baselines equal the single ones)."""
    from ..baselines.batched import Looped, make_batched_baseline
    from .batched.env import HybridVectorEnv
    from .presets import load_preset

    groups: dict = {}
    for i, j in enumerate(jobs):
        groups.setdefault(_group_key(j), []).append(i)
    out: list = [None] * len(jobs)
    for idx in groups.values():
        pol: dict = {}
        for i in idx:  # each policy's envs contiguous
            pol.setdefault(_policy_key(jobs[i]), []).append(i)
        idx = [i for members in pol.values() for i in members]
        job0 = jobs[idx[0]]
        preset = load_preset(job0.preset)
        n = len(idx)
        env = HybridVectorEnv(
            num_envs=n, preset=preset, sensor_noise=job0.sensor_noise,
            per_env=[{"virtual": {"kind": "wall", "stiffness": jobs[i].stiffness,
                                  "damping": jobs[i].damping},
                      "user": user_for(jobs[i].test, preset, jobs[i].press_fraction,
                                       jobs[i].hold_time)} for i in idx])
        from ..baselines import make_baseline
        policies, lo = [], 0
        for members in pol.values():
            j = jobs[members[0]]
            if j.factory is None:
                from .validation import ConfigError
                raise ConfigError("zwidth: job.factory: a policy factory is required")
            m, params = len(members), dict(j.params)
            p = (make_batched_baseline(j.policy, env, m, **params) if j.factory is make_baseline
                 else Looped(j.policy, env, m, factory=j.factory, **params))
            policies.append((slice(lo, lo + m), p))
            lo += m
        obs, _ = env.reset(seed=[job0.seed] * n)
        acts = np.empty((n, 2), dtype=np.float32)
        active = np.ones(n, dtype=bool)
        terminated = np.zeros(n, dtype=bool)
        reasons: list = [None] * n
        length = np.zeros(n, dtype=np.intp)
        thetas, phases = [], []
        start = np.ones(n, dtype=bool)
        while active.any():
            for sl, p in policies:
                acts[sl] = p.predict(obs[sl], episode_start=start[sl], deterministic=True)[0]
            start = np.zeros(n, dtype=bool)
            obs, _r, te, tr, info = env.step(acts)
            thetas.append(info["theta"].copy())
            ph = info["phase"]
            phases.append(ph)
            length[active] += 1
            newly = active & te
            for i in np.flatnonzero(newly).tolist():
                reasons[i] = info["termination_reason"][i]
            terminated |= newly
            active &= ~(te | tr | (ph == "release") | (ph == "exit"))
        th = np.array(thetas)
        ph = np.array(phases, dtype=object)
        for c, i in enumerate(idx):
            L = length[c]
            out[i] = judge(jobs[i], preset, th[:L, c], ph[:L, c], bool(terminated[c]),
                           reasons[c], float(env._vpos[c]))
            if on_result:
                on_result(i, out[i])
            if progress:
                progress(1)
    return out


def hold_oscillation(theta: np.ndarray, hold: np.ndarray, n_settle: int, quantum: float,
                     surface: float) -> tuple[float, float, float, float] | None:
    """The oscillation test of a hold: the detrended peak-to-peak [rad] of the handle angle in
    the early and late halves of the hold window after ``n_settle`` transient ticks, the
    threshold ``max(4 quanta, 2 % of the depth)`` and the depth [rad] below ``surface``. None
    when the hold is too short to judge (< 10 ticks). Sustained or growing: late > threshold."""
    win = hold[n_settle:] if hold.size > n_settle + 10 else hold
    if win.size < 10:
        return None
    half = win.size // 2
    depth = abs(float(np.mean(theta[win])) - surface)
    return (oscillation(theta[win[:half]]), oscillation(theta[win[half:]]),
            max(4.0 * quantum, 0.02 * depth), depth)


def grid_jobs(policy: str, preset: str, stiffness: Iterable[float], damping: Iterable[float],
              tests: Iterable[str] = TESTS, seed: int = 0, params: dict | None = None,
              factory: Callable | None = None, **kw) -> list[ZWidthJob]:
    """The jobs of a K x B x test grid."""
    ps = tuple(sorted((params or {}).items()))
    return [ZWidthJob(policy, preset, float(k), float(b), t, seed, ps, factory, **kw)
            for k in stiffness for b in damping for t in tests]


def run_jobs(jobs: list[ZWidthJob], executor=None, max_workers: int | None = None,
             progress: Callable[[int], None] | None = None,
             on_result: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Run jobs with ``executor`` (a concurrent.futures Executor; default a ProcessPoolExecutor
    of ``max_workers`` processes; ``max_workers=1`` runs in this process). Results keep the job
    order; ``progress(n)`` and ``on_result(index, result)`` are called as jobs finish."""
    if max_workers == 1 and executor is None:
        out = []
        for i, j in enumerate(jobs):
            out.append(run_job(j))
            if on_result:
                on_result(i, out[-1])
            if progress:
                progress(1)
        return out

    own = executor is None
    ex = executor or ProcessPoolExecutor(max_workers=max_workers)
    try:
        futs = {ex.submit(run_job, j): i for i, j in enumerate(jobs)}
        out: list = [None] * len(jobs)
        for f in as_completed(futs):
            out[futs[f]] = f.result()
            if on_result:
                on_result(futs[f], out[futs[f]])
            if progress:
                progress(1)
        return out
    finally:
        if own:
            ex.shutdown()


def stability_map(results: list[dict]) -> dict[tuple[float, float], bool]:
    """(K, B) -> stable, a grid point being stable when every test there is."""
    m: dict[tuple[float, float], bool] = {}
    for r in results:
        key = (r["K"], r["B"])
        m[key] = m.get(key, True) and bool(r["stable"])
    return m


def max_stable_k(smap: dict[tuple[float, float], bool], damping: float = 0.0) -> float:
    """Largest K at B = ``damping`` such that every grid K up to it is stable (0 if the lowest
    is unstable)."""
    ks = sorted(k for (k, b) in smap if b == damping)
    best = 0.0
    for k in ks:
        if not smap[(k, damping)]:
            break
        best = k
    return best


def colgate_bound(preset, damping: float) -> float:
    """K_max [N·m/rad] of the passivity condition b > K T/2 + |B| (Colgate & Schenkel 1997),
    b = the device's viscous damping; 0 when |B| >= b."""
    m = preset.mechanics
    b = m.viscous_damping if "viscous_damping" in m.effects else 0.0
    return max(0.0, 2.0 * (b - abs(damping)) / preset.dt)


def quantization_bound(preset) -> float:
    """K_max [N·m/rad] = 2 f_c / Delta (Abbott & Okamura 2005): f_c the brake's off-state drag,
    Delta the encoder quantum (inf without either)."""
    b, s = preset.brake, preset.sensors
    fc = b.drag_torque if "coulomb_drag" in b.effects else 0.0
    if s.quantum == 0.0:
        return float("inf")
    return 2.0 * fc / s.quantum if fc > 0 else 0.0
