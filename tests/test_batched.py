"""The batched engine (envs/batched): N batched envs equal N single envs stepped by Gymnasium's
own SyncVectorEnv (same seeds, same actions, NEXT_STEP autoreset) in observations, rewards,
terminations, truncations and infos over full episodes, for every preset, every hybrid env id
and every named effect; its kwargs, seeding and errors."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import hapticgym.envs  # noqa: F401  (registers the ids)
import numpy as np
import pytest
from fullrun import FULL
from gymnasium.vector import AutoresetMode, VectorEnv
from hapticgym.envs.batched.device import exact
from hapticgym.envs.presets import PRESET_NAMES, load_preset
from hapticgym.envs.registration import ENVS
from hapticgym.envs.validation import ConfigError

IDS = list(ENVS)
WALL = "hapticgym/HybridWall-v0"
REL = 1e-9  # the documented guarantee (measured: 0, the paths agree bit for bit)


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return np.inf
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    scale = np.maximum(np.abs(a), np.abs(b))
    with np.errstate(all="ignore"):
        r = np.where(same, 0.0, np.abs(a - b) / np.where(scale > 0, scale, 1.0))
    return float(r.max()) if r.size else 0.0


def _compare_infos(got: dict, want: dict, where: str) -> float:
    assert set(got) == set(want), f"{where}: info keys {sorted(set(got) ^ set(want))}"
    worst = 0.0
    for k, w in want.items():
        g = got[k]
        if isinstance(w, dict):
            worst = max(worst, _compare_infos(g, w, f"{where}.{k}"))
        elif k.startswith("_") or w.dtype == object or w.dtype == bool:
            mask = want.get("_" + k, np.ones(len(w), dtype=bool)) if not k.startswith("_") \
                else np.ones(len(w), dtype=bool)
            assert list(g[mask]) == list(w[mask]), f"{where}: {k}: {g} vs {w}"
        else:
            mask = want["_" + k]
            worst = max(worst, _rel(g[mask], w[mask]))
            assert worst <= REL, f"{where}: {k}: {g} vs {w}"
    return worst


def compare(env_id: str, n: int = 3, seed: int = 7, episodes: int = 1, max_steps: int = 40_000,
            **kwargs) -> tuple[float, int, int]:
    """Step ``n`` batched and ``n`` single envs (SyncVectorEnv) with the same random actions
    (10 % beyond the action bounds, so clipping is exercised) until every env finished
    ``episodes`` episodes and then 3 steps more (through its autoreset). Returns the worst
    relative difference, the number of steps and the number of terminations."""
    batched = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                           **kwargs)
    single = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    return compare_envs(batched, single, env_id, n, seed, episodes, max_steps)


def compare_envs(batched, single, env_id: str, n: int, seed: int = 7, episodes: int = 1,
                 max_steps: int = 40_000) -> tuple[float, int, int]:
    """:func:`compare` on a given batched env and SyncVectorEnv of ``n`` envs each."""
    assert isinstance(batched, VectorEnv)
    rng = np.random.default_rng(seed)
    ob, ib = batched.reset(seed=seed)
    os_, is_ = single.reset(seed=seed)
    assert np.array_equal(ob, os_)
    worst = _compare_infos(ib, is_, f"{env_id} reset")
    ended = np.zeros(n, dtype=int)
    terminations = 0
    extra = 0
    for t in range(max_steps):
        a = rng.uniform(-1.1, 1.1, (n, 2)).astype(np.float32)
        ob, rb, tb, trb, ib = batched.step(a)
        os_, rs, ts, trs, is_ = single.step(a)
        where = f"{env_id} step {t}"
        assert np.array_equal(tb, ts) and np.array_equal(trb, trs), where
        worst = max(worst, _rel(ob, os_), _rel(rb, rs), _compare_infos(ib, is_, where))
        assert worst <= REL, f"{where}: obs {ob} vs {os_}, rewards {rb} vs {rs}"
        ended += tb | trb
        terminations += int(tb.sum())
        if (ended >= episodes).all():
            extra += 1
            if extra > 3:
                break
    else:
        raise AssertionError(f"{env_id}: episodes did not end within {max_steps} steps")
    batched.close()
    single.close()
    return worst, t + 1, terminations


# ------------------------------------------------------------------ every preset x every env
# By default each env id once and each preset at least once (the env's own dynamics and the
# preset's parts are what differ; the 5 kHz dills_particle runs are the slow ones); under
# HAPTICGYM_FULL the whole matrix, four envs over two episodes each.
SUBSET = [("hapticgym/HybridWall-v0", "rossa_loadcell"), ("hapticgym/HybridSpring-v0", "rossa_mr"),
          ("hapticgym/HybridButton-v0", "dills_particle"),
          ("hapticgym/HybridUnknownStiffness-v0", "ge_cam"),
          ("hapticgym/HybridFreeSpace-v0", "rossa_mr")]
MATRIX = [(e, p) for e in IDS for p in PRESET_NAMES] if FULL else SUBSET


def test_the_default_subset_covers_every_env_id_and_preset():
    assert {e for e, _ in SUBSET} == set(IDS) and {p for _, p in SUBSET} == set(PRESET_NAMES)


@pytest.mark.parametrize("env_id, preset", MATRIX)
def test_batched_equals_single_envs(env_id, preset):
    worst, steps, _ = compare(env_id, n=4 if FULL else 2, episodes=2 if FULL else 1,
                              preset=preset)
    assert worst <= REL


# ------------------------------------------------------------------ every named effect
def _variant(name: str, **parts):
    """A preset with some part parameters replaced: parts = {part: {field: value}}."""
    p = load_preset(name)
    return dataclasses.replace(p, **{k: dataclasses.replace(getattr(p, k), **v)
                                     for k, v in parts.items()})


def _with(name: str, add=(), **parts):
    """A preset with the named effects ``add`` switched on (each in its part) and part
    parameters replaced: parts = {part: {field: value}}."""
    from hapticgym.envs.effects import EFFECTS
    p = load_preset(name)
    parts = {k: dict(v) for k, v in parts.items()}
    for e in add:
        part = "sensors" if EFFECTS[e].part == "sensor" else EFFECTS[e].part
        over = parts.setdefault(part, {})
        over["effects"] = tuple(over.get("effects", getattr(p, part).effects)) + (e,)
    return _variant(name, **parts)


EFFECT_CASES = {
    # brake: Karnopp (rossa_loadcell), Dahl (dills_particle), each with backlash
    "karnopp_backlash": (WALL, lambda: _with("rossa_loadcell", ["backlash"],
                                             brake={"backlash": 0.01})),
    "dahl_backlash": ("hapticgym/HybridButton-v0",
                      lambda: _with("dills_particle", ["backlash"],
                                    brake={"backlash": 0.004})),
    "dahl_backlash_alpha_below_1": ("hapticgym/HybridButton-v0", lambda: _with(
        "dills_particle", ["backlash"], brake={"backlash": 0.004, "dahl_alpha": 0.6})),
    "dahl_backlash_wide_band": ("hapticgym/HybridSpring-v0", lambda: _with(
        "dills_particle", ["backlash"], brake={"backlash": 0.02})),
    "dahl_alpha_below_1": ("hapticgym/HybridButton-v0",
                           lambda: _variant("dills_particle", brake={"dahl_alpha": 0.6})),
    "dahl_alpha_above_1": ("hapticgym/HybridButton-v0",
                           lambda: _variant("dills_particle", brake={"dahl_alpha": 1.7})),
    "transport_delay_nonlinear": (WALL, lambda: _with(
        "rossa_loadcell", ["transport_delay"],
        brake={"transport_delay": 0.004, "qs_poly": (0.3, 1.2, -0.5)})),
    "transport_delay_linear": (WALL, lambda: _with(
        "rossa_loadcell", ["transport_delay"], brake={"transport_delay": 0.003})),
    "magnetic_hysteresis_first_order_coil": (WALL, lambda: _with(
        "rossa_loadcell", ["magnetic_hysteresis"],
        brake={"magnetic_hysteresis_width": 0.05, "qs_poly": (0.3, 1.2, -0.5)})),
    "coil_saturation_cubic_curve": (WALL, lambda: _with(
        "rossa_loadcell", ["coil_saturation"],
        brake={"coil_saturation": 2.5, "qs_poly": (0.3, 1.2, -0.5)})),
    "coil_saturation_with_magnetic_hysteresis": ("hapticgym/HybridSpring-v0", lambda: _with(
        "rossa_mr", ["coil_saturation"], brake={"coil_saturation": 1.2})),
    "eddy_first_order_coil": (WALL, lambda: _variant(
        "rossa_loadcell", brake={"eddy_time_constant": 0.02})),
    "eddy_equal_lags": (WALL, lambda: _variant(
        "rossa_loadcell", brake={"eddy_time_constant": 0.2})),
    "eddy_pi_coil": ("hapticgym/HybridSpring-v0", lambda: _variant(
        "rossa_mr", brake={"eddy_time_constant": 0.01})),
    "no_coil_lag_no_drag_no_saturation": (WALL, lambda: _variant(
        "rossa_mr", brake={"effects": ()})),
    "sensor_lowpass_second_order_resonant": (WALL, lambda: _variant(
        "rossa_loadcell", sensors={"torque_sensor_second_order": 0.5})),
    "sensor_lowpass_second_order_real_poles": ("hapticgym/HybridButton-v0", lambda: _variant(
        "dills_particle", sensors={"torque_sensor_second_order": 0.2})),
    "sensor_lowpass_critically_damped": (WALL, lambda: _variant(
        "rossa_loadcell", sensors={"torque_sensor_second_order": 0.25})),
    "sensor_noise_both_sensors": (WALL, lambda: _variant(
        "rossa_mr", sensors={"torque_sensor": "brake_torque", "torque_sensor_noise": 0.003,
                             "effects": ("sensor_lowpass", "sensor_offset"),
                             "torque_sensor_offset": -0.002})),
    # the sensor placements: torque-channel latency (brake-torque sensor of rossa_loadcell,
    # the external/user torque transducer of rossa_mr), encoder latency and play, and the
    # external-torque transducer's offset
    "torque_sensor_delay_brake_torque": (WALL, lambda: _with(
        "rossa_loadcell", ["torque_sensor_delay"], sensors={"torque_sensor_delay": 0.003})),
    "torque_sensor_delay_user_torque": (WALL, lambda: _with(
        "rossa_mr", ["torque_sensor_delay", "sensor_offset"],
        sensors={"torque_sensor_delay": 0.002, "torque_sensor": "brake_torque",
                 "torque_sensor_noise": 0.002, "torque_sensor_offset": 0.001})),
    "encoder_delay": (WALL, lambda: _with(
        "rossa_loadcell", ["encoder_delay"], sensors={"encoder_delay": 0.004})),
    "encoder_backlash": ("hapticgym/HybridSpring-v0", lambda: _with(
        "rossa_loadcell", ["encoder_backlash"], sensors={"encoder_backlash": 0.01})),
    "encoder_backlash_and_delay_fine_encoder": ("hapticgym/HybridButton-v0", lambda: _with(
        "dills_particle", ["encoder_backlash", "encoder_delay"],
        sensors={"encoder_backlash": 0.002, "encoder_delay": 0.0006})),
    "external_torque_offset": (WALL, lambda: _with(
        "rossa_mr", ["external_torque_offset"], sensors={"user_torque_offset": -0.02})),
    "ideal_encoder_no_velocity_filter": (WALL, lambda: _variant(
        "rossa_loadcell", sensors={"counts_per_rev": 0, "velocity_cutoff": 0.0})),
    "cogging": (WALL, lambda: _with("rossa_loadcell", ["cogging"],
                                    motor={"cogging_torque": 0.01, "cogging_periods": 12})),
    "computational_delay": (WALL, lambda: dataclasses.replace(
        load_preset("rossa_loadcell"), computational_delay=True)),
    "voltage_drive": ("hapticgym/HybridFreeSpace-v0", lambda: load_preset("ge_cam")),
    "no_viscous_damping": (WALL, lambda: _variant("rossa_loadcell",
                                                  mechanics={"effects": ()})),
}


@pytest.mark.parametrize("case", sorted(EFFECT_CASES))
def test_batched_equals_single_envs_for_every_effect(case):
    env_id, make = EFFECT_CASES[case]
    preset = make()
    assert compare(env_id, n=2, preset=preset)[0] <= REL


# effects of the prescribed-motion brake only (the calibration's brake rig): both engines refuse
PRESCRIBED_MOTION_ONLY = {"drag_stribeck"}
# effects of the single env only: the batched engine refuses them (tested below)
SINGLE_ENGINE_ONLY = {"presliding_scaling"}


def test_effect_cases_cover_every_named_effect():
    from hapticgym.envs.effects import EFFECT_NAMES
    seen = set()
    for env_id, make in EFFECT_CASES.values():
        seen |= make().effects
    for name in PRESET_NAMES:
        seen |= load_preset(name).effects
    assert seen | PRESCRIBED_MOTION_ONLY | SINGLE_ENGINE_ONLY == set(EFFECT_NAMES)
    assert not seen & (PRESCRIBED_MOTION_ONLY | SINGLE_ENGINE_ONLY)


def test_the_batched_engine_refuses_presliding_scaling_and_the_single_env_runs_it():
    preset = _with("dills_particle", ["presliding_scaling"],
                   brake={"dahl_stiffness_exponent": 1.0})
    env = gym.make(WALL, preset=preset)
    env.reset(seed=0)
    for _ in range(50):
        env.step(env.action_space.sample())
    env.close()
    with pytest.raises(ConfigError, match="presliding_scaling"):
        gym.make_vec(WALL, num_envs=2, vectorization_mode="vector_entry_point", preset=preset)


@pytest.mark.parametrize("effect", sorted(PRESCRIBED_MOTION_ONLY))
def test_both_engines_refuse_a_prescribed_motion_only_effect(effect):
    preset = _with("rossa_loadcell", [effect], brake={"drag_breakaway": 0.01})
    with pytest.raises(ConfigError, match=effect):
        gym.make(WALL, preset=preset)
    with pytest.raises(ConfigError, match=effect):
        gym.make_vec(WALL, num_envs=2, vectorization_mode="vector_entry_point", preset=preset)


@pytest.mark.parametrize("alpha", [0.6, 1.0, 1.7])
def test_dahl_play_over_arrays_equals_the_scalar_brake_in_every_branch(alpha):
    """Brake._dahl_play's branches over arrays, state by state, bit for bit: the shaft beyond
    either edge, inside the band with and without strain, relaxing partly or releasing its
    strain, resting exactly on an edge (binary-fraction angles) after the capacity fell, and
    with no capacity."""
    from hapticgym.envs.batched.device import BatchedDevice
    from hapticgym.envs.device.brake import Brake

    p = _with("dills_particle", ["backlash"], brake={"backlash": 0.25, "dahl_alpha": alpha,
                                                     "dahl_stiffness": 50.0})
    rng = np.random.default_rng(3)
    n = 400
    theta = rng.uniform(-0.5, 0.5, n)
    theta_b = theta - rng.uniform(-0.2, 0.2, n)
    cap = rng.uniform(0.0, 1.0, n)
    f = rng.uniform(-1.0, 1.0, n) * cap
    theta_b[:40], theta[:40] = 0.375, 0.5         # on the + edge
    theta_b[40:80], theta[40:80] = -0.375, -0.5   # on the - edge
    f[:80] *= rng.uniform(0.5, 1.5, 80)           # on an edge, after the capacity fell
    cap[30:40] = cap[70:80] = 0.0
    f[80:120] = 0.0                               # no strain
    cap[120:160] = 0.0                            # no capacity, a strain left
    f[120:160] = rng.uniform(-0.1, 0.1, 40)
    theta[160:200] = theta_b[160:200] + rng.uniform(-0.125, 0.125, 40)  # well inside
    dev = BatchedDevice(p, n)
    dev.theta_b, dev.friction, dev.capacity = theta_b.copy(), f.copy(), cap.copy()
    dev._dahl_play(theta)
    want_f, want_tb = np.empty(n), np.empty(n)
    b = Brake(p.brake, p.dt)
    for i in range(n):
        b.theta_b, b.friction, b.capacity = theta_b[i], f[i], cap[i]
        b._dahl_play(theta[i])
        want_f[i], want_tb[i] = b.friction, b.theta_b
    assert np.array_equal(dev.friction, want_f) and np.array_equal(dev.theta_b, want_tb)
    assert np.all(np.abs(dev.friction) <= dev.capacity)
    released = (f != 0.0) & (want_f == 0.0) & (cap > 0.0)
    assert released.any() and ((want_f != 0.0) & (want_tb == theta_b)).any()


@pytest.mark.parametrize("kwargs", [
    {"sensors": "light"},
    {"sensor_noise": False, "control_rate": 2000.0, "substeps": 3},
    {"reward_weights": {"energy": 0.1, "chatter": 0.0}},
    {"stiffness_range": [0.5, 0.5]},
    {"user": {"protocol": "hold", "duration": 0.3}},
    {"user": {"protocol": "chirp", "duration": 0.4}},
    {"user": {"protocol": "chirp", "duration": 0.3, "chirp_f0": 2.0, "chirp_f1": 40.0}},
    {"virtual": {"kind": "damper", "damping": 0.02}},
])
def test_batched_equals_single_envs_for_kwargs(kwargs):
    assert compare(WALL, n=2, **kwargs)[0] <= REL


@pytest.mark.parametrize("mechanics, reason", [({"max_angle": 0.095}, "angle out of range"),
                                               ({"max_speed": 0.3}, "speed out of range")])
def test_terminations_match(mechanics, reason):
    """Episodes that end by leaving the valid range (terminated, not truncated)."""
    preset = _variant("rossa_loadcell", mechanics=mechanics)
    worst, _, terminations = compare(WALL, n=3, episodes=2, preset=preset)
    assert worst <= REL and terminations >= 3
    env = gym.make(WALL, preset=preset)
    env.reset(seed=0)
    for _ in range(5000):
        *_, te, tr, info = env.step(np.array([-1.0, 0.5], dtype=np.float32))
        if te or tr:
            break
    assert te and info["termination_reason"] == reason


def test_per_env_virtual_kinds_and_user_protocols_match_single_envs():
    """Envs of several virtual kinds and user protocols in one vector env (as the leaderboard
    runs a preset's press and free-space scenarios) equal their single envs, through the
    autoresets."""
    per_env = [{"virtual": {"kind": "wall"}}, {"virtual": {"kind": "spring"}},
               {"virtual": {"kind": "button"}},
               {"virtual": {"kind": "wall", "position": 0.05}},
               {"virtual": {"kind": "free"}, "user": {"protocol": "free_space", "duration": 0.5}},
               {"virtual": {"kind": "spring", "position": 0.0},
                "user": {"protocol": "chirp", "duration": 0.4}},
               {"virtual": {"kind": "spring"}, "user": {"protocol": "hold", "duration": 0.3}}]
    n = len(per_env)
    batched = gym.make_vec(WALL, num_envs=n, vectorization_mode="vector_entry_point",
                           per_env=per_env)
    single = gym.vector.SyncVectorEnv([lambda kw=kw: gym.make(WALL, **kw) for kw in per_env],
                                      observation_mode="different")
    assert compare_envs(batched, single, WALL, n, episodes=2)[0] <= REL


def test_unknown_stiffness_with_hardening():
    assert compare("hapticgym/HybridUnknownStiffness-v0", n=2,
                   virtual={"hardening": 50.0})[0] <= REL


# ------------------------------------------------------------------ API
def test_make_vec_returns_a_next_step_vector_env_for_every_hybrid_id():
    for env_id in IDS:
        env = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        assert isinstance(env, VectorEnv) and env.num_envs == 3
        assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        assert env.observation_space.shape == (3,) + env.single_observation_space.shape
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert r.shape == te.shape == tr.shape == (3,) and info["_tau_d"].all()


def test_per_env_kwargs_and_seed_list_match_single_envs():
    per_env = [{"virtual": {"stiffness": k, "position": x}, "reward_weights": {"energy": w},
                "user": {"press_torque": [p, p]}}
               for k, x, w, p in ((0.3, 0.1, 1.0, 0.1), (0.9, 0.0, 0.1, 0.15),
                                  (1.5, -0.2, 0.0, 0.05))]
    b = gym.make_vec(WALL, num_envs=3, vectorization_mode="vector_entry_point",
                     per_env=per_env, stiffness_range=None, sensor_noise=False)
    singles = [gym.make(WALL, stiffness_range=None, sensor_noise=False, **p) for p in per_env]
    seeds = [11, None, 5]
    singles[1].reset(seed=3)  # a seed of None keeps the env's generator: seed both alike
    b.reset(seed=[11, 3, 5])
    obs, info = b.reset(seed=seeds)
    want = [e.reset(seed=s) for e, s in zip(singles, seeds)]
    assert np.array_equal(obs, np.array([o for o, _ in want]))
    assert list(info["stiffness"]) == [0.3, 0.9, 1.5]
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        obs, r, *_ = b.step(a)
        for i, e in enumerate(singles):
            o, ri, *_ = e.step(a[i])
            assert np.array_equal(obs[i], o) and r[i] == ri


def test_reset_options_and_mask():
    b = gym.make_vec(WALL, num_envs=3, vectorization_mode="vector_entry_point")
    obs, info = b.reset(seed=1, options={"stiffness": [0.5, 0.6, 0.7]})
    assert list(info["stiffness"]) == [0.5, 0.6, 0.7]
    s = gym.make(WALL)
    s.reset(seed=2, options={"stiffness": 0.6})
    assert s.unwrapped.episode_stiffness == 0.6
    b.step(np.zeros((3, 2), dtype=np.float32))
    mask = np.array([False, True, False])
    obs2, info2 = b.reset(seed=[None, 9, None], options={"reset_mask": mask})
    assert info2["_stiffness"].tolist() == [False, True, False]
    assert obs2[1, 1] == 0.0  # a fresh episode starts at rest


def test_bad_input_raises_one_clear_error():
    mk = lambda **kw: gym.make_vec(WALL, vectorization_mode="vector_entry_point", **kw)  # noqa: E731
    with pytest.raises(TypeError, match="unknown kwarg 'stifness'"):
        mk(num_envs=2, stifness=1.0)
    with pytest.raises(ConfigError, match="num_envs"):
        mk(num_envs=0)
    with pytest.raises(ConfigError, match="sensor_noise"):
        mk(num_envs=2, sensor_noise="yes")
    with pytest.raises(ConfigError, match="per_env"):
        mk(num_envs=2, per_env=[{}])
    with pytest.raises(TypeError, match="per_env\\[1\\]: unknown key 'preset'"):
        mk(num_envs=2, per_env=[{}, {"preset": "rossa_mr"}])
    with pytest.raises(ConfigError, match="record_trace"):
        mk(num_envs=2, record_trace=True)
    env = mk(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 2)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ConfigError, match="stiffness"):
        env.reset(options={"stiffness": -1.0})
    with pytest.raises(ConfigError, match="protocol"):
        env.reset(options={"user": {"protocol": "chirp"}})


def test_exact_transcendentals_match_math_where_numpy_differs():
    """numpy's SIMD exp differs from libm in the last bit for some arguments; the engine's
    ``exact`` does not (and falls back to numpy where math refuses, e.g. sin(inf))."""
    import math
    x = np.random.default_rng(0).uniform(-30, 30, 20_000)
    assert exact(math.exp, x).tolist() == [math.exp(v) for v in x.tolist()]
    assert np.isnan(exact(math.sin, np.array([np.inf, 0.0]), np.sin)[0])
