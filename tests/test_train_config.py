"""Agent configs: every shipped config validates; bad input gives one ConfigError naming the
file and key; the CLI turns it into exit code 2 and writes nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hapticgym.agents.cli import main
from hapticgym.agents.config import ALGOS, config_from_mapping, config_to_mapping, load_config
from hapticgym.envs.validation import ConfigError

CONFIGS = sorted((Path(__file__).parents[1] / "configs" / "agents").glob("*.yaml"))


def test_every_algorithm_family_has_a_config_with_reasons():
    algos = set()
    for p in CONFIGS:
        cfg = load_config(p)
        algos.add(cfg.algo)
        assert "#" in p.read_text().split("algo:")[0], f"{p.name}: no comment giving the reasons"
    assert {"ppo", "sac", "td3"} <= algos


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_shipped_config_round_trips(path):
    cfg = load_config(path)
    again = config_from_mapping(yaml.safe_load(yaml.safe_dump(config_to_mapping(cfg))), "x")
    assert again == cfg


def _err(data: dict) -> str:
    base = {"algo": "ppo", "env": {"id": "Pendulum-v1"}}
    base.update(data)
    with pytest.raises(ConfigError) as e:
        config_from_mapping(base, "cfg.yaml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("cfg.yaml")
    return msg


def test_unknown_keys_are_named():
    assert "'bogus'" in _err({"bogus": 1})
    assert "'n_step'" in _err({"algo_kwargs": {"n_step": 100}})
    assert "'net_arc'" in _err({"policy_kwargs": {"net_arc": [64]}})
    assert "'histroy'" in _err({"wrappers": {"histroy": 2}})
    # a SAC-only key is unknown for PPO
    assert "'buffer_size'" in _err({"algo_kwargs": {"buffer_size": 10}})


def test_wrong_types_and_ranges_are_named():
    assert "learning_rate" in _err({"algo_kwargs": {"learning_rate": "fast"}})
    assert "learning_rate" in _err({"algo_kwargs": {"learning_rate": 0.0}})
    assert "gamma" in _err({"algo_kwargs": {"gamma": 1.5}})
    assert "n_steps" in _err({"algo_kwargs": {"n_steps": 10.5}})
    assert "net_arch[1]" in _err({"policy_kwargs": {"net_arch": [64, 0]}})
    assert "total_timesteps" in _err({"train": {"total_timesteps": -3}})
    assert "history" in _err({"wrappers": {"history": True}})
    assert "batch_size" in _err({"algo_kwargs": {"n_steps": 100, "batch_size": 64}})
    assert "algo" in _err({"algo": "dqn"})
    assert "kwargs" in _err({"env": {"id": "Pendulum-v1", "kwargs": [1, 2]}})
    assert "zwidth_gate" in _err({"eval": {"zwidth_gate": 4.0, "zwidth_stiffness": [5.0]}})


def test_no_python_source_is_evaluated():
    # activation functions come from an allow-list of names, never from Python source
    msg = _err({"policy_kwargs": {"activation_fn": "torch.nn.ReLU"}})
    assert "activation_fn" in msg and "'relu'" in msg
    msg = _err({"algo": "sac", "algo_kwargs": {"ent_coef": "__import__('os').getcwd()"}})
    assert "ent_coef" in msg
    cfg = config_from_mapping({"algo": "sac", "algo_kwargs": {"ent_coef": 0.05}}, "x")
    assert cfg.algo_kwargs.ent_coef == "0.05"


def test_options_of_other_algorithms_are_rejected():
    assert "lstm_hidden_size" in _err({"policy_kwargs": {"lstm_hidden_size": 32}})
    assert "n_quantiles" in _err({"algo": "sac", "policy_kwargs": {"n_quantiles": 5}})
    assert "vf" in _err({"algo": "td3", "policy_kwargs": {"vf": [64]}})
    for a in ALGOS:  # every algorithm builds from an empty section
        config_from_mapping({"algo": a}, "x")


def test_cli_bad_config_exit_2_one_line_nothing_written(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: ppo\nalgo_kwargs: {gamma: 2.0}\n")
    run = tmp_path / "run"
    assert main(["train", "--config", str(bad), "--run-dir", str(run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gamma" in err[0] and "bad.yaml" in err[0]
    assert not run.exists()
    # a bad env kwarg is caught before anything is written
    bad.write_text("algo: ppo\nenv: {id: hapticgym/HybridWall-v0, kwargs: {presett: x}}\n")
    assert main(["train", "--config", str(bad), "--run-dir", str(run)]) == 2
    assert "presett" in capsys.readouterr().err
    assert not run.exists()
    assert main(["train", "--config", str(tmp_path / "missing.yaml")]) == 2
    assert main(["train", "--resume"]) == 2


def test_a_run_is_not_resumed_under_another_config(tmp_path):
    """A run directory keeps the config it was trained with: resuming it (or taking it as
    finished, as a sweep does) under a config that changes what it learns is refused with a
    one-line error naming the keys; a longer total or other held-out scoring is not a change.
    The check runs before anything is trained or written."""
    from hapticgym.agents.rundir import check_same_training, write_run_files
    from hapticgym.agents.train import train

    cfg = load_config(str(Path("configs/agents/ppo_wall_fast.yaml")), {"train.seed": 1})
    run = tmp_path / "run"
    run.mkdir()
    write_run_files(cfg, run, None)
    (run / "state.json").write_text('{"finished": true, "num_timesteps": 10}')
    longer = load_config("configs/agents/ppo_wall_fast.yaml",
                         {"train.seed": 1, "train.total_timesteps": 5, "heldout.episodes": 7})
    check_same_training(run, longer)  # no error
    other = load_config("configs/agents/ppo_wall_fast.yaml",
                        {"train.seed": 1, "wrappers.action_repeat": 7, "algo_kwargs.gamma": 0.9})
    with pytest.raises(ConfigError, match=r"algo_kwargs\.gamma, wrappers\.action_repeat"):
        train(other, run, resume=True)
    # a sweep over an edited config finds the finished run of the old one in its folder
    from hapticgym.agents.sweep import SweepJob, run_job

    changed = tmp_path / "changed.yaml"
    text = Path("configs/agents/ppo_wall_fast.yaml").read_text()
    assert "action_repeat: 10" in text
    changed.write_text(text.replace("action_repeat: 10", "action_repeat: 7"))
    with pytest.raises(ConfigError, match=r"run: trained with another config "
                                          r"\(wrappers\.action_repeat differ\)"):
        run_job(SweepJob(str(changed), 1, str(run)))
    assert run_job(SweepJob("configs/agents/ppo_wall_fast.yaml", 1, str(run),
                            {"train.total_timesteps": 5}))["finished"]
