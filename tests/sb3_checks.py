"""A short SB3 training run checked for what a broken env would spoil."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


def learn_and_check(model, env_id: str, steps: int) -> None:
    """``model.learn(steps)`` counts exactly ``steps``, moves the policy's weights (the loss
    reached them) and keeps them finite (no NaN or inf from the env's observations or rewards);
    the trained policy's actions then lie in the action space of a fresh env, whose rewards and
    observations stay finite."""
    import torch  # collected test modules stay torch-free

    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=steps)
    after = [p.detach() for p in model.policy.parameters()]
    assert model.num_timesteps == steps
    assert all(bool(torch.isfinite(p).all()) for p in after)
    assert any(not torch.equal(a, b) for a, b in zip(after, before)), "no weight moved"
    env = gym.make(env_id)
    obs, _ = env.reset(seed=123)
    for _ in range(20):
        a, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(a)
        obs, r, term, trunc, _ = env.step(a)
        assert np.isfinite(r) and np.all(np.isfinite(obs))
        if term or trunc:
            obs, _ = env.reset()
    env.close()
