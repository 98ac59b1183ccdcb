"""Model selection behind a Z-width gate (``eval.zwidth_gate``): an evaluation becomes
``best_model.zip`` only when the policy holds the walls up to the gate stably; when none does,
the best evaluation regardless of the gate is kept and ``state.json`` says so."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from hapticgym.agents.cli import main

FAST = Path(__file__).parents[1] / "configs" / "agents" / "ppo_wall_fast.yaml"
pytestmark = pytest.mark.slow  # trains


def _run(tmp_path, gate: float, stiffness: list[float]) -> tuple[dict, list[str]]:
    cfg = yaml.safe_load(FAST.read_text())
    cfg["train"]["total_timesteps"] = 2048
    cfg["eval"] = {"freq": 1024, "episodes": 1, "seed": 100000, "zwidth_gate": gate,
                   "zwidth_stiffness": stiffness}
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    assert main(["train", "--config", str(path), "--run-dir", str(run), "--no-progress"]) == 0
    state = json.loads((run / "state.json").read_text())
    lines = (run / "evaluations.csv").read_text().splitlines()
    assert lines[0].split(",")[2] == "zwidth_gate_passed"
    return state, lines


def test_gate_no_evaluation_passes_keeps_the_ungated_best(tmp_path):
    # a brake-fraction policy this young cannot hold K = 20000 N·m/rad: nothing passes
    state, lines = _run(tmp_path, 20000.0, [20000.0])
    assert state["best_gate_passed"] is False
    assert state["best_score"] == state["best_ungated_score"]
    assert all(line.split(",")[2] in ("0", "") for line in lines[1:])
    assert (tmp_path / "run" / "best_model.zip").exists()


def test_gate_a_soft_wall_passes(tmp_path):
    state, lines = _run(tmp_path, 0.5, [0.5])
    assert state["best_gate_passed"] is True
    assert lines[1].split(",")[2] == "1"  # the first evaluation is always probed
