"""Seeded evaluation episodes of an agent and their means: the scoring shared by the training
callbacks (model selection) and the held-out scoring."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from hapticgym.envs.evaluation import evaluate
from hapticgym.envs.metrics import vibration_term


def domain_score(row: dict, vibration_weight: float = 0.0) -> float:
    """Higher is better: the env's own episode return, i.e. minus the weighted sum (docs/metrics.md) of
    rendering error, stiction, chatter and energy terms with the weights the env is configured
    with (one definition: :mod:`hapticgym.envs.metrics`, the env's reward), minus the
    configured vibration penalty (``wrappers.vibration_penalty``) when training uses it, so
    model selection scores the objective that was trained."""
    return float(row["return"]) - vibration_weight * float(row.get("vibration", 0.0))


def evaluate_agent(policy, env, episodes: int, seed: int) -> list[dict]:
    """Seeded episodes of ``policy`` on the bare ``env`` through the evaluation protocol of
    :func:`hapticgym.envs.evaluation.evaluate` (the same code path as ``hapticgym evaluate``);
    each row gets the episode ``return`` too (recorded by ``RecordEpisodeStatistics``)."""
    rec = gym.wrappers.RecordEpisodeStatistics(env, buffer_length=episodes)
    if not hasattr(env.unwrapped, "user_params"):  # not a hapticgym env: the return only
        rows = []
        for k in range(episodes):
            obs, _ = rec.reset(seed=seed + k)
            policy.reset()
            done = False
            while not done:
                obs, _, term, trunc, _ = rec.step(policy.predict(obs, deterministic=True)[0])
                done = term or trunc
            rows.append({"seed": seed + k})
    else:
        rows, eps = evaluate(policy, rec, episodes=episodes, seed=seed, keep=True)
        rated = env.unwrapped.preset.brake.rated_torque
        for r, ep in zip(rows, eps):
            tau_r = ep.data["tau_brake"] + ep.data["tau_motor"]
            prev = np.concatenate(([0.0], tau_r[:-1]))
            r["vibration"] = float(sum(vibration_term(a, b, rated) for a, b in zip(tau_r, prev)))
    for r, ret in zip(rows, list(rec.return_queue)[-episodes:]):
        r["return"] = float(ret)
    return rows


def mean_rows(rows: list[dict]) -> dict[str, float]:
    """Mean of each numeric column over the finite values (NaN when none is finite)."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys and k != "seed" and not isinstance(r[k], str)]
    out = {}
    for k in keys:
        vals = [float(r[k]) for r in rows if _is_number(r.get(k))]
        out[k] = float(np.mean(vals)) if vals else float("nan")
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) \
        and math.isfinite(float(v))
