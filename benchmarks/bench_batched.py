"""Device-ticks per second of the batched engine next to the single env (``make bench``).

One run measures, in interleaved rounds (best round each, robust to other load; the CPU
time of this process is reported too, less sensitive to other processes on a shared machine):
``gym.make("hapticgym/HybridWall-v0")`` stepped one device at a time, and
``gym.make_vec(..., vectorization_mode="vector_entry_point")`` at N = 1, 64 and 4096 devices
(autoresets included, actions sampled before the timed loop). A device-tick is one control
tick of one device (one env step of one sub-env). Then, in a fresh process, the memory of
N = 65 536 devices (resident set growth per device after construction, reset and 20 steps).

Targets: >= 1 M device-ticks/s at N = 4096 and >= 20x the single env in the same run;
N = 65 536 within 2 GiB.

    .venv/bin/python benchmarks/bench_batched.py [--rounds 3] [--env ID] [--sizes 1 64 4096]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import gymnasium as gym
import hapticgym.envs  # noqa: F401  (registers the ids)
import numpy as np

WALL = "hapticgym/HybridWall-v0"


def _clocks() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


class Single:
    def __init__(self, env_id: str, seconds: float):
        self.env = gym.make(env_id)
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(5000)]
        self.env.reset(seed=0)
        self.steps = max(2000, int(seconds / (self._run(500)[0] / 500)))
        self.best = self.best_cpu = 0.0

    def _run(self, n: int) -> tuple[float, float]:
        env, acts, step = self.env, self.actions, self.env.step
        t0, c0 = _clocks()
        for k in range(n):
            _, _, te, tr, _ = step(acts[k % 5000])
            if te or tr:
                env.reset()
        t1, c1 = _clocks()
        return t1 - t0, c1 - c0

    def round(self) -> None:
        wall, cpu = self._run(self.steps)
        self.best = max(self.best, self.steps / wall)
        self.best_cpu = max(self.best_cpu, self.steps / cpu)


class Batched:
    def __init__(self, env_id: str, n: int, seconds: float):
        self.n = n
        self.env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        rng = np.random.default_rng(0)
        self.actions = rng.uniform(-1, 1, (64, n, 2)).astype(np.float32)
        self.env.reset(seed=0)
        est = self._run(20)[0] / 20
        self.steps = max(20, int(seconds / est))
        self.best = self.best_cpu = 0.0

    def _run(self, k: int) -> tuple[float, float]:
        step, acts = self.env.step, self.actions
        t0, c0 = _clocks()
        for i in range(k):
            step(acts[i % 64])
        t1, c1 = _clocks()
        return t1 - t0, c1 - c0

    def round(self) -> None:
        wall, cpu = self._run(self.steps)
        self.best = max(self.best, self.n * self.steps / wall)
        self.best_cpu = max(self.best_cpu, self.n * self.steps / cpu)


MEMORY = """
import json, sys, numpy as np, gymnasium as gym, hapticgym.envs
def rss():
    return int(open("/proc/self/statm").read().split()[1]) * 4096
gym.make_vec(sys.argv[1], num_envs=2, vectorization_mode="vector_entry_point").reset(seed=0)
n = int(sys.argv[2]); r0 = rss()
env = gym.make_vec(sys.argv[1], num_envs=n, vectorization_mode="vector_entry_point")
env.reset(seed=0)
a = np.zeros((n, 2), dtype=np.float32)
for _ in range(20):
    env.step(a)
print(json.dumps({"total": rss(), "per_device": (rss() - r0) / n}))
"""


def memory(env_id: str, n: int) -> dict:
    out = subprocess.run([sys.executable, "-c", MEMORY, env_id, str(n)], capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=1.0, help="target length of a round [s]")
    ap.add_argument("--env", default=WALL)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 4096])
    ap.add_argument("--memory-n", type=int, default=65536, help="0: skip the memory check")
    args = ap.parse_args(argv)
    single = Single(args.env, args.seconds)
    batched = {n: Batched(args.env, n, args.seconds) for n in args.sizes}
    for _ in range(args.rounds):
        single.round()
        for b in batched.values():
            b.round()
    ref = single.best
    refc = single.best_cpu
    print(f"{args.env}: device-ticks per second of wall time (and per CPU second of this "
          f"process), best of {args.rounds} interleaved rounds")
    print(f"{'engine':<22}{'device-ticks/s':>16}{'us/device-tick':>16}{'x single':>10}"
          f"{'per CPU s':>14}{'x single':>10}")
    print(f"{'single env':<22}{ref:>16.0f}{1e6 / ref:>16.3f}{1.0:>10.2f}{refc:>14.0f}"
          f"{1.0:>10.2f}")
    for n, b in batched.items():
        print(f"{f'batched N = {n}':<22}{b.best:>16.0f}{1e6 / b.best:>16.3f}{b.best / ref:>10.2f}"
              f"{b.best_cpu:>14.0f}{b.best_cpu / refc:>10.2f}")
    big = batched.get(4096)
    if big is not None:
        ok = big.best >= 1e6 and big.best >= 20 * ref
        ok_cpu = big.best_cpu >= 1e6 and big.best_cpu >= 20 * refc
        load = os.getloadavg()[0]
        print(f"target batched N = 4096 >= 1 M device-ticks/s and >= 20x the single env: "
              f"{'met' if ok else 'NOT met'} (wall time, load average {load:.1f} on "
              f"{os.cpu_count()} CPUs); per CPU second: {'met' if ok_cpu else 'NOT met'}")
    if args.memory_n:
        m = memory(args.env, args.memory_n)
        ok = m["total"] <= 2 * 2**30
        print(f"memory N = {args.memory_n}: {m['per_device']:.0f} bytes per device, process "
              f"{m['total'] / 2**20:.0f} MiB; target within 2 GiB: {'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
