"""``hapticgym sweep``: training jobs as Ray tasks on a local instance the command starts and
stops itself; a second call resumes the runs instead of restarting them."""

from __future__ import annotations

import csv
import json

import pytest
from fullrun import FULL
from hapticgym.agents.cli import main
from hapticgym.agents.sweep import parse_seeds, parse_sets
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
