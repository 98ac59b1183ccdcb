"""The plain rl_zoo3 command trains PPO on hapticgym/HybridWall-v0, unchanged.

``python -m rl_zoo3.train --algo ppo --env hapticgym/HybridWall-v0 --gym-packages hapticgym.envs
-n 4000`` needs nothing from us but the registration: rl_zoo3 (>= 2.x) falls back to the
``default`` entry of its ``hyperparams/ppo.yml`` for env ids it has no tuned entry for. The short
version runs with ``-n 1000`` (PPO still collects one full 2048-step rollout and trains on it);
``HAPTICGYM_FULL=1`` runs the full ``-n 4000``. The command runs in ``tmp_path`` so its
``logs/`` folder lands there.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from fullrun import FULL


def command(n: int) -> list[str]:
    """The plain command (docs/rl-libraries.md shows it with ``-n 4000``)."""
    return ["python", "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "hapticgym/HybridWall-v0",
            "--gym-packages", "hapticgym.envs", "-n", str(n)]


def _train(tmp_path, n: int) -> subprocess.CompletedProcess:
    cmd = [sys.executable, *command(n)[1:]]
    return subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=900)


def _check(tmp_path, res):
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert "Using 'default' hyperparameters" in res.stdout
    run = tmp_path / "logs" / "ppo" / "hapticgym-HybridWall-v0_1"
    assert (run / "hapticgym-HybridWall-v0.zip").stat().st_size > 1000
    monitor = (run / "0.monitor.csv").read_text().splitlines()
    assert len(monitor) >= 3  # header lines + at least one finished episode


@pytest.mark.slow
def test_rlzoo_train_plain_command(tmp_path):
    _check(tmp_path, _train(tmp_path, 4000 if FULL else 1000))
