"""PPO training throughput on the single-env DummyVecEnv and on the batched engine.

For an agent config (default ``configs/agents/ppo_wall_fast.yaml``) the same PPO model
(``hapticgym.agents.train.build_model``) learns for ``--steps`` agent steps on
``make_train_env`` with ``env.n_envs = 1`` (DummyVecEnv, single env) and with
``env.batched: true`` at each ``--n-envs`` (the rollout ``n_steps`` divided by n_envs so the
update size stays the config's); reported: agent steps/s, device-ticks/s (x action_repeat) and
the ratio to the single env. No callbacks (evaluation and checkpoints excluded).

    .venv/bin/python benchmarks/bench_train.py [--config PATH] [--steps 32768] [--n-envs 16 64]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def measure(cfg, steps: int) -> float:
    import torch
    from hapticgym.agents.train import build_model, make_train_env

    torch.set_num_threads(1)
    venv = make_train_env(cfg, seed=0)
    with tempfile.TemporaryDirectory() as d:
        model = build_model(cfg, venv, Path(d), seed=0)
        model.learn(cfg.algo_kwargs.n_steps * cfg.env.n_envs)  # warm-up: one rollout + update
        t0 = time.perf_counter()
        model.learn(steps, reset_num_timesteps=False)
        dt = time.perf_counter() - t0
    venv.close()
    return steps / dt


def main(argv=None) -> int:
    from hapticgym.agents.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs/agents/ppo_wall_fast.yaml"))
    ap.add_argument("--steps", type=int, default=32768)
    ap.add_argument("--n-envs", type=int, nargs="+", default=[16, 64])
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    k = max(1, cfg.wrappers.action_repeat)
    rows = []
    base = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, n_envs=1, batched=False))
    rows.append(("single env (DummyVecEnv, 1)", measure(base, args.steps)))
    rollout = cfg.algo_kwargs.n_steps * cfg.env.n_envs
    for n in args.n_envs:
        hp = dataclasses.replace(cfg.algo_kwargs, n_steps=max(1, rollout // n))
        c = dataclasses.replace(cfg, algo_kwargs=hp,
                                env=dataclasses.replace(cfg.env, n_envs=n, batched=True))
        rows.append((f"batched, n_envs = {n}", measure(c, args.steps)))
    ref = rows[0][1]
    print(f"PPO training throughput, {Path(args.config).name} (action_repeat {k}), "
          f"{args.steps} agent steps")
    print(f"{'training env':<30}{'agent steps/s':>15}{'device-ticks/s':>16}{'x single':>10}")
    for name, sps in rows:
        print(f"{name:<30}{sps:>15.0f}{sps * k:>16.0f}{sps / ref:>10.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
