"""``hapticgym train --resume``: a run killed mid-way (SIGKILL, after a checkpoint exists)
continues from its last checkpoint and finishes with the step count of an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from fullrun import FULL
from hapticgym.agents.cli import main

pytestmark = pytest.mark.slow  # trains

CONFIG = """
# resume test: PPO on the default wall, small rollouts so checkpoints come quickly
algo: {algo}
env: {{id: hapticgym/HybridWall-v0, kwargs: {{sensor_noise: false}}}}
algo_kwargs: {hp}
policy_kwargs: {{net_arch: [32, 32]}}
wrappers: {{action: {{mode: brake_fraction}}, action_repeat: 5}}
train: {{total_timesteps: {total}, checkpoint_freq: {ckpt}, progress_bar: false}}
eval: {{freq: 1000000, episodes: 1}}
"""


def _cli(*args) -> list[str]:
    code = "import sys; from hapticgym.agents.cli import main; sys.exit(main(sys.argv[1:]))"
    return [sys.executable, "-c", code, *args]


def test_killed_run_resumes_to_the_right_step_count(tmp_path):
    # killed at >= 1024 steps either way; the resumed part is 2048 steps by default
    n_steps, total = 256, 6000 if FULL else 3072
    cfg = tmp_path / "ppo.yaml"
    cfg.write_text(CONFIG.format(algo="ppo", hp=f"{{n_steps: {n_steps}, batch_size: 64}}",
                                 total=total, ckpt=512))
    run = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(_cli("train", "--config", str(cfg), "--run-dir", str(run),
                                 "--no-progress"), env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    state_file = run / "state.json"
    deadline = time.time() + 120
    killed_at = None
    while time.time() < deadline and proc.poll() is None:
        if state_file.exists():
            st = json.loads(state_file.read_text())
            if st.get("checkpoint") and st["num_timesteps"] >= 1024:
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                killed_at = st["num_timesteps"]
                break
        time.sleep(0.05)
    assert killed_at is not None, "the run finished or failed before it could be killed: " \
        + (proc.stderr.read().decode() if proc.stderr else "")
    proc.stderr.close()
    st = json.loads(state_file.read_text())
    assert not st["finished"] and st["num_timesteps"] < total
    assert not (run / "final_model.zip").exists()
    assert (run / st["checkpoint"]).exists()  # a complete checkpoint survived the kill
    res = subprocess.run(_cli("train", "--resume", "--run-dir", str(run), "--no-progress"),
                         env=env, capture_output=True, text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stderr
    st = json.loads(state_file.read_text())
    # PPO finishes whole rollouts: an uninterrupted run ends at the first multiple of n_steps
    # at or past total; checkpoints sit on rollout boundaries, so the resumed run does too
    expected = -(-total // n_steps) * n_steps
    assert st["finished"] and st["num_timesteps"] == expected
    assert st.get("resumes") == 1
    from stable_baselines3 import PPO

    assert PPO.load(str(run / "final_model.zip"), device="cpu").num_timesteps == expected
    assert not list(run.rglob("*.tmp"))


@pytest.mark.parametrize("algo", ["sac", "td3", "tqc", "recurrent_ppo"])
def test_other_algorithms_train_checkpoint_and_resume(tmp_path, algo):
    hp = ("{n_steps: 64, batch_size: 32}" if algo == "recurrent_ppo"
          else "{learning_starts: 50, buffer_size: 2000, batch_size: 32}")
    cfg = tmp_path / f"{algo}.yaml"
    cfg.write_text(CONFIG.format(algo=algo, hp=hp, total=192, ckpt=64))
    run = tmp_path / "run"
    assert main(["train", "--config", str(cfg), "--run-dir", str(run), "--no-progress"]) == 0
    st = json.loads((run / "state.json").read_text())
    assert st["finished"] and st["num_timesteps"] == 192
    if algo != "recurrent_ppo":
        assert list((run / "checkpoints").glob("*_replay.pkl"))
    # extend the finished run by 64 steps
    assert main(["train", "--resume", "--run-dir", str(run), "--total-timesteps", "256",
                 "--no-progress"]) == 0
    assert json.loads((run / "state.json").read_text())["num_timesteps"] == 256


def test_any_registered_gymnasium_env_trains(tmp_path):
    cfg = tmp_path / "pendulum.yaml"
    cfg.write_text("algo: ppo\nenv: {id: Pendulum-v1}\nalgo_kwargs: {n_steps: 128, batch_size: 64}"
                   "\nwrappers: {scale_obs: false}\ntrain: {total_timesteps: 256, "
                   "checkpoint_freq: 128}\neval: {freq: 128, episodes: 1}\n")
    run = tmp_path / "run"
    assert main(["train", "--config", str(cfg), "--run-dir", str(run), "--no-progress"]) == 0
    assert (run / "best_model.zip").exists() and (run / "final_model.zip").exists()
    # hapticgym-only wrappers on a foreign env: one clear error, nothing written
    cfg.write_text("algo: ppo\nenv: {id: Pendulum-v1}\nwrappers: {action: {mode: brake_fraction}}\n")
    assert main(["train", "--config", str(cfg), "--run-dir", str(tmp_path / "r2")]) == 2
    assert not (tmp_path / "r2").exists()
