"""The independent device-rig data generator: torque-driven recordings this project's simulator
did not produce (scored by :mod:`hapticgym.calibration.independent` with ``--rig device``).

Nothing here imports ``hapticgym.envs`` physics: no pymunk, no ``HybridDevice``; the shaft is
integrated by its own implicit scheme with functional forms deliberately different from the
project's (``envs/device/``, ``calibration/excitation.py``); the coil, the delayed command and
the magnetic hysteresis are the brake generator's (``independent_models.brake_capacity``).
numpy/scipy only.

Generator (a handle driven by a known external torque, simulated at ``FINE`` = 10 substeps per
1 kHz sample; the motor renders a spring from the encoder reading, as a user's rig does):

- shaft of inertia J (0.5-8x the preset's: a rig's handle and couplers are rarely known), Newton
  ``J omega' = tau_ext + tau_motor - F - smooth torques``, implicit Euler with the bristle state;
- brake friction from a LuGre/Bouc-Wen bristle (base: stiff, presliding 10 urad, so an ideal
  Coulomb brake that holds at rest), torque level ``T tanh(c x)/tanh(c)`` of the normalised coil
  current (not a cubic);
- motor: the command through a first-order current loop of 0.05-0.15 ms, saturated at the preset's
  peak torque; it renders ``-k theta_m - b d(theta_m)/dt`` from the encoder reading of the sample
  before (k: the rated brake torque at 0.17-0.5 rad, 25-50 % of critical damping with J: drawn);
- external-torque transducer: 2nd-order Butterworth 2-4 kHz (a lag below the noise at 15 Hz), Gaussian noise 0.3-1 % of the
  rated brake torque, 16-bit ADC over +-2 rated; encoder: ``floor`` counts of a CPR drawn from
  {4096, 8192, 10000, 65536} with a random index phase.

Hidden effects (the workflow's names; forms differ from the project's):

==========================  ================================================================
``coulomb_drag``            ``D tanh(omega/omega0)``: smooth, zero at rest
``viscous_damping``         ``b omega + b2 omega|omega|``
``dahl_hysteresis``         Bouc-Wen presliding (2-6 mrad, exponent 1.5-3) with bristle damping
``electrical_lag``          RL coil behind a PI amplifier with voltage limit, then an eddy lag
``magnetic_hysteresis``     Prandtl-Ishlinskii on the current, gap shaped by ``sin(pi x)``
``backlash``                dead band (2-6 mrad) to a massless brake rotor whose bristle relaxes
                            over 0.2-1 ms once the shaft leaves the edge (not a play operator)
``transport_delay``         fractional delay of the brake current command, 5-30 ms
``external_torque_offset``  constant 2-6 % of rated on the transducer, plus a slow drift of 0.3 %
``torque_sensor_delay``     fractional transducer/DAQ latency, 3-15 ms
``encoder_delay``           fractional encoder latency, 1.5-5 ms (the rendered spring sees it too)
``encoder_backlash``        dead band of 2-6 mrad between the shaft and the encoder
==========================  ================================================================

Excitation (own, not ``torque_drive_excitation``): a linear chirp (0.3 Hz to 8-15 Hz) with the
brake off and then on, trapezoidal pushes of drawn levels, ramps and holds at drawn currents,
a random binary torque (switching every 30-300 ms) under a slowly varying brake current,
sinusoid bursts of growing amplitude, current steps under a held push, and free motion; the
segments in a random order, the external torque smooth on the fine grid (not held per sample).
"""

from __future__ import annotations

import math

import numpy as np
from hapticgym.envs.presets import load_preset  # start values only, no physics
from scipy.signal import butter, lfilter

from .draws import log_uniform
from .independent_models import FINE, RATE, brake_capacity, check_hidden, draw_coil

EFFECTS = ("coulomb_drag", "viscous_damping", "dahl_hysteresis", "electrical_lag",
           "magnetic_hysteresis", "backlash", "transport_delay", "external_torque_offset",
           "torque_sensor_delay", "encoder_delay", "encoder_backlash")
PAIRS = (("coulomb_drag", "dahl_hysteresis"), ("electrical_lag", "external_torque_offset"),
         ("viscous_damping", "encoder_delay"))
PRESET = "rossa_loadcell"
CPRS = (4096, 8192, 10000, 65536)
BASE = ("torque_saturation",)
# Entropy tag of this generator's seed sequence (the 1001st prime; the brake generator uses
# the 10000th), so one case seed draws other numbers here than in the other generators.
STREAM_TAG = 7927


# ---------------------------------------------------------------------------- truth
def draw_truth(hidden, rng: np.random.Generator, preset) -> dict:
    """Drawn parameters of one case (SI). Every size is an ASSUMPTION chosen to be visible
    above the drawn noise."""
    hidden = check_hidden(hidden, EFFECTS)
    T = preset.brake.rated_torque * log_uniform(rng, 0.5, 2.0)
    J = preset.mechanics.inertia * log_uniform(rng, 0.5, 8.0)
    cpr = int(rng.choice(CPRS))
    ks = T * float(rng.uniform(2.0, 6.0))  # the rendered spring: rated torque at 0.17-0.5 rad
    v = {
        "hidden": list(hidden), "T": T, "J": J, "cpr": cpr, "q": 2 * math.pi / cpr,
        "i_r": preset.brake.rated_current * float(rng.uniform(0.8, 1.25)),
        "c": float(rng.uniform(0.4, 1.6)),                  # tanh curvature of the level
        "delta0": 1e-5,                                     # base bristle length [rad]
        "tau_motor": 1e-3 * float(rng.uniform(0.05, 0.15)),  # motor current loop [s]
        "motor_peak": preset.motor.max_output_torque,
        "ks": ks, "bs": float(rng.uniform(0.5, 1.0)) * math.sqrt(ks * J),
        "fc": log_uniform(rng, 2000.0, 4000.0),             # transducer Butterworth [Hz]
        "noise": T * float(rng.uniform(0.003, 0.01)),
        "lsb": 4.0 * T / 65536.0,                           # 16-bit ADC over +-2 rated
        "f_chirp": float(rng.uniform(8.0, 15.0)),
    }
    if "coulomb_drag" in hidden:
        v["drag"] = T * float(rng.uniform(0.03, 0.10))
        v["drag_w0"] = log_uniform(rng, 0.02, 0.1)
    if "viscous_damping" in hidden:
        # 5-15 % of rated at 3 rad/s, plus up to 30 % more from a quadratic term
        v["b"] = T / 3.0 * float(rng.uniform(0.05, 0.15))
        v["b2"] = v["b"] / 3.0 * float(rng.uniform(0.0, 0.3))
    if "dahl_hysteresis" in hidden:
        v["bw_delta"] = max(2 * v["q"], 1e-3 * float(rng.uniform(2.0, 6.0)))
        v["bw_n"] = float(rng.uniform(1.5, 3.0))
        v["bw_gamma"] = float(rng.uniform(0.1, 0.4))
    if "electrical_lag" in hidden:
        v.update(draw_coil(rng, v["i_r"]))
    if "magnetic_hysteresis" in hidden:
        v["mh_h"] = float(rng.uniform(0.025, 0.05))
        v["mh_rho"] = float(rng.uniform(0.03, 0.1))
    if "backlash" in hidden:
        v["gap"] = max(1e-3 * float(rng.uniform(2.0, 6.0)), 3 * v["q"])
        v["relax"] = 1e-3 * float(rng.uniform(0.2, 1.0))
    if "transport_delay" in hidden:
        v["delay"] = _fractional(rng, 5.0, 30.0)
    if "external_torque_offset" in hidden:
        v["offset"] = T * float(rng.uniform(0.02, 0.06)) * float(rng.choice([-1.0, 1.0]))
        v["drift"] = T * 0.003 * float(rng.choice([-1.0, 1.0]))
    if "torque_sensor_delay" in hidden:
        v["sensor_delay"] = _fractional(rng, 3.0, 15.0)
    if "encoder_delay" in hidden:
        v["encoder_delay"] = _fractional(rng, 1.5, 5.0)
    if "encoder_backlash" in hidden:
        v["encoder_gap"] = max(1e-3 * float(rng.uniform(2.0, 6.0)), 3 * v["q"])
    return v


def _fractional(rng: np.random.Generator, lo_ms: float, hi_ms: float) -> float:
    """A delay [s] drawn in [lo, hi] ms, kept clearly between two samples."""
    d = float(rng.uniform(lo_ms, hi_ms))
    if abs(d - round(d)) < 0.2:
        d += 0.4
    return d * 1e-3


# ---------------------------------------------------------------------------- excitation
def excitation(duration: float, rng: np.random.Generator, T: float, i_r: float,
               f_chirp: float):
    """Own torque-driven excitation: ``(tau_fine, i_cmd)``, the external torque on the fine
    grid [N·m] (``n * FINE`` samples) and the 1 kHz brake current command [A]."""
    h = 1.0 / (RATE * FINE)
    n = int(round(duration * RATE))
    nf = n * FINE
    s = duration / 20.0

    def m_of(T_s):
        return max(2, int(round(T_s * s / h)))

    def chirp():
        m = m_of(5.0)
        tt = np.arange(m) * h
        f0, f1 = 0.3, f_chirp
        ph = 2 * math.pi * (f0 * tt + 0.5 * (f1 - f0) / tt[-1] * tt * tt)
        amp = T * float(rng.uniform(0.1, 0.2))
        cur = np.zeros(m)
        cur[m // 2:] = i_r * float(rng.uniform(0.1, 0.3))
        return amp * np.sin(ph), cur

    def pushes():
        tau, cur = [], []
        for _ in range(6):
            lv = T * float(rng.uniform(0.2, 0.5)) * float(rng.choice([-1.0, 1.0]))
            r, hd = m_of(float(rng.uniform(0.2, 0.6))), m_of(float(rng.uniform(0.2, 0.5)))
            tau.append(lv * np.concatenate([np.linspace(0, 1, r), np.ones(hd),
                                            np.linspace(1, 0, r)]))
            cur.append(np.full(2 * r + hd, i_r * float(rng.uniform(0.0, 0.7))))
        return np.concatenate(tau), np.concatenate(cur)

    def binary():
        m = m_of(4.0)
        tau = np.empty(m)
        j, sgn = 0, 1.0
        lv = T * float(rng.uniform(0.15, 0.3))
        while j < m:
            L = min(m - j, max(1, int(float(rng.uniform(0.03, 0.3)) / h)))
            tau[j:j + L] = sgn * lv
            sgn = -sgn
            j += L
        tt = np.arange(m) * h
        cur = i_r * 0.3 * (1.0 - np.cos(2 * math.pi * tt / (tt[-1] + h) * 2.0))
        return tau, cur

    def bursts():
        tau, cur = [], []
        for lvl in (0.0, 0.3):
            f = float(rng.uniform(1.0, 4.0))
            m = m_of(1.5)
            tt = np.arange(m) * h
            tau.append(T * 0.3 * (tt / tt[-1]) * np.sin(2 * math.pi * f * tt))
            cur.append(np.full(m, lvl * i_r))
        return np.concatenate(tau), np.concatenate(cur)

    def steps_under_push():
        m = m_of(0.3)
        lv = T * float(rng.uniform(0.2, 0.4)) * float(rng.choice([-1.0, 1.0]))
        levels = rng.permutation([0.0, 0.5, 0.9, 0.2, 0.7])
        return (np.full(m * len(levels), lv), np.repeat(levels * i_r, m))

    def free():
        m = m_of(1.2)
        return np.zeros(m), np.zeros(m)

    segs = [chirp, pushes, binary, bursts, steps_under_push, free]
    order = rng.permutation(len(segs))
    parts = [segs[k]() for k in order]
    tau = np.concatenate([p[0] for p in parts])
    cur = np.concatenate([p[1] for p in parts])
    if len(tau) < nf:
        tau = np.concatenate([tau, np.zeros(nf - len(tau))])
        cur = np.concatenate([cur, np.zeros(nf - len(cur))])
    tau, cur = tau[:nf], cur[:nf]
    kb = int(0.005 / h)  # the rig's actuator rounds the edges over 5 ms
    tau = np.convolve(tau, np.ones(kb) / kb, mode="same")
    return tau, cur[::FINE].copy()


# ---------------------------------------------------------------------------- physics
def _delayed(x: np.ndarray, d: float, dt: float) -> np.ndarray:
    """``x`` (sampled every ``dt``) delayed by ``d`` [s], linear interpolation, held at the
    first value before the start."""
    t = np.arange(len(x)) * dt
    return np.interp(t - d, t, x, left=x[0])


def simulate(v: dict, duration: float, rng: np.random.Generator, trace: bool = False):
    """One recording with the drawn truth ``v``: the logged columns (t, tau_ext, motor_cmd,
    brake_current_cmd, theta) and, with ``trace``, the fine-grid internals (angle, speed, the
    brake's friction ``F`` (it acts on the shaft as ``-F``), the motor torque, whether the brake
    engages the shaft, whether the shaft is inside the backlash band, the applied external
    torque, the capacity)."""
    hidden = set(v["hidden"])
    h = 1.0 / (RATE * FINE)
    tau_f, i_cmd = excitation(duration, rng, v["T"], v["i_r"], v["f_chirp"])
    cap = brake_capacity(i_cmd, v)[0].tolist()
    n = len(i_cmd)
    J, T = v["J"], v["T"]
    if "dahl_hysteresis" in hidden:
        delta, nn, gam = v["bw_delta"], v["bw_n"], v["bw_gamma"]
    else:
        delta, nn, gam = v["delta0"], 1.0, 0.0
    beta = 1.0 - gam
    sig0 = T / delta
    sig1 = 2 * 0.7 * math.sqrt(sig0 * J)  # bristle damping: 0.7 of critical with the shaft
    K = sig0 + sig1 / h
    D, w0 = v.get("drag", 0.0), v.get("drag_w0", 1.0)
    b, b2 = v.get("b", 0.0), v.get("b2", 0.0)
    backlash = "backlash" in hidden
    gap_half = 0.5 * v.get("gap", 0.0)
    relax = math.exp(-h / v["relax"]) if backlash else 0.0
    g_m = 1.0 - math.exp(-h / v["tau_motor"])
    peak = v["motor_peak"]
    ks, bs = v["ks"], v["bs"]
    q = v["q"]
    phase = float(rng.uniform(0, q))
    enc_d = v.get("encoder_delay", 0.0)
    enc_gap = v.get("encoder_gap", 0.0)
    th = w = z = tm = 0.0
    phi = 0.0                  # brake rotor (backlash): starts centred on the shaft
    side = 0.0                 # +1 / -1: the shaft bears on that edge of the band
    theta_log = np.empty(n)
    motor_cmd = np.empty(n)
    hist_t: list[float] = []   # true angles at the sample times (for the delayed encoder)
    enc_prev = enc_now = 0.0
    follower = 0.0             # the encoder's side of its dead band
    tf = tau_f.tolist()
    tr_th, tr_w, tr_f, tr_m, tr_e, tr_b = ([] for _ in range(6))
    for k in range(n):
        hist_t.append(th)
        enc_true = _lagged(hist_t, k, enc_d) if enc_d > 0.0 else th
        if enc_gap > 0.0:
            half = 0.5 * enc_gap
            if enc_true - follower > half:
                follower = enc_true - half
            elif follower - enc_true > half:
                follower = enc_true + half
            enc_true = follower
        enc_prev, enc_now = enc_now, (math.floor((enc_true + phase) / q)
                                      - math.floor(phase / q)) * q
        theta_log[k] = enc_now  # sampled at t_k, with the transducer
        u = -ks * enc_now - bs * (enc_now - enc_prev) * RATE
        u = min(max(u, -peak), peak)
        motor_cmd[k] = u
        for j in range(k * FINE, (k + 1) * FINE):
            c = cap[j]
            tm += g_m * (u - tm)
            smooth = D * math.tanh(w / w0) + b * w + b2 * w * abs(w)
            slope = D * (1.0 - math.tanh(w / w0) ** 2) / w0 + b + 2 * b2 * abs(w)
            drive = tf[j] + tm - smooth + slope * w
            engaged = True
            if backlash:
                gap = th - phi
                if side == 0.0:
                    if gap >= gap_half and w > 0.0:
                        side = 1.0      # the shaft reaches an edge moving outwards
                    elif gap <= -gap_half and w < 0.0:
                        side = -1.0
                elif side * w < 0.0:
                    side = 0.0          # the shaft leaves the edge: the rotor is free
                engaged = side != 0.0
            if c <= 1e-12 * T:
                z = 0.0
                engaged = False
            if engaged:
                zmax = c / sig0
                r = abs(z) / zmax
                zs = 1.0 if z >= 0.0 else -1.0
                rn = r ** (nn - 1.0) / zmax if nn != 1.0 else 1.0 / zmax
                # implicit Euler of z' = omega - a z and J omega' = drive - F - slope omega,
                # F = sig0 z + sig1 z'; a (Bouc-Wen's rate factor) from the step's end speed:
                # a predictor with the start speed, then a corrector with the predicted one
                # (in steady sliding z then stays at its capacity exactly)
                w_end = w
                for _ in range(2):
                    a = rn * (beta * abs(w_end) + gam * w_end * zs)
                    den_z = 1.0 + h * max(a, 0.0)
                    z0c, e = z / den_z, h / den_z
                    w_end = (J / h * w + drive - K * z0c + sig1 * z / h) / (J / h + K * e + slope)
                w_new = w_end
                z_new = z0c + e * w_new
                F = sig0 * z_new + sig1 * (z_new - z) / h
                z = min(max(z_new, -zmax), zmax)  # past the capacity the brake slips
            else:
                if backlash:
                    z *= relax  # the free rotor's bristle relaxes
                w_new = (J / h * w + drive) / (J / h + slope)
                F = 0.0
            w = w_new
            th += h * w
            if backlash and side != 0.0:
                phi = th - side * gap_half
            if trace:
                tr_th.append(th)
                tr_w.append(w)
                tr_f.append(F)
                tr_m.append(tm)
                tr_e.append(engaged)
                tr_b.append(backlash and side == 0.0)
    # the external-torque transducer
    bb, aa = butter(2, v["fc"], fs=RATE * FINE)
    y = lfilter(bb, aa, tau_f)[::FINE].copy()
    t = np.arange(n) / RATE
    if "torque_sensor_delay" in hidden:
        y = _delayed(y, v["sensor_delay"], 1.0 / RATE)
    if "external_torque_offset" in hidden:
        y += v["offset"] + v["drift"] * t / max(t[-1], 1e-9)
    y += v["noise"] * rng.standard_normal(n)
    y = np.round(y / v["lsb"]) * v["lsb"]
    cols = {"t": t, "tau_ext": y, "motor_cmd": motor_cmd, "brake_current_cmd": i_cmd,
            "theta": theta_log}
    if trace:
        return cols, {"theta": np.array(tr_th), "w": np.array(tr_w), "F": np.array(tr_f),
                      "tau_motor": np.array(tr_m), "engaged": np.array(tr_e),
                      "in_band": np.array(tr_b),
                      "tau_ext": tau_f, "cap": np.array(cap), "h": h}
    return cols


def _lagged(hist: list[float], k: int, d: float) -> float:
    """The true angle ``d`` [s] before sample ``k`` (linear between samples)."""
    x = k - d * RATE
    if x <= 0.0:
        return hist[0]
    i = int(math.floor(x))
    f = x - i
    return hist[i] + f * (hist[min(i + 1, k)] - hist[i])


def make_case(hidden, seed: int, duration: float = 20.0, preset_name: str = PRESET):
    """(columns, truth) of one case; the seed and the hidden set fix every draw."""
    p = load_preset(preset_name)
    rng = np.random.default_rng([seed, STREAM_TAG, *[EFFECTS.index(e) for e in hidden]])
    v = draw_truth(hidden, rng, p)
    return simulate(v, duration, rng), v
