"""SB3 PPO and SAC train on every registered env: a few updates each, checked for finite,
moving weights and valid actions (:func:`sb3_checks.learn_and_check`). PPO on
hapticgym/HybridWall-v0 is left to test_train_fast.py, which checks that it learns."""

from __future__ import annotations

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import pytest
from fullrun import FULL
from hapticgym.envs.registration import ENVS
from sb3_checks import learn_and_check

NET = {"net_arch": [32, 32]}  # small nets: a few updates, not learning (SB3 writes into
# the policy_kwargs it is given, so each model gets its own copy: dict(NET))
N_STEPS = 256                 # PPO rollout length
PPO_STEPS = N_STEPS * (8 if FULL else 2)
SAC_STEPS = 2000 if FULL else 300

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("env_id", [e for e in ENVS if e != "hapticgym/HybridWall-v0"])
def test_ppo_updates(env_id):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make(env_id), n_steps=N_STEPS, batch_size=64, n_epochs=2,
                policy_kwargs=dict(NET), seed=0, device="cpu")
    learn_and_check(model, env_id, PPO_STEPS)


@pytest.mark.parametrize("env_id", list(ENVS))
def test_sac_updates(env_id):
    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", gym.make(env_id), learning_starts=SAC_STEPS // 3, batch_size=64,
                train_freq=4, gradient_steps=1, policy_kwargs=dict(NET), seed=0, device="cpu")
    learn_and_check(model, env_id, SAC_STEPS)
