"""CI check of learning: ``hapticgym train`` on the FAST config, then the trained policy must
score clearly better than a random policy, than the brake-only baseline and than the untrained
network on the env's own reward over several seeded episodes. Also checks that the run
directory is self-describing and loadable by ``hapticgym evaluate``."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
import yaml
from hapticgym.agents.cli import main
from hapticgym.agents.config import load_config
from hapticgym.agents.train import build_model, load_agent, make_train_env
from hapticgym.agents.wrappers import AgentPolicy
from hapticgym.baselines import make_baseline

FAST = Path(__file__).parents[1] / "configs" / "agents" / "ppo_wall_fast.yaml"
EPISODES = 5
# trains; one xdist worker runs the module, so the run of the module fixture is trained once
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("train_fast")]
SEED = 777_000  # evaluation seeds: neither training (0...) nor model selection (100000...)


def _returns(env, policy, episodes=EPISODES, seed=SEED) -> np.ndarray:
    out = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        if policy == "random":
            env.action_space.seed(seed + k)
        else:
            policy.reset()
        done, ret = False, 0.0
        while not done:
            a = env.action_space.sample() if policy == "random" else policy.predict(obs)[0]
            obs, r, term, trunc, _ = env.step(a)
            ret += r
            done = term or trunc
        out.append(ret)
    return np.array(out)


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    run = tmp_path_factory.mktemp("fast") / "run"
    assert main(["train", "--config", str(FAST), "--run-dir", str(run), "--no-progress"]) == 0
    return run


def test_run_directory_is_self_describing(fast_run):
    for name in ("config.yaml", "run.json", "state.json", "best_model.zip", "final_model.zip",
                 "evaluations.csv"):
        assert (fast_run / name).exists(), name
    cfg = yaml.safe_load((fast_run / "config.yaml").read_text())
    assert cfg["algo"] == "ppo" and cfg["env_id"] == "hapticgym/HybridWall-v0"
    assert cfg["env_kwargs"]["preset"] == "rossa_loadcell"
    state = json.loads((fast_run / "state.json").read_text())
    total = load_config(FAST).train.total_timesteps
    assert state["finished"] and state["num_timesteps"] == total
    assert list((fast_run / "checkpoints").glob("ckpt_*.zip"))
    assert not list(fast_run.rglob("*.tmp"))  # atomic writes leave no temporaries
    # TensorBoard holds the domain metrics as scalars
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    ev = next((fast_run / "tb").rglob("events.out.tfevents.*"))
    acc = EventAccumulator(str(ev))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    for t in ("domain/rendering_error", "domain/stiction_impulse", "domain/release_delay",
              "domain/chatter_rate", "domain/energy", "domain/score", "train_terms/rendering",
              "zwidth/max_stable_k"):
        assert t in tags, t


def test_trained_policy_beats_random_brake_only_and_untrained(fast_run):
    cfg = load_config(FAST)
    env = gym.make(cfg.env.id, **cfg.env.kwargs)
    agent = _returns(env, load_agent(fast_run / "best_model.zip", env))
    random = _returns(env, "random")
    brake_only = _returns(env, make_baseline("brake_only", env))
    untrained_model = build_model(cfg, make_train_env(cfg, cfg.train.seed), fast_run / "tb0",
                                  cfg.train.seed)
    u = env.unwrapped
    untrained = _returns(env, AgentPolicy(untrained_model, cfg.wrappers, u.obs_fields, u.preset))
    print(f"mean return: agent {agent.mean():.3f}, untrained {untrained.mean():.3f}, "
          f"brake_only {brake_only.mean():.3f}, random {random.mean():.3f}")
    # "clearly better": by a margin larger than the spread of the episodes
    assert agent.mean() > random.mean() + 3 * random.std() / np.sqrt(EPISODES) + 1.0
    assert agent.mean() > brake_only.mean() + 1.0
    assert agent.mean() > untrained.mean() + 0.1  # it learned, not just the parameterization
    # user by user: a brake that renders nothing of a press it holds costs about 1 per second
    # of contact on the relative rendering term, so brake_only's best user is compared with the
    # agent on that user, not with the agent's mean over all five
    assert np.all(agent > brake_only), (agent, brake_only)


def test_evaluate_command_scores_the_run(fast_run, tmp_path, capsys):
    out = tmp_path / "ev"
    assert main(["evaluate", "--policy", str(fast_run / "best_model.zip"), "--env",
                 "hapticgym/HybridWall-v0", "--env-kwargs",
                 "{preset: rossa_loadcell, sensor_noise: false}", "--episodes", "2",
                 "--out", str(out)]) == 0
    assert "rendering_error" in capsys.readouterr().out
    assert (out / "summary.json").exists()
