"""Episode metrics (docs/design.md, metrics) on hand-made signals, and the evaluation protocol end to end."""

import math

import numpy as np
import pytest
from hapticgym.agents.cli import main
from hapticgym.baselines import make_baseline
from hapticgym.envs import metrics as M
from hapticgym.envs.evaluation import evaluate, make_env, summarize
from hapticgym.envs.presets import load_preset

DT = 1e-3


def test_rendering_error_is_normalized_rms_over_contact():
    td = np.r_[np.zeros(50), -np.ones(100), np.zeros(50)]
    assert M.rendering_error(td, td) == 0.0
    assert M.rendering_error(np.zeros_like(td), td) == pytest.approx(1.0)
    # a 10 % error during contact only; free-space samples do not count
    tr = td * 1.1 + np.r_[np.ones(50), np.zeros(150)]
    assert M.rendering_error(tr, td) == pytest.approx(0.1)


def test_stiction_impulse_and_peak():
    n = 300
    td = -np.ones(n) * 0.05
    tb = np.zeros(n)
    tb[100:200] = 0.02           # brake pushes into the wall: opposes tau_d < 0
    tb[200:250] = -0.04          # brake with tau_d: not stiction
    imp, peak = M.stiction(tb, td, DT)
    assert imp == pytest.approx(0.02 * 0.1) and peak == pytest.approx(0.02)
    assert M.stiction(tb, np.zeros(n), DT) == (0.0, 0.0)  # no contact, no stiction


def test_release_delay_from_force_drop_to_motion_out():
    t = np.arange(2000) * DT
    surface, depth = 0.1, 0.05
    th = np.full_like(t, surface + depth)
    th[:100] = surface - 0.01
    k = 1.0
    td = np.where(th > surface, -k * (th - surface), 0.0)
    fu = np.where(t < 1.0, 0.06, 0.06 - (t - 1.0) * 0.5)   # |tau_d| = 0.05: drops below at 1.02
    move = t >= 1.3                                       # handle released at 1.3 s
    th[move] = surface + depth - (t[move] - 1.3) * 0.5
    td = np.where(th > surface, -k * (th - surface), 0.0)
    rel = t >= 0.9
    d = M.release_delay(t, th, td, fu, rel)
    # wants out at 1.02 s; moved out by 2 % of depth (1 mm) at 1.3 + 0.002 s
    assert d == pytest.approx(1.302 - 1.02, abs=2 * DT)
    assert math.isnan(M.release_delay(t, np.full_like(t, surface + depth),
                                      np.full_like(t, -0.05), fu, rel))  # stuck


def test_release_after_a_fast_hit_is_not_stuck():
    """A handle that hits the wall fast (its first contact sample lies deeper than where it
    then rests) and is pulled out is released, not stuck: the way out is the way the wall
    pushes, the depth is measured from the surface."""
    t = np.arange(2000) * DT
    surface, depth, k = 0.1, 0.0015, 60.0
    th = np.full_like(t, surface + depth)
    th[:100] = surface - 0.01
    th[100:110] = surface + 0.0025  # the hit overshoots, then settles at the hold depth
    out = t >= 1.2
    th[out] = np.maximum(surface + depth - (t[out] - 1.2) * 0.05, surface - 0.01)
    td = np.where(th > surface, -k * (th - surface), 0.0)
    fu = np.where(t < 1.0, 0.09, 0.0)
    rel = t >= 1.0
    # wants out at 1.0 s; out by 2 % of the 1.5 mrad depth (30 urad at 0.05 rad/s) at 1.2006 s
    for s in (surface, None):
        assert M.release_delay(t, th, td, fu, rel, s) == pytest.approx(0.2006, abs=2 * DT)


def test_release_of_a_wall_rendered_too_stiff_is_not_stuck():
    """A device that renders more than tau_d (here twice it) balances the user's force with its
    own: the user's force never drops below abs(tau_d) while the handle is in the wall, and the
    handle follows the hand out as the force falls. Its release delay is 0, not stuck; a handle
    the wall holds (in contact to the end) is still stuck."""
    t = np.arange(2000) * DT
    surface, k = 0.1, 20.0
    fu = np.where(t < 1.0, 0.06, np.maximum(0.06 - (t - 1.0) * 0.3, -0.01))
    th = np.where(t < 0.1, surface - 0.01, surface + np.maximum(fu, 0.0) / (2 * k))
    th[fu <= 0.0] = surface - 0.002  # out once the hand pulls back
    td = np.where(th > surface, -k * (th - surface), 0.0)
    assert np.all(fu[(td != 0.0) & (t >= 1.0)] >= np.abs(td[(td != 0.0) & (t >= 1.0)]))
    rel = t >= 1.0
    assert M.release_delay(t, th, td, fu, rel, surface) == 0.0
    held = np.where(t < 0.1, surface - 0.01, surface + 0.0015)
    assert math.isnan(M.release_delay(t, held, np.where(held > surface, -0.03, 0.0),
                                      np.where(t < 1.0, 0.06, 0.035), rel, surface))


def test_chatter_rate_counts_transitions_during_contact():
    n = 1000
    cap = np.where((np.arange(n) // 50) % 2 == 0, 0.1, 0.0)  # toggles every 50 ms
    contact = np.ones(n, bool)
    r = M.chatter_rate(cap, 0.11, 0.0, DT, contact)
    assert r == pytest.approx(19 / 1.0)
    assert M.chatter_rate(np.full(n, 0.1), 0.11, 0.0, DT, contact) == 0.0


def test_high_frequency_share():
    t = np.arange(2000) * DT
    low = np.sin(2 * np.pi * 10 * t)
    both = low + np.sin(2 * np.pi * 200 * t)
    c = np.ones_like(t, bool)
    assert M.high_frequency_share(low, DT, c) < 0.01
    assert M.high_frequency_share(both, DT, c) == pytest.approx(0.5, abs=0.02)


def test_bandwidth_of_an_ideal_and_a_delayed_spring():
    rng = np.random.default_rng(0)
    fs = 5000.0
    th = rng.standard_normal(int(20 * fs))
    K = 100.0
    f, H = M.impedance(th, K * th, 1 / fs)
    assert np.allclose(np.abs(H[1:200]), K, rtol=1e-9)
    assert M.bandwidth(f, H, K, 1.0, 100.0) == 100.0  # "at least 100 Hz" (Dills et al. Table II)
    d = 12  # samples: 2.4 ms delay -> phase -45 deg at fs / (8 d) = 52 Hz
    f, H = M.impedance(th, K * np.r_[np.zeros(d), th[:-d]], 1 / fs)
    assert M.bandwidth(f, H, K, 1.0, 100.0) == pytest.approx(fs / (8 * d), abs=1.5)


def test_motor_dissipation_share():
    w = np.ones(100)
    assert M.motor_dissipation_share(np.zeros(100), -np.ones(100), w, DT) == 0.0
    assert M.motor_dissipation_share(-np.ones(100), -np.ones(100), w, DT) == pytest.approx(0.5)
    assert M.motor_dissipation_share(np.ones(100), -np.ones(100), w, DT) == 0.0  # motor drives


def test_approach_torque_is_the_resistance_before_the_first_contact():
    contact = np.r_[np.zeros(4, bool), np.ones(3, bool), np.zeros(3, bool)]
    tr = np.r_[0.002, -0.004, 0.002, -0.004, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
    assert M.approach_torque(tr, contact) == pytest.approx(0.003)  # after the contact: not counted
    assert math.isnan(M.approach_torque(tr, np.ones(10, bool)))


class _PushesBack:
    """Motor-only wall plus a constant motor torque against the approach in free space."""

    def __init__(self, env, push):
        self.inner, self.push = make_baseline("motor_only", env), push
        self.tm = env.unwrapped.preset.motor.max_output_torque
        self.i_tau = env.unwrapped.obs_fields.index("tau_d")

    def reset(self):
        self.inner.reset()

    def predict(self, obs, **kw):
        a, s = self.inner.predict(obs, **kw)
        a = np.array(a, dtype=np.float32)
        if obs[self.i_tau] == 0.0:
            a[1] = self.push / self.tm  # the users approach towards theta > 0
        return a, s


def test_a_split_that_resists_the_approach_shows_in_the_approach_torque():
    """The wall's partitioners render nothing before the contact; a motor that pushes back at
    the approaching hand (-5 mN·m, about half the held-out users' approach torque) reads 5
    mN·m there, and the approach takes longer."""
    env = make_env(preset="rossa_loadcell", virtual={"kind": "wall"})
    clean, eps0 = evaluate(make_baseline("motor_only", env), env, episodes=3, seed=3, keep=True)
    pushed, eps1 = evaluate(_PushesBack(env, -0.005), env, episodes=3, seed=3, keep=True)
    assert summarize(clean)["approach_torque"] < 1e-4
    assert summarize(pushed)["approach_torque"] == pytest.approx(0.005, rel=0.05)
    first = [np.flatnonzero(e.data["tau_d"] != 0.0)[0] for e in eps0]
    later = [np.flatnonzero(e.data["tau_d"] != 0.0)[0] for e in eps1]
    assert all(b > a for a, b in zip(first, later))


def test_motor_only_renders_the_wall_and_brake_only_sticks():
    # users pressing within the 150 mN·m motor peak and the 110 mN·m brake (Load-cell paper §III)
    env = make_env(preset="rossa_loadcell", virtual={"kind": "wall"},
                   user={"press_torque": (0.05, 0.09), "pull_torque": (0.01, 0.03)})
    rows, eps = evaluate(make_baseline("motor_only", env), env, episodes=2, seed=3, keep=True)
    s = summarize(rows)
    # current-driven motor at 1 kHz: the rendered torque follows tau_d within 1 %
    assert s["rendering_error"] < 0.01 and s["stuck"] == 0.0 and s["stiction_impulse"] == 0.0
    # energy metric = the device's copper-loss bookkeeping (one definition)
    assert eps[0].energy["energy_J"] == pytest.approx(
        eps[0].energy["motor_copper_J"] + eps[0].energy["brake_copper_J"])
    rows, _ = evaluate(make_baseline("brake_only", env), env, episodes=2, seed=3)
    s = summarize(rows)
    # a brake cannot push the handle out: the users' pull (<= 30 mN·m) is below the stuck
    # brake's capacity (|tau_d| at the hold), so nobody leaves the wall
    assert s["stuck"] == 1.0 and s["stiction_impulse"] > 0.0
    assert s["motor_dissipation"] < 1e-3


def test_evaluate_cli(tmp_path, capsys):
    out = tmp_path / "ev"
    rc = main(["evaluate", "--policy", "constant_ratio:c=0.5", "--env",
               "hapticgym/HybridWall-v0", "--episodes", "1", "--out", str(out)])
    assert rc == 0
    assert (out / "episodes.csv").exists() and (out / "summary.json").exists()
    assert "rendering_error" in capsys.readouterr().out
    assert main(["evaluate", "--policy", "nonsense", "--episodes", "1",
                 "--out", str(tmp_path / "x")]) == 2
    assert main(["evaluate", "--policy", "motor_only", "--episodes", "0"]) == 2
    # the MR device has no load cell: the load-cell baseline cannot run there
    assert main(["evaluate", "--policy", "loadcell_deltaF", "--env-kwargs",
                 "{preset: rossa_mr}", "--episodes", "1", "--out", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.slow  # a small leaderboard sweep
def test_leaderboard_cli_small(tmp_path, capsys):
    sc = tmp_path / "tiny.yaml"
    sc.write_text("name: tiny\npresets: [rossa_loadcell, rossa_mr]\n"
                  "users: {seeds: [1000], quick: 1}\n"
                  "scenarios:\n  wall: {virtual: {kind: wall}, user: {protocol: press_hold_release}}\n"
                  "  free_space: {virtual: {kind: free}, user: {protocol: free_space, duration: 0.5}}\n")
    out = tmp_path / "lb"
    rc = main(["leaderboard", "--scenarios", str(sc), "--baselines",
               "motor_only,loadcell_deltaF", "--out", str(out)])
    assert rc == 0
    md = (out / "leaderboard.md").read_text()
    assert "## rossa_loadcell" in md and "## rossa_mr" in md and "**" in md
    # the MR device has no load cell: that row is all dashes there
    mr = md.split("## rossa_mr")[1]
    row = next(line for line in mr.splitlines() if line.startswith("| loadcell_deltaF"))
    assert {c.strip() for c in row.strip("|").split("|")[1:]} == {"—"}
    assert (out / "leaderboard.csv").exists() and (out / "leaderboard_bars.png").exists()
    assert (out / "leaderboard_release_rossa_loadcell.png").exists()
    assert main(["leaderboard", "--scenarios", "nonexistent", "--out", str(tmp_path / "z")]) == 2
    assert main(["leaderboard", "--include-agents", str(tmp_path / "norun"),
                 "--out", str(tmp_path / "z")]) == 2
    assert not (tmp_path / "z").exists()


def test_light_imports_and_sb3_zip_policy(tmp_path):
    """envs/baselines import no torch/SB3/matplotlib; evaluate loads a bare SB3 .zip lazily and
    finds its algorithm class by trying (no sidecar)."""
    import subprocess
    import sys

    code = ("import sys, hapticgym.baselines, hapticgym.envs.evaluation, hapticgym.envs.zwidth, "
            "hapticgym.envs.metrics, hapticgym.agents.cmd_evaluate, hapticgym.agents.cmd_zwidth, "
            "hapticgym.agents.cmd_leaderboard; "
            "bad = [m for m in ('torch', 'stable_baselines3', 'matplotlib') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    from stable_baselines3 import SAC

    env = make_env("hapticgym/HybridWall-v0")
    SAC("MlpPolicy", env, learning_starts=10, buffer_size=100, seed=0).save(tmp_path / "m.zip")
    out = tmp_path / "ev"
    assert main(["evaluate", "--policy", str(tmp_path / "m.zip"), "--episodes", "1",
                 "--env-kwargs", "{user: {protocol: hold, duration: 0.3}}",
                 "--out", str(out)]) == 0
    assert (out / "summary.json").exists()


def test_bandwidth_is_zero_when_the_lowest_frequency_fails():
    f = np.arange(0.0, 101.0)
    H = np.full(f.shape, 3.0 + 0j)  # +9.5 dB everywhere
    assert M.bandwidth(f, H, 1.0, 1.0, 100.0) == 0.0


def test_breakthrough_and_divergence_are_told_apart():
    """A passive brake pushed beyond its capacity lets the handle through: breakthrough, never
    divergence. An active wall far above its Z-width (Colgate-Schenkel: K > 2 b / T) oscillates
    in the hold with no input power behind it: diverged, never breakthrough."""
    press = {"press_torque": [0.15, 0.2], "hold_time": [0.4, 0.5]}  # > the 0.11 N·m brake
    env = make_env(preset="rossa_loadcell", user=press)
    rows, _ = evaluate(make_baseline("brake_only", env), env, episodes=6, seed=0)
    assert sum(r["breakthrough"] for r in rows) >= 3
    assert all(r["diverged"] == 0.0 for r in rows)
    # the same presses within what brake and motor hold together: no breakthrough
    rows, _ = evaluate(make_baseline("constant_ratio", env, c=0.5), env, episodes=6, seed=0)
    assert all(r["breakthrough"] == 0.0 for r in rows)
    # motor-only wall far above the passivity bound 2 (b + b_hand) / T ~ 30 N·m/rad of the
    # device's and the hand's damping
    stiff = make_env(preset="rossa_loadcell", sensor_noise=False,
                     virtual={"kind": "wall", "stiffness": 200.0},
                     user={"press_torque": [0.05, 0.05], "hold_time": [0.5, 0.5]})
    rows, _ = evaluate(make_baseline("motor_only", stiff), stiff, episodes=2, seed=0)
    assert all(r["diverged"] == 1.0 and r["breakthrough"] == 0.0 for r in rows)
    # a brake released mid-hold lets the handle drift (no oscillation): not diverged
    wall = make_env(preset="rossa_loadcell")
    rows, _ = evaluate(make_baseline("loadcell_deltaF", wall), wall, episodes=8, seed=0)
    assert all(r["diverged"] == 0.0 for r in rows)


def test_fused_tick_terms_equal_the_individual_definitions():
    """metrics.tick_terms (the env's hot path) is bit-identical to the per-term functions,
    including tau_d = 0, a brake torque of either sign, an engage transition and a rendering
    error beyond the reward's bound."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        tau_b, tau_m = rng.normal(0.0, 0.05, 2)
        tau_d = rng.choice([0.0, *rng.normal(0.0, 0.05, 2)])
        cap, drag = abs(rng.normal(0.0, 0.05)), abs(rng.normal(0.0, 0.002))
        was = bool(rng.integers(2))
        mc, bc = abs(rng.normal(0.0, 1e-4, 2))
        engaged = M.brake_engaged(cap, 0.11, drag)
        floor = rng.choice([0.005, 0.0275])  # the error crosses the cap in a share of the draws
        assert M.tick_terms(tau_b, tau_m, tau_d, cap, drag, 0.11, was, mc, bc, floor) == (
            M.reward_rendering_term(tau_b + tau_m, tau_d, floor), M.stiction_term(tau_b, tau_d),
            engaged,
            M.chatter_term(engaged, was), M.energy_term(mc, bc))


def test_the_rewards_rendering_error_is_relative_to_the_desired_torque():
    """The reward's rendering term is the squared error relative to tau_d, floored at
    RENDERING_FLOOR x the rated torque and capped at RENDERING_CAP squared: a static hold with a
    wall alpha times too stiff (the handle at x = F / (alpha K), tau_d = F / alpha, the device
    balancing the user's F) costs (alpha - 1)^2, as the scored rendering error (RMS(e) /
    RMS(tau_d)) squared says, and one alpha times too soft (1/alpha - 1)^2. The absolute error
    it replaces charged a too-stiff wall at most F^2 however stiff. No tick costs more than the
    termination charge's rendering part per second."""
    p = load_preset("rossa_loadcell")
    floor = M.rendering_floor(p)
    assert floor == pytest.approx(M.RENDERING_FLOOR * p.brake.rated_torque)
    F = 3.0  # N·m: far above the floor, whose share of tau_d^2 is < 1e-3 here
    for alpha in (0.5, 0.8, 1.25, 1.8, 2.5):
        td = F / alpha
        want = (alpha - 1.0) ** 2
        assert M.reward_rendering_term(F, td, floor) == pytest.approx(want, rel=1e-3)
        assert M.rendering_error([F] * 3, [td] * 3) ** 2 == pytest.approx(want, rel=1e-12)
    assert M.reward_rendering_term(F, F / 3.5, floor) == M.RENDERING_CAP ** 2  # 2.5^2 > cap^2
    # deep in a broken-through wall the error approaches tau_d itself: about 1 per second
    assert M.reward_rendering_term(0.1, -36.0, floor) == pytest.approx(1.0, rel=1e-2)
    assert M.reward_rendering_term(0.01, 0.0, floor) == pytest.approx((0.01 / floor) ** 2)
    s = M.reward_scales(p)["rendering"] / p.dt  # per second
    assert s * M.RENDERING_CAP ** 2 < M.termination_rate(p)
