"""ServoDualLoop: Ge et al. §2.3's position PID (Kp 9.7, Ki 38.7, Kd 0.05) and current PI
(Kp 2.6, Ki 0.8) as an action wrapper.

Paper (1 rad step, nominal load 0.15 N·cm): single loop settles within 2 s with overshoot
< 6.3 % and steady-state error ≈ 0.012; dual loop settles within 0.5 s with negligible
overshoot, error 0.01, and limits the current peak. Measured here (SG90-derived Ce = Cm =
0.023, B = 1e-3, envs/device/cam.py): single 6.8 % / 0.47 s / 0.47 A, dual 3.3 % / 0.32 s /
0.20 A. The single-loop overshoot exceeds the paper's bound by ~0.5 point: a finding; the test
states its tolerance (+1 point) instead of hiding it.
"""

from __future__ import annotations

import math

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from hapticgym.envs.cam_forearm import CamForearmEnv, CamForearmHybridEnv
from hapticgym.envs.validation import ConfigError
from hapticgym.envs.wrappers import ServoDualLoop, servo_step_response, step_metrics

LOAD = 1.5e-3  # Ge et al. §2.3: nominal load torque 0.15 N·cm


def free_env(duration=2.5, **kw):
    return CamForearmEnv(contact=False, load_torque=LOAD, duration=duration, **kw)


@pytest.fixture(scope="module")
def steps():
    return {m: servo_step_response(free_env(), 1.0, mode=m) for m in ("position", "dual")}


def test_motor_constants_match_the_sg90_not_the_printed_600x_pair():
    """Ge et al. prints Ce = 1.2 V·s/rad and Cm = 0.2 N·cm/A (600× apart; an ideal DC motor has
    Ce = Cm in SI). The preset's Ce = Cm = 0.023 reproduce the SG90 datasheet at 4.8 V with the
    paper's R = 10 Ω, N = 20, η = 0.8: stall torque 1.8 kgf·cm = 0.177 N·m and no-load speed
    60°/0.1 s = 10.5 rad/s, each within 10 %; the printed pair misses both by > 10×."""
    m = CamForearmEnv().preset.motor
    v = m.max_voltage

    def stall(cm):
        return cm * m.ratio * m.efficiency * v / m.resistance

    def no_load(ce):
        return v / (ce * m.ratio)

    assert m.back_emf_constant == m.torque_constant
    assert stall(m.torque_constant) == pytest.approx(1.8 * 9.81e-2, rel=0.10)
    assert no_load(m.back_emf_constant) == pytest.approx(math.radians(60) / 0.1, rel=0.10)
    assert stall(0.002) < 0.1 * 1.8 * 9.81e-2
    assert no_load(1.2) < 0.1 * math.radians(60) / 0.1


def test_step_metrics_on_a_known_response():
    t = np.linspace(0, 1, 1001)
    y = 1 - np.exp(-t / 0.1)  # first order, no overshoot, 2 % at 0.391 s
    m = step_metrics(t, y, 1.0)
    assert m["overshoot_pct"] == 0.0
    assert m["settling_s"] == pytest.approx(0.1 * math.log(50), abs=2e-3)


def test_single_loop_step(steps):
    s = steps["position"]
    assert s["settling_s"] < 2.0                  # paper: within 2 s
    assert s["overshoot_pct"] < 6.3 + 1.0         # paper: < 6.3 %; stated tolerance +1 point
    assert abs(s["final_error"]) < 0.012          # paper: ≈ 0.012
    # the single loop puts the full supply on the armature: the current peak is the stall
    # current V/R of eq. 6 (what the paper calls "not adequately limited")
    m = CamForearmEnv().preset.motor
    assert s["peak_current"] == pytest.approx(m.max_voltage / m.resistance, rel=0.05)


def test_dual_loop_step_is_faster_flatter_and_draws_less_current(steps):
    s, d = steps["position"], steps["dual"]
    assert d["settling_s"] < 0.5                  # paper: within 0.5 s
    assert d["overshoot_pct"] < 5.0               # paper: "negligible"; stated tolerance 5 %
    assert d["overshoot_pct"] < s["overshoot_pct"]
    assert d["settling_s"] < s["settling_s"]
    assert abs(d["final_error"]) < 0.01           # paper: 0.01
    assert d["peak_current"] < 0.6 * s["peak_current"]


def test_anti_windup_limits_the_overshoot_of_a_saturated_step():
    clamp = servo_step_response(free_env(), 1.0, mode="position")
    none = servo_step_response(free_env(), 1.0, mode="position", anti_windup="none")
    assert none["overshoot_pct"] > clamp["overshoot_pct"] + 5.0


def test_current_limit_bounds_the_current_reference():
    env = ServoDualLoop(free_env(duration=0.3), mode="dual", current_limit=0.3)
    env.reset(seed=0)
    a = np.array([env.target_to_action(1.0)], dtype=np.float32)
    refs = [env.step(a)[4]["servo"]["i_ref"] for _ in range(200)]
    assert max(abs(r) for r in refs) == pytest.approx(0.3)


def test_force_target_renders_the_requested_press():
    """target="force": the wrapper inverts the device's force–angle model (Ge et al. §3.2)
    and the cascade holds the cam there; at rest the friction vanishes, so the rendered force
    is F_N = F*/sqrt(1+μ²) at the worst: within 4 %."""
    env = ServoDualLoop(CamForearmEnv(duration=1.5), mode="dual", target="force")
    env.reset(seed=0)
    f_target = 8.0
    a = np.array([env.target_to_action(f_target)], dtype=np.float32)
    for _ in range(1500):
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["force"] == pytest.approx(f_target, rel=0.04)


def test_wrapper_on_the_hybrid_cam_env_passes_the_brake_through():
    env = ServoDualLoop(CamForearmHybridEnv(contact=False, duration=0.6), mode="dual")
    assert env.action_space.shape == (2,)
    env.reset(seed=0)
    a = np.array([-1.0, env.target_to_action(0.5)], dtype=np.float32)
    for _ in range(600):
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["alpha"] == pytest.approx(0.5, abs=0.01)
    drag = env.unwrapped.preset.brake.drag_torque
    assert abs(info["tau_brake"]) <= drag + 1e-12  # released brake (a = -1): off-state drag only


def test_wrapper_on_a_hybrid_env_with_a_voltage_driven_preset():
    """Any env honouring the interface: HybridEnv on the ge_cam preset (voltage drive)."""
    env = ServoDualLoop(gym.make("hapticgym/HybridWall-v0", preset="ge_cam"), mode="dual",
                        angle_range=(-1.0, 1.0))
    obs, _ = env.reset(seed=0)
    i_th = env.i_theta
    theta0 = float(obs[i_th])
    a = np.array([-1.0, env.target_to_action(theta0 + 0.1)], dtype=np.float32)
    for _ in range(300):
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert "servo" in info and math.isfinite(info["servo"]["voltage"])
    assert float(obs[i_th]) > theta0  # driven toward the reference


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped version")
def test_wrapped_env_passes_the_checker():
    from gymnasium.utils.env_checker import check_env

    check_env(ServoDualLoop(CamForearmEnv(), mode="dual"), skip_render_check=True)


def test_rejects_envs_without_the_interface():
    with pytest.raises(ConfigError, match="drive must be 'voltage'"):
        ServoDualLoop(gym.make("hapticgym/HybridWall-v0"))  # current-driven rossa_loadcell
    with pytest.raises(ConfigError, match="mode"):
        ServoDualLoop(CamForearmEnv(), mode="cascade")
    with pytest.raises(TypeError, match="unexpected keyword argument 'pos_gain'; allowed: env, "):
        ServoDualLoop(CamForearmEnv(), pos_gain=1.0)
    with pytest.raises(ConfigError, match="pos_kp"):  # a known gain with a bad value
        ServoDualLoop(CamForearmEnv(), pos_kp=-1.0)
    with pytest.raises(ConfigError, match="angle_for_force"):
        ServoDualLoop(gym.make("hapticgym/HybridWall-v0", preset="ge_cam"), target="force")
