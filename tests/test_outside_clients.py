"""Every registered env id, unmodified, under the RL libraries researchers bring: TorchRL, skrl,
Tianshou, CleanRL's PPO recipe, Stable-Baselines3 and rl_zoo3.

The code run is the code printed in docs/rl-libraries.md: each test takes the first code block
under the page's heading for that library, swaps in the env id and runs it, then checks what it
built. The SB3 checker and SB3 training on every id live in test_env_checkers.py and
test_sb3_smoke.py, the rl_zoo3 command in test_rlzoo.py; here their page examples are run (SB3)
or compared with the command that test runs (rl_zoo3).
"""

from __future__ import annotations

import multiprocessing
import re
import shlex
from pathlib import Path

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
import torch
from hapticgym.envs.registration import CAM_ENVS, ENVS

PAGE = Path(__file__).parents[1] / "docs" / "rl-libraries.md"
ALL_IDS = [*ENVS, *CAM_ENVS]
PAGE_ID = "hapticgym/HybridWall-v0"  # the id the page's examples use


def snippet(section: str) -> str:
    """The first fenced code block under the page's ``## section`` heading."""
    text = PAGE.read_text()
    part = re.search(rf"^## {re.escape(section)}\n(.*?)(?=^## |\Z)", text, re.M | re.S)
    assert part, f"{PAGE.name}: no section {section!r}"
    code = re.search(r"^```\w*\n(.*?)^```", part.group(1), re.M | re.S)
    assert code, f"{PAGE.name}: no code block under {section!r}"
    return code.group(1)


def run_snippet(section: str, env_id: str = PAGE_ID, edits: tuple = ()) -> dict:
    """Run a page example on ``env_id`` (after the exact text ``edits``); its globals."""
    src = snippet(section)
    for old, new in edits:
        assert src.count(old) == 1, f"{section}: {old!r} not once in the example"
        src = src.replace(old, new)
    assert PAGE_ID in src
    src = src.replace(PAGE_ID, env_id)
    ns: dict = {"__name__": "rl_libraries_example"}
    exec(compile(src, f"{PAGE.name} ({section})", "exec"), ns)
    return ns


@pytest.fixture(autouse=True)
def _keep_the_start_method():
    """Importing TorchRL sets the process-wide multiprocessing start method to spawn; undo it
    after each test so the rest of the suite keeps Python's default."""
    before = multiprocessing.get_start_method(allow_none=True)
    yield
    multiprocessing.set_start_method(before, force=True)


@pytest.fixture(scope="module", autouse=True)
def _one_torch_thread():
    """The examples' networks are tiny: torch's thread pool only adds contention on 2 cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def _tianshou_interpreted():
    """Numba compiles Tianshou's replay-buffer index code when it first builds a buffer (5 to 10
    s); for these short collections it runs as plain Python. Only takes effect if Tianshou is
    first imported here."""
    import numba

    before = numba.config.DISABLE_JIT
    numba.config.DISABLE_JIT = True
    yield
    numba.config.DISABLE_JIT = before


def _spaces(env_id):
    env = gym.make(env_id)
    return env.observation_space.shape, env.action_space.shape


# ---------------------------------------------------------------------------------- TorchRL
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_torchrl(env_id):
    # ParallelEnv forks its workers here: spawned ones would each import torch afresh (about 10
    # s for the two on 2 cores). What spawn needs of the env, that the id's module prefix
    # registers the ids in a fresh interpreter, test_envs.py checks in a fresh process.
    multiprocessing.set_start_method("fork", force=True)
    ns = run_snippet("TorchRL", env_id)
    obs_shape, act_shape = _spaces(env_id)
    rollout, batch = ns["rollout"], ns["batch"]
    assert rollout.batch_size == torch.Size([100])
    assert rollout["observation"].shape == (100, *obs_shape)
    assert rollout["action"].shape == (100, *act_shape)
    assert rollout["action"].abs().max() <= 1.0
    assert torch.isfinite(rollout["next", "reward"]).all()
    assert not rollout["next", "done"].any()  # 100 ticks are well inside an episode
    assert batch.batch_size == torch.Size([2, 20])
    assert torch.isfinite(batch["next", "observation"]).all()
    assert not torch.equal(batch["next", "observation"][:, 0], batch["next", "observation"][:, -1])
    assert ns["env"].wrapper_frame_skip == 1  # the frameskip kwarg was dropped on the TypeError


def test_torchrl_frame_skip_falls_back_to_its_own():
    from torchrl.envs import GymEnv

    env = GymEnv(PAGE_ID, frame_skip=4)
    assert env.wrapper_frame_skip == 4
    td = env.rollout(5)
    assert td.batch_size == torch.Size([5]) and torch.isfinite(td["next", "reward"]).all()


# ------------------------------------------------------------------------------------- skrl
@pytest.mark.parametrize("mode", ["single", "sync", "async"])
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_skrl(env_id, mode):
    vec = 'gym.make_vec("hapticgym/HybridWall-v0", num_envs=2, vectorization_mode="sync")'
    edits = {"single": ((vec, 'gym.make("hapticgym/HybridWall-v0")'),),
             "sync": (), "async": (('vectorization_mode="sync"', 'vectorization_mode="async"'),)}
    ns = run_snippet("skrl", env_id, edits[mode])
    n = 1 if mode == "single" else 2
    obs_shape, act_shape = _spaces(env_id)
    env, obs, reward = ns["env"], ns["obs"], ns["reward"]
    assert env.num_envs == n and env.action_space.shape == act_shape
    assert isinstance(obs, torch.Tensor) and obs.dtype == torch.float32
    assert obs.shape == (n, *obs_shape) and torch.isfinite(obs).all()
    assert reward.shape == (n, 1) and torch.isfinite(reward).all()
    assert ns["terminated"].shape == ns["truncated"].shape == (n, 1)
    assert not (ns["terminated"] | ns["truncated"]).any()  # 50 ticks: inside an episode


# --------------------------------------------------------------------------------- Tianshou
@pytest.mark.usefixtures("_tianshou_interpreted")
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_tianshou(env_id):
    stats = run_snippet("Tianshou", env_id)["stats"]
    assert stats.n_collected_episodes == 2
    assert len(stats.lens) == 2 and all(1 <= n <= 100 for n in stats.lens)
    assert stats.n_collected_steps == sum(stats.lens)
    assert np.isfinite(stats.returns).all() and (np.asarray(stats.returns) != 0).all()


# ---------------------------------------------------------------------------------- CleanRL
class _Agent(torch.nn.Module):
    """CleanRL's ppo_continuous_action.py agent: tanh MLPs, a state-independent log std."""

    def __init__(self, n_obs: int, n_act: int):
        super().__init__()

        def mlp(n_out: int, std: float) -> torch.nn.Sequential:
            layers = [torch.nn.Linear(n_obs, 64), torch.nn.Linear(64, 64), torch.nn.Linear(64, n_out)]
            for layer, s in zip(layers, (np.sqrt(2), np.sqrt(2), std)):
                torch.nn.init.orthogonal_(layer.weight, s)
                torch.nn.init.constant_(layer.bias, 0.0)
            return torch.nn.Sequential(layers[0], torch.nn.Tanh(), layers[1], torch.nn.Tanh(),
                                       layers[2])

        self.critic = mlp(1, 1.0)
        self.actor_mean = mlp(n_act, 0.01)
        self.actor_logstd = torch.nn.Parameter(torch.zeros(1, n_act))

    def get_action_and_value(self, x, action=None):
        mean = self.actor_mean(x)
        probs = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = probs.sample()
        return action, probs.log_prob(action).sum(1), probs.entropy().sum(1), self.critic(x)


def _ppo_update(envs, num_steps=64, gamma=0.99, gae_lambda=0.95, clip=0.2, epochs=2, minibatches=4):
    """One iteration of ppo_continuous_action.py: a rollout, GAE, clipped-surrogate epochs.
    Returns the agent, its parameters before the update, the losses and the observations."""
    torch.manual_seed(0)
    n = envs.num_envs
    obs_shape, act_shape = envs.single_observation_space.shape, envs.single_action_space.shape
    agent = _Agent(int(np.prod(obs_shape)), int(np.prod(act_shape)))
    optimizer = torch.optim.Adam(agent.parameters(), lr=3e-4, eps=1e-5)
    obs = torch.zeros((num_steps, n, *obs_shape))
    actions = torch.zeros((num_steps, n, *act_shape))
    logprobs, rewards, dones, values = (torch.zeros((num_steps, n)) for _ in range(4))
    next_obs, _ = envs.reset(seed=0)
    next_obs, next_done = torch.Tensor(next_obs), torch.zeros(n)
    for step in range(num_steps):
        obs[step], dones[step] = next_obs, next_done
        with torch.no_grad():
            action, logprob, _, value = agent.get_action_and_value(next_obs)
        values[step], actions[step], logprobs[step] = value.flatten(), action, logprob
        next_obs, reward, terminations, truncations, _ = envs.step(action.numpy())
        rewards[step] = torch.tensor(reward, dtype=torch.float32).view(-1)
        next_obs = torch.Tensor(next_obs)
        next_done = torch.Tensor(np.logical_or(terminations, truncations).astype(np.float32))
    with torch.no_grad():
        next_value = agent.critic(next_obs).reshape(1, -1)
        advantages, lastgaelam = torch.zeros_like(rewards), 0.0
        for t in reversed(range(num_steps)):
            nonterminal = 1.0 - (next_done if t == num_steps - 1 else dones[t + 1])
            nextvalues = next_value if t == num_steps - 1 else values[t + 1]
            delta = rewards[t] + gamma * nextvalues * nonterminal - values[t]
            advantages[t] = lastgaelam = delta + gamma * gae_lambda * nonterminal * lastgaelam
        returns = advantages + values
    b_obs, b_actions = obs.reshape((-1, *obs_shape)), actions.reshape((-1, *act_shape))
    b_logprobs, b_adv = logprobs.reshape(-1), advantages.reshape(-1)
    b_returns = returns.reshape(-1)
    before = [p.detach().clone() for p in agent.parameters()]
    losses = []
    for _ in range(epochs):
        for mb in torch.randperm(num_steps * n).chunk(minibatches):
            _, newlogprob, entropy, newvalue = agent.get_action_and_value(b_obs[mb], b_actions[mb])
            ratio = (newlogprob - b_logprobs[mb]).exp()
            adv = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
            pg_loss = torch.max(-adv * ratio, -adv * ratio.clamp(1 - clip, 1 + clip)).mean()
            v_loss = 0.5 * ((newvalue.view(-1) - b_returns[mb]) ** 2).mean()
            loss = pg_loss - 0.0 * entropy.mean() + 0.5 * v_loss
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
            optimizer.step()
            losses.append(loss.item())
    return agent, before, losses, obs


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_cleanrl_ppo_continuous_action_update(env_id):
    envs = run_snippet("CleanRL", env_id)["envs"]
    agent, before, losses, obs = _ppo_update(envs)
    assert len(losses) == 8 and np.isfinite(losses).all()
    after = list(agent.parameters())
    assert all(not torch.equal(b, a) for b, a in zip(before, after))  # every tensor learned
    assert obs.abs().max() <= 10.0  # TransformObservation's clip on the normalized observation
    rms = envs.envs[0].get_wrapper_attr("obs_rms")
    assert rms.count > 64 and np.isfinite(rms.var).all() and (rms.var > 0).any()
    envs.close()


# --------------------------------------------------------------------- the batched engine
@pytest.mark.parametrize("env_id", list(ENVS))  # the cam envs have no batched twin
def test_batched_engine_under_torchrl_skrl_and_sb3(env_id):
    """The native vector env through TorchRL's GymWrapper (specs checked, a [4, 50] rollout),
    skrl's gymnasium wrapper (torch actions) and SB3's PPO on the batched adapter."""
    ns = run_snippet("The batched engine", env_id)
    assert tuple(ns["torchrl_env"].batch_size) == (4,)
    assert tuple(ns["rollout"].batch_size) == (4, 50)
    assert ns["obs"].shape[0] == 4 and ns["reward"].shape == (4, 1)
    assert torch.isfinite(ns["obs"]).all()
    assert ns["model"].num_timesteps >= 256


# ------------------------------------------------------------------ Stable-Baselines3, rl_zoo3
def test_sb3_example():
    model = run_snippet("Stable-Baselines3")["model"]
    assert model.num_timesteps == 256


def test_rlzoo3_example_is_the_tested_command():
    from test_rlzoo import command

    assert shlex.split(snippet("RL Baselines3 Zoo")) == command(4000)
