"""Train an SB3 agent from an :class:`~hapticgym.agents.config.AgentConfig` into a run directory
(its layout: :mod:`hapticgym.agents.rundir`).

``--resume`` loads the last checkpoint and continues to the configured total step count
(on-policy checkpoints sit on rollout boundaries so the step count matches an uninterrupted
run; the env RNG streams restart from new seeds, so a resumed run is not bit-identical).

Importing this module imports SB3 and torch.
"""

from __future__ import annotations

from pathlib import Path

import torch

from .atomic import atomic_save_model, atomic_write_json
from .callbacks import CheckpointCallback, DomainEvalCallback, TrainInfoCallback, ZWidthCallback
from .config import ON_POLICY, AgentConfig
from .factories import (
    algo_class,
    build_model,
    env_contract,
    eval_env_kwargs,
    make_bare_env,
    make_train_env,
)
from .loading import load_agent  # noqa: F401  (also importable from here)
from .rundir import check_same_training, read_state, write_run_files
from .wrappers import wrap_env

# Training-env seeds of the k-th resume: seed + k * RESUME_SEED_STRIDE. A prime (the 1000th) well
# above any n_envs, so the seed ranges seed + i of successive resumes never overlap.
RESUME_SEED_STRIDE = 7919


def train(cfg: AgentConfig, run_dir: Path, resume: bool = False,
          progress_bar: bool | None = None) -> dict:
    """Train (or resume) into ``run_dir``; returns the final state dict."""
    torch.set_num_threads(cfg.train.torch_threads)
    run_dir = Path(run_dir)
    seed = cfg.train.seed
    state = read_state(run_dir) if resume else {}
    if resume and (run_dir / "config.yaml").exists():
        check_same_training(run_dir, cfg)
    if resume and state.get("finished"):
        if cfg.train.total_timesteps <= int(state.get("num_timesteps", 0)):
            return state
        state["checkpoint"] = "final_model.zip"  # extend a finished run
    # validate the env (and its kwargs) before anything is written
    probe = make_bare_env(cfg.env.id, cfg.env.kwargs)
    fields, _ = env_contract(probe)
    probe.close()
    probe = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    probe.close()
    wrap_env(make_bare_env(cfg.env.id, cfg.env.kwargs), cfg.wrappers).close()

    run_dir.mkdir(parents=True, exist_ok=True)
    write_run_files(cfg, run_dir, fields)
    ckpt = state.get("checkpoint")
    if ckpt:  # fresh env seeds after a resume (the interrupted streams cannot be restored)
        state["resumes"] = int(state.get("resumes", 0)) + 1
    venv = make_train_env(cfg, seed + RESUME_SEED_STRIDE * int(state.get("resumes", 0)))
    tb_dir = run_dir / "tb"
    cls = algo_class(cfg.algo)
    if ckpt:
        model = cls.load(str(run_dir / ckpt), env=venv, device="cpu")
        replay = run_dir / ckpt.replace(".zip", "_replay.pkl")
        if cfg.algo not in ON_POLICY and replay.exists():
            model.load_replay_buffer(str(replay))
        done = int(model.num_timesteps)
    else:
        model = build_model(cfg, venv, tb_dir, seed)
        done = 0
    state.update({"total_timesteps": cfg.train.total_timesteps, "algo": cfg.algo,
                  "finished": False})
    callbacks = [TrainInfoCallback(),
                 CheckpointCallback(run_dir, cfg, state),
                 DomainEvalCallback(run_dir, cfg, state)]
    if cfg.eval.zwidth_freq > 0:
        callbacks.append(ZWidthCallback(run_dir, cfg, state))
    remaining = cfg.train.total_timesteps - done
    show = cfg.train.progress_bar if progress_bar is None else progress_bar
    if remaining > 0:
        model.learn(remaining, callback=callbacks, log_interval=cfg.train.log_interval,
                    tb_log_name="run", reset_num_timesteps=not ckpt, progress_bar=show)
    callbacks[2].final(model)  # a last evaluation at the final step (may update best)
    atomic_save_model(model, run_dir / "final_model.zip")
    if not (run_dir / "best_model.zip").exists():
        atomic_save_model(model, run_dir / "best_model.zip")
    state.update({"num_timesteps": int(model.num_timesteps), "finished": True})
    atomic_write_json(run_dir / "state.json", state)
    venv.close()
    return state
