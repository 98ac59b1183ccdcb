"""The closed-loop check of an export: the exported C function (ctypes) as the controller of
whole episodes gives the Python policy's metrics."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

LOOP_RTOL, LOOP_ATOL = 1e-4, 1e-6  # float32 network in C, the same seeded episodes


def assert_closed_loop_matches(export_dir: Path, agent, env, build_dir: Path) -> None:
    """Two seeded episodes with the C controller and with ``agent`` (the Python policy) agree
    on every finite metric within LOOP_RTOL / LOOP_ATOL."""
    from hapticgym.agents.export import CController, ControllerPolicy, compile_c
    from hapticgym.envs.evaluation import evaluate

    inputs = json.loads((export_dir / "spec.json").read_text())["obs_inputs"]
    c = CController(compile_c(export_dir, build_dir), len(inputs))
    sel = [list(env.unwrapped.obs_fields).index(f) for f in inputs]
    rows_c, _ = evaluate(ControllerPolicy(c, np.array(sel)), env, episodes=2, seed=31_000)
    rows_py, _ = evaluate(agent, env, episodes=2, seed=31_000)
    compared = 0
    for rc, rp in zip(rows_c, rows_py):
        for k, v in rp.items():
            if isinstance(v, float) and np.isfinite(v):
                assert rc[k] == pytest.approx(v, rel=LOOP_RTOL, abs=LOOP_ATOL), k
                compared += 1
    print({k: (rows_c[0][k], rows_py[0][k]) for k in ("rendering_error", "stiction_impulse",
                                                       "energy", "chatter_rate")})
    assert compared > 10
