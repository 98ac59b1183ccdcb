"""Wrappers and AgentPolicy: the agent acting on the bare env (what ``hapticgym evaluate`` and
the leaderboard run) issues exactly the actions it issues inside its training wrappers, and the
brake-fraction parameterization renders the partition it claims."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from hapticgym.agents.config import ActionParams, WrapperParams, config_from_mapping
from hapticgym.agents.train import build_model, make_train_env
from hapticgym.agents.wrappers import AgentPolicy, CurriculumWrapper, Partition, wrap_env
from hapticgym.envs.spaces import action_to_commands
from hapticgym.envs.validation import ConfigError

KW = {"preset": "rossa_loadcell", "stiffness_range": [15.0, 50.0]}


class _Record(gym.Wrapper):
    def __init__(self, env):
        super().__init__(env)
        self.actions = []

    def step(self, action):
        self.actions.append(np.asarray(action, dtype=np.float32).copy())
        return self.env.step(action)


@pytest.mark.parametrize("wrappers", [
    {"action": {"mode": "brake_fraction", "motor": "residual"}, "action_repeat": 5,
     "history": 4},
    {"action": {"mode": "raw"}, "history": 3},
    {"action": {"mode": "brake_fraction", "measured_brake": True}, "action_repeat": 2},
    {"action": {"mode": "brake_fraction", "measured_brake": True, "brake_gate": "feasible"},
     "action_repeat": 2},
    {"action": {"mode": "brake_fraction", "motor": "residual", "brake_gate": "outward",
                "release_distance": 2e-3}, "action_repeat": 2},
    {"action": {"mode": "brake_fraction", "motor": "contact_residual"}, "action_repeat": 5,
     "history": 4},
    {"action": {"mode": "baseline_residual", "baseline": "loadcell_deltaF"}, "history": 2,
     "action_repeat": 3, "vibration_penalty": 0.01},
    {"action": {"mode": "baseline_residual", "residual_form": "relative"}, "history": 2,
     "action_repeat": 3, "vibration_penalty": 0.01},
    {"action": {"mode": "baseline_residual", "residual_form": "relative",
                "residual_brake_max": 1.0}, "history": 2, "action_repeat": 3},
])
def test_agent_policy_on_bare_env_matches_wrapped_env(wrappers, tmp_path):
    cfg = config_from_mapping({"algo": "ppo", "env": {"id": "hapticgym/HybridWall-v0",
                                                      "kwargs": KW},
                               "algo_kwargs": {"n_steps": 64, "batch_size": 32},
                               "policy_kwargs": {"log_std_init": 0.0},
                               "wrappers": wrappers}, "test")
    model = build_model(cfg, make_train_env(cfg, 0), tmp_path / "tb", 0)
    # wrapped: the SB3 model steps the training wrappers
    rec = _Record(gym.make(cfg.env.id, **KW))
    wenv = wrap_env(rec, cfg.wrappers)
    obs, _ = wenv.reset(seed=3)
    done = False
    while not done:
        a, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, _ = wenv.step(a)
        done = term or trunc
    # bare: AgentPolicy mirrors the wrappers tick by tick
    env = gym.make(cfg.env.id, **KW)
    u = env.unwrapped
    pol = AgentPolicy(model, cfg.wrappers, u.obs_fields, u.preset)
    obs, _ = env.reset(seed=3)
    acts, done = [], False
    while not done:
        a, _ = pol.predict(obs)
        acts.append(a)
        obs, _, term, trunc, _ = env.step(a)
        done = term or trunc
    assert len(acts) == len(rec.actions) > 500
    np.testing.assert_array_equal(np.array(acts), np.array(rec.actions))


def test_brake_fraction_partition():
    env = gym.make("hapticgym/HybridWall-v0")
    u = env.unwrapped
    fields, preset = u.obs_fields, u.preset
    obs = np.zeros(len(fields))
    obs[fields.index("tau_d")] = -0.06
    p = Partition(fields, preset, ActionParams(mode="brake_fraction"))
    for a0, f in ((-1.0, 0.0), (0.0, 0.5), (1.0, 1.0)):
        brake, motor = action_to_commands(*p(np.array([a0, 0.3]), obs), preset)
        assert brake == pytest.approx(f * 0.06, abs=1e-6)       # f |tau_d| to the brake
        assert motor == pytest.approx((1 - f) * -0.06, abs=1e-6)  # the rest to the motor
        assert brake >= 0.0
    p = Partition(fields, preset, ActionParams(mode="brake_fraction", motor="residual",
                                               residual_scale=0.2))
    _, motor = action_to_commands(*p(np.array([-1.0, 0.5]), obs), preset)
    assert motor == pytest.approx(-0.06 + 0.5 * 0.2 * preset.motor.max_output_torque, abs=1e-6)
    # contact_residual: the same residual while the object asks for a torque, none in free space
    p = Partition(fields, preset, ActionParams(mode="brake_fraction", motor="contact_residual",
                                               residual_scale=0.2))
    _, motor = action_to_commands(*p(np.array([-1.0, 0.5]), obs), preset)
    assert motor == pytest.approx(-0.06 + 0.5 * 0.2 * preset.motor.max_output_torque, abs=1e-6)
    free = np.zeros(len(fields))
    for a in (np.array([-1.0, 1.0]), np.array([1.0, -1.0]), np.array([0.3, 0.7])):
        brake, motor = action_to_commands(*p(a, free), preset)
        assert brake == pytest.approx(0.0, abs=1e-9) and motor == 0.0
    # the sensor-light env has no brake-torque sensor to compensate with
    light = gym.make("hapticgym/HybridWall-v0", sensors="light").unwrapped
    with pytest.raises(ConfigError, match="measured_brake"):
        Partition(light.obs_fields, light.preset, ActionParams(mode="brake_fraction",
                                                               measured_brake=True))


def test_brake_gate_passes_only_a_brake_that_can_render_tau_d():
    """Dills et al. §I.B: a brake can render tau_d only while its torque has tau_d's sign, or,
    at zero brake torque, while the user moves against tau_d (P = -tau_d omega > 0)."""
    env = gym.make("hapticgym/HybridWall-v0")
    u = env.unwrapped
    fields, preset = u.obs_fields, u.preset
    p = Partition(fields, preset, ActionParams(mode="brake_fraction", measured_brake=True,
                                               brake_gate="feasible"))
    a = np.array([0.0, 0.0])  # f = 0.5
    for brake_torque, omega, passed in ((-0.02, 0.0, True),   # holds against the press
                                        (0.02, 0.0, False),   # the brake resists the exit
                                        (0.0, 1.0, True),     # the user presses in: P > 0
                                        (0.0, -1.0, False),   # the wall pushes out: P < 0
                                        (0.0, 0.0, False)):   # at rest, no brake torque
        obs = np.zeros(len(fields))
        obs[fields.index("tau_d")] = -0.06
        obs[fields.index("brake_torque")] = brake_torque
        obs[fields.index("omega")] = omega
        brake, motor = action_to_commands(*p(a, obs), preset)
        assert brake == pytest.approx(0.03 if passed else 0.0, abs=1e-6), (brake_torque, omega)
        assert motor == pytest.approx(-0.06 - brake_torque, abs=1e-6)  # measured_brake
    light = gym.make("hapticgym/HybridWall-v0", sensors="light").unwrapped
    with pytest.raises(ConfigError, match="brake_gate feasible needs the brake_torque"):
        Partition(light.obs_fields, light.preset, ActionParams(mode="brake_fraction",
                                                               brake_gate="feasible"))
    with pytest.raises(ConfigError, match="apply to mode brake_fraction"):
        config_from_mapping({"algo": "ppo", "env": {"id": "hapticgym/HybridWall-v0"},
                             "wrappers": {"action": {"mode": "raw", "brake_gate": "feasible"}}},
                            "test")


def test_outward_gate_is_a_play_operator_on_the_depth():
    """The brake may hold while the handle last moved in; pulled out by more than the release
    distance it may not, until it has moved in by that distance again (here tau_d < 0, so
    the depth is theta)."""
    from hapticgym.agents.wrappers import OutwardGate

    g = OutwardGate(1, 1e-3)
    steps = [(0.0, -0.1, True),       # contact starts
             (0.5e-3, -0.1, True),    # deeper
             (0.0, -0.1, True),       # out by 0.5 mrad: within the distance
             (-0.6e-3, -0.1, False),  # out by 1.1 mrad from the deepest point
             (-0.2e-3, -0.1, False),  # in by 0.4 mrad
             (0.5e-3, -0.1, True),    # in by 1.1 mrad
             (0.5e-3, 0.0, True),     # no contact: open
             (-5e-3, 0.1, True),      # a new contact on the other side restarts the operator
             (-4.5e-3, 0.1, True),    # tau_d > 0: the depth is -theta, this is 0.5 mrad out
             (-3.9e-3, 0.1, False)]   # 1.1 mrad out
    for theta, tau_d, hold in steps:
        assert bool(g(np.array([theta]), np.array([tau_d]))[0]) is hold, (theta, tau_d)
    g.reset()
    assert bool(g(np.array([-3.9e-3]), np.array([0.1]))[0])  # a fresh contact after reset


def test_curriculum_widens_the_stiffness_range():
    from hapticgym.agents.config import CurriculumParams

    env = CurriculumWrapper(gym.make("hapticgym/HybridWall-v0", stiffness_range=[1.0, 100.0]),
                            CurriculumParams(steps=1000, start_fraction=0.0))
    ks = []
    for s in range(3):
        env.reset(seed=s)
        ks.append(env.unwrapped.episode_stiffness)
    assert ks == pytest.approx([1.0] * 3)  # start: the soft end only
    env.steps = 500
    assert env.current_range() == pytest.approx((1.0, 10.0))
    env.steps = 10_000
    assert env.current_range() == pytest.approx((1.0, 100.0))
    with pytest.raises(ConfigError, match="curriculum"):
        wrap_env(gym.make("hapticgym/HybridButton-v0"),
                 dataclasses.replace(WrapperParams(), curriculum=CurriculumParams(steps=10)))


def test_sensor_light_agent_reads_only_its_fields():
    dev = gym.make("hapticgym/HybridWall-v0").unwrapped
    light = gym.make("hapticgym/HybridWall-v0", sensors="light").unwrapped
    assert set(light.obs_fields) < set(dev.obs_fields)
    wp = WrapperParams()
    pol = AgentPolicy(None, wp, light.obs_fields, dev.preset, env_fields=dev.obs_fields)
    assert [dev.obs_fields[i] for i in pol.select] == list(light.obs_fields)
    with pytest.raises(ConfigError, match="does not measure"):
        AgentPolicy(None, wp, dev.obs_fields, dev.preset, env_fields=light.obs_fields)


def test_vibration_penalty_shapes_only_the_training_reward():
    from hapticgym.agents.wrappers import VibrationPenalty
    from hapticgym.envs.metrics import vibration_term

    base = gym.make("hapticgym/HybridWall-v0", sensor_noise=False, stiffness_range=[40.0, 40.0])
    shaped = VibrationPenalty(gym.make("hapticgym/HybridWall-v0", sensor_noise=False,
                                       stiffness_range=[40.0, 40.0]), 0.5)
    base.reset(seed=1)
    obs, _ = shaped.reset(seed=1)
    rated = base.unwrapped.preset.brake.rated_torque
    prev, total = 0.0, 0.0
    for k in range(400):
        a = np.array([-1.0, float(np.clip(obs[2] / 0.15, -1, 1))], dtype=np.float32)  # motor only
        _, r0, *_ = base.step(a)
        obs, r1, _, _, info = shaped.step(a)
        tau_r = info["tau_brake"] + info["tau_motor"]
        v = vibration_term(tau_r, prev, rated)
        prev = tau_r
        assert r1 == pytest.approx(r0 - 0.5 * v, abs=1e-12)
        total += v
    assert total > 0.0  # the motor-only wall at K = 40 N·m/rad does buzz


def test_zero_residual_is_the_baseline():
    from hapticgym.agents.wrappers import BaselineResidual
    from hapticgym.baselines import make_baseline

    env = gym.make("hapticgym/HybridWall-v0", stiffness_range=[40.0, 40.0])
    u = env.unwrapped
    res = BaselineResidual(u.obs_fields, u.preset, ActionParams(mode="baseline_residual",
                                                                residual_scale=0.3))
    ref = make_baseline("loadcell_deltaF", env)
    obs, _ = env.reset(seed=2)
    res.reset()
    ref.reset()
    for _ in range(600):
        a = res(np.zeros(2), obs)
        np.testing.assert_array_equal(a, ref.predict(obs)[0])
        obs, *_ = env.step(a)
    assert res(np.array([1.0, -1.0]), obs)[1] <= ref.predict(obs)[0][1]


def test_a_relative_residual_never_holds_a_brake_the_baseline_released():
    """residual_form relative rescales the baseline's commands: brake request x (1 + s a0),
    motor x clip(1 + s a1, 0, 1). A zero action is the baseline, and whatever the agent does,
    where the baseline's brake is off (its release) the env's brake is off too, and the motor is
    never stronger than the baseline's own command."""
    from hapticgym.agents.wrappers import BaselineResidual
    from hapticgym.baselines import make_baseline

    env = gym.make("hapticgym/HybridWall-v0", stiffness_range=[40.0, 40.0])
    u = env.unwrapped
    params = ActionParams(mode="baseline_residual", residual_scale=0.3, residual_form="relative")
    zero, res = (BaselineResidual(u.obs_fields, u.preset, params) for _ in range(2))
    ref = make_baseline("loadcell_deltaF", env)  # each keeps its own delta-F state
    rng = np.random.default_rng(4)
    obs, _ = env.reset(seed=5)
    for p in (zero, res, ref):
        p.reset()
    released = engaged = 0
    done = False
    while not done:
        b = ref.predict(obs)[0]
        np.testing.assert_array_equal(zero(np.zeros(2), obs), b)
        a = rng.uniform(-1.0, 1.0, 2)
        out = res(a, obs)
        u_base, u_out = 0.5 * (b[0] + 1.0), 0.5 * (out[0] + 1.0)
        assert u_out == pytest.approx(min(1.0, u_base * (1.0 + 0.3 * a[0])), abs=1e-6)
        assert out[1] == pytest.approx(b[1] * min(1.0, 1.0 + 0.3 * a[1]), abs=1e-6)
        assert out[1] * b[1] >= 0.0 and abs(out[1]) <= abs(b[1])  # never a stronger motor
        if b[0] == -1.0:
            assert out[0] == -1.0
            released += 1
        else:
            engaged += 1
        obs, _, term, trunc, _ = env.step(b)
        done = term or trunc
    assert released > 100 and engaged > 100  # the episode has both a hold and a release


def test_a_brake_max_of_one_only_weakens_the_baselines_brake():
    """residual_brake_max 1: the brake request is the baseline's times min(1 + s a0, 1), never
    more than the baseline's own request; below 1 the agent weakens it as before."""
    from hapticgym.agents.wrappers import residual_on_baseline

    rng = np.random.default_rng(7)
    base = rng.uniform(-1.0, 1.0, (500, 2))
    a = rng.uniform(-1.0, 1.0, (500, 2))
    out = residual_on_baseline(base, a, 0.3, "relative", 0.0, brake_max=1.0)
    u_base, u_out = 0.5 * (base[:, 0] + 1.0), 0.5 * (out[:, 0] + 1.0)
    assert np.all(u_out <= u_base + 1e-6)
    np.testing.assert_allclose(u_out, u_base * np.minimum(1.0 + 0.3 * a[:, 0], 1.0), atol=1e-6)
    free = residual_on_baseline(base, a, 0.3, "relative", 0.0)  # no bound: up to 1.3x
    assert np.any(0.5 * (free[:, 0] + 1.0) > u_base + 0.01)
    # the bound has a meaning only for the relative form: elsewhere it is refused, not ignored
    with pytest.raises(ConfigError, match="residual_brake_max applies to mode baseline_residual"):
        config_from_mapping({"algo": "ppo", "env": {"id": "hapticgym/HybridWall-v0"},
                             "wrappers": {"action": {"mode": "baseline_residual",
                                                     "residual_brake_max": 1.0}}}, "test")
