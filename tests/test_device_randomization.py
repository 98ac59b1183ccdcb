"""Domain randomization over the device (envs/randomization.py, HybridEnv
``device_randomization``) and the held-out device set (agents/heldout.py): draws lie in their
ranges and act on the physics, are seeded and leave the scenario stream alone; held-out devices
lie outside every training range."""

from __future__ import annotations

import math

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from hapticgym.agents.config import load_config
from hapticgym.agents.heldout import heldout_devices
from hapticgym.envs.errors import ConfigError
from hapticgym.envs.presets import load_preset
from hapticgym.envs.randomization import DEFAULT_RANGES, FACTORS, parse_randomization

NOM = load_preset("rossa_loadcell")


def _env(**kw):
    return gym.make("hapticgym/HybridWall-v0", preset="rossa_loadcell", **kw).unwrapped


def _field(preset, part, field):
    return getattr(getattr(preset, part), field)


def test_defaults_are_the_documented_ranges():
    assert DEFAULT_RANGES["brake_torque"] == (0.8, 1.2)
    assert DEFAULT_RANGES["coil_time_constant"] == (0.8, 1.2)
    assert DEFAULT_RANGES["inertia"] == (0.8, 1.2)
    assert DEFAULT_RANGES["sensor_noise"] == (0.5, 2.0)
    assert "hand_impedance" in DEFAULT_RANGES


def test_draws_lie_in_their_ranges_and_scale_the_physical_device():
    env = _env(device_randomization=True)
    seen = {k: [] for k in FACTORS}
    for s in range(200):
        _, info = env.reset(seed=s)
        f = info["device_factors"]
        dev = env.device_preset
        assert env.preset == NOM  # the controller-facing preset stays nominal
        for k, (lo, hi) in DEFAULT_RANGES.items():
            assert lo <= f[k] <= hi, (k, f[k])
            seen[k].append(f[k])
            for part, field in FACTORS[k]:
                assert _field(dev, part, field) == pytest.approx(
                    f[k] * _field(NOM, part, field), rel=1e-12)
        # the interaction runs on the drawn device
        assert env.interaction.device.brake.p.rated_torque == dev.brake.rated_torque
    for k, (lo, hi) in DEFAULT_RANGES.items():  # the draws spread over the range
        v = np.log(seen[k])
        assert v.min() < math.log(lo) + 0.2 * math.log(hi / lo)
        assert v.max() > math.log(hi) - 0.2 * math.log(hi / lo)


def test_an_action_is_a_fraction_of_the_drawn_brake():
    """Full brake action on a drawn device: the brake is commanded its own (drawn) rating, so
    the same action gives f x the nominal torque."""
    env = _env(device_randomization={"brake_torque": [0.8, 0.8]})
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert info["brake_cmd"] == pytest.approx(0.8 * NOM.brake.rated_torque, rel=1e-12)


def test_draws_are_seeded_and_leave_the_scenario_alone():
    a, b, plain = _env(device_randomization=True), _env(device_randomization=True), _env()
    fa = [a.reset(seed=s)[1]["device_factors"] for s in (1, 2, 1)]
    assert fa[0] == fa[2] and fa[0] != fa[1]
    for s in (3, 4):
        ia, ib, ip = a.reset(seed=s)[1], b.reset(seed=s)[1], plain.reset(seed=s)[1]
        assert ia["device_factors"] == ib["device_factors"]
        assert ia["stiffness"] == ip["stiffness"]  # same users and stiffness as without
        assert ia["press_torque"] == ip["press_torque"]


def test_bad_randomization_is_one_config_error():
    with pytest.raises(ConfigError, match="unknown factor 'stiction'"):
        parse_randomization({"stiction": [0.9, 1.1]})
    with pytest.raises(ConfigError, match="0 < lo <= hi"):
        parse_randomization({"inertia": [1.2, 0.8]})
    assert parse_randomization(None) is None
    assert "inertia" not in parse_randomization({"inertia": None})


def test_heldout_devices_lie_outside_every_training_range():
    devs = heldout_devices(NOM, n=64)
    below = {k: 0 for k in DEFAULT_RANGES}
    for d in devs:
        for k, (lo, hi) in DEFAULT_RANGES.items():
            part, field = FACTORS[k][0]
            f = _field(d, part, field) / _field(NOM, part, field)
            assert f < lo or f > hi, (d.name, k, f)
            below[k] += f < lo
    assert all(0 < n < 64 for n in below.values())  # both sides occur
    assert [d.name for d in devs[:2]] == ["rossa_loadcell_heldout0", "rossa_loadcell_heldout1"]
    again = heldout_devices(NOM, n=64)
    assert all(x == y for x, y in zip(devs, again))  # a fixed set


def test_the_randomized_config_builds_its_envs():
    cfg = load_config("configs/agents/ppo_wall_light_dr.yaml")
    env = gym.make(cfg.env.id, **cfg.env.kwargs).unwrapped
    assert env.device_randomization == DEFAULT_RANGES
    ev = gym.make(cfg.env.id, **{**cfg.env.kwargs, **cfg.eval.env_kwargs}).unwrapped
    assert ev.device_randomization is None


def test_score_heldout_on_devices_cli(tmp_path, capsys):
    """``hapticgym train --score-heldout RUN --devices N``: every policy on each held-out
    device (rows per policy and device in the CSV, mean ± std over the devices in the table);
    bad input is one line, exit 2."""
    import csv
    import shutil

    from hapticgym.agents import zoo
    from hapticgym.agents.cli import main

    run = tmp_path / "run"
    shutil.copytree(zoo.zoo_dir("ppo_wall_full_short"), run)
    assert main(["train", "--score-heldout", str(run), "--devices", "2", "--episodes", "1"]) == 0
    rows = list(csv.DictReader((run / "heldout_devices.csv").open()))
    policies = {r["policy"] for r in rows}
    assert "agent:run" in policies and "loadcell_deltaF" in policies
    assert {r["device"] for r in rows} == {"rossa_loadcell_heldout0", "rossa_loadcell_heldout1"}
    assert len(rows) == 2 * len(policies)
    table = (run / "heldout_devices.md").read_text()
    assert "| agent:run |" in table and "±" in table
    # the agent against the best baseline, paired over both devices' episodes
    assert "Δ return vs " in table and "same 2 held-out episodes of the 2 devices" in table
    # a sensor-light run meets the baselines with their own sensors (δF with its load cell)
    light = tmp_path / "light"
    shutil.copytree(zoo.zoo_dir("ppo_wall_light_short"), light)
    assert main(["train", "--score-heldout", str(light), "--devices", "1", "--episodes",
                 "1"]) == 0
    rows = list(csv.DictReader((light / "heldout_devices.csv").open()))
    assert {"agent:light", "loadcell_deltaF"} <= {r["policy"] for r in rows}
    capsys.readouterr()
    for argv, needle in ((["train", "--devices", "2"], "only with --score-heldout"),
                         (["train", "--score-heldout", str(run), "--devices", "0"], "[1, 64]")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err
