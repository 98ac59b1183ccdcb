"""The independent brake-rig data generator: recordings this project's simulator did not
produce (the runner that scores the calibration workflow on them:
:mod:`hapticgym.calibration.independent`).

Nothing here imports ``hapticgym.envs`` physics: the generator is written from the physics with
functional forms deliberately different from the project's (``envs/device/brake.py``,
``calibration/excitation.py``); numpy/scipy only.

Generator (prescribed-motion brake rig, simulated at ``FINE`` = 10 substeps per 1 kHz sample):

- torque level ``T tanh(c x)/tanh(c)`` of the normalised coil flux ``x`` (c drawn), not a cubic;
- friction direction from a stiff bristle (LuGre with constant g, presliding length 10 urad,
  well below an encoder count): an ideal Coulomb brake that holds its torque at rest;
- torque sensor: 2nd-order Butterworth (80-300 Hz), Gaussian noise 0.5-1.5 % of rated, 12-bit
  ADC over +-2 rated; encoder: ``floor`` counts of a CPR drawn from {2000, 4096, 10000, 65536}.

Hidden effects (names of the workflow's library; forms differ from the project's):

=====================  ======================================================================
``coulomb_drag``       ``D tanh(omega/omega0)``: smooth, zero at rest (the project's drag is a
                       Coulomb term that holds at rest)
``viscous_damping``    ``b omega + b2 omega|omega|``
``dahl_hysteresis``    Bouc-Wen presliding (exponent n 1.5-3, gamma 0.1-0.4) with LuGre bristle
                       damping sigma1 (not Dahl's exponential)
``electrical_lag``     RL coil behind a PI current amplifier with voltage limit (2nd order),
                       then an eddy-current flux lag (1st order)
``magnetic_hysteresis`` Prandtl-Ishlinskii (4 play operators) on the current, gap shaped by
                       ``sin(pi x)`` (the project: exponential branch switch, ``4x(1-x)``)
``backlash``           dead zone with a stiff contact spring-damper to a brake rotor of its own
                       inertia, Karnopp stick on the rotor (not a massless play operator)
``transport_delay``    fractional delay of the current command, 5-30 ms, exact box average on
                       the fine grid (the project: integer ticks)
``sensor_offset``      constant 2-6 % of rated, random sign, plus a slow drift of 0.3 %
=====================  ======================================================================

Excitation (own, not ``brake_excitation``): sinusoidal reversal packets ``A (1 - cos)`` of
several amplitudes at a mid and at zero current, a current staircase up and down under a
smoothed random-walk speed, slow and fast current ramps, a random-walk speed sweep up to
~6 rad/s at a mid and at zero current, rest with current steps, small reversals at high current;
the velocity is box-smoothed (10 ms) so reversals are smooth, not the triangles of the project.
"""

from __future__ import annotations

import math

import numpy as np
from hapticgym.envs.presets import load_preset  # start values only, no physics
from scipy.signal import butter, lfilter

from .draws import log_uniform

EFFECTS = ("coulomb_drag", "viscous_damping", "dahl_hysteresis", "electrical_lag",
           "magnetic_hysteresis", "backlash", "transport_delay", "sensor_offset")
PAIRS = (("coulomb_drag", "dahl_hysteresis"), ("electrical_lag", "sensor_offset"))
FINE = 10           # substeps per logged sample: 10 kHz physics for 1 kHz logging
RATE = 1000.0       # logging rate [Hz]
PRESET = "rossa_loadcell"
CPRS = (2000, 4096, 10000, 65536)
BASE = ("torque_saturation", "sensor_lowpass")
# Entropy tag of this generator's seed sequence: the 10000th prime, so a case seed draws other
# numbers here than in the other generators seeded with the same integer.
STREAM_TAG = 104729


# ---------------------------------------------------------------------------- truth
def check_hidden(hidden, effects) -> tuple:
    """``hidden`` as a tuple; an unknown name, or backlash with Dahl (not generated: a rotor
    with Bouc-Wen presliding), -> ValueError."""
    hidden = tuple(hidden)
    unknown = [h for h in hidden if h not in effects]
    if unknown:
        raise ValueError(f"unknown effect {unknown[0]!r}; allowed: {', '.join(effects)}")
    if "backlash" in hidden and "dahl_hysteresis" in hidden:
        raise ValueError("backlash with dahl_hysteresis is not generated (rotor + Bouc-Wen)")
    return hidden


def draw_coil(rng: np.random.Generator, i_r: float) -> dict:
    """A PI-driven RL coil with an eddy lag (``electrical_lag``): R, L, PI gains placing the
    closed loop at 3-10 Hz with damping 0.6-1, a 30 V limit, an eddy time constant of 4-20 ms."""
    R = 24.0 / i_r * float(rng.uniform(0.6, 0.9))   # ASSUMPTION: 24 V class coil
    L = R * log_uniform(rng, 0.005, 0.02)           # L/R 5-20 ms
    wn = 2 * math.pi * log_uniform(rng, 3.0, 10.0)  # closed-loop natural frequency
    zeta = float(rng.uniform(0.6, 1.0))
    return {"R": R, "L": L, "kp": max(2 * zeta * wn * L - R, 0.1 * R), "ki": wn * wn * L,
            "vmax": 30.0, "tau_eddy": log_uniform(rng, 0.004, 0.02)}


def draw_truth(hidden, rng: np.random.Generator, preset_torque: float = 0.11,
               preset_current: float = 0.29) -> dict:
    """Drawn parameters of one generator case (SI). Every size is an ASSUMPTION chosen to be
    visible above the drawn noise (0.5-1.5 % of rated torque)."""
    hidden = check_hidden(hidden, EFFECTS)
    # ASSUMPTION: rated torque 0.5-2x the preset's, so the preset only gives start values
    T = preset_torque * log_uniform(rng, 0.5, 2.0)
    cpr = int(rng.choice(CPRS))
    q = 2 * math.pi / cpr
    v = {
        "hidden": list(hidden), "T": T, "i_r": preset_current * float(rng.uniform(0.8, 1.25)),
        # ASSUMPTION: tanh curvature 0.4-1.6: level at half current 0.52-0.72 of rated
        "c": float(rng.uniform(0.4, 1.6)),
        "cpr": cpr, "q": q,
        "fc": log_uniform(rng, 80.0, 300.0),                 # sensor Butterworth cutoff [Hz]
        "noise": T * float(rng.uniform(0.005, 0.015)),
        "lsb": 4.0 * T / 4096.0,                     # ASSUMPTION: 12-bit ADC over +-2 rated
        "delta0": 1e-5,                              # base bristle length [rad], << a count
    }
    if "coulomb_drag" in hidden:
        v["drag"] = T * float(rng.uniform(0.03, 0.10))     # ASSUMPTION: 3-10 % of rated
        v["drag_w0"] = log_uniform(rng, 0.02, 0.1)                 # [rad/s] smoothing speed
    if "viscous_damping" in hidden:
        # ASSUMPTION: 8-20 % of rated at 6 rad/s, plus up to 30 % more from a quadratic term
        v["b"] = T / 6.0 * float(rng.uniform(0.08, 0.2))
        v["b2"] = v["b"] / 6.0 * float(rng.uniform(0.0, 0.3))
    if "dahl_hysteresis" in hidden:
        v["bw_delta"] = max(2 * q, 1e-3 * float(rng.uniform(3.0, 10.0)))  # presliding [rad]
        v["bw_n"] = float(rng.uniform(1.5, 3.0))
        v["bw_gamma"] = float(rng.uniform(0.1, 0.4))
        v["bw_tau1"] = 1e-3 * float(rng.uniform(0.1, 0.5))   # sigma1 / sigma0 [s]
    if "electrical_lag" in hidden:
        v.update(draw_coil(rng, v["i_r"]))
    if "magnetic_hysteresis" in hidden:
        v["mh_h"] = float(rng.uniform(0.025, 0.05))   # half-gap: gap 5-10 % of rated at peak
        v["mh_rho"] = float(rng.uniform(0.03, 0.1))   # play radius scale (fraction of i_r)
    if "backlash" in hidden:
        # ASSUMPTION: 2-6 mrad total, at least 2 counts of the drawn encoder
        v["gap"] = max(1e-3 * float(rng.uniform(2.0, 6.0)), 2 * q)
        v["J_r"] = 5e-6 * T / 0.11          # ASSUMPTION: small brake rotor [kg m^2]
        v["k_c"] = T / 5e-5                 # contact spring: 50 urad at rated torque
        v["c_c"] = 2 * 0.3 * math.sqrt(v["k_c"] * v["J_r"])   # damping ratio 0.3
    if "transport_delay" in hidden:
        d = float(rng.uniform(5.0, 30.0))
        if abs(d - round(d)) < 0.2:           # keep it clearly non-integer in samples
            d += 0.4
        v["delay"] = d * 1e-3
    if "sensor_offset" in hidden:
        v["offset"] = T * float(rng.uniform(0.02, 0.06)) * float(rng.choice([-1.0, 1.0]))
        v["drift"] = T * 0.003 * float(rng.choice([-1.0, 1.0]))  # over the recording
    return v


# ---------------------------------------------------------------------------- excitation
def excitation(duration: float, rng: np.random.Generator, i_r: float, q: float = 0.0):
    """Own brake-rig excitation. Returns ``(i_cmd, w_fine)``: the 1 kHz current command [A]
    (``n = duration * RATE`` samples) and the shaft velocity on the fine grid [rad/s]
    (``n * FINE`` samples, box-smoothed)."""
    h = 1.0 / (RATE * FINE)
    s = duration / 20.0
    n = int(round(duration * RATE))
    w_parts: list[np.ndarray] = []
    i_parts: list[np.ndarray] = []

    def j(lo=0.85, hi=1.15):
        return float(rng.uniform(lo, hi))

    def push(w, i_level):
        w = np.asarray(w, float)
        w_parts.append(w)
        i_parts.append(np.broadcast_to(np.asarray(i_level, float), w.shape).copy())

    def hold(T, w0, i_level):
        push(np.full(max(1, int(T * s / h)), w0), i_level)

    def packet(A, i_level, cycles):
        """Sinusoidal reversals: theta = A (1 - cos 2 pi f t), peak speed clip(10 A, .3, 2.5)."""
        A = max(A, 3 * q)
        v = float(np.clip(10 * A, 0.3, 2.5))
        f = v / (2 * math.pi * A)
        tt = np.arange(int(cycles / f / h)) * h
        push(A * 2 * math.pi * f * np.sin(2 * math.pi * f * tt), i_level)

    def walk(T, vmax, i_level, vmin=0.0, flips=2):
        """Smoothed random walk of the speed: knots every 0.25-0.5 s, cosine blends."""
        m = max(2, int(T * s / h))
        knots = [0.0]
        while knots[-1] < m * h:
            knots.append(knots[-1] + rng.uniform(0.25, 0.5))
        vals = rng.uniform(vmin, vmax, len(knots)) * rng.choice([-1, 1])
        if flips:  # sign flips at random knots
            sgn = np.ones(len(knots))
            for k in rng.choice(np.arange(1, len(knots)), size=min(flips, len(knots) - 1),
                                replace=False):
                sgn[k:] *= -1
            vals = np.abs(vals) * sgn
        tt = np.arange(m) * h
        k = np.clip(np.searchsorted(knots, tt, side="right") - 1, 0, len(knots) - 2)
        u = (tt - np.asarray(knots)[k]) / (np.asarray(knots)[k + 1] - np.asarray(knots)[k])
        sm = 0.5 - 0.5 * np.cos(np.pi * u)
        push(vals[k] + (vals[k + 1] - vals[k]) * sm, i_level)

    cyc = 2 if s >= 0.75 else 1
    hold(0.4, 0.0, 0.0)                                   # rest at zero current: offset
    for A in (0.004, 0.012, 0.04, 0.12, 0.35):            # reversals, several amplitudes
        packet(A * j(), 0.55 * i_r * j(0.95, 1.05), cyc if A < 0.1 else 1)
    for A in (0.03, 0.25):                                # reversals at zero current: drag
        packet(A * j(), 0.0, 1)
    # current staircase, up and down steps of several sizes, under a random-walk speed
    levels = np.array([0.3, 0.7, 1.0, 0.5, 0.15, 0.85, 0.4, 0.0, 0.6, 0.25])
    levels = np.clip(levels * rng.uniform(0.92, 1.0, len(levels)), 0, 1)
    m_step = max(1, int(0.45 * s / h))
    seg_i = np.repeat(levels * i_r, m_step)
    before = len(w_parts)
    walk(0.45 * len(levels), 3.0, 0.0, vmin=0.4, flips=2)
    ww = w_parts[before]
    ww = np.sign(ww) * np.maximum(np.abs(ww), 0.4)   # keep sliding (no zero crossings dwell)
    m = min(len(ww), len(seg_i))
    w_parts[before] = ww[:m]
    i_parts[before] = seg_i[:m]
    # slow current triangle at constant speed, then a fast one
    for T, w0 in ((2.4, -0.8 * j()), (0.5, 1.5 * j())):
        m = max(2, int(T * s / h))
        tri = np.concatenate([np.linspace(0, i_r, m // 2), np.linspace(i_r, 0, m - m // 2)])
        push(np.full(m, w0), tri)
    # speed sweep (random walk up to ~6 rad/s) at a mid and at zero current
    walk(2.6, 6.0, 0.4 * i_r * j(0.9, 1.1), flips=3)
    walk(1.2, 6.0, 0.0, flips=1)
    # rest with current steps (the brake holds its torque while stuck)
    hold(0.25, 0.0, 0.0)
    hold(0.15, 0.6, 0.5 * i_r)                             # slide, then stop and step
    for lv in (0.9, 0.3, 0.6, 0.0):
        hold(0.35, 0.0, lv * i_r)
    for A in (0.006, 0.05):                               # small reversals at high current
        packet(A * j(), 0.9 * i_r, cyc)
    w = np.concatenate(w_parts)
    i_f = np.concatenate(i_parts)
    # stretch/trim to the duration, then box-smooth the velocity over 10 ms
    nf = n * FINE
    if len(w) < nf:
        w = np.concatenate([w, np.zeros(nf - len(w))])
        i_f = np.concatenate([i_f, np.zeros(nf - len(i_f))])
    w, i_f = w[:nf], i_f[:nf]
    kb = int(0.01 / h)
    w = np.convolve(w, np.ones(kb) / kb, mode="same")
    i_cmd = i_f[::FINE].copy()          # the 1 kHz command (ZOH on the fine grid)
    return i_cmd, w


# ---------------------------------------------------------------------------- physics
def torque_level(x: np.ndarray, c: float) -> np.ndarray:
    """Normalised torque level tanh(c x)/tanh(c) of the normalised flux x (saturating)."""
    return np.tanh(c * np.clip(x, 0.0, None)) / math.tanh(c)


def delayed_command(i_cmd: np.ndarray, delay: float) -> np.ndarray:
    """The ZOH command delayed by ``delay`` [s] (fractional), box-averaged over each fine
    substep (exact: a cumulative integral differenced)."""
    h = 1.0 / (RATE * FINE)
    nf = len(i_cmd) * FINE
    edges = np.arange(nf + 1) * h - delay          # fine-step edges, shifted back
    dt = 1.0 / RATE

    def integral(t):  # integral of the ZOH command from 0 to t (command 0 before 0)
        t = np.clip(t, 0.0, len(i_cmd) * dt)
        k = np.minimum((t / dt).astype(int), len(i_cmd) - 1)
        cum = np.concatenate([[0.0], np.cumsum(i_cmd) * dt])
        return cum[k] + i_cmd[k] * (t - k * dt)

    return np.diff(integral(edges)) / h


def brake_capacity(i_cmd: np.ndarray, v: dict):
    """The brake's torque capacity on the fine grid [N·m] from the 1 kHz current command
    (delayed, through the coil, on the tanh curve, with the play-operator hysteresis, as
    ``v["hidden"]`` says). Returns ``(capacity, coil input, coil current)`` on the fine grid."""
    hidden = set(v["hidden"])
    i_in = delayed_command(i_cmd, v.get("delay", 0.0)) if "transport_delay" in hidden \
        else np.repeat(i_cmd, FINE)
    cur = coil_current(i_in, v) if "electrical_lag" in hidden else i_in
    x = cur / v["i_r"]
    level = v["T"] * torque_level(x, v["c"])
    if "magnetic_hysteresis" in hidden:
        m = play_hysteresis(x, v["mh_rho"])
        level = level + v["T"] * v["mh_h"] * np.sin(np.pi * np.clip(x, 0.0, 1.0)) * m
    return np.clip(level, 0.0, None), i_in, cur


def coil_current(i_in: np.ndarray, v: dict) -> np.ndarray:
    """RL coil behind a PI current amplifier with a voltage limit (semi-implicit Euler on the
    fine grid, anti-windup by clamping), then a first-order eddy-current flux lag (exact)."""
    h = 1.0 / (RATE * FINE)
    R, L, kp, ki, vmax = v["R"], v["L"], v["kp"], v["ki"], v["vmax"]
    out = np.empty(len(i_in))
    i = 0.0
    integ = 0.0
    a = h / L
    for k, ref in enumerate(i_in.tolist()):
        e = ref - i
        u = kp * e + integ
        if u > vmax:
            u = vmax
        elif u < -vmax:
            u = -vmax
        else:
            integ += ki * e * h
        i = (i + a * u) / (1.0 + a * R)     # implicit in the resistive term
        out[k] = i
    g = math.exp(-h / v["tau_eddy"])
    return lfilter([1 - g], [1, -g], out)


def play_hysteresis(x: np.ndarray, rho: float) -> np.ndarray:
    """Prandtl-Ishlinskii state in [-1, 1]: mean of 4 normalised play operators of radii
    rho*(0.3, 0.6, 1.0, 1.6) on x (-1 on a rising branch, +1 on a falling one)."""
    radii = rho * np.array([0.3, 0.6, 1.0, 1.6])
    out = np.empty(len(x))
    r = radii.tolist()
    y = [float(x[0])] * 4  # start neutral at the first value
    for k, xk in enumerate(x.tolist()):
        m = 0.0
        for jj in range(4):
            if xk - y[jj] > r[jj]:
                y[jj] = xk - r[jj]
            elif y[jj] - xk > r[jj]:
                y[jj] = xk + r[jj]
            m += (y[jj] - xk) / r[jj]
        out[k] = m / 4.0
    return out


def bristle_friction(theta: np.ndarray, w: np.ndarray, cap: np.ndarray, v: dict) -> np.ndarray:
    """Friction on a prescribed shaft [N·m]: stiff LuGre bristle (base: an ideal Coulomb brake
    holding its torque at rest) or, with ``dahl_hysteresis``, Bouc-Wen presliding plus bristle
    damping. ``cap`` is the current-dependent capacity per fine step."""
    T = v["T"]
    n = len(theta)
    out = np.empty(n)
    F = 0.0
    dth = np.diff(theta, prepend=theta[0]).tolist()
    capl = cap.tolist()
    if "dahl_hysteresis" not in v["hidden"]:
        sig = T / v["delta0"]
        for k in range(n):
            c = capl[k]
            dx = dth[k]
            if c <= 0.0:
                F = 0.0
            elif dx != 0.0:
                fs = c if dx > 0 else -c
                F = fs + (F - fs) * math.exp(-sig * abs(dx) / c)
            if F > c:
                F = c
            elif F < -c:
                F = -c
            out[k] = F
        return out
    sig = T / v["bw_delta"]
    nn, gam = v["bw_n"], v["bw_gamma"]
    beta = 1.0 - gam
    h = 1.0 / (RATE * FINE)
    tau1 = v["bw_tau1"]
    for k in range(n):
        c = capl[k]
        dx = dth[k]
        F0 = F
        if c <= 0.0:
            F = 0.0
        elif dx != 0.0:
            d_eff = c / sig
            if abs(dx) > 8 * d_eff:
                F = c if dx > 0 else -c
            else:
                m = max(1, int(math.ceil(abs(dx) / (0.1 * d_eff))))
                du = dx / m
                for _ in range(m):  # RK2 (midpoint) on dF/dx
                    def g(Fv):
                        s = min(abs(Fv) / c, 1.0)
                        sg = 1.0 if du * Fv > 0 else -1.0
                        return sig * (1.0 - (beta * sg + gam) * s ** nn)
                    Fm = F + 0.5 * du * g(F)
                    F = F + du * g(Fm)
        if F > c:
            F = c
        elif F < -c:
            F = -c
        # LuGre bristle damping: sigma1 * dz/dt = tau1 * dF/dt (zero in steady sliding)
        out[k] = F + tau1 * (F - F0) / h
    return out


def backlash_friction(theta: np.ndarray, w: np.ndarray, cap: np.ndarray, extra, v: dict):
    """Shaft -> dead zone with a stiff contact spring-damper -> brake rotor of inertia J_r with
    Karnopp stick friction (capacity ``cap``) and the smooth torques ``extra(omega_r)`` (returns
    value and slope). Implicit Euler. Returns the housing torque F + extra(omega_r) [N·m]."""
    h = 1.0 / (RATE * FINE)
    g = 0.5 * v["gap"]
    J, kc, cc = v["J_r"], v["k_c"], v["c_c"]
    phi = float(theta[0])
    wr = 0.0
    out = np.empty(len(theta))
    thl, wl, capl = theta.tolist(), w.tolist(), cap.tolist()
    for k in range(len(thl)):
        th, ws, c = thl[k], wl[k], capl[k]
        de, dslope = extra(wr)
        e_pred = th - phi - h * wr
        side = 1.0 if e_pred > g else (-1.0 if e_pred < -g else 0.0)
        for _ in range(2):
            if side != 0.0:
                A = kc * (th - phi - g * side) + cc * ws
                B = kc * h + cc
            else:
                A = B = 0.0
            # J (wr' - wr)/h = A - B wr' - F - (de + dslope (wr' - wr))
            rhs = J * wr / h + A - de + dslope * wr
            den = J / h + B + dslope
            f_stick = rhs
            if c > 0 and abs(f_stick) <= c:
                F, wn = f_stick, 0.0
            else:
                F = (c if f_stick > 0 else -c) if c > 0 else 0.0
                wn = (rhs - F) / den
            if side != 0.0 and side * (A - B * wn) < 0.0:
                side = 0.0  # a contact cannot pull: free instead
                continue
            break
        phi += h * wn
        wr = wn
        de2, _ = extra(wr)
        out[k] = F + de2
    return out


DIAGNOSES = {
    "exact_angle": "log the true angle instead of the encoder's",
    "first_order_sensor": "a first-order torque sensor (the fitted form) instead of Butterworth",
    "stiff_bristle": "base bristle length 0.1 urad instead of 10 urad (presliding removed)",
}


def simulate(v: dict, duration: float, rng: np.random.Generator, trace: bool = False,
             diagnose=()):
    """One recording of the generator with the drawn truth ``v``: dict of the logged columns
    (t, theta, brake_current_cmd, tau_brake) and, with ``trace``, the fine-grid internals.
    ``diagnose`` (names of :data:`DIAGNOSES`) swaps parts of the base model for the fitting
    model's forms, every random draw staying the same: what that difference costs the
    workflow."""
    diagnose = set(diagnose)
    unknown = diagnose - set(DIAGNOSES)
    if unknown:
        raise ValueError(f"unknown diagnosis {sorted(unknown)}; known: {sorted(DIAGNOSES)}")
    exact_angle = "exact_angle" in diagnose
    if "stiff_bristle" in diagnose:
        v = {**v, "delta0": 1e-7}
    hidden = set(v["hidden"])
    i_r = v["i_r"]
    i_cmd, w = excitation(duration, rng, i_r, v["q"])
    h = 1.0 / (RATE * FINE)
    theta = np.concatenate([[0.0], np.cumsum(w[:-1]) * h])
    cap, i_in, cur = brake_capacity(i_cmd, v)

    def extra(om):
        """Smooth torques on the brake rotor: value and slope d/domega."""
        val = slope = 0.0
        if "coulomb_drag" in hidden:
            th_ = math.tanh(om / v["drag_w0"])
            val += v["drag"] * th_
            slope += v["drag"] * (1 - th_ * th_) / v["drag_w0"]
        if "viscous_damping" in hidden:
            val += v["b"] * om + v["b2"] * om * abs(om)
            slope += v["b"] + 2 * v["b2"] * abs(om)
        return val, slope

    if "backlash" in hidden:
        tau = backlash_friction(theta, w, cap, extra, v)
    else:
        tau = bristle_friction(theta, w, cap, v)
        if "coulomb_drag" in hidden:
            tau = tau + v["drag"] * np.tanh(w / v["drag_w0"])
        if "viscous_damping" in hidden:
            tau = tau + v["b"] * w + v["b2"] * w * np.abs(w)
    bb, aa = butter(1 if "first_order_sensor" in diagnose else 2, v["fc"], fs=RATE * FINE)
    sensed = lfilter(bb, aa, tau)
    n = len(i_cmd)
    t = np.arange(n) / RATE
    y = sensed[::FINE].copy()
    if "sensor_offset" in hidden:
        y += v["offset"] + v["drift"] * t / max(t[-1], 1e-9)
    y += v["noise"] * rng.standard_normal(n)
    y = np.round(y / v["lsb"]) * v["lsb"]
    q = v["q"]
    phase = float(rng.uniform(0, q))                 # encoder index phase
    th_log = theta[::FINE]
    th_m = (np.floor((th_log + phase) / q) - math.floor(phase / q)) * q
    cols = {"t": t, "theta": th_log.copy() if exact_angle else th_m,
            "brake_current_cmd": i_cmd, "tau_brake": y}
    if trace:
        return cols, {"theta": theta, "w": w, "cap": cap, "tau": tau, "i_in": i_in,
                      "current": cur, "sensed": sensed, "h": h}
    return cols


def make_case(hidden, seed: int, duration: float = 20.0, preset_name: str = PRESET,
              diagnose=()):
    """(columns, truth) of one case; the seed and the hidden set fix every draw."""
    p = load_preset(preset_name)
    rng = np.random.default_rng([seed, STREAM_TAG, *[EFFECTS.index(e) for e in hidden]])
    v = draw_truth(hidden, rng, p.brake.rated_torque, p.brake.rated_current)
    return simulate(v, duration, rng, diagnose=diagnose), v
