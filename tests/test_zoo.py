"""The model zoo: every shipped model loads, is small, has a complete card, and re-measures its
card's held-out check; ``zoo:NAME`` works in evaluate, zwidth, export and leaderboard, and
``hapticgym zoo`` lists the models. The command line stays light (no torch/SB3/onnx on import)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from hapticgym.agents import zoo
from hapticgym.agents.cli import main

NAMES = zoo.zoo_names()
# The held-out check is deterministic (seeded users, deterministic policy); the tolerance
# leaves room for float32 differences of another torch build or CPU (the closed-loop test in
# test_export.py shows that action differences of ~5e-7 move the metrics by < 1e-4 relative).
RTOL, ATOL = 1e-3, 1e-6


def test_the_zoo_has_models():
    assert len(NAMES) >= 2, NAMES


@pytest.mark.parametrize("name", NAMES)
def test_card_and_files(name):
    d = zoo.zoo_dir(name)
    for f in ("card.yaml", "config.yaml", "run.json", "best_model.zip"):
        assert (d / f).exists(), f
        assert (d / f).stat().st_size < zoo.MAX_FILE_BYTES, f
    card = zoo.load_card(name)
    for k in ("config", "seed", "training", "heldout", "check", "reproduce", "note"):
        assert card.get(k) is not None, k
    assert card["training"]["total_timesteps"] > 0
    assert "not one of the robust" in card["note"]
    assert card["obs_fields"] == json.loads((d / "run.json").read_text())["obs_fields"]
    assert {"return", "rendering_error", "max_stable_k"} <= set(card["heldout"]["metrics"])
    assert any(c.startswith("hapticgym train --config") for c in card["reproduce"])


@pytest.mark.parametrize("name", NAMES)
def test_heldout_score_matches_the_card(name):
    card = zoo.load_card(name)
    got = zoo.heldout_check(zoo.zoo_dir(name), card["check"]["episodes"], card["check"]["seed"])
    print(name, got)
    for k, v in card["check"]["metrics"].items():
        assert got[k] == pytest.approx(v, rel=RTOL, abs=ATOL), k


def test_zoo_command_lists_them(capsys):
    assert main(["zoo"]) == 0
    out = capsys.readouterr().out
    for n in NAMES:
        assert f"zoo:{n}" in out
    assert main(["zoo", NAMES[0]]) == 0
    assert "reproduce" in capsys.readouterr().out


@pytest.mark.slow  # a small Z-width sweep and leaderboard
def test_evaluate_zwidth_leaderboard_with_zoo(tmp_path, capsys):
    name = next(n for n in NAMES if zoo.load_card(n)["preset"] == "rossa_loadcell")
    assert main(["evaluate", "--policy", f"zoo:{name}", "--episodes", "1", "--env-kwargs",
                 "{preset: rossa_loadcell}", "--out", str(tmp_path / "ev")]) == 0
    assert (tmp_path / "ev" / "summary.json").exists()
    assert main(["zwidth", "--policy", f"zoo:{name}", "--nk", "2", "--nb", "1", "--tests",
                 "press_hold", "--no-active", "--workers", "1", "--out",
                 str(tmp_path / "zw")]) == 0
    s = json.loads((tmp_path / "zw" / "summary.json").read_text())
    assert s["preset"] == zoo.load_card(name)["preset"] and s["grid_points"] == 2
    assert main(["zwidth", "--policy", f"zoo:{name}", "--preset", "dills_particle"]) == 2
    assert "control rate of 1000 Hz" in capsys.readouterr().err
    assert main(["leaderboard", "--quick", "--scenarios", "standard", "--baselines",
                 "motor_only", "--presets", "rossa_loadcell", "--include-agents", "zoo",
                 "--out", str(tmp_path / "lb")]) == 0
    md = (tmp_path / "lb" / "leaderboard.md").read_text()
    for n in NAMES:
        assert f"zoo:{n}" in md
    # the batched engine runs the baselines over arrays and the agents as before: the same board
    assert main(["leaderboard", "--quick", "--scenarios", "standard", "--baselines",
                 "motor_only", "--presets", "rossa_loadcell", "--include-agents", "zoo",
                 "--engine", "batched", "--out", str(tmp_path / "lb_batched")]) == 0
    assert (tmp_path / "lb_batched" / "leaderboard.csv").read_text() == \
        (tmp_path / "lb" / "leaderboard.csv").read_text()


def test_command_line_imports_stay_light():
    code = ("import sys, hapticgym.agents.cli as c; c.build_parser(); import hapticgym.agents.zoo; "
            "bad = [m for m in ('torch', 'stable_baselines3', 'onnx', 'onnxruntime') "
            "if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
