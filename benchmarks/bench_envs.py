"""Steps per second of every hapticgym env next to Pendulum-v1 (``make bench``).

Each env is stepped exactly as ``gym.make`` returns it (with its default wrappers), with a fixed
sequence of actions sampled *before* the timed loop (gymnasium's ``benchmark_step`` samples inside
its loop, and ``Box.sample()`` alone costs tens of microseconds, which would hide the env's own
cost). Resets inside the loop are timed too (they are part of running an env).

Robust to other load on the machine: the envs are measured in interleaved rounds (Pendulum-v1,
env 1, env 2, ..., then again), each figure is the best round, and a round lasts ~``--seconds``
(``--steps`` steps at most, at least 2000).

Targets: default ``hapticgym/HybridWall-v0`` >= 0.8x Pendulum-v1 and >= 4x real time;
``hapticgym/CamForearm-v0`` and ``hapticgym/CamForearmHybrid-v0`` >= 0.5x Pendulum-v1.

    .venv/bin/python benchmarks/bench_envs.py [--rounds 5] [--steps 20000] [--env ID ...]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import hapticgym.envs  # noqa: F401  (registers the ids)
from hapticgym.envs.registration import CAM_ENVS, ENVS

REFERENCE = "Pendulum-v1"


class Runner:
    """One env as ``gym.make`` returns it, with actions sampled up front."""

    def __init__(self, env_id: str, max_steps: int, seconds: float, seed: int = 0):
        self.env = env = gym.make(env_id)
        env.action_space.seed(seed)
        self.actions = [env.action_space.sample() for _ in range(5000)]
        env.reset(seed=seed)
        est = self._run(500) / 500  # calibration: slow envs get fewer steps per round
        self.steps = max(2000, min(max_steps, int(seconds / est)))
        self.best = 0.0
        u = env.unwrapped
        self.rate = (u.preset.control_rate if hasattr(getattr(u, "preset", None), "control_rate")
                     else 1.0 / u.dt if hasattr(u, "dt") else float("nan"))

    def _run(self, n: int) -> float:
        env, actions, n_act = self.env, self.actions, len(self.actions)
        step = env.step
        t0 = time.perf_counter()
        for k in range(n):
            _, _, terminated, truncated, _ = step(actions[k % n_act])
            if terminated or truncated:
                env.reset()
        return time.perf_counter() - t0

    def round(self) -> None:
        self.best = max(self.best, self.steps / self._run(self.steps))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20000, help="max steps per env and round")
    ap.add_argument("--seconds", type=float, default=0.5, help="target length of a round [s]")
    ap.add_argument("--env", nargs="+", action="extend", default=None,
                    help="env ids, repeatable (default: all registered)")
    args = ap.parse_args(argv)
    ids = args.env or [*ENVS, *CAM_ENVS]
    runners = {i: Runner(i, args.steps, args.seconds) for i in [REFERENCE, *ids]}
    for _ in range(args.rounds):
        for r in runners.values():
            r.round()
    ref = runners[REFERENCE].best
    print(f"{'env':<38}{'steps/s':>10}{'us/step':>9}{'x Pendulum':>12}{'rate [Hz]':>11}"
          f"{'x real time':>13}")
    ok = None
    cam = {}
    for env_id, r in runners.items():
        sps = r.best
        if env_id == REFERENCE:
            print(f"{env_id:<38}{sps:>10.0f}{1e6 / sps:>9.2f}{1.0:>12.2f}")
            continue
        ratio, rtf = sps / ref, sps / r.rate
        print(f"{env_id:<38}{sps:>10.0f}{1e6 / sps:>9.2f}{ratio:>12.2f}{r.rate:>11.0f}"
              f"{rtf:>13.1f}")
        if env_id == "hapticgym/HybridWall-v0":
            ok = ratio >= 0.8 and rtf >= 4.0
        if env_id in CAM_ENVS:
            cam[env_id] = ratio >= 0.5
    if ok is not None:
        print(f"target HybridWall-v0 >= 0.8x {REFERENCE} and >= 4x real time: "
              f"{'met' if ok else 'NOT met'}")
    for env_id, met in cam.items():
        print(f"target {env_id.split('/')[-1]} >= 0.5x {REFERENCE}: {'met' if met else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
