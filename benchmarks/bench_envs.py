"""Steps per second of every hapticgym env next to Pendulum-v1 (``make bench``).

Each env is stepped exactly as ``gym.make`` returns it (with its default wrappers), with a fixed
sequence of actions sampled *before* the timed loop (gymnasium's ``benchmark_step`` samples inside
its loop, and ``Box.sample()`` alone costs tens of microseconds, which would hide the env's own
cost). Resets inside the loop are timed too (they are part of running an env). Each figure is the
best of ``--repeats`` runs of ``--steps`` steps, to be robust to other load on the machine.

Target (issue 3): default ``hapticgym/HybridWall-v0`` >= 0.6x Pendulum-v1 and >= 4x real time.

    .venv/bin/python benchmarks/bench_envs.py [--steps 20000] [--repeats 5] [--env ID ...]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import hapticgym.envs  # noqa: F401  (registers the ids)
from hapticgym.envs.registration import CAM_ENVS, ENVS


def steps_per_second(env_id: str, steps: int, repeats: int, seed: int = 0) -> float:
    env = gym.make(env_id)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(min(steps, 5000))]
    n_act = len(actions)
    best = 0.0
    env.reset(seed=seed)
    for _ in range(repeats):
        step = env.step
        t0 = time.perf_counter()
        for k in range(steps):
            _, _, terminated, truncated, _ = step(actions[k % n_act])
            if terminated or truncated:
                env.reset()
        dt = time.perf_counter() - t0
        best = max(best, steps / dt)
    env.close()
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--env", nargs="*", default=None, help="env ids (default: all registered)")
    args = ap.parse_args(argv)
    ids = args.env or [*ENVS, *CAM_ENVS]
    ref = steps_per_second("Pendulum-v1", args.steps, args.repeats)
    print(f"{'env':<38}{'steps/s':>10}{'us/step':>9}{'x Pendulum':>12}{'rate [Hz]':>11}"
          f"{'x real time':>13}")
    print(f"{'Pendulum-v1':<38}{ref:>10.0f}{1e6 / ref:>9.2f}{1.0:>12.2f}{'':>11}{'':>13}")
    ok = True
    for env_id in ids:
        sps = steps_per_second(env_id, args.steps, args.repeats)
        u = gym.make(env_id).unwrapped
        rate = u.preset.control_rate if hasattr(u.preset, "control_rate") else 1.0 / u.dt
        ratio, rtf = sps / ref, sps / rate
        print(f"{env_id:<38}{sps:>10.0f}{1e6 / sps:>9.2f}{ratio:>12.2f}{rate:>11.0f}{rtf:>13.1f}")
        if env_id == "hapticgym/HybridWall-v0":
            ok = ratio >= 0.6 and rtf >= 4.0
    print(f"target HybridWall-v0 >= 0.6x Pendulum-v1 and >= 4x real time: "
          f"{'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
