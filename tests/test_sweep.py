"""``hapticgym sweep``: training jobs as Ray tasks on a local instance the command starts and
stops itself; a second call resumes the runs instead of restarting them."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from fullrun import FULL
from hapticgym.agents.cli import main
from hapticgym.agents.heldout import paired_return_difference, paired_summary
from hapticgym.agents.sweep import parse_seeds, parse_sets, seed_table
from hapticgym.envs.errors import UsageError

FAST = "configs/agents/ppo_wall_fast.yaml"
TINY = ["--set", "train.checkpoint_freq=512", "--set", "eval.freq=512",
        "--set", "eval.episodes=1", "--set", "eval.zwidth_freq=0"]


def test_seed_and_override_parsing():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0-2,7,1") == [0, 1, 2, 7]
    assert parse_sets(["train.total_timesteps=2048", "algo_kwargs.gamma=0.99"]) == {
        "train.total_timesteps": 2048, "algo_kwargs.gamma": 0.99}
    for bad in ("4-1", "a", "", "-3"):
        with pytest.raises(UsageError):
            parse_seeds(bad)
    for bad in (["train.total_timesteps"], ["gamma=0.9"], ["train.seed=3"],
                ["wrappers..history=2"]):
        with pytest.raises(UsageError):
            parse_sets(bad)
    # a nested key reaches the nested section of the config
    from hapticgym.agents.config import load_config

    sets = parse_sets(["wrappers.action.brake_gate=feasible", "wrappers.history=2"])
    cfg = load_config("configs/agents/ppo_dills_full.yaml", sets)
    assert cfg.wrappers.action.brake_gate == "feasible" and cfg.wrappers.history == 2
    cfg = load_config("configs/agents/ppo_dills_full.yaml",
                      parse_sets(["wrappers.action.brake_gate=none"]))
    assert cfg.wrappers.action.brake_gate == "none" and cfg.wrappers.action.measured_brake


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["sweep", "--config", FAST, "--seeds", "3-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seeds" in err[0]
    assert main(["sweep", "--config", FAST, "--seeds", "0", "--set", "train.nosuch=1",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0]
    assert not any(tmp_path.iterdir())  # nothing written, Ray never started
    # a config the device cannot run (the gate needs a brake-torque sensor the light env lacks)
    assert main(["sweep", "--config", "configs/agents/ppo_dills_light.yaml", "--seeds", "0",
                 "--set", "wrappers.action.brake_gate=feasible", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs the brake_torque sensor" in err[0], err
    assert not any(tmp_path.iterdir())


# the first sweep's budget, then twice it on resume: one PPO rollout of the FAST config (512
# steps) by default, two under HAPTICGYM_FULL
BUDGET = 1024 if FULL else 512


@pytest.mark.slow
def test_two_job_sweep_on_local_ray_then_resume(tmp_path, capsys):
    ray = pytest.importorskip("ray")
    out = tmp_path / "sweep"
    args = ["sweep", "--config", FAST, "--seeds", "0-1", "--out", str(out), "--num-cpus", "2",
            "--episodes", "1", "--no-zwidth", *TINY]
    assert main(args + ["--set", f"train.total_timesteps={BUDGET}"]) == 0
    assert not ray.is_initialized()  # the local instance was stopped
    for s in (0, 1):
        state = json.loads((out / f"ppo_wall_fast_s{s}" / "state.json").read_text())
        assert state["finished"] and state["num_timesteps"] >= BUDGET
    md = (out / "sweep.md").read_text()
    assert "mean ± std over 2 seeds" in md and "| seed 0 |" in md and "| seed 1 |" in md
    assert "| constant_ratio |" in md and "| loadcell_deltaF |" in md  # the baselines beside
    assert "Δ return vs " in md  # each seed against the best baseline on the same episodes
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [r["policy"] for r in rows[:4]] == ["mean", "std", "seed 0", "seed 1"]
    assert float(rows[1]["rendering_error"]) >= 0.0
    assert (out / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the same sweep with a larger budget continues both runs from where they stopped
    capsys.readouterr()
    assert main(args + ["--set", f"train.total_timesteps={2 * BUDGET}"]) == 0
    log = capsys.readouterr().out
    assert log.count("(resumed)") == 2
    for s in (0, 1):
        state = json.loads((out / f"ppo_wall_fast_s{s}" / "state.json").read_text())
        assert state["finished"] and state["num_timesteps"] >= 2 * BUDGET


def _rows(agent_offsets, noise, n=30, seed=0):
    """Held-out rows of two baselines and agents whose per-episode returns are the better
    baseline's plus an offset and ±noise in turn (so the paired difference's mean is the
    offset and its standard error noise / sqrt(n - 1), exactly)."""
    rng = np.random.default_rng(seed)
    users = rng.uniform(-0.7, -0.3, n)  # the episodes' spread, shared by every policy
    rows = [{"policy": "constant_ratio", "return": float(np.mean(users - 0.2)),
             "returns": list(users - 0.2)},
            {"policy": "loadcell_deltaF", "return": float(np.mean(users)), "returns": list(users)}]
    for k, off in enumerate(agent_offsets):
        r = users + off + noise * np.resize([1.0, -1.0], n)
        rows.append({"policy": f"agent:run_s{k}", "return": float(np.mean(r)), "returns": list(r)})
    return rows


def test_paired_difference_against_the_best_baseline():
    """Each agent is compared with the best baseline on the same episodes: the pairing removes
    the users' spread (0.4 wide here), so an offset of 0.01 is resolved when the agent's own
    noise is small and not when it is as large as the offset."""
    best, diffs = paired_return_difference(_rows([0.01, -0.01], noise=0.001))
    assert best == "loadcell_deltaF"
    (m0, se0, n0), (m1, _, _) = diffs["agent:run_s0"], diffs["agent:run_s1"]
    assert n0 == 30 and abs(m0 - 0.01) < 1e-12 and abs(m1 + 0.01) < 1e-12
    assert abs(se0 - 0.001 / np.sqrt(29)) < 1e-9
    s = paired_summary(best, diffs)
    assert "Above loadcell_deltaF: 1 of 2" in s and "two standard errors: 1 of 2" in s
    _, noisy = paired_return_difference(_rows([0.01, 0.01, 0.01], noise=0.1))
    assert all(se > 0.01 for _, se, _ in noisy.values())  # 0.1 / sqrt(29) = 0.019
    assert "two standard errors: 0 of 3" in paired_summary(best, noisy)


def test_seed_table_shows_each_seeds_paired_difference():
    rows = _rows([0.02, 0.002], noise=0.001)
    table, csv_rows = seed_table(rows, {0: "agent:run_s0", 1: "agent:run_s1"}, ("return",))
    assert "| policy | return | Δ return vs loadcell_deltaF |" in table
    seed0 = next(line for line in table.splitlines() if line.startswith("| seed 0 |"))
    assert "+0.02" in seed0 and "±" in seed0
    assert "Above loadcell_deltaF: 2 of 2; by more than two standard errors: 2 of 2" in table
    by = {r["policy"]: r for r in csv_rows}
    assert abs(by["seed 0"]["return_vs_best"] - 0.02) < 1e-12
    assert "return_vs_best" not in by["constant_ratio"]


def test_score_heldout_compares_each_run_with_the_best_baseline(tmp_path):
    """``hapticgym train --score-heldout RUN``: the table and the CSV carry the run's paired
    return difference to the best baseline on the same held-out episodes."""
    import shutil

    from hapticgym.agents import zoo

    run = tmp_path / "run"
    shutil.copytree(zoo.zoo_dir("ppo_wall_full_short"), run)
    assert main(["train", "--score-heldout", str(run), "--episodes", "3"]) == 0
    rows = {r["policy"]: r for r in csv.DictReader((run / "heldout.csv").open())}
    best = max((r for p, r in rows.items() if not p.startswith("agent:")),
               key=lambda r: float(r["return"]))
    agent = rows["agent:run"]
    diff = float(agent["return"]) - float(best["return"])
    assert abs(float(agent["return_vs_best"]) - diff) < 1e-9  # the mean of paired differences
    assert float(agent["return_vs_best_se"]) >= 0.0 and best["return_vs_best"] == ""
    md = (run / "heldout.md").read_text()
    assert f"Δ return vs {best['policy']}" in md and "on the same 3 held-out episodes" in md
