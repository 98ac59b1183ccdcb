"""The papers' claims reproduced in simulation, with stated tolerances (Dills et al., the load-cell paper, Rossa, Lozada & Micaelli).

Every test prints its measured numbers next to the paper's (``pytest -s``); the README lists
them. Short versions run by default; ``HAPTICGYM_FULL=1`` runs finer grids and more users.
"""

import itertools

import numpy as np
import pytest
from fullrun import FULL
from hapticgym.baselines import make_baseline
from hapticgym.baselines.loadcell_deltaF import DeltaFDetector
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.evaluation import episode_metrics, evaluate, make_env, run_episode, summarize
from hapticgym.envs.presets import load_preset
from hapticgym.envs.zwidth import grid_jobs, max_stable_k, run_jobs, stability_map

DILLS = load_preset("dills_particle")
R2 = DILLS.moment_arm ** 2
USERS = list(range(1000, 1012 if FULL else 1006))
pytestmark = pytest.mark.slow  # sweeps over users, grids and windows


def users(preset_name: str) -> dict:
    """The scripted users of these checks, fixed here (independent of the env's defaults):
    press 50-90 mN·m on the 110 mN·m brake of the load-cell paper (inside its rating, as in the load-cell paper
    Fig. 6a), pull 10-30 mN·m, scaled to other presets by their rated brake torque."""
    s = load_preset(preset_name).brake.rated_torque / 0.110
    return {"protocol": "press_hold_release", "approach_torque": (0.005 * s, 0.012 * s),
            "press_torque": (0.05 * s, 0.09 * s), "pull_torque": (0.01 * s, 0.03 * s)}


def n_per_mm(k_rot: float) -> float:
    return k_rot / R2 / 1e3


def brake_off_time(d) -> float:
    """Time [s] after which the brake request stays zero (the final brake->motor transition)."""
    on = np.flatnonzero(d["brake_cmd"] > 0)
    return float(d["t"][on[-1]]) if on.size else float("nan")


# ---------------------------------------------------------------------------- Dills et al.
def test_dills_hybrid_max_stable_wall_exceeds_active_only():
    """Dills et al. §III.A, Table II: max stable wall 60 N/mm hybrid vs 30 N/mm active only, 5 kHz.
    Claim checked: hybrid >= 1.5 x active only ("clearly above"; the paper's ratio is 2)."""
    assert DILLS.control_rate == 5000.0
    grid = [10, 15, 20, 30, 45, 60, 90] if not FULL else [10, 15, 20, 25, 30, 40, 50, 60, 75,
                                                          90, 120]
    ks = [g * 1e3 * R2 for g in grid]
    out = {}
    for pol in ("motor_only", "dills_model_based"):
        jobs = grid_jobs(pol, "dills_particle", ks, [0.0], factory=make_baseline,
                         hold_time=0.35 if not FULL else 0.6)
        out[pol] = n_per_mm(max_stable_k(stability_map(run_jobs(jobs, max_workers=1))))
    print(f"\n[Dills et al.] max stable wall: hybrid {out['dills_model_based']:.0f} N/mm "
          f"(paper 60), active only {out['motor_only']:.0f} N/mm (paper 30), grid {grid}")
    assert out["dills_model_based"] >= 1.5 * out["motor_only"]
    assert out["dills_model_based"] >= 30.0


def test_dills_stiffness_transition_removes_the_sticky_wall_at_low_stiffness():
    """Dills et al. §I.C: at low stiffness the hybrid "displays undesirable sticky wall effects";
    rendering actively below the 20-21 N/mm transition removes them. Checked on a 2 N/mm wall:
    with the transition the brake's torque against tau_d (stiction peak) is at most half of the
    always-hybrid controller's, and the brake does not chatter."""
    env = make_env(preset="dills_particle", virtual={"kind": "wall", "stiffness": 2e3 * R2},
                   user=users("dills_particle"))
    res = {}
    for tag, kw in (("transition", {}), ("always_hybrid", {"transition": (0.0, 1e-3)})):
        rows = [episode_metrics(run_episode(env, make_baseline("dills_model_based", env, **kw),
                                            seed=s), env.unwrapped.preset) for s in USERS]
        res[tag] = summarize(rows)
    a, b = res["transition"], res["always_hybrid"]
    print(f"\n[Dills et al.] 2 N/mm wall: stiction peak {a['stiction_peak'] * 1e3:.1f} vs "
          f"{b['stiction_peak'] * 1e3:.1f} mN·m (always hybrid), impulse "
          f"{a['stiction_impulse'] * 1e3:.2f} vs {b['stiction_impulse'] * 1e3:.2f} mN·m·s, "
          f"release delay {a['release_delay'] * 1e3:.1f} vs {b['release_delay'] * 1e3:.1f} ms, "
          f"chatter {a['chatter_rate']:.2f} vs {b['chatter_rate']:.2f} 1/s")
    assert a["stiction_peak"] <= 0.5 * b["stiction_peak"]
    assert a["chatter_rate"] == 0.0 < b["chatter_rate"]
    assert a["stuck"] == 0.0


def test_dills_free_space_transparency():
    """Dills et al. §III.C: 0.06-0.15 N of resistive force in free space with the torque feedback
    masking the latent brake drag. Tolerance: at most the paper's 0.15 N, at least a tenth of its
    0.06 N, and at most a third of the uncompensated device's drag force."""
    env = make_env(preset="dills_particle", virtual={"kind": "free"},
                   user={"protocol": "free_space", "duration": 1.5})
    hyb = summarize(evaluate(make_baseline("dills_model_based", env), env, episodes=3,
                             seed=1000)[0])["transparency"]
    off = summarize(evaluate(make_baseline("motor_only", env), env, episodes=3,
                             seed=1000)[0])["transparency"]
    print(f"\n[Dills et al.] free-space force: {hyb:.3f} N with brake-torque feedback "
          f"(paper 0.06-0.15 N), {off:.3f} N uncompensated (paper Fig. 9a: device off)")
    assert 0.006 <= hyb <= 0.15
    assert hyb <= off / 3.0


def test_dills_rendering_bandwidth_of_a_stiff_spring():
    """Dills et al. §III.B, Fig. 8, Table II: a 60 N/mm virtual spring is rendered "up to at least
    100 Hz with minimal magnitude or phase distortion" (chirp 0.1-100 Hz, Welch, Hann, 50 %).
    Checked: the rendered impedance -tau_r/theta stays within 3 dB and 45 deg of K over the whole
    chirp band, 1-100 Hz (chirp torque 5 % of the rated brake torque, ASSUMPTION)."""
    a = 0.05 * DILLS.brake.rated_torque
    env = make_env(preset="dills_particle",
                   virtual={"kind": "spring", "position": 0.0, "stiffness": 60e3 * R2},
                   user={"protocol": "chirp", "duration": 4.0, "chirp_f0": 0.5,
                         "chirp_f1": 100.0, "amplitude": (a, a)})
    rows, _ = evaluate(make_baseline("dills_model_based", env), env, episodes=1, seed=1000)
    print(f"\n[Dills et al.] 60 N/mm spring: rendering bandwidth >= {rows[0]['bandwidth']:.0f} Hz "
          f"(paper: at least 100 Hz; the chirp ends at 100 Hz)")
    assert rows[0]["diverged"] == 0.0 and rows[0]["breakthrough"] == 0.0
    assert rows[0]["bandwidth"] >= 100.0


# ------------------------------------------------------------------- Load-cell paper (drum load cell)
def test_loadcell_deltaF_removes_the_release_stiction_of_power_flow():
    """Load-cell paper §I-II: power-flow partitioning cannot tell at zero velocity that the user wants
    out (stiction); dF detection releases the brake. Checked on rossa_loadcell walls with the
    same users: power flow leaves users stuck or releases later; dF leaves nobody stuck and
    releases sooner on average."""
    env = make_env(preset="rossa_loadcell", virtual={"kind": "wall"}, user=users("rossa_loadcell"))
    res = {n: summarize(evaluate(make_baseline(n, env), env, episodes=len(USERS),
                                 seed=USERS[0])[0]) for n in ("power_flow", "loadcell_deltaF")}
    pf, df = res["power_flow"], res["loadcell_deltaF"]
    print(f"\n[Load-cell paper] wall release, power flow vs dF: stuck {pf['stuck']:.2f} vs "
          f"{df['stuck']:.2f}, release delay {pf['release_delay'] * 1e3:.0f} vs "
          f"{df['release_delay'] * 1e3:.0f} ms, stiction impulse "
          f"{pf['stiction_impulse'] * 1e3:.1f} vs {df['stiction_impulse'] * 1e3:.1f} mN·m·s, "
          f"chatter {pf['chatter_rate']:.2f} vs {df['chatter_rate']:.2f} 1/s")
    assert df["stuck"] == 0.0
    assert pf["stuck"] > 0.0 or pf["chatter_rate"] > 2.0 * df["chatter_rate"]
    pf_delay = pf["release_delay"] if np.isfinite(pf["release_delay"]) else np.inf  # all stuck
    assert df["release_delay"] < pf_delay


def test_loadcell_deltaF_snr_and_delay_grow_with_window():
    """Load-cell paper Fig. 3/5 trend: a larger window t0 raises the SNR of dF and the delay to cross
    alpha = 0.9 max(dF). The paper's Exp. 2 on the rossa_loadcell device: brake at its rated
    110 mN·m, the motor steps its torque down (80 -> 20 mN·m, square input), the load cell
    (140 Hz, noise) is read at 1 kHz."""
    p = load_preset("rossa_loadcell")
    dev = HybridDevice(p)
    dev.reset(0.0, np.random.default_rng(0))
    period, hi, lo = 2.0, 0.08, 0.02
    n = int(3 * period / p.dt)
    F = np.empty(n)
    for k in range(n):
        dev.tick(p.brake.rated_torque, hi if (k * p.dt) % period < period / 2 else lo)
        F[k] = dev.sensors.brake_torque
    drops = np.arange(period / 2, 3 * period, period)
    snr, delay = [], []
    windows = (0.01, 0.03, 0.1, 0.35)
    for t0 in windows:
        det = DeltaFDetector(p.dt, t0, t0)
        dF = np.array([det.update(f) for f in F])
        segs = [dF[int(ts / p.dt):int((ts + 0.9) / p.dt)] for ts in drops]
        peak = max(s.max() for s in segs)
        quiet = np.concatenate([dF[int((ts + 0.8) / p.dt):int((ts + 0.95) / p.dt)]
                                for ts in drops])
        snr.append(peak / quiet.std())
        delay.append(np.mean([np.flatnonzero(s >= 0.9 * peak)[0] * p.dt for s in segs]))
    print("\n[Load-cell paper] dF vs window t0 " + ", ".join(
        f"t0={t * 1e3:.0f} ms: SNR {s:.0f}, delay {d * 1e3:.0f} ms"
        for t, s, d in zip(windows, snr, delay)) + " (paper Fig. 5: both rise with t0)")
    assert all(b > a for a, b in itertools.pairwise(snr))
    assert all(b > a for a, b in itertools.pairwise(delay))


def test_loadcell_brake_released_before_the_force_changes_sign():
    """Load-cell paper Fig. 6: on 400 and 800 mN·m/rad walls "the brake is turned off before ... the
    input force changes sign". Checked for every user on both walls."""
    lines = []
    for K in (0.4, 0.8):
        env = make_env(preset="rossa_loadcell", virtual={"kind": "wall", "stiffness": K},
                       user=users("rossa_loadcell"))
        pol = make_baseline("loadcell_deltaF", env)
        lead, early = [], 0
        for s in USERS:
            d = run_episode(env, pol, seed=s).data
            t_off = brake_off_time(d)
            rel = np.flatnonzero(d["phase"] >= 3)
            sign = np.flatnonzero((d["phase"] >= 3) & (d["tau_user"] <= 0.0))
            assert sign.size, "the scripted user must pull at the end"
            lead.append(d["t"][sign[0]] - t_off)
            early += int(t_off < d["t"][rel[0]])
        lines.append(f"K={K}: brake off {np.mean(lead) * 1e3:.0f} ms (min "
                     f"{np.min(lead) * 1e3:.0f}) before the force sign change; released "
                     f"already during the hold in {early}/{len(USERS)}")
        assert min(lead) > 0.0
    print("\n[Load-cell paper] " + "; ".join(lines))


# ---------------------------------------------------------------- Rossa, Lozada & Micaelli (power flow)
def test_powerflow_torque_detection_releases_later_than_measurement():
    """Rossa, Lozada & Micaelli §4: torque detection "imposes an inherent delay in the transition brake/motor"
    compared with torque measurement (§3). Paired users on the rossa_mr spring: the final
    brake->motor transition comes later with detection, on average and for most users."""
    env = make_env(preset="rossa_mr", virtual={"kind": "spring"}, user=users("rossa_mr"))
    t = {}
    for n in ("power_flow_measurement", "power_flow_detection"):
        pol = make_baseline(n, env)
        t[n] = np.array([brake_off_time(run_episode(env, pol, seed=s).data) for s in USERS])
    lag = t["power_flow_detection"] - t["power_flow_measurement"]
    print(f"\n[Rossa, Lozada & Micaelli] detection releases {np.mean(lag) * 1e3:.0f} ms later than measurement "
          f"on average (per user: {np.round(lag * 1e3).astype(int).tolist()} ms; paper: measurement "
          f"transfers ~0.1 s after the user starts releasing, Fig. 3, detection only when the "
          f"torque reaches zero, ~1.2 s, Fig. 4)")
    assert np.mean(lag) > 0.02
    assert np.mean(lag > 0) >= 0.8


def test_powerflow_motor_rarely_dissipates_under_power_flow():
    """Rossa, Lozada & Micaelli §5: "the motor is rarely used to dissipate energy". Tolerance: under power flow
    the motor absorbs < 5 % of the energy the actuators absorb (motor only: all of it)."""
    out = {}
    for kind in ("spring", "wall"):
        env = make_env(preset="rossa_mr", virtual={"kind": kind}, user=users("rossa_mr"))
        out[kind] = summarize(evaluate(make_baseline("power_flow", env), env, episodes=4,
                                       seed=USERS[0])[0])["motor_dissipation"]
    print(f"\n[Rossa, Lozada & Micaelli] motor share of the dissipated energy under power flow: spring "
          f"{out['spring']:.2e}, wall {out['wall']:.2e}")
    assert max(out.values()) < 0.05


def test_dills_zwidth_stable_region_with_damping():
    """Z-width over K x B: the hybrid's stable region is larger than active only's (short grid
    by default, the full one under HAPTICGYM_FULL)."""
    grid = (20, 45, 90) if not FULL else (10, 20, 30, 45, 60, 90, 135)
    ks = [k * 1e3 * R2 for k in grid]
    bs = [-0.01, 0.0, 0.01]
    area = {}
    for pol in ("motor_only", "dills_model_based"):
        res = run_jobs(grid_jobs(pol, "dills_particle", ks, bs, factory=make_baseline,
                                 hold_time=0.35 if not FULL else 0.6), max_workers=1)
        area[pol] = sum(stability_map(res).values())
    print(f"\n[Dills et al.] stable K x B grid points (of {len(ks) * len(bs)}, K {grid} N/mm, "
          f"B {bs} N·m·s/rad): {area}")
    assert area["dills_model_based"] > area["motor_only"]


def test_dills_online_stiffness_estimate_tracks_unknown_walls():
    """Dills et al. appendix B: the least-squares restoring-force estimate of an unknown wall's
    stiffness drives the hybrid transition. Closed loop on dills_particle walls of 5, 25 and
    40 N/mm: the median estimate in contact is within 2 % of the truth and the brake share
    w is 0 below and 1 above the 20-21 N/mm transition."""
    for k_mm, w_expected in ((5.0, 0.0), (25.0, 1.0), (40.0, 1.0)):
        env = make_env(preset="dills_particle",
                       virtual={"kind": "wall", "stiffness": k_mm * 1e3 * R2},
                       user=users("dills_particle"))
        pol = make_baseline("dills_model_based", env)
        obs, _ = env.reset(seed=1000)
        pol.reset()
        ks, ws = [], []
        done = False
        while not done:
            a, _ = pol.predict(obs)
            obs, _r, te, tr, info = env.step(a)
            done = te or tr
            if info["tau_d"] != 0.0 and info["phase"] in ("hold", "release"):
                ks.append(n_per_mm(pol.k_est))
                ws.append(pol.weight)
        assert ks, "the user must reach the wall"
        assert np.median(ks) == pytest.approx(k_mm, rel=0.02)
        assert np.median(ws) == w_expected
