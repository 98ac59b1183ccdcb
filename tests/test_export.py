"""``hapticgym export``: ONNX and C99 forms of a trained partitioner, with the observation
scaling, history, action repeat and partition folded in, agree with the SB3 policy through its
wrappers (``AgentPolicy``) to 1e-5 on recorded observations; the C function compiles with
``cc -O2`` and, as the controller of a whole HybridWall-v0 episode, gives the SB3 policy's
metrics; bad input is one line and exit 2."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from export_checks import assert_closed_loop_matches
from hapticgym.agents.cli import main

pytest.importorskip("onnxruntime")
# one xdist worker runs the module, so its module fixtures (the export) are built once
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)"),
              pytest.mark.xdist_group("export")]

ZOO = "ppo_wall_full_short"  # history 4, action repeat 5, brake fraction + residual motor
TOL = 1e-5
# Closed loop: the C function's actions differ from torch's by ~5e-7 (float32 rounding), so
# the episodes are the same up to that; metrics are compared to 1e-4 relative + 1e-6 absolute.


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    import torch

    torch.set_num_threads(1)
    out = tmp_path_factory.mktemp("export") / "out"
    assert main(["export", "--policy", f"zoo:{ZOO}", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def agent_env():
    from hapticgym.agents import zoo
    from hapticgym.agents.factories import eval_env_kwargs, make_bare_env
    from hapticgym.agents.loading import load_agent
    from hapticgym.agents.rundir import load_run_config

    d = zoo.zoo_dir(ZOO)
    cfg = load_run_config(d)
    env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    yield load_agent(d, env), env
    env.close()


def _zoo_names():
    from hapticgym.agents import zoo
    return [n for n in zoo.zoo_names() if n != ZOO]


@pytest.mark.parametrize("name", _zoo_names())
def test_every_zoo_model_exports_and_checks(name, tmp_path):
    """Every shipped model (both presets, both sensor sets, the residual on delta-F) exports
    and its ONNX and C forms agree with the SB3 policy to 1e-5 on 10 000 recorded ticks."""
    out = tmp_path / name
    assert main(["export", "--policy", f"zoo:{name}", "--out", str(out)]) == 0
    check = json.loads((out / "check.json").read_text())
    assert check["ticks"] == 10_000
    assert check["max_abs_diff_onnx"] <= TOL and check["max_abs_diff_c"] <= TOL


def test_export_writes_the_files_and_its_check_holds(exported):
    for f in ("policy.onnx", "policy.h", "policy.c", "spec.json", "README.md", "check.json"):
        assert (exported / f).exists(), f
    check = json.loads((exported / "check.json").read_text())
    assert check["ticks"] == 10_000 and check["episodes"] >= 2
    assert check["max_abs_diff_onnx"] <= TOL and check["max_abs_diff_c"] <= TOL
    print(f"check: {check}")
    spec = json.loads((exported / "spec.json").read_text())
    assert spec["history"] == 4 and spec["action_repeat"] == 5
    assert spec["partition"]["residual"] is True
    readme = (exported / "README.md").read_text()
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| ([^|]+) \|", readme, re.M)
    assert [r[1] for r in rows] == spec["obs_inputs"]  # fields in order, with units
    # the previous commands are the function's own output: state, not input
    assert spec["fed_back"] == ["last_brake", "last_motor"]
    assert spec["obs_inputs"] + spec["fed_back"] == spec["network_fields"]
    assert dict((r[1], r[2].strip()) for r in rows)["tau_d"] == "N·m"
    assert "1000 Hz" in readme and "hapticgym_policy_reset" in readme


def test_c_is_dependency_free_c99_with_static_const_weights(exported):
    src = (exported / "policy.c").read_text()
    hdr = (exported / "policy.h").read_text()
    includes = set(re.findall(r"#include [<\"]([^>\"]+)[>\"]", src + hdr))
    assert includes <= {"math.h", "string.h", "policy.h"}, includes
    assert re.search(r"static const float WT0\[\d+\]", src)
    assert "void hapticgym_policy_step(const float *obs, float *action, hapticgym_state *s)" in hdr
    assert "void hapticgym_policy_reset(hapticgym_state *s)" in hdr


def test_onnx_and_c_match_the_sb3_policy_on_fresh_observations(exported, agent_env, tmp_path):
    """Independent of the export's own check: a new recording (other seeds), the ONNX graph in
    onnxruntime and the C file compiled here with cc -O2."""
    from hapticgym.agents.export import CController, OnnxController, compile_c, record, replay

    agent, env = agent_env
    rec = record(agent, env, 3000, seed=4242)
    assert rec["start"].sum() >= 2  # spans an episode boundary (state reset)
    d_onnx = np.abs(replay(OnnxController(exported / "policy.onnx"), rec) - rec["action"]).max()
    n_fed = len(json.loads((exported / "spec.json").read_text())["obs_inputs"])
    c = CController(compile_c(exported, tmp_path / "build"), n_fed)
    d_c = np.abs(replay(c, rec) - rec["action"]).max()
    print(f"max abs diff: ONNX {d_onnx:.3g}, C {d_c:.3g}")
    assert d_onnx <= TOL and d_c <= TOL
    # timing: target < 20 µs per tick with the network running (a decision tick); the fastest
    # of 40 runs of 200 ticks, so that other jobs on a shared CPU do not decide the result
    fed = rec["obs"][:, :n_fed]
    best_us = c.bench_best_ns(fed, decide=True) / 1e3
    mean_us = c.bench_ns(fed, reps=3) / 1e3
    print(f"C per tick: mean {mean_us:.3g} µs, decision tick (fastest run) {best_us:.3g} µs")
    assert best_us < 20.0


def test_closed_loop_episode_with_the_c_controller(exported, agent_env, tmp_path):
    """A whole HybridWall-v0 episode with the C function (ctypes) as the controller gives the
    SB3 policy's metrics."""
    agent, env = agent_env
    assert_closed_loop_matches(exported, agent, env, tmp_path / "build")


def _synthetic_run(tmp_path: Path, wrappers: dict, activation: str, algo: str = "ppo") -> Path:
    """An untrained model of another parameterization saved as a run directory (no training)."""
    from hapticgym.agents.config import config_from_mapping
    from hapticgym.agents.factories import build_model, make_train_env
    from hapticgym.agents.rundir import write_run_files

    hp = {"n_steps": 64, "batch_size": 32} if algo == "ppo" else {"buffer_size": 100}
    data = {"algo": algo, "env": {"id": "hapticgym/HybridWall-v0",
                                  "kwargs": {"preset": "rossa_loadcell", "sensor_noise": False}},
            "algo_kwargs": hp,
            "policy_kwargs": {"net_arch": [16, 8], "activation_fn": activation},
            "wrappers": wrappers}
    cfg = config_from_mapping(data, "synthetic")
    venv = make_train_env(cfg, 0)
    model = build_model(cfg, venv, tmp_path / "tb", 0)
    run = tmp_path / "run"
    run.mkdir()
    fields = venv.envs[0].unwrapped.obs_fields
    write_run_files(cfg, run, fields)
    model.save(str(run / "best_model.zip"))
    return run


@pytest.mark.parametrize("wrappers,activation,algo", [
    ({"action": {"mode": "brake_fraction", "measured_brake": True}, "history": 3,
      "action_repeat": 2}, "relu", "ppo"),
    ({"action": {"mode": "raw"}, "scale_obs": False}, "elu", "ppo"),
    ({"action": {"mode": "brake_fraction", "motor": "residual"}, "history": 2}, "tanh", "sac"),
    ({"action": {"mode": "brake_fraction", "motor": "contact_residual"}, "history": 2,
      "action_repeat": 5}, "tanh", "ppo"),
    ({"action": {"mode": "brake_fraction"}, "action_repeat": 3}, "relu", "td3"),
    ({"action": {"mode": "brake_fraction", "measured_brake": True, "brake_gate": "feasible"},
      "action_repeat": 2}, "tanh", "ppo"),
    ({"action": {"mode": "brake_fraction", "motor": "residual", "brake_gate": "outward",
                 "release_distance": 2e-3}, "action_repeat": 3}, "tanh", "ppo"),
], ids=["ppo-measured_brake-history3-relu", "ppo-raw-unscaled-elu", "sac-residual-history2",
        "ppo-contact_residual",
        "td3-repeat3", "ppo-brake_gate", "ppo-outward_gate"])
def test_other_parameterizations_export_exactly(tmp_path, wrappers, activation, algo):
    """Untrained models (no training): the folding, not the learning, is under test."""
    run = _synthetic_run(tmp_path, wrappers, activation, algo)
    out = tmp_path / "out"
    assert main(["export", "--policy", str(run), "--out", str(out), "--check-ticks", "1500"]) == 0
    check = json.loads((out / "check.json").read_text())
    assert check["max_abs_diff_onnx"] <= TOL and check["max_abs_diff_c"] <= TOL


# ---------------------------------------------------------------------------------- bad input
def _one_line_exit_2(argv, capsys, needle: str):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_unknown_zoo_name(capsys, tmp_path):
    _one_line_exit_2(["export", "--policy", "zoo:nope", "--out", str(tmp_path)], capsys,
                     "unknown model 'nope'")
    _one_line_exit_2(["evaluate", "--policy", "zoo:nope"], capsys, "unknown model 'nope'")
    _one_line_exit_2(["zwidth", "--policy", "zoo:nope"], capsys, "unknown model 'nope'")


def test_run_directory_without_a_model(capsys, tmp_path):
    from hapticgym.agents import zoo

    run = tmp_path / "run"
    shutil.copytree(zoo.zoo_dir(ZOO), run)
    (run / "best_model.zip").unlink()
    _one_line_exit_2(["export", "--policy", str(run), "--out", str(tmp_path / "o")], capsys,
                     "no such model file")
    _one_line_exit_2(["export", "--policy", str(tmp_path / "none"), "--out", str(tmp_path)],
                     capsys, "no such run directory")
    (tmp_path / "file").write_text("")
    _one_line_exit_2(["export", "--policy", f"zoo:{ZOO}", "--out", str(tmp_path / "file")],
                     capsys, "is not a folder")


def test_env_whose_fields_differ_from_the_model(capsys, tmp_path):
    from hapticgym.agents import zoo

    # the full-sensor model on a sensor-light env (no load cell)
    _one_line_exit_2(["evaluate", "--policy", f"zoo:{ZOO}", "--episodes", "1", "--env-kwargs",
                      "{preset: rossa_loadcell, sensors: light}", "--out", str(tmp_path / "e")],
                     capsys, "does not measure brake_torque")
    # a run whose recorded fields are not what the model was trained on
    run = tmp_path / "run"
    shutil.copytree(zoo.zoo_dir(ZOO), run)
    info = json.loads((run / "run.json").read_text())
    info["obs_fields"] = [f for f in info["obs_fields"] if f != "motor_current"]
    (run / "run.json").write_text(json.dumps(info))
    _one_line_exit_2(["export", "--policy", str(run), "--out", str(tmp_path / "o")], capsys,
                     "the model takes observations of shape")
    # wrappers edited after training
    shutil.copy(zoo.zoo_dir(ZOO) / "run.json", run / "run.json")
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    cfg["wrappers"]["history"] = 2
    (run / "config.yaml").write_text(yaml.safe_dump(cfg))
    _one_line_exit_2(["export", "--policy", str(run), "--out", str(tmp_path / "o")], capsys,
                     "disagree on the wrappers")
