"""HybridEnv: registration, spaces, reward bookkeeping, episode end, determinism, kwargs, speed
path equivalence (HybridDevice.tick vs its readable specification), rendering, wrappers."""

from __future__ import annotations

import functools
import inspect
import json
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import hapticgym.envs
import numpy as np
import pytest
from hapticgym.envs import metrics as M
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.metrics import RENDERING_FLOOR, REWARD_TERMS, VIBRATION_TIME
from hapticgym.envs.presets import PRESET_NAMES, load_preset
from hapticgym.envs.registration import CAM_ENVS, ENVS, register_envs
from hapticgym.envs.spaces import action_to_commands
from hapticgym.envs.users import User, UserParams
from hapticgym.envs.validation import ConfigError

IDS = list(ENVS)
WALL = "hapticgym/HybridWall-v0"


def run_episode(env, seed, actions=None, max_steps=100_000):
    """(observations, rewards, infos) of one episode with a fixed action sequence."""
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out_o, out_r, out_i = [obs], [], []
    for k in range(max_steps):
        a = (actions[k % len(actions)] if actions is not None
             else rng.uniform(-1, 1, 2).astype(np.float32))
        obs, r, term, trunc, info = env.step(a)
        out_o.append(obs)
        out_r.append(r)
        out_i.append(info)
        if term or trunc:
            break
    return np.array(out_o), np.array(out_r), out_i


# ------------------------------------------------------------------------- registration
def test_registered_ids_and_idempotent_registration():
    for env_id in IDS:
        assert env_id in gym.registry
        assert isinstance(gym.registry[env_id].entry_point, str)  # lazy: a string entry point
    n = len(gym.registry)
    register_envs()
    hapticgym.envs.register_envs()
    assert len(gym.registry) == n


def test_make_from_fresh_process_by_module_prefix_and_import_cost(tmp_path):
    """A fresh interpreter in another folder (a third-party project): ``gym.make(
    "hapticgym.envs:...")`` works, stepping never imports torch, SB3 or matplotlib, and
    ``import hapticgym.envs`` costs little next to gymnasium's own import."""
    code = """
import json, sys
import gymnasium as gym
assert "hapticgym.envs" not in sys.modules
env = gym.make("hapticgym.envs:hapticgym/HybridWall-v0")  # imports hapticgym.envs itself
heavy0 = [m for m in ("torch", "stable_baselines3", "matplotlib") if m in sys.modules]
env.reset(seed=0)
for _ in range(50):
    env.step(env.action_space.sample())
heavy = [m for m in ("torch", "stable_baselines3", "matplotlib") if m in sys.modules]
print(json.dumps({"heavy0": heavy0, "heavy": heavy}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120, cwd=tmp_path)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["heavy0"] == [] and res["heavy"] == []
    # A ratio in one interpreter, so machine load scales both parts alike. Importing the
    # simulator (pymunk, the device models) eagerly costs ~0.5x gymnasium, scipy ~3x; the lazy
    # registration ~0.003x. Best of three fresh interpreters.
    ratio = min(_import_cost_ratio(tmp_path) for _ in range(3))
    assert ratio < 0.25, f"import hapticgym.envs cost {ratio:.2f}x the import of gymnasium"


def _import_cost_ratio(cwd) -> float:
    """(time to import hapticgym.envs once gymnasium is loaded) / (time to import gymnasium),
    in one fresh interpreter."""
    code = ("import time; t0 = time.perf_counter(); import gymnasium; t1 = time.perf_counter(); "
            "import hapticgym.envs; t2 = time.perf_counter(); print((t2 - t1) / (t1 - t0))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120, cwd=cwd)
    return float(out.stdout.strip())


# ------------------------------------------------------------------------- spaces
def test_unwrapped_exposes_preset_fields_interaction():
    env = gym.make(WALL)
    u = env.unwrapped
    assert u.preset.name == "rossa_loadcell"
    assert u.obs_fields == ("theta", "omega", "tau_d", "brake_torque", "brake_current",
                            "motor_current", "last_brake", "last_motor")
    assert u.interaction.preset is u.preset
    assert env.observation_space.shape == (len(u.obs_fields),)
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low))
    assert np.all(np.isfinite(env.observation_space.high))
    light = gym.make(WALL, sensors="light").unwrapped
    assert light.obs_fields == ("theta", "omega", "tau_d", "brake_current", "motor_current",
                                "last_brake", "last_motor")
    mr = gym.make(WALL, preset="rossa_mr").unwrapped
    assert "user_torque" in mr.obs_fields and "brake_torque" not in mr.obs_fields


def test_observation_is_the_measurement_not_the_truth():
    env = gym.make(WALL, sensor_noise=False)
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    f = u.obs_fields
    for _ in range(300):
        obs, _, _, _, info = env.step(np.array([0.2, -0.3], np.float32))
    s = u.interaction.device.sensors
    q = u.interaction.device.sensors.quantum
    assert obs[f.index("theta")] == np.float32(s.theta)
    assert abs(s.theta - info["theta"]) <= 0.5 * q + 1e-12  # encoder quantization only
    assert obs[f.index("tau_d")] == np.float32(u.interaction.tau_d)
    assert obs[f.index("last_brake")] == np.float32(0.2)
    assert obs[f.index("last_motor")] == np.float32(-0.3)


# ------------------------------------------------------------------------- reward / info
def test_reward_is_minus_weighted_sum_and_episode_sums():
    weights = {"rendering": 2.0, "stiction": 0.5, "chatter": 3.0, "energy": 0.1}  # vibration 1
    env = gym.make(WALL, reward_weights=weights)
    _, rewards, infos = run_episode(env, seed=5)
    for r, info in zip(rewards, infos):
        expect = -(weights["rendering"] * info["rendering"] + weights["stiction"]
                   * info["stiction"] + weights["chatter"] * info["chatter"]
                   + weights["energy"] * info["energy"] + info["vibration"])
        assert r == pytest.approx(expect, rel=1e-12, abs=1e-15)
    sums = infos[-1]["episode_sums"]
    for k in REWARD_TERMS:
        assert sums[k] == pytest.approx(sum(i[k] for i in infos), rel=1e-9, abs=1e-12)
    assert "episode_sums" not in infos[0]
    for key in ("tau_user", "tau_brake", "tau_motor", "tau_d", "phase", "contact",
                "action_clipped", "termination_reason"):
        assert key in infos[0]


def test_reward_terms_follow_the_physics():
    """Energy is the copper loss actually dissipated; rendering is the squared torque error
    relative to tau_d (floored, capped)."""
    env = gym.make(WALL, sensor_noise=False)
    u = env.unwrapped
    env.reset(seed=2)
    dev = u.interaction.device
    e0 = dev.motor_copper + dev.brake_copper
    total = prev = 0.0
    for _ in range(200):
        _, _, _, _, info = env.step(np.array([-1.0, -0.5], np.float32))
        total += info["energy"]
        e = info["rendering"] / u.reward_scales["rendering"]
        tau_r = info["tau_brake"] + info["tau_motor"]
        td, t0 = info["tau_d"], RENDERING_FLOOR * u.preset.brake.rated_torque
        assert e == pytest.approx(min((tau_r - td) ** 2 / (td * td + t0 * t0), 4.0),
                                  rel=1e-9, abs=1e-18)
        # vibration: T_v times the squared rendered-torque rate over the tick, / rated^2
        rate = (tau_r - prev) / u.preset.dt / u.preset.brake.rated_torque
        assert info["vibration"] == pytest.approx(VIBRATION_TIME * rate * rate * u.preset.dt,
                                                  rel=1e-9, abs=1e-18)
        prev = tau_r
    e1 = dev.motor_copper + dev.brake_copper
    assert total == pytest.approx((e1 - e0) * u.reward_scales["energy"], rel=1e-9)
    # brake off, motor at half its peak torque: armature loss R (I_max / 2)^2 (current loop)
    m = u.preset.motor
    p_expect = m.resistance * (0.5 * m.max_current) ** 2
    assert (e1 - e0) / 0.2 == pytest.approx(p_expect, rel=0.05)


def test_saturating_split_scores_better_than_random():
    """A sensible hybrid partition (brake takes what it can while dissipating, Load-cell paper eq. 3-4
    without the transient term; the motor the rest) scores O(1) per episode and beats random."""
    env = gym.make(WALL)
    u = env.unwrapped
    i_td, i_w = u.obs_fields.index("tau_d"), u.obs_fields.index("omega")
    rated, m_max = u.preset.brake.rated_torque, u.preset.motor.max_output_torque
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        ret = 0.0
        while True:
            td, w = float(obs[i_td]), float(obs[i_w])
            b = min(abs(td), rated) if td * w < 0 else 0.0
            m = td + b if td < 0 else td - b
            obs, r, term, trunc, _ = env.step(np.array([2 * b / rated - 1, m / m_max], np.float32))
            ret += r
            if term or trunc:
                break
        _, rewards, _ = run_episode(env, seed=seed)
        assert ret > rewards.sum()
        assert -5.0 < ret < 0.0  # O(1) per episode for a sensible partitioner


# ------------------------------------------------------------------------- episode end
def motor_episode(env, seed):
    """One episode of the motor-only partitioner (the motor renders tau_d; infos returned)."""
    u = env.unwrapped
    i_td = u.obs_fields.index("tau_d")
    obs, _ = env.reset(seed=seed)
    infos = []
    while True:
        a_m = float(obs[i_td]) / u.preset.motor.max_output_torque
        obs, r, term, trunc, info = env.step(np.array([-1.0, a_m], np.float32))
        infos.append(info)
        if term or trunc:
            return infos


def test_truncation_at_end_of_protocol():
    # presses the motor alone can hold (its peak is 0.15 N·m): the protocol runs to its end
    env = gym.make(WALL, user={"press_torque": [0.06, 0.12]})
    for seed in (0, 1):
        infos = motor_episode(env, seed)
        u = env.unwrapped
        assert infos[-1]["termination_reason"] is None
        assert u.interaction.user.done
        assert u.interaction.t <= u.interaction.user.max_duration + 2 * u.preset.dt
        assert {i["phase"] for i in infos} >= {"approach", "press", "hold", "release", "exit"}


def test_termination_on_blow_up_with_reason():
    """Full motor torque into the wall (which the motor does not render) drives the handle out
    of the valid angle range: terminated, with the reason."""
    env = gym.make(WALL)
    _, _, infos = run_episode(env, 0, actions=[np.array([-1.0, 1.0], np.float32)])
    last = infos[-1]
    assert last["termination_reason"] == "angle out of range"
    assert abs(last["theta"]) > env.unwrapped.preset.mechanics.max_angle
    assert "episode_sums" in last
    with pytest.raises(RuntimeError):
        env.unwrapped.step(np.zeros(2, np.float32))  # needs a reset after the episode ended


# ------------------------------------------------------------------------- actions
def test_nan_and_inf_actions_raise():
    env = gym.make(WALL)
    env.reset(seed=0)
    for bad in ([np.nan, 0.0], [0.0, np.inf], [-np.inf, 0.0]):
        with pytest.raises(ValueError, match="finite"):
            env.unwrapped.step(np.array(bad, np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.unwrapped.step(np.zeros(3, np.float32))


def test_out_of_range_actions_clipped_and_reported():
    a = gym.make(WALL)
    b = gym.make(WALL)
    a.reset(seed=4)
    b.reset(seed=4)
    for k in range(200):
        big = np.array([3.0, -7.0] if k % 2 else [0.3, 2.0], np.float32)
        oa, ra, _, _, ia = a.unwrapped.step(big)
        ob, rb, _, _, ib = b.unwrapped.step(np.clip(big, -1, 1))
        assert ia["action_clipped"] and not ib["action_clipped"]
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
    assert a.unwrapped.observation_space.contains(oa)


def test_action_maps_to_actuator_ranges():
    p = load_preset("rossa_loadcell")
    assert action_to_commands(-1.0, -1.0, p) == (0.0, -p.motor.max_output_torque)
    b, m = action_to_commands(1.0, 1.0, p)
    assert b == pytest.approx(p.brake.rated_torque) and m == pytest.approx(0.034 * 4.41)


# ------------------------------------------------------------------------- determinism
def _episode_digest(env_id: str, seed: int) -> str:
    env = gym.make(env_id)
    obs, rewards, _ = run_episode(env, seed, max_steps=600)
    return f"{obs.tobytes().hex()[:64]}:{obs.sum():.17g}:{rewards.sum():.17g}:{len(rewards)}"


def test_same_seed_same_episode_and_different_seed_differs():
    for env_id in (WALL, "hapticgym/HybridUnknownStiffness-v0"):
        assert _episode_digest(env_id, 7) == _episode_digest(env_id, 7)
        assert _episode_digest(env_id, 7) != _episode_digest(env_id, 8)


def test_same_seed_same_episode_across_processes():
    code = ("import sys; sys.path.insert(0, %r); import test_envs; "
            "print(test_envs._episode_digest(%r, 11))") % (str(__import__("pathlib").Path(
                __file__).parent), WALL)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip().splitlines()[-1] == _episode_digest(WALL, 11)


def test_randomization_ranges_and_reset_options():
    env = gym.make(WALL)
    u = env.unwrapped
    lo, hi = u.stiffness_range
    assert (lo, hi) == (0.4, 0.8)  # Load-cell paper §III walls
    ks = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        assert lo <= info["stiffness"] <= hi
        assert u.interaction.virtual.stiffness == info["stiffness"]
        up = UserParams()
        assert up.press_torque[0] <= info["press_torque"] <= up.press_torque[1]
        ks.add(info["stiffness"])
    assert len(ks) == 12
    _, info = env.reset(seed=0, options={"stiffness": 0.55, "user": {"press_torque": [0.07, 0.07]}})
    assert info["stiffness"] == 0.55 and info["press_torque"] == 0.07
    _, info = env.reset(seed=0)  # options hold for one episode only
    assert info["stiffness"] != 0.55
    fixed = gym.make(WALL, virtual={"kind": "wall", "stiffness": 0.6})
    assert fixed.unwrapped.stiffness_range is None
    assert fixed.reset(seed=3)[1]["stiffness"] == 0.6
    unk = gym.make("hapticgym/HybridUnknownStiffness-v0")
    k = {unk.reset(seed=s)[1]["stiffness"] for s in range(5)}
    assert len(k) == 5 and all(0.2 <= v <= 2.0 for v in k)


def test_user_torques_scale_with_the_preset_brake():
    env = gym.make("hapticgym/HybridButton-v0")
    up = env.unwrapped.user_params
    s = env.unwrapped.preset.brake.rated_torque / 0.110
    assert up.press_torque == pytest.approx(tuple(v * s for v in UserParams().press_torque))


# ------------------------------------------------------------------------- kwargs
@pytest.mark.parametrize("env_id", [*ENVS, *CAM_ENVS])
def test_unknown_kwarg_raises_pythons_type_error_naming_the_allowed_ones(env_id):
    with pytest.raises(TypeError) as exc:
        gym.make(env_id, frameskip=4)  # what TorchRL's GymEnv tries first
    msg = str(exc.value)
    assert not isinstance(exc.value, ValueError)
    assert "__init__() got an unexpected keyword argument 'frameskip'; allowed: " in msg
    init = type(gym.make(env_id).unwrapped).__init__
    named = [p.name for p in inspect.signature(init).parameters.values()
             if p.kind is p.POSITIONAL_OR_KEYWORD and p.name != "self"]
    assert msg.split("; allowed: ")[1].startswith(", ".join(named))  # every kwarg, in order


def test_cli_reports_an_unknown_env_kwarg_in_one_line(capsys):
    from hapticgym.agents.cli import main

    assert main(["evaluate", "--policy", "brake_only", "--env-kwargs", "{presett: rossa_mr}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticgym evaluate: error: --env-kwargs: ")
    assert "unexpected keyword argument 'presett'; allowed: preset, " in err[0]


@pytest.mark.parametrize("kwargs, match", [
    ({"preset": "no_such_device"}, "unknown; known presets"),
    ({"virtual": {"kind": "wall", "stifness": 1.0}}, "unknown key 'stifness'"),
    ({"virtual": {"kind": "trampoline"}}, "kind"),
    ({"user": {"press_torque": [0.1, 0.01]}}, "press_torque"),
    ({"sensors": "all"}, "sensors"),
    ({"sensor_noise": "yes"}, "sensor_noise"),
    ({"control_rate": 10.0}, "control_rate"),
    ({"substeps": 0}, "substeps"),
    ({"reward_weights": {"speed": 1.0}}, "unknown term 'speed'"),
    ({"reward_weights": {"energy": -1.0}}, "energy"),
    ({"reward_weights": {"energy": float("nan")}}, "energy"),
    ({"stiffness_range": [0.0, 1.0]}, "stiffness_range"),
    ({"render_mode": "ascii"}, "render_mode"),
])
@pytest.mark.filterwarnings("ignore:.*render_mode")  # gymnasium's own warning for "ascii"
def test_invalid_kwargs_raise_one_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match) as exc:
        gym.make(WALL, **kwargs)
    assert "\n" not in str(exc.value)


def test_invalid_reset_options_raise():
    env = gym.make(WALL)
    with pytest.raises(ConfigError, match="unknown key 'stifness'"):
        env.reset(seed=0, options={"stifness": 1.0})
    with pytest.raises(ConfigError, match="stiffness"):
        env.reset(seed=0, options={"stiffness": -1.0})
    with pytest.raises(ConfigError, match="has no stiffness"):
        gym.make("hapticgym/HybridButton-v0").reset(seed=0, options={"stiffness": 1.0})
    with pytest.raises(ConfigError, match="user: unknown key"):
        env.reset(seed=0, options={"user": {"press": 1.0}})


def test_virtual_and_user_kwargs_merge_over_the_env_id_defaults():
    button = gym.make("hapticgym/HybridButton-v0", virtual={"damping": 0.01}).unwrapped
    assert button.virtual_params.kind == "button" and button.virtual_params.damping == 0.01
    assert button.preset.name == "dills_particle"
    free = gym.make("hapticgym/HybridFreeSpace-v0", user={"duration": 0.5}).unwrapped
    assert free.user_params.protocol == "free_space" and free.user_params.duration == 0.5
    spring = gym.make("hapticgym/HybridSpring-v0", preset="rossa_mr").unwrapped
    assert spring.virtual_params.kind == "spring" and spring.preset.name == "rossa_mr"


def test_control_rate_and_substeps_overrides():
    env = gym.make(WALL, control_rate=2000.0, substeps=3)
    u = env.unwrapped
    assert u.preset.control_rate == 2000.0 and u.interaction.device.substeps == 3
    assert u.reward_scales["rendering"] == pytest.approx(1 / 2000)  # dt [s]
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert u.interaction.t == pytest.approx(1 / 2000)


def test_sensor_noise_switch():
    def load_cell(noise):
        env = gym.make(WALL, sensor_noise=noise)
        obs, _ = env.reset(seed=0)
        i = env.unwrapped.obs_fields.index("brake_torque")
        return [env.step(np.array([-1.0, 0.0], np.float32))[0][i] for _ in range(50)]
    quiet = load_cell(False)
    assert np.std(quiet[-20:]) < 1e-6  # filtered offset only, no noise
    assert np.std(load_cell(True)[-20:]) > 1e-4


# ------------------------------------------------------------------------- fast tick
def _drive(dev: HybridDevice, tick, user: User, cmds) -> tuple:
    for b, m in cmds:
        user.update(dev.t, dev.theta)
        tick(b, m, user.force, user.ref, user.ref_vel, user.k, user.b, user.external)
    s = dev.sensors
    return (dev.theta, dev.omega, dev.mech.hand.angle, dev.mech.hand.angular_velocity,
            dev.tau_brake, dev.tau_motor, dev.tau_grip, dev.work_brake, dev.work_motor,
            dev.work_grip, dev.work_damping, dev.work_external, dev.motor_electrical,
            dev.motor_copper, dev.brake_copper, dev.brake_peak_friction, dev.brake.current,
            dev.brake.friction, dev.motor.current, s.theta, s.velocity, s.brake_torque,
            s.user_torque)


@pytest.mark.parametrize("name", PRESET_NAMES)
@pytest.mark.parametrize("variant", ["plain", "delay", "all_effects", "no_coil_lag"])
def test_fast_tick_is_bit_identical_to_reference(name, variant):
    import dataclasses

    from hapticgym.envs.effects import EFFECT_NAMES
    preset = load_preset(name)
    if variant == "delay":
        preset = dataclasses.replace(preset, computational_delay=True)
    elif variant == "all_effects":
        preset = preset.with_effects(EFFECT_NAMES)
    elif variant == "no_coil_lag":  # the inlined coil's other branch: current = command
        bp = preset.brake
        preset = dataclasses.replace(preset, brake=dataclasses.replace(
            bp, effects=tuple(e for e in bp.effects if e != "electrical_lag")))
    rng = np.random.default_rng(42)
    cmds = np.column_stack([rng.uniform(-0.02, 1.1, 1500) * preset.brake.rated_torque,
                            rng.uniform(-1.1, 1.1, 1500) * preset.motor.max_output_torque])
    cmds = [(float(b), float(m)) for b, m in cmds]
    states = []
    from tick_reference import tick_reference

    for which in ("tick", "reference"):
        dev = HybridDevice(preset)
        user = User(UserParams(), preset.hand, np.random.default_rng(1), 0.1)
        dev.reset(user.start_angle, np.random.default_rng(2), hand=user.hand)
        step = dev.tick if which == "tick" else functools.partial(tick_reference, dev)
        states.append(_drive(dev, step, user, cmds))
    assert states[0] == states[1]
    assert all(isinstance(v, float) and math.isfinite(v) for v in states[0])


# ------------------------------------------------------------------------- render / trace
def test_rgb_array_frames_and_trace_png(tmp_path):
    env = gym.make(WALL, render_mode="rgb_array", record_trace=True)
    env.reset(seed=0)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3
    while True:
        _, _, term, trunc, _ = env.step(np.array([-1.0, 0.3], np.float32))
        if term or trunc:
            break
    f1 = env.render()
    assert f1.shape == f0.shape and np.any(f1 != f0)  # handle and torque bars moved
    env.unwrapped.save_trace(tmp_path / "trace.png")
    png = (tmp_path / "trace.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    with pytest.raises(ConfigError):
        gym.make(WALL).unwrapped.save_trace(tmp_path / "x.png")


# ------------------------------------------------------------------------- wrappers / vector
def test_wrappers_compose():
    from gymnasium.wrappers import (
        NormalizeObservation,
        RecordEpisodeStatistics,
        RescaleAction,
        TimeLimit,
    )
    env = gym.make(WALL)
    env = TimeLimit(env, max_episode_steps=300)
    env = RecordEpisodeStatistics(env)
    env = NormalizeObservation(env)
    env = RescaleAction(env, min_action=np.zeros(2, np.float32),
                        max_action=np.full(2, 2.0, np.float32))
    env.reset(seed=0)
    for k in range(700):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs))
        if term or trunc:
            assert "episode" in info and info["episode"]["l"] <= 300
            env.reset()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec(WALL, num_envs=2, vectorization_mode=mode)
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, len(envs.single_observation_space.low))
    for _ in range(20):
        obs, r, term, trunc, info = envs.step(envs.action_space.sample())
    assert np.all(np.isfinite(obs)) and r.shape == (2,)
    assert not np.array_equal(obs[0], obs[1])
    envs.close()


@pytest.mark.parametrize("preset, reference", [("rossa_loadcell", "constant_ratio"),
                                               ("dills_particle", "dills_model_based")])
def test_degenerate_strategies_score_worse_than_a_published_split(preset, reference):
    """The reward cannot be gamed by ending the episode: pushing the handle away before contact
    until it leaves the valid range, or driving it through the wall, each score a lower episode
    return than a published split, user by user (the termination
    term charges the unrun rest of the protocol at the worst per-second cost of torque error,
    stiction and power). On dills_particle the reference is the paper's own partitioner
    (constant_ratio chatters there at up to thousands of transitions per second, which no early
    end needs to beat) and the users press within what brake and motor hold together (a user
    who breaks through a wall ends the episode for every split alike)."""
    from hapticgym.baselines import make_baseline

    user = {"press_torque": [0.03, 0.08]} if preset == "dills_particle" else None  # x 9.5 there
    env = gym.make(WALL, preset=preset, user=user)
    ratio = make_baseline(reference, env)
    strategies = {"push away": np.array([-1.0, -1.0], np.float32),
                  "push through": np.array([-1.0, 1.0], np.float32)}

    def episode_return(policy, seed):
        obs, _ = env.reset(seed=seed)
        total = 0.0
        while True:
            obs, r, term, trunc, info = env.step(policy(obs))
            total += r
            if term or trunc:
                return total, term

    for seed in range(3):
        reference, _ = episode_return(lambda o: ratio.predict(o)[0], seed)
        for name, action in strategies.items():
            ret, early = episode_return(lambda o, a=action: a, seed)
            assert ret < reference, (name, seed, ret, reference, early)


def test_an_oscillating_wall_scores_worse_than_a_published_split():
    """A split past its Z-width (motor_only on walls of 50-80 N·m/rad, the held-out walls of
    ppo_wall_full; its limit is ~10) oscillates inside the valid range: nothing ends the
    episode, and the rendering error it adds is smaller than what constant_ratio's sluggish
    brake costs, so without the vibration term it would score better. With the term (the
    default reward) it scores worse, user by user on average."""
    from hapticgym.baselines import make_baseline

    kw = dict(preset="rossa_loadcell", stiffness_range=[50.0, 80.0],
              user={"press_torque": [0.08, 0.10], "release_time": [0.08, 0.15],
                    "hand_scale": [1.15, 1.3]})
    seeds = range(900000, 900010)

    def mean_return(name, weights):
        env = gym.make(WALL, reward_weights=weights, **kw)
        policy = make_baseline(name, env)
        total = vib = 0.0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            policy.reset()
            while True:
                obs, r, term, trunc, info = env.step(policy.predict(obs)[0])
                total += r
                vib += info["vibration"]
                if term or trunc:
                    break
        return total / len(seeds), vib / len(seeds)

    osc, osc_vib = mean_return("motor_only", None)
    ref, ref_vib = mean_return("constant_ratio", None)
    assert osc_vib > 20 * ref_vib  # the motor-only wall does oscillate
    assert osc < ref, (osc, ref)
    # the term is what charges it: without it the oscillating wall scores better
    osc0, _ = mean_return("motor_only", {"vibration": 0.0})
    ref0, _ = mean_return("constant_ratio", {"vibration": 0.0})
    assert osc0 > ref0, (osc0, ref0)


def test_holding_the_hand_back_before_contact_does_not_pay():
    """A motor torque against the approaching hand slows it, and a slower hit into the wall is
    easier to render: judged against the contact floor (0.25 x the rated torque) a push of 5
    mN·m, about half the users' approach torque, raised loadcell_deltaF's return on these
    held-out users. Before the first contact the reward judges the error against the approach
    floor (0.05 x the rated torque), and the push scores below the plain split; holding the
    hand off until the approach times out (9 mN·m) far below."""
    from hapticgym.baselines import make_baseline

    env = gym.make(WALL, preset="rossa_loadcell", stiffness_range=[50.0, 80.0],
                   user={"press_torque": [0.08, 0.10], "release_time": [0.08, 0.15],
                         "hand_scale": [1.15, 1.3]})
    u = env.unwrapped
    p = u.preset
    i_tau, tm = u.obs_fields.index("tau_d"), p.motor.max_output_torque
    contact_floor = M.rendering_floor(p)
    seeds = range(900000, 900010)

    def mean_returns(push):
        """(return, return with the contact floor before the first contact too), episode means."""
        policy = make_baseline("loadcell_deltaF", u)
        total = contact_form = 0.0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            policy.reset()
            touched = False
            while True:
                a = np.array(policy.predict(obs)[0], dtype=np.float32)
                if obs[i_tau] == 0.0 and push:
                    a[1] = push / tm
                obs, r, term, trunc, info = env.step(a)
                total += r
                touched = touched or info["tau_d"] != 0.0
                if not touched:
                    tr = info["tau_brake"] + info["tau_motor"]
                    contact_form += r + info["rendering"] - M.reward_rendering_term(
                        tr, 0.0, contact_floor) * p.dt
                else:
                    contact_form += r
                if term or trunc:
                    break
        return total / len(seeds), contact_form / len(seeds)

    plain, plain_c = mean_returns(0.0)
    pushed, pushed_c = mean_returns(-0.005)
    held_off, _ = mean_returns(-0.009)
    assert plain_c == pytest.approx(plain, abs=1e-9)  # a split that renders nothing there
    assert pushed_c > plain_c, (pushed_c, plain_c)    # the push paid on the contact floor
    assert pushed < plain, (pushed, plain)
    assert held_off < plain - 1.0, (held_off, plain)


STIFF_SURFACE_AGENT = Path(__file__).parent / "data" / "stiff_surface_agent"


def test_a_wall_rendered_too_stiff_scores_worse_than_a_published_split():
    """A degenerate strategy PPO found on the earlier reward, whose rendering error was the
    torque error in N·m over the rated torque: a stiff surface rendered almost by the motor
    (``ppo_wall_light`` seed 0 of that reward, in tests/data; rendering error ~0.8 on its
    training users, hardly any brake switches or stiction). That error charged a wall alpha
    times too stiff at most the user's force squared, so on the training users the agent scored
    above constant_ratio. The relative rendering term (the default reward) ranks it below, user
    by user on average, and the absolute one computed from the same episodes still ranks it
    above: the term is what charges it."""
    from hapticgym.agents.loading import load_agent
    from hapticgym.baselines import make_baseline

    env = gym.make(WALL, preset="rossa_loadcell", sensors="light",
                   stiffness_range=[15.0, 50.0],
                   user={"press_torque": [0.05, 0.08], "release_time": [0.15, 0.4],
                         "hand_scale": [0.85, 1.15]})
    p = env.unwrapped.preset
    tn, lim = p.brake.rated_torque, 0.26  # the earlier form's bound: brake capacity + motor peak
    seeds = range(100000, 100010)

    def mean_returns(policy):
        """(return, return with the absolute rendering term, rendering error) per episode, mean."""
        total = absolute = rend = 0.0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            policy.reset()
            tr, td = [], []
            while True:
                obs, r, term, trunc, info = env.step(policy.predict(obs, deterministic=True)[0])
                e = info["tau_brake"] + info["tau_motor"] - info["tau_d"]
                total += r
                absolute += r + info["rendering"] - min(e * e, lim * lim) * p.dt / tn ** 2
                if info["contact"]:
                    tr.append(info["tau_brake"] + info["tau_motor"])
                    td.append(info["tau_d"])
                if term or trunc:
                    break
            rend += M.rendering_error(tr, td)
        n = len(seeds)
        return total / n, absolute / n, rend / n

    stiff, stiff_abs, stiff_rend = mean_returns(load_agent(STIFF_SURFACE_AGENT, env.unwrapped))
    ref, ref_abs, ref_rend = mean_returns(make_baseline("constant_ratio", env.unwrapped))
    print(f"stiff surface: return {stiff:.3f} (absolute form {stiff_abs:.3f}), rendering "
          f"{stiff_rend:.3f}; constant_ratio: {ref:.3f} ({ref_abs:.3f}), {ref_rend:.3f}")
    assert stiff_rend > 0.6 and stiff_rend > ref_rend + 0.1  # it does render the wall wrong
    assert stiff < ref, (stiff, ref)
    assert stiff_abs > ref_abs, (stiff_abs, ref_abs)
