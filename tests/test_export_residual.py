"""``hapticgym export`` of a ``baseline_residual`` model on ``loadcell_deltaF``: the baseline
(offset calibration, the delta-F detector's windows, the release latch, the brake branch with
h(t)) runs every control tick inside the exported ONNX graph and C function, which agree with
``AgentPolicy.predict`` to 1e-5 on recorded observations and as the controller of whole
HybridWall-v0 episodes; with a zero network action they are the baseline itself, bit for bit in
C. Other baselines as residual bases are refused with one line.

The models are untrained (no training: the folding is under test), with the last layer's
weights drawn large enough that the residual moves the commands by up to its full scale."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from export_checks import assert_closed_loop_matches
from hapticgym.agents.cli import main

pytest.importorskip("onnxruntime")
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)"),
              pytest.mark.xdist_group("export")]

TOL = 1e-5

ABSOLUTE = {"action": {"mode": "baseline_residual", "baseline": "loadcell_deltaF",
                       "residual_scale": 0.3}, "history": 4, "action_repeat": 5}
RELATIVE = {"action": {"mode": "baseline_residual", "baseline": "loadcell_deltaF",
                       "residual_scale": 0.4, "residual_form": "relative",
                       "residual_motor_scale": 0.6}, "history": 2, "action_repeat": 3}
# the agent may only weaken the brake (a0 > 0 is cut to the baseline's request)
WEAKEN = {**RELATIVE, "action": {**RELATIVE["action"], "residual_brake_max": 1.0}}


def residual_run(tmp_path: Path, wrappers: dict, last_layer: str = "random") -> Path:
    """An untrained PPO model saved as a run directory on rossa_loadcell with its load cell and
    sensor noise (the detector sees noise). ``last_layer``: ``random`` (actions across
    [-1, 1], some clipped) or ``zero`` (the action is 0: the baseline itself)."""
    import torch
    from hapticgym.agents.config import config_from_mapping
    from hapticgym.agents.factories import build_model, make_train_env
    from hapticgym.agents.rundir import write_run_files

    data = {"algo": "ppo", "env": {"id": "hapticgym/HybridWall-v0",
                                   "kwargs": {"preset": "rossa_loadcell"}},
            "algo_kwargs": {"n_steps": 64, "batch_size": 32},
            "policy_kwargs": {"net_arch": [16, 8], "activation_fn": "tanh"},
            "wrappers": wrappers}
    cfg = config_from_mapping(data, "synthetic")
    venv = make_train_env(cfg, 0)
    model = build_model(cfg, venv, tmp_path / "tb", 0)
    net = model.policy.action_net
    with torch.no_grad():
        if last_layer == "zero":
            net.weight.zero_()
            net.bias.zero_()
        else:
            g = torch.Generator().manual_seed(0)
            net.weight.copy_(torch.randn(net.weight.shape, generator=g) * 0.8)
            net.bias.copy_(torch.tensor([0.2, -0.3]))
    run = tmp_path / "run"
    run.mkdir()
    write_run_files(cfg, run, venv.envs[0].unwrapped.obs_fields)
    model.save(str(run / "best_model.zip"))
    venv.close()
    return run


def _agent_env(run: Path):
    from hapticgym.agents.factories import eval_env_kwargs, make_bare_env
    from hapticgym.agents.loading import load_agent
    from hapticgym.agents.rundir import load_run_config

    cfg = load_run_config(run)
    env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    return load_agent(run, env), env


@pytest.fixture(scope="module", params=["absolute", "relative", "weaken"])
def exported(request, tmp_path_factory):
    """(run, out, check) of an exported residual model; the absolute one is checked on the
    default 10 000 ticks."""
    import torch

    torch.set_num_threads(1)
    tmp = tmp_path_factory.mktemp(f"residual_{request.param}")
    wrappers, ticks = {"absolute": (ABSOLUTE, 10_000), "relative": (RELATIVE, 3000),
                       "weaken": (WEAKEN, 3000)}[request.param]
    run = residual_run(tmp, wrappers)
    out = tmp / "out"
    assert main(["export", "--policy", str(run), "--out", str(out), "--check-ticks",
                 str(ticks)]) == 0
    return run, out, json.loads((out / "check.json").read_text())


def test_residual_export_check_holds(exported):
    run, out, check = exported
    assert check["max_abs_diff_onnx"] <= TOL and check["max_abs_diff_c"] <= TOL
    print(f"check: {check}")
    spec = json.loads((out / "spec.json").read_text())
    assert spec["partition"] is None and spec["baseline"]["name"] == "loadcell_deltaF"
    assert spec["baseline"]["n0"] == 30 and spec["baseline"]["nd"] == 30  # t0 = 30 ms at 1 kHz
    readme = (out / "README.md").read_text()
    for state in ("df_f", "df_d", "df_k", "off_sum", "off_n", "calibrated", "released",
                  "brake_on", "t_on"):
        assert f"`{state}`" in readme, state
    src = (out / "policy.c").read_text() + (out / "policy.h").read_text()
    assert set(re.findall(r"#include [<\"]([^>\"]+)[>\"]", src)) <= {"math.h", "string.h",
                                                                     "policy.h"}


def test_residual_onnx_and_c_match_on_fresh_observations(exported, tmp_path):
    """A new recording (other seeds) that goes through every part of the baseline: offset
    calibration, the brake branch, dF releases; the residual moves the commands."""
    from hapticgym.agents.export import CController, OnnxController, compile_c, record, replay

    run, out, _ = exported
    agent, env = _agent_env(run)
    rec = record(agent, env, 4000, seed=4242)
    env.close()
    assert rec["start"].sum() >= 2
    base = agent.partition.base  # the Python baseline again on the recorded observations
    calibrating = braking = releases = 0
    base_act = np.empty_like(rec["action"])
    for i, (o, s) in enumerate(zip(rec["obs"], rec["start"])):
        if s:
            base.reset()
        was = base.released
        base_act[i] = base.predict(o)[0]
        calibrating += base._calibrating
        braking += base.t_on is not None
        releases += base.released and not was
    print(f"baseline: {calibrating} calibrating ticks, {braking} brake ticks, {releases} "
          f"releases; max |residual| {np.abs(rec['action'] - base_act).max():.3g}")
    assert calibrating > 0 and braking > 100 and releases >= 2
    assert np.abs(rec["action"] - base_act).max() > 0.1
    d_onnx = np.abs(replay(OnnxController(out / "policy.onnx"), rec) - rec["action"]).max()
    n_fed = len(json.loads((out / "spec.json").read_text())["obs_inputs"])
    c = CController(compile_c(out, tmp_path / "build"), n_fed)
    d_c = np.abs(replay(c, rec) - rec["action"]).max()
    print(f"max abs diff: ONNX {d_onnx:.3g}, C {d_c:.3g}")
    assert d_onnx <= TOL and d_c <= TOL
    fed = rec["obs"][:, :n_fed]
    print(f"C per tick: mean {c.bench_ns(fed, reps=3) / 1e3:.3g} µs, decision tick (fastest "
          f"run) {c.bench_best_ns(fed, decide=True) / 1e3:.3g} µs")


def test_closed_loop_episode_with_the_c_residual_controller(exported, tmp_path):
    run, out, _ = exported
    agent, env = _agent_env(run)
    assert_closed_loop_matches(out, agent, env, tmp_path / "build")
    env.close()


def test_zero_residual_is_the_baseline_bit_for_bit(tmp_path):
    """With a zero network action the exported function is loadcell_deltaF alone: the C
    function equals the Python baseline exactly (float64, operation for operation). ONNX is
    allowed one float32 step of a command (onnxruntime's Exp may differ from libm's exp in the
    last float64 bit; measured: bit for bit too)."""
    from hapticgym.agents.export import CController, OnnxController, compile_c, record, replay

    run = residual_run(tmp_path, ABSOLUTE, last_layer="zero")
    out = tmp_path / "out"
    assert main(["export", "--policy", str(run), "--out", str(out), "--check-ticks", "0"]) == 0
    agent, env = _agent_env(run)
    rec = record(agent, env, 3000, seed=7)
    base = agent.partition.base
    want = np.empty_like(rec["action"])
    for i, (o, s) in enumerate(zip(rec["obs"], rec["start"])):
        if s:
            base.reset()
        want[i] = base.predict(o)[0]
    env.close()
    assert np.array_equal(rec["action"], want)  # the policy is the baseline
    n_fed = len(json.loads((out / "spec.json").read_text())["obs_inputs"])
    got_c = replay(CController(compile_c(out, tmp_path / "build"), n_fed), rec)
    assert np.array_equal(got_c, want)
    d_onnx = np.abs(replay(OnnxController(out / "policy.onnx"), rec) - want).max()
    print(f"zero residual: max abs diff ONNX {d_onnx:.3g}, C 0")
    assert d_onnx <= 1.2e-7, d_onnx


@pytest.mark.parametrize("baseline", ["power_flow", "constant_ratio"])
def test_other_baselines_are_refused_with_one_line(tmp_path, capsys, baseline):
    run = residual_run(tmp_path, {"action": {"mode": "baseline_residual", "baseline": baseline}})
    assert main(["export", "--policy", str(run), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"baseline {baseline!r}" in err, err
