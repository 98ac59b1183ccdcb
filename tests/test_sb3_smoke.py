"""SB3 PPO and SAC train a couple of thousand steps on every registered env without error."""

from __future__ import annotations

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from fullrun import FULL
from hapticgym.envs.registration import ENVS

STEPS = 10_000 if FULL else 2_000
NET = {"net_arch": [32, 32]}  # small nets: this checks the plumbing, not learning


def _check_model(model, env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        a, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(a)
        obs, r, term, trunc, _ = env.step(a)
        assert np.isfinite(r)
        if term or trunc:
            obs, _ = env.reset()


@pytest.mark.parametrize("env_id", list(ENVS))
def test_ppo_runs(env_id):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make(env_id), n_steps=500, batch_size=100, n_epochs=2,
                policy_kwargs=NET, seed=0, device="cpu")
    model.learn(total_timesteps=STEPS)
    assert model.num_timesteps >= STEPS
    _check_model(model, env_id)


@pytest.mark.parametrize("env_id", list(ENVS))
def test_sac_runs(env_id):
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", gym.make(env_id), learning_starts=STEPS // 2, batch_size=64,
                train_freq=4, gradient_steps=1, policy_kwargs=NET, seed=0, device="cpu")
    model.learn(total_timesteps=STEPS)
    assert model.num_timesteps >= STEPS
    _check_model(model, env_id)
