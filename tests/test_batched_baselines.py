"""Baselines over a batch (baselines/batched.py) give the scalar baselines' actions bit for bit,
and the Z-width sweep on the batched engine gives the single-env sweep's results."""

from __future__ import annotations

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from hapticgym.baselines import make_baseline
from hapticgym.baselines.batched import Looped, make_batched_baseline
from hapticgym.envs.zwidth import grid_jobs, run_job, run_jobs_batched


@pytest.mark.parametrize("name, env_id, preset, params", [
    ("motor_only", "hapticgym/HybridWall-v0", "rossa_loadcell", {}),
    ("brake_only", "hapticgym/HybridSpring-v0", "rossa_mr", {}),
    ("constant_ratio", "hapticgym/HybridWall-v0", "rossa_loadcell", {"c": 0.6}),
    ("dills_model_based", "hapticgym/HybridButton-v0", "dills_particle", {}),
    ("dills_model_based", "hapticgym/HybridWall-v0", "dills_particle", {"stiffness": 30.0}),
    ("dills_model_based", "hapticgym/HybridWall-v0", "rossa_loadcell", {}),
    ("loadcell_deltaF", "hapticgym/HybridWall-v0", "rossa_loadcell", {}),
    ("loadcell_deltaF", "hapticgym/HybridSpring-v0", "rossa_loadcell", {"latch": False}),
    ("loadcell_deltaF", "hapticgym/HybridWall-v0", "rossa_loadcell", {"offset": 0.004,
                                                                      "beta": float("inf")}),
    ("energy_stiffness_bounding", "hapticgym/HybridWall-v0", "rossa_loadcell", {}),
    ("energy_stiffness_bounding", "hapticgym/HybridSpring-v0", "rossa_mr",
     {"brake_damping": 0.0}),
    ("power_flow", "hapticgym/HybridWall-v0", "rossa_mr", {}),
    ("power_flow", "hapticgym/HybridSpring-v0", "rossa_loadcell", {"zero_velocity": 0.05}),
    ("power_flow_measurement", "hapticgym/HybridWall-v0", "rossa_mr", {}),
    ("power_flow_measurement", "hapticgym/HybridWall-v0", "rossa_mr", {"motor_limit": False}),
    ("power_flow_detection", "hapticgym/HybridWall-v0", "rossa_mr", {}),
])
@pytest.mark.parametrize("looped", [False, True], ids=["array", "looped"])
def test_batched_baseline_equals_scalar_baselines(name, env_id, preset, params, looped):
    """The array version, and the looped scalar policies (asked for ``partition`` directly),
    give each scalar baseline's ``predict`` bit for bit over whole episodes."""
    n = 3
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        preset=preset)
    singles = [gym.make(env_id, preset=preset) for _ in range(n)]
    if looped:
        policy = Looped(name, venv.unwrapped.preset, n, **params)
        assert policy._direct
    else:
        policy = make_batched_baseline(name, venv, n, version="array", **params)
        assert not isinstance(policy, Looped)  # every one of these has its array version
    scalars = [make_baseline(name, e, **params) for e in singles]
    obs, _ = venv.reset(seed=3)
    sobs = [e.reset(seed=3 + i)[0] for i, e in enumerate(singles)]
    start = np.ones(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    for _ in range(20_000):
        a, _ = policy.predict(obs, episode_start=start)
        for i, (p, e) in enumerate(zip(scalars, singles)):
            if done[i]:
                continue
            ai, _ = p.predict(sobs[i], episode_start=np.array([start[i]]))
            assert np.array_equal(a[i], ai), (name, i)
            sobs[i], _, te, tr, _ = e.step(ai)
            done[i] = te or tr
        if done.all():
            break
        start = np.zeros(n, dtype=bool)
        obs, _, te, tr, _ = venv.step(a)
        assert np.array_equal(obs[~done], np.array(sobs)[~done])
    assert done.all()


@pytest.mark.parametrize("policy, preset", [("dills_model_based", "dills_particle"),
                                            ("motor_only", "rossa_loadcell"),
                                            ("loadcell_deltaF", "rossa_loadcell")])
def test_zwidth_on_the_batched_engine_gives_the_single_env_results(policy, preset):
    ks = [0.5, 40.0, 2000.0] if preset == "dills_particle" else [0.2, 5.0, 400.0]
    jobs = grid_jobs(policy, preset, ks, [-0.002, 0.0], factory=make_baseline, hold_time=0.25)
    batched = run_jobs_batched(jobs)
    single = [run_job(j) for j in jobs]
    assert len({r["stable"] for r in single}) == 2  # the grid has both outcomes
    for b, s in zip(batched, single):
        assert b.keys() == s.keys()
        for k in s:
            assert b[k] == s[k] or (isinstance(s[k], float) and np.isnan(s[k])
                                    and np.isnan(b[k])), (k, b, s)


def test_leaderboard_jobs_on_the_batched_engine_give_the_single_env_results():
    from hapticgym.agents.cmd_leaderboard import (
        BoardJob,
        load_scenarios,
        run_board_job,
        run_board_jobs_batched,
    )
    sset = load_scenarios("standard", quick=True)
    # every scenario (virtual kinds and user protocols side by side) in one vector env
    jobs = [BoardJob(n, "rossa_loadcell", sc, sset.seeds)
            for sc in sset.scenarios for n in ("constant_ratio", "power_flow", "loadcell_deltaF")]
    assert len({sc.user.get("protocol") for sc in sset.scenarios}) > 1
    batched = run_board_jobs_batched(jobs)
    for j, b in zip(jobs, batched):
        s = run_board_job(j)
        assert (b["partitioner"], b["scenario"]) == (j.partitioner, j.scenario.name)
        assert b["rows"] == s["rows"] or all(
            all(x == y or (x != x and y != y) for x, y in zip(rb.values(), rs.values()))
            and rb.keys() == rs.keys() for rb, rs in zip(b["rows"], s["rows"]))
        if s["trace"] is not None:
            assert all(np.array_equal(b["trace"][k], s["trace"][k]) for k in s["trace"])


def test_zwidth_batched_runs_several_policies_in_one_vector_env():
    jobs = (grid_jobs("dills_model_based", "dills_particle", [1.0, 60.0], [0.0, 0.005],
                      factory=make_baseline)
            + grid_jobs("motor_only", "dills_particle", [1.0, 3000.0], [0.0],
                        factory=make_baseline))
    batched = run_jobs_batched(jobs)
    single = [run_job(j) for j in jobs]
    assert [r["policy"] for r in batched] == [j.policy for j in jobs]
    for b, s in zip(batched, single):
        assert all(b[k] == s[k] or (s[k] != s[k] and b[k] != b[k]) for k in s)
