"""Metrics (docs/design.md, metrics): one definition each, used by every evaluation and by the env's reward.

Notation: tau_d desired torque, tau_b and tau_m the actual brake and motor torques on the rotor,
tau_r = tau_b + tau_m. Per-tick terms are defined here first; episode metrics are built from
the same functions.
"""

from __future__ import annotations

import math as _math

import numpy as _np

# ----------------------------------------------------------------------------- per-tick terms
ENGAGE_FRACTION = 0.05  # brake counts as engaged when its capacity exceeds 5 % of rated torque


def rendering_term(tau_r: float, tau_d: float) -> float:
    """Squared rendering error (tau_r - tau_d)^2 [N²·m²] (counted during contact)."""
    e = tau_r - tau_d
    return e * e


def stiction_term(tau_b: float, tau_d: float) -> float:
    """Brake torque opposing the desired torque, max(0, -sgn(tau_d) tau_b) [N·m]; with
    tau_d = 0 any brake torque is unwanted, |tau_b|."""
    if tau_d > 0.0:
        return -tau_b if tau_b < 0.0 else 0.0
    if tau_d < 0.0:
        return tau_b if tau_b > 0.0 else 0.0
    return -tau_b if tau_b < 0.0 else tau_b


def brake_engaged(capacity: float, rated_torque: float, drag: float = 0.0) -> bool:
    """Brake engaged: current-dependent capacity above ENGAGE_FRACTION of rated torque."""
    return capacity - drag > ENGAGE_FRACTION * rated_torque


def chatter_term(engaged: bool, was_engaged: bool) -> float:
    """1 for an engage/disengage transition of the brake this tick, else 0."""
    return 1.0 if engaged != was_engaged else 0.0


# ASSUMPTION: the reward judges a torque error against the torque the object asks for, never
# against less than RENDERING_FLOOR x the rated brake torque (0.25 x 110 mN·m = 27.5 mN·m on
# rossa_loadcell, a third to a half of its users' press torques), and counts it up to
# RENDERING_CAP times that (docs/environments/index.md, "Reward").
RENDERING_FLOOR = 0.25
RENDERING_CAP = 2.0


# ASSUMPTION: on the way to the object (every tick before the episode's first contact, where
# tau_d = 0) the error is judged against APPROACH_FLOOR x the rated brake torque (5 %: 5.5
# mN·m on rossa_loadcell, the level below which the brake counts as off; the users approach
# with 5-12 mN·m), not RENDERING_FLOOR: the object asks for nothing there, and any torque
# resists the approaching hand. Against the contact floor a resistance of 5 mN·m cost 0.03 per
# second and slowed the hand enough to soften the hit: it raised loadcell_deltaF's return on
# the held-out users by 0.06 (docs/results.md, "A reward that paid for holding the hand back").
APPROACH_FLOOR = ENGAGE_FRACTION


def approach_floor(preset) -> float:
    """The torque [N·m] the reward's rendering error is judged against before the episode's
    first contact: :data:`APPROACH_FLOOR` x the rated brake torque."""
    return APPROACH_FLOOR * preset.brake.rated_torque


def rendering_floor(preset) -> float:
    """The smallest torque [N·m] the reward's rendering error is judged against:
    :data:`RENDERING_FLOOR` x the rated brake torque."""
    return RENDERING_FLOOR * preset.brake.rated_torque


def reward_rendering_term(tau_r: float, tau_d: float, floor: float) -> float:
    """The reward's rendering term [-]: the squared error relative to the desired torque,
    (tau_r - tau_d)^2 / (tau_d^2 + floor^2), counted up to :data:`RENDERING_CAP` squared.

    Relative, as the scored rendering error is (:func:`rendering_error`): a wall rendered
    alpha times too stiff costs (alpha - 1)^2 in a static hold, one rendered alpha times too
    soft (1/alpha - 1)^2, up to the cap. An absolute error would charge a too-stiff wall at most
    the user's force squared (the stiffer the wall, the shallower the handle and the smaller
    tau_d = K x), so it pays for walls rendered stiffer than asked. ``floor``
    (:func:`rendering_floor`) keeps the free space (tau_d = 0) and the first and last ticks of a
    contact from being judged against a vanishing torque; before the episode's first contact
    the env passes :func:`approach_floor` instead."""
    e = tau_r - tau_d
    r = e * e / (tau_d * tau_d + floor * floor)
    return r if r < RENDERING_CAP * RENDERING_CAP else RENDERING_CAP * RENDERING_CAP


def tick_terms(tau_b: float, tau_m: float, tau_d: float, capacity: float, drag: float,
               rated_torque: float, was_engaged: bool, motor_copper: float,
               brake_copper: float, floor: float) -> tuple[float, float, bool, float, float]:
    """The per-tick terms in one call (the env's hot path): ``(reward_rendering_term(tau_b +
    tau_m, tau_d, floor), stiction_term(tau_b, tau_d), brake_engaged(capacity,
    rated_torque, drag), chatter_term(engaged, was_engaged), energy_term(motor_copper,
    brake_copper))``, the same arithmetic as those functions (tests/test_metrics.py checks them
    equal)."""
    e = tau_b + tau_m - tau_d
    rend = e * e / (tau_d * tau_d + floor * floor)
    if rend > RENDERING_CAP * RENDERING_CAP:
        rend = RENDERING_CAP * RENDERING_CAP
    if tau_d > 0.0:
        stic = -tau_b if tau_b < 0.0 else 0.0
    elif tau_d < 0.0:
        stic = tau_b if tau_b > 0.0 else 0.0
    else:
        stic = -tau_b if tau_b < 0.0 else tau_b
    engaged = capacity - drag > ENGAGE_FRACTION * rated_torque
    return (rend, stic, engaged, 1.0 if engaged != was_engaged else 0.0,
            motor_copper + brake_copper)


# ------------------------------------------------------------------ energy and reward scaling
REWARD_TERMS = ("rendering", "stiction", "chatter", "energy", "termination", "vibration")

# ASSUMPTION: one engage/disengage transition of the brake costs as much as 0.1 s of rendering
# error equal to the rated brake torque (so ~10 transitions in one press are "O(1)-bad").
CHATTER_COST = 0.1


# ASSUMPTION: the vibration term charges T_v * integral of (d tau_r/dt / tau_n)^2 dt with
# T_v = 10 us: at a 1 kHz control rate 0.01 (delta tau_r / tau_n)^2 per tick. Summed over an
# episode of the held-out users on walls of 50-80 N·m/rad (rossa_loadcell), (delta tau_r /
# tau_n)^2 is ~170 for motor_only (its wall oscillates in 87 % of the holds), 23 for
# loadcell_deltaF and 2 for constant_ratio: with T_v an oscillating wall costs more than it
# saves in rendering error, and a split that does not oscillate pays ~0.02-0.2.
VIBRATION_TIME = 1e-5


def vibration_term(tau_r: float, prev_tau_r: float, rated_torque: float) -> float:
    """Squared change of the rendered torque tau_b + tau_m [N·m] over a tick, normalised by
    the rated brake torque [-] (a wall that buzzes or oscillates; ``prev_tau_r`` is 0 on an
    episode's first tick)."""
    d = (tau_r - prev_tau_r) / rated_torque
    return d * d


def energy_term(motor_copper: float, brake_copper: float) -> float:
    """Electrical energy dissipated over a tick [J]: motor armature plus brake coil I²R losses."""
    return motor_copper + brake_copper


def termination_rate(preset) -> float:
    """Cost per second [1/s, in reward units] charged for the time an episode that left the
    valid range did not run: the worst the actuators can do while it runs, i.e. the rendering
    error at its cap (:data:`RENDERING_CAP` squared), a fully engaged brake against tau_d
    (capacity tau_c: rated torque with its magnetic-hysteresis margin, plus drag) and both
    actuators at full current, RENDERING_CAP^2 + tau_c / tau_n + 1. So ending an episode
    early never costs less than finishing it with the worst torque error, stiction and power
    the actuators can produce (chatter and vibration excepted: a split that chatters or buzzes
    at every tick still scores worse). Without it the per-tick costs, all >= 0, make leaving
    the valid range, e.g. by pushing the handle away before contact, the best strategy."""
    b = preset.brake
    cap = b.rated_torque * (1.0 + b.magnetic_hysteresis_width) + b.drag_torque
    return RENDERING_CAP * RENDERING_CAP + cap / b.rated_torque + 1.0


def termination_term(preset, remaining: float) -> float:
    """Charge for an episode that left the valid range with ``remaining`` [s] of its protocol
    unrun (:func:`termination_rate` x remaining); 0 for an episode that runs to its end."""
    return termination_rate(preset) * (remaining if remaining > 0.0 else 0.0)


def reference_power(preset) -> float:
    """Both actuators at full current [W]: R_m I_max² + R_coil I_rated² (energy normaliser)."""
    m, b = preset.motor, preset.brake
    return m.resistance * m.max_current ** 2 + b.coil_resistance * b.rated_current ** 2


def reward_scales(preset) -> dict[str, float]:
    """Factors that turn the per-tick terms into O(1)-per-episode reward terms.

    rendering (:func:`reward_rendering_term`, already relative) is integrated over the tick
    (x dt), so an error equal to the desired torque held for 1 s costs 1; stiction |tau_b| is
    normalised by the rated brake torque and integrated, so the rated torque against tau_d for
    1 s costs 1;
    chatter counts transitions at :data:`CHATTER_COST` each; energy [J] is divided by
    :func:`reference_power` x 1 s; vibration (:func:`vibration_term`, already normalised) is
    divided by dt (a torque rate, integrated) times :data:`VIBRATION_TIME`, so that a smooth
    oscillation costs the same at every control rate.
    """
    tn = preset.brake.rated_torque
    dt = preset.dt
    return {"rendering": dt, "stiction": dt / tn, "chatter": CHATTER_COST,
            "energy": 1.0 / reference_power(preset), "termination": 1.0,
            "vibration": VIBRATION_TIME / dt}


def episode_sums(steps) -> dict[str, float]:
    """Sum each reward term over an iterable of per-step mappings (e.g. the env's infos)."""
    out = dict.fromkeys(REWARD_TERMS, 0.0)
    for s in steps:
        for k in REWARD_TERMS:
            out[k] += s[k]
    return out


# ============================================================================= episode metrics
# (evaluation, leaderboard, paper claims.) Built from the per-tick terms above; each
# takes per-tick arrays of one episode (SI units, one sample per control tick of length dt).

HF_CUTOFF = 50.0        # Hz, chatter's high-frequency torque share (docs/design.md, metrics: "e.g. 50 Hz")
RELEASE_FRACTION = 0.02  # handle "moves out" once it left 2 % of its depth (ASSUMPTION)


def _contact(tau_d, contact=None):
    tau_d = _np.asarray(tau_d, dtype=float)
    return tau_d != 0.0 if contact is None else _np.asarray(contact, dtype=bool)


def rendering_error(tau_r, tau_d, contact=None) -> float:
    """RMS(tau_r - tau_d) / RMS(tau_d) over contact (docs/design.md, metrics) [-]; NaN without contact."""
    m = _contact(tau_d, contact)
    td = _np.asarray(tau_d, dtype=float)[m]
    if td.size == 0:
        return float("nan")
    tr = _np.asarray(tau_r, dtype=float)[m]
    den = _math.sqrt(float(_np.mean(td * td)))
    num = _math.sqrt(float(_np.mean([rendering_term(a, b) for a, b in zip(tr, td)])))
    return num / den if den > 0 else float("nan")


def stiction(tau_b, tau_d, dt: float, contact=None) -> tuple[float, float]:
    """(impulse [N·m·s], peak [N·m]) of the brake torque opposing tau_d, the integral and the
    maximum of :func:`stiction_term` over contact (tau_d != 0)."""
    td = _np.asarray(tau_d, dtype=float)
    m = _contact(td, contact) & (td != 0.0)
    terms = [stiction_term(a, b) for a, b in zip(_np.asarray(tau_b, dtype=float)[m], td[m])]
    if not terms:
        return 0.0, 0.0
    return float(sum(terms) * dt), float(max(terms))


def release_delay(t, theta, tau_d, tau_user, release_mask, surface: float | None = None) -> float:
    """Time [s] from the moment the user's force into the object drops below abs(tau_d) (the
    user wants out; searched from the first ``release_mask`` sample, i.e. once the scripted user
    starts releasing) to the moment the handle has moved out by RELEASE_FRACTION of its depth.
    The depth is measured from ``surface``, the object's surface angle [rad] (without it, from
    the angle at first contact); "out" is the way the object pushes, the sign of tau_d (the
    angle at first contact can lie deeper than the handle's rest in the object when it hits
    fast, so the way out is not read off it). 0 when the handle is out of the object during
    the release before the user's force has dropped below abs(tau_d): a device that renders
    more than tau_d balances the user's force with its own and lets the handle follow the hand
    out (an error of rendering, not of release). NaN when the handle never moves out (the user
    stays stuck) or the user never wants out."""
    t = _np.asarray(t, dtype=float)
    th = _np.asarray(theta, dtype=float)
    td = _np.asarray(tau_d, dtype=float)
    fu = _np.asarray(tau_user, dtype=float)
    rel = _np.asarray(release_mask, dtype=bool)
    touch = _np.flatnonzero(td != 0.0)
    start = _np.flatnonzero(rel)
    if touch.size == 0 or start.size == 0:
        return float("nan")
    if surface is None:
        surface = th[touch[0]]
    want = None
    for i in range(start[0], len(t)):
        if td[i] != 0.0 and -_np.sign(td[i]) * fu[i] < abs(td[i]):
            want = i
            break
    if want is None:
        return 0.0 if bool(_np.any(td[start[0]:] == 0.0)) else float("nan")
    depth = abs(th[want] - surface)
    inward = -_np.sign(td[want])
    target = th[want] - inward * max(RELEASE_FRACTION * depth, 1e-9)
    out = _np.flatnonzero(inward * (th[want:] - target) <= 0.0)
    return float(t[want + out[0]] - t[want]) if out.size else float("nan")


def chatter_rate(capacity, rated_torque: float, drag: float, dt: float, contact) -> float:
    """Brake engage/disengage transitions per second during contact [1/s]
    (:func:`brake_engaged`, :func:`chatter_term`)."""
    m = _np.asarray(contact, dtype=bool)
    if not m.any():
        return 0.0
    cap = _np.asarray(capacity, dtype=float)
    n = 0.0
    was = brake_engaged(cap[0], rated_torque, drag)
    for i in range(1, len(cap)):
        e = brake_engaged(cap[i], rated_torque, drag)
        if m[i]:
            n += chatter_term(e, was)
        was = e
    return n / (m.sum() * dt)


def _longest_run(mask):
    m = _np.concatenate(([False], _np.asarray(mask, dtype=bool), [False]))
    d = _np.diff(m.astype(int))
    starts, ends = _np.flatnonzero(d == 1), _np.flatnonzero(d == -1)
    if starts.size == 0:
        return slice(0, 0)
    k = int(_np.argmax(ends - starts))
    return slice(int(starts[k]), int(ends[k]))


def high_frequency_share(tau_r, dt: float, contact, cutoff: float = HF_CUTOFF) -> float:
    """Share of the rendered-torque power above ``cutoff`` [Hz] over the longest contact
    segment (linear trend removed, periodogram) [-]; NaN if the segment is too short."""
    from scipy.signal import periodogram

    seg = _np.asarray(tau_r, dtype=float)[_longest_run(contact)]
    if seg.size < max(16, int(4.0 / (cutoff * dt))):
        return float("nan")
    f, p = periodogram(seg, fs=1.0 / dt, detrend="linear", window="hann")
    tot = float(p[1:].sum())
    return float(p[f > cutoff].sum()) / tot if tot > 0 else 0.0


def transparency(tau_r, moment_arm: float, skip: int = 0) -> tuple[float, float]:
    """Free space: mean resistive torque abs(tau_b + tau_m) [N·m] and the force at the moment
    arm [N] (Dills et al. §III.C reports 0.06-0.15 N), after ``skip`` initial samples."""
    a = _np.abs(_np.asarray(tau_r, dtype=float)[skip:])
    m = float(a.mean()) if a.size else float("nan")
    return m, m / moment_arm


def approach_torque(tau_r, contact) -> float:
    """Mean abs(tau_b + tau_m) [N·m] on the way to the object: every tick before the first one
    in contact. The object asks for no torque there, so anything rendered is resistance in
    free space, felt by the user and slowing the approach; NaN when the first tick is in
    contact."""
    a = _np.abs(_np.asarray(tau_r, dtype=float))
    hit = _np.flatnonzero(_np.asarray(contact, dtype=bool))
    n = int(hit[0]) if hit.size else a.size
    return float(a[:n].mean()) if n else float("nan")


def impedance(theta, torque, dt: float, segment: float = 1.0):
    """Impedance torque/angle from a chirp: Welch cross-spectral estimate (Hann window, 50 %
    overlap, scipy.signal; Dills et al. Fig. 8), H(f) = P_theta,torque / P_theta,theta [N·m/rad].
    Returns (f [Hz], H complex)."""
    from scipy.signal import csd, welch

    fs = 1.0 / dt
    n = min(len(theta), max(16, round(segment * fs)))
    th = _np.asarray(theta, dtype=float)
    tq = _np.asarray(torque, dtype=float)
    f, pxx = welch(th, fs=fs, window="hann", nperseg=n, noverlap=n // 2)
    _, pxy = csd(th, tq, fs=fs, window="hann", nperseg=n, noverlap=n // 2)
    with _np.errstate(divide="ignore", invalid="ignore"):
        return f, pxy / pxx


def bandwidth(f, H, stiffness: float, f_lo: float, f_hi: float, tol_db: float = 3.0,
              tol_deg: float = 45.0) -> float:
    """Rendering bandwidth against the ideal virtual spring [Hz]: the highest frequency in
    [f_lo, f_hi] up to which |H|/K stays within ±tol_db and the phase within ±tol_deg (f_hi
    when the whole band passes, i.e. "at least f_hi"; 0 when already f_lo fails)."""
    f = _np.asarray(f)
    sel = (f >= f_lo) & (f <= f_hi)
    last = 0.0
    for fi, h in zip(f[sel], _np.asarray(H)[sel]):
        mag = 20.0 * _math.log10(max(abs(h), 1e-300) / stiffness)
        ph = _math.degrees(_math.atan2(h.imag, h.real))
        if abs(mag) > tol_db or abs(ph) > tol_deg:
            return last
        last = float(fi)
    return float(f_hi) if sel.any() else float("nan")


def motor_dissipation_share(tau_m, tau_b, omega, dt: float) -> float:
    """Share of the energy absorbed by the actuators that the motor absorbs [-] (Rossa, Lozada & Micaelli §5:
    under power flow "the motor is rarely used to dissipate energy"); NaN if none absorbed."""
    w = _np.asarray(omega, dtype=float)
    pm = _np.maximum(0.0, -_np.asarray(tau_m, dtype=float) * w).sum() * dt
    pb = _np.maximum(0.0, -_np.asarray(tau_b, dtype=float) * w).sum() * dt
    return float(pm / (pm + pb)) if pm + pb > 0 else float("nan")


def energy(device) -> dict[str, float]:
    """Electrical energy of an episode [J] from a HybridDevice's bookkeeping: motor drive
    integral v i (negative: regenerated), motor and brake-coil copper losses R i^2."""
    return {"motor_drive_J": float(device.motor_electrical),
            "motor_copper_J": float(device.motor_copper),
            "brake_copper_J": float(device.brake_copper),
            "energy_J": float(device.motor_copper + device.brake_copper)}
