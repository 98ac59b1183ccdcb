"""The cam–forearm device of Ge et al.: geometry, compliant contact, envs.

Paper numbers (Ge et al. §2.2.2, §3): no force before 38°; 11.57 / 11.86 N at 59.4° / 60.1°;
32.37 N at 90.7°. Our geometry (tangent-blend scale, envs/device/cam.py) reproduces the first
contact and the *shape* of the curve but renders ~30 % less force than the paper; that is a
finding (the paper's 32.37 N = sqrt(1+μ²)·11.2·(13.8 − 11) takes the lobe tip at q = 13.8 mm over
an 11 mm base circle, which this parabola cannot join), checked here by the invariants that
produce it, not hidden.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import hapticgym.envs  # noqa: F401
import numpy as np
import pytest
from hapticgym.envs.cam_forearm import CamForearmEnv, CamForearmHybridEnv
from hapticgym.envs.device.cam import CamForearm, CamParams, load_cam_params, long_end_force
from hapticgym.envs.validation import ConfigError
from sb3_checks import learn_and_check

MU = 0.25
SQ = math.sqrt(1.0 + MU * MU)


@pytest.fixture(scope="module")
def cam():
    return CamForearm(load_cam_params())


@pytest.fixture(scope="module")
def curve(cam):
    deg = np.round(np.arange(0.0, 150.0 + 1e-9, 0.1), 1)
    return deg, cam.force_curve(np.radians(deg))


def test_tissue_stiffness_is_E_A_over_L():
    p = load_cam_params()
    assert p.stiffness == pytest.approx(0.12e6 * 100e-6 / 1.1e-3, rel=1e-12)  # 10.909 N/mm
    # the paper prints 11.2 N/mm (Ge et al. eq. 3): the override reproduces it
    assert CamParams(stiffness_override=11.2e3).stiffness == 11.2e3


def test_geometry_tangent_blend_scale_and_convex_lobe(cam):
    p = cam.p
    r_min = math.sqrt(4 * 3.3 * 13.8 - 4 * 3.3 ** 2)  # closest point of eq. 1's parabola
    assert p.scale == pytest.approx(11.0 / r_min, rel=1e-12)
    assert cam.tip_mm == pytest.approx(13.8 * p.scale, rel=1e-12)
    verts = cam.short_lobe.get_vertices()
    assert len(verts) == p.arc_points  # pymunk kept every arc vertex: the lobe is convex
    radii = np.array([math.hypot(v.x, v.y) for v in verts])
    assert radii.min() >= 11.0 * (1 - 1e-9)  # the lobe never cuts into the base circle
    assert radii.max() == pytest.approx(cam.tip_mm, rel=1e-9)


def test_no_force_before_first_contact_at_38_deg(cam, curve):
    deg, f = curve
    assert np.all(f[deg < 38.0] == 0.0)
    assert f[deg == 38.2][0] > 0.0
    onset = deg[np.nonzero(f > 0)[0][0]]
    assert abs(onset - 38.0) <= 0.1  # Ge et al.: first contact at 38°


def test_peak_is_the_tip_penetration(cam, curve):
    deg, f = curve
    i = int(np.argmax(f))
    expect = SQ * cam.k * (cam.tip_mm - 11.0)  # eq. 2-4 at the lobe tip
    assert f[i] == pytest.approx(expect, rel=5e-3)
    assert deg[i] == pytest.approx(math.degrees(cam.peak_angle), abs=0.2)


def test_curve_is_smooth_and_monotone_up_to_the_peak(cam, curve):
    deg, f = curve
    a, b = np.searchsorted(deg, 38.0), int(np.argmax(f))
    seg = f[a:b + 1]
    assert np.all(np.diff(seg) >= -1e-9)  # pressing deeper never lowers the force
    # no contact-solver spikes: |second difference| on a 0.1° grid stays at the level of the
    # curvature of a smooth curve (F'' ~ 100 N/rad² gives ~3e-4 N); a rigid impulse or a facet
    # switch would show up as a jump orders of magnitude larger
    assert np.max(np.abs(np.diff(f, 2))) < 5e-3


def test_pymunk_penetration_matches_exact_geometry(cam):
    """The pymunk query (polygons) against an independent dense computation of the deepest
    point of the analytic parabola inside the analytic ellipse."""
    p = cam.p
    s = p.scale
    a_mm, b_mm = p.ellipse_a * s, p.ellipse_b * s
    cy = cam.forearm_center[1]
    xm = math.sqrt(4 * p.parabola_p * (p.parabola_q - 2 * p.parabola_p))
    x = np.linspace(-xm, xm, 4001)
    body_pts = np.stack([x * s, (x * x / (4 * p.parabola_p) - p.parabola_q) * s], axis=1)
    u = np.linspace(0, 2 * math.pi, 40000, endpoint=False)
    ell = np.stack([a_mm * np.cos(u), cy + b_mm * np.sin(u)], axis=1)
    for deg in (45.0, 60.0, 75.0, 93.0):
        beta = math.radians(deg) + cam.offset
        c, sn = math.cos(beta), math.sin(beta)
        pts = body_pts @ np.array([[c, sn], [-sn, c]])
        inside = pts[(pts[:, 0] / a_mm) ** 2 + ((pts[:, 1] - cy) / b_mm) ** 2 < 1.0]
        d2 = ((inside[:, None, :] - ell[None, ::4, :]) ** 2).sum(-1).min(axis=1)
        exact = math.sqrt(d2.max())
        assert cam.depth(math.radians(deg)) == pytest.approx(exact, abs=0.01), deg


def test_frictionless_contact_conserves_energy_and_torque_is_smooth():
    """With μ = 0 the tissue is a conservative spring: a cam spun through the contact by pymunk
    with only the contact torque keeps ½Jω² + ½kδ² (the torque is consistent with the force),
    and the torque along the angle has no facet steps."""
    cam = CamForearm(CamParams(friction=0.0))
    body = cam.body
    cam.set_angle(math.radians(36.0))
    body.angular_velocity = 4.0  # rad/s: ½Jω² = 3.2 mJ, enough for δ ≈ 0.77 mm
    J, h = body.moment, 2e-4

    def energy():
        d = cam.query()[0]
        return 0.5 * J * body.angular_velocity ** 2 + 0.5 * cam.k * d * d * 1e-3

    e0, e_min, e_max, d_max = energy(), math.inf, -math.inf, 0.0
    for _ in range(4000):
        a = body.angle - cam.offset
        body.torque = cam.contact(a, body.angular_velocity, 1e-3)[0]
        cam.space.step(h)
        e = energy()
        e_min, e_max = min(e_min, e), max(e_max, e)
        d_max = max(d_max, cam.query()[0])
    assert d_max > 0.5  # mm: the cam really went into the tissue (and came back out)
    assert body.angular_velocity < 0
    assert (e_max - e_min) / e0 < 0.01
    deg = np.arange(40.0, 140.0, 0.02)
    tau = []
    for d in deg:
        cam.set_angle(math.radians(d))
        tau.append(cam.contact(math.radians(d), 0.0, 1e-3)[0])
    tau = np.array(tau)
    assert np.max(np.abs(np.diff(tau))) < 0.01 * np.max(np.abs(tau))


def test_reaction_torque_loads_the_motor():
    """Constant voltage into the arm, frictionless: the cam settles where the tissue's reaction
    torque balances the motor's stall torque Cm·N·η·V/R (Ge et al. eq. 6-7)."""
    env = CamForearmEnv(cam={"friction": 0.0}, duration=1.5)
    env.reset(seed=0)
    m = env.preset.motor
    volts = 0.8
    done = False
    while not done:
        _, _, term, trunc, info = env.step(np.array([volts / m.max_voltage], dtype=np.float32))
        done = term or trunc
    dev = env.device
    stall = m.torque_constant * m.ratio * m.efficiency * volts / m.resistance
    assert abs(dev.omega) < 1e-3
    assert 38.0 < math.degrees(dev.alpha) < math.degrees(dev.geom.peak_angle)
    assert -dev.tau_contact == pytest.approx(stall, rel=0.02)
    assert info["force"] > 1.0


def test_friction_dissipates_and_gives_eq4_magnitude():
    """Sliding into the arm, |F| = sqrt(1+μ²) F_N (eq. 4), and friction opposes the rotation."""
    cam = CamForearm(load_cam_params())
    a = math.radians(70.0)
    cam.set_angle(a)
    t_slide, fn, fx, fy, _ = cam.contact(a, 1.0, 1e-3)       # 1 rad/s ≫ regularisation
    t_free = CamForearm(CamParams(friction=0.0))
    t_free.set_angle(a)
    t0 = t_free.contact(a, 1.0, 1e-3)[0]
    assert math.hypot(fx, fy) == pytest.approx(SQ * fn, rel=1e-6)
    assert t_slide < t0  # extra torque against the positive rotation


def test_long_end_force_eq5():
    p = load_cam_params().long_end
    assert long_end_force(1.0, p) == pytest.approx(0.39 * 20 * 0.8 / (0.028 * 20), rel=1e-12)


def test_paper_curve_shape_and_hull_variant_peak(curve):
    """Shape: the paper's forces at 59.4° and 60.1° relative to the one at 90.7° are matched
    within 15 % (stated tolerance). Magnitude: with the paper's own reading of the geometry
    (scale 1 mm/unit, lobe tip 13.8 mm over an 11 mm base circle, flanks closing the lobe) the
    peak is the paper's 32.37 N within 3 % (k = E·A/L = 10.9 N/mm instead of the printed 11.2)."""
    deg, f = curve
    f90 = np.interp(90.7, deg, f)
    for d, paper in ((59.4, 11.57), (60.1, 11.86)):
        assert np.interp(d, deg, f) / f90 == pytest.approx(paper / 32.37, rel=0.15)
    hull = CamForearm(CamParams(scale_mm=1.0))
    peak = hull.static_force(hull.peak_angle)
    assert peak == pytest.approx(32.37, rel=0.03)
    assert hull.static_force(math.radians(37.9)) == 0.0


@pytest.mark.parametrize("env_id", ["hapticgym/CamForearm-v0", "hapticgym/CamForearmHybrid-v0"])
def test_checkers_pass_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def test_episode_schedule_reward_and_determinism():
    env = CamForearmEnv()
    obs, _ = env.reset(seed=3)
    sched = env.schedule
    assert len(sched) == 3
    for c in sched:
        assert 0.0 < c.target <= env.force_range[1] + 1e-9
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (400, 1)).astype(np.float32)
    trace = []
    for a in acts:
        obs, r, _, _, info = env.step(a)
        assert r == pytest.approx(-sum(info["terms"].values()), rel=1e-12)
        assert env.observation_space.contains(obs)
        trace.append((r, info["force"]))
    env2 = CamForearmEnv()
    env2.reset(seed=3)
    trace2 = [(r, i["force"]) for _, r, _, _, i in (env2.step(a) for a in acts)]
    assert trace == trace2


def test_same_seed_same_episode_across_processes():
    import subprocess
    import sys

    code = ("import numpy as np, gymnasium as gym, hapticgym.envs\n"
            "e = gym.make('hapticgym/CamForearmHybrid-v0'); e.reset(seed=11)\n"
            "r = np.random.default_rng(1).uniform(-1, 1, (600, 2)).astype(np.float32)\n"
            "r[:, 0] = -0.9 + 0.1 * r[:, 0]; r[:, 1] = 0.35 + 0.3 * r[:, 1]\n"  # light brake, press
            "print(repr(sum(e.step(a)[4]['force'] for a in r)))\n")
    outs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True).stdout for _ in range(2)}
    assert len(outs) == 1 and float(outs.pop()) > 0.0


def test_termination_on_runaway_with_reason():
    env = CamForearmEnv(contact=False, duration=5.0)
    env.reset(seed=0)
    for _ in range(5000):
        _, _, term, trunc, info = env.step(np.array([1.0], dtype=np.float32))
        assert term == (info["termination_reason"] is not None)
        if term or trunc:
            break
    assert term and "max_angle" in info["termination_reason"]  # free cam spun past 6.3 rad


def test_target_force_follows_the_schedule():
    env = CamForearmEnv(schedule=[{"side": "front", "intensity": 1.0, "start": 0.1, "hold": 0.2}])
    env.reset(seed=0)
    fmax = env.peak_force * env.scenario.front_fraction
    assert env.target_force(0.05) == 0.0
    assert env.target_force(0.2) == pytest.approx(fmax)
    inner = CamForearmEnv(schedule=[{"side": "inner", "intensity": 0.5, "start": 0.0,
                                     "hold": 0.2}])
    inner.reset(seed=0)
    assert inner.target_force(0.1) == pytest.approx(0.5 * 11.57 / 32.37 * fmax)


def test_hybrid_brake_holds_a_press_with_the_motor_off():
    """The brake variant: press to ~60°, then full brake and zero voltage — the cam stays and
    the force is kept while the motor draws no power."""
    env = CamForearmHybridEnv(duration=2.0)
    env.reset(seed=0)
    v_hold = 0.8 / env.preset.motor.max_voltage
    for _ in range(800):
        _, _, _, _, info = env.step(np.array([-1.0, v_hold], dtype=np.float32))
    a0, f0 = info["alpha"], info["force"]
    assert f0 > 3.0
    e0 = env.device.motor_electrical
    for _ in range(500):
        _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert abs(info["alpha"] - a0) < math.radians(0.5)
    assert info["force"] == pytest.approx(f0, rel=0.03)
    assert abs(env.device.motor_electrical - e0) < 1e-3  # J


@pytest.mark.parametrize("kwargs, match", [
    ({"cam": {"bogus": 1}}, "unknown key 'bogus'"),
    ({"cam": {"scale_mm": 0.5}}, "scale_mm"),
    ({"scenario": {"sides": ["back"]}}, "unknown side 'back'"),
    ({"schedule": [{"side": "front", "start": -1}]}, "start"),
    ({"load_torque": -1.0}, "load_torque"),
    ({"preset": "rossa_loadcell"}, "motor.drive"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_kwargs_raise_one_line_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match) as exc:
        CamForearmEnv(**kwargs)
    assert "\n" not in str(exc.value)


def test_render_frames_show_the_press():
    env = CamForearmEnv(render_mode="rgb_array",
                        schedule=[{"side": "front", "intensity": 1.0, "start": 0.0, "hold": 1.0}])
    env.reset(seed=0)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3
    for _ in range(600):
        env.step(np.array([0.4], dtype=np.float32))
    f1 = env.render()
    assert f1.shape == f0.shape and np.any(f1 != f0)  # the cam turned, the force bar grew
    assert CamForearmEnv().render() is None


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["hapticgym/CamForearm-v0", "hapticgym/CamForearmHybrid-v0"])
def test_sb3_ppo_trains_on_the_cam_envs(env_id):
    """Two PPO updates: finite, moving weights and valid actions (sb3_checks)."""
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make(env_id), n_steps=256, batch_size=64, n_epochs=1,
                seed=0, device="cpu")
    learn_and_check(model, env_id, 512)


def test_cam_curve_cli_writes_outputs(tmp_path):
    from hapticgym.agents.cli import main

    assert main(["cam-curve", "--out", str(tmp_path), "--duration", "1.0"]) == 0
    for name in ("force_angle.csv", "force_angle.png", "step_response.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert main(["cam-curve", "--out", str(tmp_path / "x"), "--step", "5"]) == 2
    assert not (tmp_path / "x").exists()


# ---------------------------------------------------------------- contact table vs live queries
@pytest.mark.parametrize("params", [load_cam_params(), CamParams(scale_mm=1.0)],
                         ids=["tangent_blend", "hull"])
def test_contact_table_matches_live_pymunk_queries(params):
    """The tabulated contact (what the envs step) against live pymunk queries (``contact_live``,
    the definition) at 2000 random angles across the contact window and 0.1 rad beyond it.
    Stated tolerances: depth 2e-3 mm (0.1 % of the ~2-3 mm peak penetration; the kink-free
    tangent-blend profile stays under 1e-4 mm, the hull's flank-arc kink sets the bound); torque
    at rest and sliding 3e-4 N·m (0.5 % of the peak contact torque); friction lever 0.03 mm
    (0.3 % of the ~11 mm radius); force on the arm: magnitude 0.02 N, direction within one facet
    of the forearm polygon (the live normal is a facet normal, the table's is interpolated)."""
    cam = CamForearm(params)
    assert cam.table is not None and not cam.space.shapes  # the stepped space has no shapes
    lo, hi = cam.window
    rng = np.random.default_rng(7)
    facet = math.pi / params.ellipse_points * params.ellipse_a / params.ellipse_b  # [rad]

    def evaluate(contact, a):
        tau0, fn, fx, fy, d = contact(a, 0.0, 1e-3)
        tau_slide = contact(a, 100.0, 1e-3)[0]  # tanh -> 1: torque - μ F_N lever
        lever = (tau0 - tau_slide) * 1e3 / (MU * fn) if fn > 0 else math.nan
        return tau0, tau_slide, fn, fx, fy, d, lever

    n_contact = 0
    for a in rng.uniform(lo - 0.1, hi + 0.1, 2000):
        t_tab, s_tab, fn_tab, fx_tab, fy_tab, d_tab, lev_tab = evaluate(cam.contact, a)
        t_live, s_live, fn_live, fx_live, fy_live, d_live, lev_live = evaluate(
            cam.contact_live, a)
        assert abs(d_tab - d_live) <= 2e-3, a
        assert abs(fn_tab - fn_live) <= cam.k * 2e-3, a
        assert abs(t_tab - t_live) <= 3e-4, a
        assert abs(s_tab - s_live) <= 3e-4, a
        f_tab, f_live = math.hypot(fx_tab, fy_tab), math.hypot(fx_live, fy_live)
        assert abs(f_tab - f_live) <= 0.02, a
        if fn_tab > 0 and fn_live > 0:
            n_contact += 1
            assert abs(lev_tab - lev_live) <= 0.03, a
            if f_live > 0.5:  # N: below, the deepest feature may be a lobe vertex's
                ang = math.atan2(fx_tab * fy_live - fy_tab * fx_live,
                                 fx_tab * fx_live + fy_tab * fy_live)
                assert abs(ang) <= facet, a
    assert n_contact > 1000  # most samples are in contact: the comparison is not vacuous


@pytest.mark.parametrize("cls", [CamForearmEnv, CamForearmHybridEnv])
def test_episode_on_the_contact_table_matches_live_queries(cls):
    """A full open-loop episode pressing into the arm and back (and braking, hybrid), stepped
    on the table and on live pymunk queries (``CamDevice(contact_table=False)``). Stated
    tolerances: true angle 2e-5 rad; measured angle within one encoder count and velocity
    estimate within what one count does through the 50 Hz filter (0.41 rad/s); motor current
    1e-4 A; force 5e-3 N (0.03 % of the ~18 N peak); contact torque 2e-4 N·m; reward 5e-3 per
    step and 1e-5 of the return."""
    from hapticgym.envs.device.cam import CamDevice

    def run(table: bool):
        env = cls(schedule=[{"side": "front", "intensity": 0.8, "start": 0.2, "hold": 0.6}],
                  duration=2.0)
        if not table:
            env.device = CamDevice(env.preset, env.cam_params, brake=env.with_brake,
                                   contact_table=False)
        env.reset(seed=0)
        rows = []
        for k in range(2000):
            t = k * env.dt
            v = 0.3 + 0.25 * math.sin(2.0 * math.pi * t / 0.7)
            a = [-0.6 + 0.4 * math.sin(2.0 * math.pi * t / 0.5), v] if env.with_brake else [v]
            obs, r, term, trunc, info = env.step(np.array(a, dtype=np.float32))
            rows.append([*obs, r, info["force"], info["alpha"], info["tau_contact"]])
            assert not term
        return np.array(rows), env

    tab, env = run(True)
    live, _ = run(False)
    f = {name: i for i, name in enumerate(env.obs_fields)}
    n = len(env.obs_fields)
    assert live[:, n + 1].max() > 10.0  # N: the cam really pressed into the arm
    d = np.abs(tab - live).max(axis=0)
    quantum = 2.0 * math.pi / env.preset.sensors.counts_per_rev
    assert d[f["theta"]] <= quantum + 1e-6  # (float32 observation)
    assert d[f["omega"]] <= 0.5
    assert d[f["motor_current"]] <= 1e-4
    assert d[n] <= 5e-3 and d[n + 1] <= 5e-3 and d[n + 2] <= 2e-5 and d[n + 3] <= 2e-4
    assert tab[:, n].sum() == pytest.approx(live[:, n].sum(), rel=1e-5)


def test_contact_table_torque_is_the_derivative_of_its_energy():
    """No energy from the table: with μ = 0 the work of the tabulated contact torque over any
    angle interval equals the drop of the penalty energy ½ k δ² between its ends (within 1e-9 J
    of ~2e-2 J; the trapezoid rule on a 25 µrad grid). The live path pairs a pointwise depth with
    a central-difference slope and misses this identity by ~1e-7 J."""
    cam = CamForearm(CamParams(friction=0.0))
    lo, hi = cam.window
    rng = np.random.default_rng(3)
    largest = 0.0
    for _ in range(3):
        a, b = np.sort(rng.uniform(lo, hi, 2))
        x = np.linspace(a, b, int((b - a) / 2.5e-5) + 1)
        tau = np.array([cam.contact(float(v), 0.0, 1e-3)[0] for v in x])
        work = float(np.sum(0.5 * (tau[1:] + tau[:-1]) * np.diff(x)))  # [J]
        da, db = cam.contact(float(a), 0.0, 1e-3)[4], cam.contact(float(b), 0.0, 1e-3)[4]
        assert work == pytest.approx(0.5 * cam.k * (da * da - db * db) * 1e-3, abs=1e-9)
        largest = max(largest, abs(work))
    assert largest > 1e-3  # J: the intervals cross the contact


@pytest.mark.parametrize("substeps", [1, 4])
def test_cam_device_bounce_keeps_its_energy_at_any_substep_count(substeps):
    """CamDevice's Verlet substeps: a frictionless cam (μ = 0, no viscous damping, the motor's
    circuit open: R = 100 MΩ) thrown into the tissue comes back out with its energy
    ½Jω² + ½kδ² kept within 0.1 % (measured 1e-4 at one substep; the substep-start torques of explicit Euler gained 1.2 % at
    h = 0.25 ms, scaling with h)."""
    import dataclasses

    from hapticgym.envs.device.cam import CamDevice
    from hapticgym.envs.presets import load_preset

    p = load_preset("ge_cam")
    p = dataclasses.replace(p, substeps=substeps,
                            mechanics=dataclasses.replace(p.mechanics, effects=()),
                            motor=dataclasses.replace(p.motor, resistance=1e8))
    dev = CamDevice(p, dataclasses.replace(load_cam_params(), friction=0.0))
    dev.reset(math.radians(36.0), np.random.default_rng(0))
    dev.geom.body.angular_velocity = 4.0
    J, k = dev.geom.body.moment, dev.geom.k

    def energy():
        return 0.5 * J * dev.omega ** 2 + 0.5 * k * dev.depth ** 2 * 1e-3

    e0, energies, d_max = energy(), [], 0.0
    for _ in range(800):
        dev.tick(0.0, 0.0)
        energies.append(energy())
        d_max = max(d_max, dev.depth)
    assert d_max > 0.5 and dev.omega < 0  # into the tissue and back out
    assert max(abs(e - e0) for e in energies) / e0 < 1e-3
