"""Property-based test: random action sequences through every registered env keep the
invariants — finite observations inside the observation space, the brake never adds energy
beyond the Dahl strain bound, and the reward is minus the weighted sum of the info terms."""

from __future__ import annotations

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from fullrun import FULL
from hapticgym.envs.metrics import REWARD_TERMS
from hapticgym.envs.registration import ENVS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

WEIGHTS = {"rendering": 1.5, "stiction": 0.7, "chatter": 2.0, "energy": 0.3, "termination": 1.2,
           "vibration": 0.8}

# an action held for a few ticks (partitioners hold commands; held pushes reach the walls)
action = st.tuples(st.floats(-1.3, 1.3), st.floats(-1.3, 1.3), st.integers(1, 40))


@pytest.fixture(scope="module")
def envs():
    """One env per id, reused across hypothesis examples (reset with the drawn seed); freed
    before interpreter shutdown (pymunk's finalizers need its module alive)."""
    made: dict[str, gym.Env] = {}
    yield made
    for env in made.values():
        env.close()
    made.clear()
    import gc
    gc.collect()


@pytest.mark.parametrize("env_id", list(ENVS))
@settings(max_examples=200 if FULL else 25, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), actions=st.lists(action, min_size=1, max_size=40))
def test_random_actions_keep_invariants(envs, env_id, seed, actions):
    if env_id not in envs:
        envs[env_id] = gym.make(env_id, reward_weights=WEIGHTS)
    env = envs[env_id]
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    space = env.observation_space
    assert space.contains(obs)
    dev = u.interaction.device
    bound = dev.brake.strain_energy_bound()
    scale = u.preset.brake.rated_torque ** 2 / 20.0  # J, for the round-off tolerance
    done = False
    w_min = dev.work_brake
    for a_b, a_m, hold in actions:
        a = np.array([a_b, a_m], dtype=np.float32)
        for _ in range(hold):
            obs, r, term, trunc, info = env.step(a)
            assert obs.dtype == np.float32 and np.all(np.isfinite(obs))
            assert space.contains(obs), (obs, space)
            assert info["action_clipped"] == (abs(a_b) > 1.0 or abs(a_m) > 1.0)
            expect = -sum(WEIGHTS[k] * info[k] for k in REWARD_TERMS)
            assert r == pytest.approx(expect, rel=1e-12, abs=1e-15)
            assert all(info[k] >= 0.0 for k in REWARD_TERMS)
            # passivity of the brake: over ANY interval [t1, t2] its work on the rotor never
            # exceeds the Dahl strain energy it can store (zero for the Karnopp brake)
            w_min = min(w_min, dev.work_brake)
            assert dev.work_brake - w_min <= bound + 1e-9 * scale, (dev.work_brake, w_min, bound)
            assert term == (info["termination_reason"] is not None)
            if term or trunc:
                done = True
                break
        if done:
            break
