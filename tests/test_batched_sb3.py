"""The SB3 adapter of the batched engine (envs/batched/sb3.py) returns what the training
DummyVecEnv of wrapped, monitored single envs returns, for every agent config's wrappers."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hapticgym.agents.config import load_config  # noqa: E402
from hapticgym.agents.train import make_train_env  # noqa: E402
from hapticgym.envs.validation import ConfigError  # noqa: E402

CONFIGS = sorted(Path(__file__).resolve().parents[1].joinpath("configs", "agents").glob("*.yaml"))


def _with_env(cfg, **env):
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, **env))


def _curriculum(cfg):
    cur = dataclasses.replace(cfg.wrappers.curriculum, steps=3000)
    return dataclasses.replace(cfg, wrappers=dataclasses.replace(cfg.wrappers, curriculum=cur,
                                                                 history=3))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_batched_training_env_equals_the_dummy_vec_env(path):
    cfg = load_config(path)
    if cfg.env.kwargs.get("device_randomization"):  # one device model per batch: refused
        with pytest.raises(ConfigError, match="device_randomization is not available"):
            make_train_env(_with_env(cfg, n_envs=3, batched=True), seed=5)
        return
    if path.stem == "ppo_wall_fast":
        cfg = _curriculum(cfg)  # also cover the curriculum and a history
    n = 3
    single = make_train_env(_with_env(cfg, n_envs=n, batched=False), seed=5)
    batched = make_train_env(_with_env(cfg, n_envs=n, batched=True), seed=5)
    assert batched.observation_space == single.observation_space
    assert batched.action_space == single.action_space
    o1, o2 = single.reset(), batched.reset()
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(0)
    episodes = 0
    steps = 3000 // max(1, cfg.wrappers.action_repeat) + 200
    for t in range(steps):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        o1, r1, d1, i1 = single.step(a)
        o2, r2, d2, i2 = batched.step(a)
        assert np.array_equal(d1, d2) and np.array_equal(r1, r2) and np.array_equal(o1, o2), t
        for a_, b_ in zip(i1, i2):
            assert a_["TimeLimit.truncated"] == b_["TimeLimit.truncated"]
            if "terminal_observation" in a_:
                assert np.array_equal(a_["terminal_observation"], b_["terminal_observation"])
                assert a_["episode_sums"] == b_["episode_sums"]
                assert (a_["episode"]["r"], a_["episode"]["l"]) == \
                    (b_["episode"]["r"], b_["episode"]["l"])
                episodes += 1
    assert episodes >= n  # every env went through an episode end and a reset
    single.close()
    batched.close()


def test_batched_config_key_checks():
    cfg = load_config(CONFIGS[0].parent / "ppo_wall_fast.yaml")
    with pytest.raises(ConfigError, match="n_envs: at most 64"):
        _with_env(cfg, n_envs=100).check("cfg")
    _with_env(cfg, n_envs=100, batched=True).check("cfg")
    with pytest.raises(ConfigError, match="batched: only for the hybrid env ids"):
        _with_env(cfg, id="hapticgym/CamForearm-v0", batched=True).check("cfg")


def test_train_runs_on_the_batched_engine(tmp_path):
    from hapticgym.agents.rundir import load_run_config
    from hapticgym.agents.train import train
    cfg = load_config(CONFIGS[0].parent / "ppo_wall_fast.yaml")
    cfg = _with_env(cfg, n_envs=8, batched=True)
    cfg = dataclasses.replace(
        cfg, algo_kwargs=dataclasses.replace(cfg.algo_kwargs, n_steps=64),
        train=dataclasses.replace(cfg.train, total_timesteps=2048, checkpoint_freq=1024,
                                  progress_bar=False),
        eval=dataclasses.replace(cfg.eval, freq=2048, episodes=1, zwidth_freq=0))
    state = train(cfg, tmp_path / "run")
    assert state["finished"] and state["num_timesteps"] >= 2048
    assert (tmp_path / "run" / "best_model.zip").exists()
    back = load_run_config(tmp_path / "run")
    assert back.env.batched and back.env.n_envs == 8
