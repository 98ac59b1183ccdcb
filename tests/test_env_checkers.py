"""gymnasium's and Stable-Baselines3's env checkers pass, without a single warning, for every
registered hapticgym env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hapticgym.envs.registration import CAM_ENVS, ENVS

ALL_IDS = [*ENVS, *CAM_ENVS]  # every id register_envs() registers


def _make(env_id):
    env = gym.make(env_id)
    if "rgb_array" in env.unwrapped.metadata.get("render_modes", []):
        env = gym.make(env_id, render_mode="rgb_array")  # so the checker tests render() too
    return env


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_gymnasium_check_env(env_id):
    env = _make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []
