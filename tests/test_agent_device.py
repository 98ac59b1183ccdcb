"""A trained agent on another device than its own (docs/training.md, "Evaluating on another
device"): ``hapticgym evaluate`` / ``zwidth`` / ``leaderboard`` accept a perturbed or calibrated
preset and say how it differs; they refuse only what changes the meaning of the agent's inputs
or outputs (observation fields, motor drive, control rate), in one line with exit code 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from hapticgym.agents import zoo
from hapticgym.agents.cli import main
from hapticgym.agents.loading import check_compatible, device_note, load_agent
from hapticgym.envs.errors import ConfigError
from hapticgym.envs.evaluation import make_env
from hapticgym.envs.presets import load_preset

LIGHT = "ppo_wall_light_short"  # encoder + currents, brake fraction
FULL = "ppo_wall_full_short"    # + the load cell (brake_torque)


def _preset_yaml(tmp_path: Path, name: str, **changes) -> Path:
    """A copy of rossa_loadcell's YAML named ``name`` with ``part.key: value`` changes."""
    from hapticgym.envs.presets import load_raw

    data = load_raw("rossa_loadcell")
    data["name"] = name
    for dotted, v in changes.items():
        part, key = dotted.split("__")
        data[part][key] = v
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.fixture(autouse=True)
def _one_thread():
    import torch

    torch.set_num_threads(1)


def test_evaluate_on_a_perturbed_device_reports_it(tmp_path, capsys):
    nominal = load_preset("rossa_loadcell")
    y = _preset_yaml(tmp_path, "perturbed", brake__rated_torque=0.8 * nominal.brake.rated_torque,
                     brake__coil_time_constant=1.3 * nominal.brake.coil_time_constant,
                     mechanics__inertia=1.25 * nominal.mechanics.inertia)
    out = tmp_path / "ev"
    assert main(["evaluate", "--policy", f"zoo:{LIGHT}", "--episodes", "1", "--env-kwargs",
                 f"{{preset: {y}}}", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "trained on preset 'rossa_loadcell', evaluated on 'perturbed'" in text
    s = json.loads((out / "summary.json").read_text())
    assert s["device_note"] == "trained on preset 'rossa_loadcell', evaluated on 'perturbed'"
    assert np.isfinite(s["summary"]["rendering_error"])


def test_a_calibrated_copy_of_the_same_name_lists_what_differs(tmp_path):
    nominal = load_preset("rossa_loadcell")
    y = _preset_yaml(tmp_path, "rossa_loadcell", brake__coil_time_constant=0.17,
                     mechanics__viscous_damping=3.1e-4)
    note = device_note(nominal, load_preset(y))
    assert note.startswith("trained on preset 'rossa_loadcell', evaluated on a preset of that "
                           "name with other parameters")
    assert "brake.coil_time_constant" in note and "mechanics.viscous_damping" in note
    assert device_note(nominal, load_preset("rossa_loadcell")) is None


def test_the_agent_keeps_its_training_device_model(tmp_path):
    """On a 20 % weaker brake the agent's brake-fraction transform still converts its N·m
    request with the nominal rating (as the exported controller does): the same observation
    gives the same env action, and the device renders 0.8x the brake command."""
    nominal = load_preset("rossa_loadcell")
    y = _preset_yaml(tmp_path, "weak_brake", brake__rated_torque=0.8 * nominal.brake.rated_torque)
    d = zoo.zoo_dir(LIGHT)
    e_nom = make_env("hapticgym/HybridWall-v0", preset="rossa_loadcell", sensors="light")
    e_weak = make_env("hapticgym/HybridWall-v0", preset=str(y), sensors="light")
    a_nom, a_weak = load_agent(d, e_nom), load_agent(d, e_weak)
    assert a_nom.device_note is None and "weak_brake" in a_weak.device_note
    np.testing.assert_array_equal(a_nom.scale, a_weak.scale)
    obs, _ = e_nom.reset(seed=3)
    e_weak.reset(seed=3)
    requested = 0.0
    for _ in range(400):  # into contact: tau_d > 0, the brake is requested
        act, _ = a_nom.predict(obs)
        act_w, _ = a_weak.predict(obs)
        np.testing.assert_array_equal(act, act_w)
        obs, _, term, trunc, info = e_nom.step(act)
        _, _, _, _, info_w = e_weak.step(act)
        assert info_w["brake_cmd"] == pytest.approx(0.8 * info["brake_cmd"], rel=1e-9, abs=1e-15)
        requested = max(requested, info["brake_cmd"])
        if term or trunc:
            break
    e_nom.close()
    e_weak.close()
    assert requested > 1e-3  # N·m: the brake was used (the light agent requests ~10 mN·m)


@pytest.mark.parametrize("agent,preset,msg", [
    (LIGHT, "dills_particle", "control rate of 1000 Hz"),   # 5 kHz device
    (FULL, "rossa_mr", "does not measure brake_torque"),     # no load cell, a handle transducer
])
def test_incompatible_devices_are_refused_in_one_line(agent, preset, msg, capsys):
    assert main(["evaluate", "--policy", f"zoo:{agent}", "--episodes", "1", "--env-kwargs",
                 f"{{preset: {preset}}}"]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1, err


def test_another_motor_drive_is_refused(tmp_path, capsys):
    y = _preset_yaml(tmp_path, "voltage_motor", motor__drive="voltage")
    with pytest.raises(ConfigError, match="motor action would change meaning"):
        check_compatible(load_preset("rossa_loadcell"), load_preset(y), "x")
    assert main(["evaluate", "--policy", f"zoo:{LIGHT}", "--episodes", "1", "--env-kwargs",
                 f"{{preset: {y}}}"]) == 2
    err = capsys.readouterr().err
    assert "current-driven motor" in err and err.count("\n") == 1, err


def test_leaderboard_runs_an_agent_where_it_is_compatible():
    from hapticgym.agents.cmd_leaderboard import agent_on_preset

    light, full = zoo.zoo_dir(LIGHT) / "best_model.zip", zoo.zoo_dir(FULL) / "best_model.zip"
    ok, note = agent_on_preset(light, "rossa_mr", {"sensors": "light"})
    assert ok and note == "trained on preset 'rossa_loadcell', evaluated on 'rossa_mr'"
    assert agent_on_preset(full, "rossa_mr", {}) == (False, None)
    assert agent_on_preset(light, "dills_particle", {"sensors": "light"}) == (False, None)


def test_leaderboard_marks_an_agent_on_another_device():
    from hapticgym.agents.cmd_leaderboard import ScenarioSet, markdown

    sset = ScenarioSet("t", ("rossa_mr",), (0,), 0, ())
    board = {("agent:x", "rossa_mr"): {"rendering_error": 0.2},
             ("motor_only", "rossa_mr"): {"rendering_error": 0.1}}
    sup = {("agent:x", "rossa_mr"): True, ("motor_only", "rossa_mr"): True}
    md = markdown(board, ["motor_only", "agent:x"], ["rossa_mr"], sset, True, sup,
                  {("agent:x", "rossa_mr"): "trained on preset 'rossa_loadcell', evaluated on "
                                            "'rossa_mr'"})
    assert "| agent:x † |" in md and "| motor_only |" in md
    assert "† agent:x: trained on preset 'rossa_loadcell', evaluated on 'rossa_mr'." in md


@pytest.mark.slow  # a 2-point Z-width sweep of an agent on a preset YAML of another name
def test_zwidth_on_a_calibrated_yaml(tmp_path, capsys):
    y = _preset_yaml(tmp_path, "my_rig", mechanics__inertia=4.4e-5)
    assert main(["zwidth", "--policy", f"zoo:{LIGHT}", "--preset", str(y), "--nk", "2", "--nb",
                 "1", "--tests", "press_hold", "--no-active", "--workers", "1", "--out",
                 str(tmp_path / "zw")]) == 0
    s = json.loads((tmp_path / "zw" / "summary.json").read_text())
    assert s["preset"] == "my_rig" and s["grid_points"] == 2
    assert s["device_note"] == "trained on preset 'rossa_loadcell', evaluated on 'my_rig'"
    assert "evaluated on 'my_rig'" in capsys.readouterr().out
