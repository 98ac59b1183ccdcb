"""Fitting a rig model's parameters to a recording (scipy ``least_squares`` on the simulator).

Every named effect's fitted parameter is described by a :class:`ParamSpec`: its ``part.field``
key, whether it is fitted in log space, bounds and starting grid derived from the data's own
scales (torque level, encoder quantum, sample period, speed range — never from a test
generator's ranges), and the smallest magnitude that is physically meaningful for this data
(``floor``: e.g. a backlash below two encoder counts or a delay below one sample cannot be told
from quantisation). Smooth parameters are fitted by ``least_squares`` with finite differences on
the simulator; non-smooth ones (``backlash`` on a quantised angle, the integer
``transport_delay``) by a 1-D search with the other parameters refitted afterwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

# effect -> fitted parameter keys (``part.field``); quasi-static curve always fitted
EFFECT_PARAMS: dict[str, tuple[str, ...]] = {
    "coulomb_drag": ("brake.drag_torque",),
    "viscous_damping": ("mechanics.viscous_damping",),
    "dahl_hysteresis": ("brake.dahl_stiffness", "brake.dahl_alpha"),  # size first, then shape
    "electrical_lag": ("brake.coil_time_constant",  # the coil's lag, then the flux's behind it
                       "brake.eddy_ratio"),
    "magnetic_hysteresis": ("brake.magnetic_hysteresis_width",  # size, then transition shape
                            "brake.magnetic_hysteresis_current_width"),
    "backlash": ("brake.backlash",),
    "transport_delay": ("brake.transport_delay",),
    "sensor_offset": ("sensors.torque_sensor_offset",),
    "torque_sensor_delay": ("sensors.torque_sensor_delay",),
    "encoder_delay": ("sensors.encoder_delay",),
    "encoder_backlash": ("sensors.encoder_backlash",),
    "external_torque_offset": ("sensors.user_torque_offset",),
    "sensor_lowpass": ("sensors.torque_sensor_bandwidth",  # bandwidth, then the filter's shape
                       "sensors.torque_sensor_second_order"),
    "torque_saturation": (),
    "cogging": (),
    # generalised forms of the base effects (tried when the model is bent, workflow.GENERALIZED)
    "coil_saturation": ("brake.coil_saturation",),
    "drag_stribeck": ("brake.drag_breakaway",  # the breakaway size, then its Stribeck speed
                      "brake.drag_stribeck_speed"),
    "presliding_scaling": ("brake.dahl_stiffness_exponent",),
}
QS_KEYS = ("brake.rated_torque", "brake.qs_a1", "brake.qs_a2")


def null_value(key: str, sp: ParamSpec) -> float:
    """The value at which a newly switched-on parameter reproduces the model without it: zero
    for a size that enters additively (drag, damping, offset, backlash, delay, hysteresis
    width), the limit bound for a size fitted in log space (a Dahl length of a tenth of a count,
    the fastest coil lag, the widest sensor bandwidth: within the resolution of the data, not
    exactly), and for a shape parameter its reference shape."""
    if key in ("brake.dahl_stiffness", "sensors.torque_sensor_bandwidth"):
        return sp.hi
    if key == "brake.coil_time_constant":
        return sp.lo
    if key in ("brake.dahl_alpha", "brake.backlash_release"):
        return 1.0
    if key in ("brake.magnetic_hysteresis_current_width", "brake.drag_stribeck_speed"):
        return sp.grid[len(sp.grid) // 2]
    return 0.0
SMOOTH_FAIL = 1e3  # residual value returned when a parameter set makes the simulation blow up


@dataclass(frozen=True)
class ParamSpec:
    key: str
    log: bool           # fitted as log(value); "zero" is the limit value -> 0 (or inf for sigma)
    lo: float
    hi: float
    grid: tuple         # starting values tried [value units]
    scale: float        # typical magnitude [value units] (finite-difference step, x_scale)
    floor: float        # smallest meaningful |value| (log params: see ``magnitude``)
    smooth: bool = True
    ticks: float = 0.0  # integer parameter in units of this period [s] (transport_delay)

    def magnitude(self, v: float, T: float) -> float:
        """The effect's size in the units of ``floor`` (Dahl: its length tau_c/sigma [rad];
        sensor lowpass: time constant 1/(2 pi f) [s]; otherwise |value|)."""
        if self.key == "brake.dahl_stiffness":
            return T / v
        if self.key == "sensors.torque_sensor_bandwidth":
            return 1.0 / (2 * math.pi * v)
        return abs(v)


@dataclass
class Scales:
    """Data scales the parameter ranges are built from."""

    T: float        # torque level [N·m]
    dt: float       # sample period [s]
    q: float        # encoder quantum [rad]
    wmax: float     # speed range [rad/s]
    duration: float
    J: float = 1e-4  # preset rotor inertia [kg·m²] (device rig)

    @classmethod
    def from_model(cls, model, T: float) -> Scales:
        th = model.rec["theta"]
        dq = np.abs(np.diff(th))
        dq = dq[dq > 0]
        # an ideal encoder: the smallest recorded step stands for the count
        q = model.preset.sensors.quantum or (float(np.min(dq)) if dq.size else 1e-4)
        w = np.abs(model.omega)
        return cls(T=T, dt=model.dt, q=q, wmax=max(float(np.percentile(w, 99)), 1e-3),
                   duration=model.dt * model.rec.n, J=model.preset.mechanics.inertia)


def geom(lo: float, hi: float, n: int) -> tuple:
    return tuple(float(x) for x in np.geomspace(lo, hi, n))


def param_spec(key: str, s: Scales) -> ParamSpec:
    """Bounds, starting grid and significance floor of a parameter for data of scales ``s``."""
    T, dt, q, wmax = s.T, s.dt, s.q, s.wmax
    if key == "brake.rated_torque":
        return ParamSpec(key, False, 0.02 * T, 20 * T, (T,), 0.1 * T, 0.0)
    if key == "brake.qs_a1":
        return ParamSpec(key, False, -2.0, 4.0, (1.0,), 0.1, 0.0)
    if key == "brake.qs_a2":
        return ParamSpec(key, False, -6.0, 6.0, (0.0,), 0.1, 0.0)
    if key == "mechanics.inertia":
        return ParamSpec(key, False, 0.0, 100 * s.J, (s.J,), 0.1 * s.J, 0.0)
    if key == "brake.drag_torque":
        return ParamSpec(key, False, 0.0, 0.5 * T, (0.01 * T, 0.05 * T), 0.01 * T, 0.005 * T)
    if key == "mechanics.viscous_damping":
        b = T / wmax
        return ParamSpec(key, False, 0.0, 2 * b, (0.0, 0.05 * b), 0.01 * b, 0.005 * b)
    if key == "brake.dahl_stiffness":
        # Dahl length T/sigma from half a count to 0.2 rad
        lens = geom(max(q, 1e-5), 0.1, 6)
        return ParamSpec(key, True, T / 0.3, T / (0.1 * q), tuple(T / x for x in lens), 1.0,
                         2 * q)
    if key == "brake.dahl_alpha":  # shape only: no significance floor of its own
        return ParamSpec(key, True, 0.3, 4.0, (1.0,), 1.0, 0.0)
    if key == "brake.coil_time_constant":
        return ParamSpec(key, True, dt / 4, max(3.0, s.duration / 5), geom(2 * dt, 0.5, 6), 1.0,
                         dt)
    if key == "brake.eddy_ratio":  # shape only, like dahl_alpha
        # eddy-current flux lag over the coil lag: 0 (first order) to 1 (two equal lags); the
        # two lags commute, so the larger is the coil's and carries the effect's size
        return ParamSpec(key, False, 0.0, 1.0, (0.0, 0.3), 0.1, 0.0)
    if key == "brake.magnetic_hysteresis_width":
        return ParamSpec(key, False, 0.0, 0.45, (0.02, 0.08), 0.01, 0.005)
    if key == "brake.magnetic_hysteresis_current_width":  # shape only, like dahl_alpha
        # current change (fraction of rated) over which a reversed branch is reached
        return ParamSpec(key, True, 0.01, 1.0, (0.04, 0.12, 0.35), 1.0, 0.0)
    if key in ("brake.backlash", "sensors.encoder_backlash"):
        # dense grid: the SSE is a sum of steps in the dead band (each reversal switches late)
        hi = 0.06
        n = math.ceil(math.log(hi / (2 * q)) / math.log(1.2)) + 1
        return ParamSpec(key, False, 0.0, 0.3, geom(2 * q, hi, max(n, 2)), q, 2 * q,
                         smooth=False)
    if key in ("sensors.torque_sensor_delay", "sensors.encoder_delay"):
        # a measurement latency: a few samples (converter, bus, filter group delay) up to 50 ms
        return ParamSpec(key, False, 0.0, min(0.05, s.duration / 10),
                         (1, 2, 3, 5, 8, 12, 18, 27, 40), dt, 0.99 * dt, smooth=False, ticks=dt)
    if key == "brake.transport_delay":
        return ParamSpec(key, False, 0.0, min(0.3, s.duration / 10),
                         (1, 2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200), dt, 0.99 * dt,
                         smooth=False, ticks=dt)
    if key in ("sensors.torque_sensor_offset", "sensors.user_torque_offset"):
        return ParamSpec(key, False, -T, T, (0.0,), 0.01 * T, 0.002 * T)
    if key == "sensors.torque_sensor_bandwidth":
        # time constant of at least two samples to be told from the sampling itself
        return ParamSpec(key, True, 0.2, 0.5 / dt, geom(1.0, 0.2 / dt, 5), 1.0, 2 * dt)
    if key == "brake.coil_saturation":
        # sharpness k of the flux curve tanh(k x)/tanh(k): 0 is the preset's curve; below
        # k = 0.3 the curve moves by < 1.2 % of the rated torque, within what the cubic's free
        # coefficients absorb (ASSUMPTION: the floor); k = 10 is a flux flat above x = 0.3
        return ParamSpec(key, False, 0.0, 10.0, (0.0, 1.0, 3.0), 0.1, 0.3)
    if key == "brake.backlash_release":  # shape only, like dahl_alpha
        # the Dahl strain a rotor free inside the dead band releases: 1 all of it (the
        # massless rotor), 0 none (held: the housing's torque stays while the band is crossed)
        return ParamSpec(key, False, 0.0, 1.0, (1.0, 0.0), 0.1, 0.0)
    if key == "brake.dahl_stiffness_exponent":
        # presliding stiffness ~ (capacity / rated)^beta: 0 is Dahl's constant sigma, 1 a
        # presliding length that does not change with the current; below 0.1 sigma changes by
        # < 7 % over a factor 2 of capacity, within what a constant sigma absorbs (ASSUMPTION:
        # the floor)
        return ParamSpec(key, False, 0.0, 1.5, (0.0, 0.5, 1.0), 0.1, 0.1)
    if key == "brake.drag_breakaway":  # the size of drag_stribeck, like the drag's
        return ParamSpec(key, False, 0.0, 0.5 * T, (0.0, 0.02 * T, 0.06 * T), 0.01 * T,
                         0.005 * T)
    if key == "brake.drag_stribeck_speed":  # shape only, like dahl_alpha
        # the speed over which the breakaway drag decays: from what a tick of an encoder
        # count resolves at the slowest (a count per 50 ms) to twice the recording's speeds
        return ParamSpec(key, True, max(q / 0.05, 1e-3 * wmax), 2.0 * wmax,
                         geom(0.03 * wmax, 0.5 * wmax, 3), 1.0, 0.0)
    if key == "sensors.torque_sensor_second_order":  # shape only, like dahl_alpha
        # from first order (0) over critically damped (0.25) to a resonance of zeta = 0.25 (4)
        return ParamSpec(key, False, 0.0, 4.0, (0.0, 0.5), 0.1, 0.0)
    raise KeyError(key)


# ------------------------------------------------------------------ statistics
def tau_int(r: np.ndarray, max_lag: int = 2000) -> float:
    """Integrated autocorrelation time [samples] of a residual (Sokal's window, c = 5)."""
    r = np.asarray(r, float) - np.mean(r)
    n = len(r)
    if n < 4 or not np.any(r):
        return 1.0
    m = 1 << math.ceil(math.log2(2 * n))
    f = np.fft.rfft(r, m)
    ac = np.fft.irfft(f * np.conj(f), m)[: min(n, max_lag)]
    ac /= ac[0]
    tau = 1.0
    for k in range(1, len(ac)):
        tau += 2 * ac[k]
        if k >= 5 * tau:
            break
    return float(min(max(tau, 1.0), n))


def n_eff(r: np.ndarray) -> float:
    """Effective number of independent samples of an autocorrelated residual: N / tau_int."""
    return max(len(r) / tau_int(r), 2.0)


# ------------------------------------------------------------------ fitting
@dataclass
class Fit:
    effects: tuple[str, ...]
    values: dict[str, float]
    free: tuple[str, ...]
    residual: np.ndarray       # simulated - measured, all samples
    sse_train: float
    n_train: int
    t_stats: dict[str, float] = field(default_factory=dict)
    nfev: int = 0
    null: bool = False  # the reference model kept: no start of the new effect fitted better

    @property
    def k(self) -> int:
        return len(self.free)


class Fitter:
    """Fits parameter subsets of one rig model on the training samples."""

    def __init__(self, model, train: np.ndarray, scales: Scales, max_nfev: int = 12):
        self.model = model
        self.train = train
        self.s = scales
        self.max_nfev = max_nfev
        self.y = model.measured
        self.nsim = 0

    def spec(self, key: str) -> ParamSpec:
        return param_spec(key, self.s)

    def simulate(self, effects, values) -> np.ndarray:
        self.nsim += 1
        try:
            y = self.model.simulate(effects, values)
        except (ValueError, OverflowError, ZeroDivisionError, ArithmeticError):
            return np.full(len(self.y), np.nan)
        return y

    def residual(self, effects, values) -> np.ndarray:
        r = self.simulate(effects, values) - self.y
        return np.where(np.isfinite(r), r, SMOOTH_FAIL)

    def sse(self, effects, values) -> float:
        r = self.residual(effects, values)[self.train]
        return float(r @ r)

    # -- transforms
    def _to_u(self, sp: ParamSpec, v: float) -> float:
        return math.log(v / sp.grid[len(sp.grid) // 2]) if sp.log else v / sp.scale

    def _to_v(self, sp: ParamSpec, u: float) -> float:
        return sp.grid[len(sp.grid) // 2] * math.exp(u) if sp.log else u * sp.scale

    def _ls(self, effects, values: dict, keys: list[str], max_nfev: int | None = None):
        specs = [self.spec(k) for k in keys]
        u0, lo, hi = [], [], []
        for sp, k in zip(specs, keys):
            v = min(max(values[k], sp.lo), sp.hi)
            if sp.log:
                v = max(v, sp.lo)
            u0.append(self._to_u(sp, v))
            lo.append(self._to_u(sp, sp.lo) if (not sp.log or sp.lo > 0) else -50)
            hi.append(self._to_u(sp, sp.hi))
        u0 = np.clip(np.array(u0), np.array(lo) + 1e-9, np.array(hi) - 1e-9)
        vals = dict(values)

        def fun(u):
            for sp, k, x in zip(specs, keys, u):
                vals[k] = self._to_v(sp, x)
            return self.residual(effects, vals)[self.train]

        res = least_squares(fun, u0, bounds=(lo, hi), method="trf", diff_step=0.02,
                            x_scale=1.0, max_nfev=max_nfev or self.max_nfev, ftol=1e-4,
                            xtol=1e-4)
        out = dict(values)
        for sp, k, x in zip(specs, keys, res.x):
            out[k] = self._to_v(sp, x)
        return out, res

    def _search_1d(self, effects, values: dict, key: str, null: float | None = None) -> dict:
        """Grid then local refinement of one (possibly non-smooth) parameter, others fixed."""
        sp = self.spec(key)
        grid = list(sp.grid) if not sp.ticks else [g * sp.ticks for g in sp.grid]
        grid = [g for g in grid if sp.lo <= g <= sp.hi] or [sp.lo]
        if null is not None and null not in grid:  # the model without the effect is a start
            grid = sorted(grid + [null])
        best_v, best = None, math.inf
        for g in grid:
            e = self.sse(effects, {**values, key: g})
            if e < best:
                best_v, best = g, e
        if sp.ticks:  # integer ticks: walk to the best neighbour
            d = round(best_v / sp.ticks)
            seen = {d: best}
            while True:
                moved = False
                for nb in (d - 1, d + 1):
                    if nb < 0 or nb * sp.ticks > sp.hi or nb in seen:
                        continue
                    seen[nb] = self.sse(effects, {**values, key: nb * sp.ticks})
                    if seen[nb] < best:
                        best, best_v, moved = seen[nb], nb * sp.ticks, True
                if not moved:
                    break
                d = round(best_v / sp.ticks)
        elif not sp.smooth:  # golden-section on the bracket around the best grid point
            i = grid.index(best_v)
            a = grid[i - 1] if i > 0 else sp.lo
            b = grid[i + 1] if i + 1 < len(grid) else min(sp.hi, 2 * best_v)
            gr = (math.sqrt(5) - 1) / 2
            c, d = b - gr * (b - a), a + gr * (b - a)
            fc = self.sse(effects, {**values, key: c})
            fd = self.sse(effects, {**values, key: d})
            for _ in range(10):
                # ties (a flat stretch of the SSE on quantised data) go to the smaller value:
                # the smallest effect the data need, away from where an overestimate fails
                if fc <= fd:
                    b, d, fd = d, c, fc
                    c = b - gr * (b - a)
                    fc = self.sse(effects, {**values, key: c})
                else:
                    a, c, fc = c, d, fd
                    d = a + gr * (b - a)
                    fd = self.sse(effects, {**values, key: d})
            for v, e in ((c, fc), (d, fd)):
                if e < best:
                    best, best_v = e, v
        return {**values, key: best_v}

    def fit(self, effects, values: dict, free: list[str], new: list[str] = (),
            alt_start: dict | None = None, ref: Fit | None = None) -> Fit:
        """Fit ``free`` parameters; the ``new`` ones (just switched on) get a grid start.

        ``alt_start`` (values overriding ``values``) is a second start: the base model's effect
        parameters may have absorbed the missing effect (a sensor lowpass smoothing late
        switches at reversals, say) and hide it from a fit started there. Both starts are
        fitted to the end and the lower training SSE is kept (a grid search from the
        alternative start alone does not tell: its other parameters are not refitted yet).

        A nested fit never loses: the searches of the ``new`` parameters include their
        :func:`null_value` (the model they extend), and with ``ref`` (the fitted model without
        them) a fit that ends with a higher training SSE than ``ref`` returns ``ref``'s point
        instead, the new parameters at their null values (``Fit.null``)."""
        starts = [dict(values)]
        if alt_start:
            alt = {**values, **alt_start}
            if any(not math.isclose(alt[k], values[k], rel_tol=1e-6, abs_tol=1e-12)
                   for k in alt_start):
                starts.append(alt)
        nf0 = self.nsim
        best = None
        for start in starts:
            f = self._fit_from(effects, start, free, new)
            if best is None or f.sse_train < best.sse_train:
                best = f
        if ref is not None and best.sse_train > ref.sse_train:
            vals = {**ref.values, **{k: null_value(k, self.spec(k)) for k in new}}
            vals = {**values, **vals}
            best = Fit(tuple(sorted(effects)), vals, tuple(free), ref.residual, ref.sse_train,
                       ref.n_train, {k: 0.0 for k in free if k in new}, null=True)
        best.nfev = self.nsim - nf0
        return best

    def _fit_from(self, effects, values: dict, free: list[str], new) -> Fit:
        values = dict(values)
        for k in new:
            values = self._search_1d(effects, values, k, null_value(k, self.spec(k)))
        smooth = [k for k in free if self.spec(k).smooth]
        rough = [k for k in free if not self.spec(k).smooth]
        res = None
        if smooth:
            values, res = self._ls(effects, values, smooth)
        for k in rough:  # refine after the smooth ones moved, then polish the smooth ones
            values = self._search_1d(effects, values, k)
        if rough and smooth:
            values, res = self._ls(effects, values, smooth, max_nfev=4)
        r = self.residual(effects, values)
        rt = r[self.train]
        fit = Fit(tuple(sorted(effects)), values, tuple(free), r, float(rt @ rt),
                  int(self.train.sum()))
        fit.t_stats = self.t_stats(effects, fit, smooth, rough, res)
        return fit

    def t_stats(self, effects, fit: Fit, smooth, rough, res) -> dict[str, float]:
        """Significance of each fitted effect parameter: |value|/standard error (Jacobian, with
        the variance inflated by tau_int for autocorrelated residuals); for non-smooth ones the
        likelihood-ratio equivalent sqrt(dSSE / s^2) of switching the parameter to zero."""
        rt = fit.residual[self.train]
        ti = tau_int(rt)
        dof = max(len(rt) - fit.k, 1)
        s2 = fit.sse_train / dof
        out: dict[str, float] = {}
        if res is not None and smooth:
            J = res.jac
            try:
                cov = np.linalg.pinv(J.T @ J) * s2 * ti
            except np.linalg.LinAlgError:
                cov = np.full((len(smooth), len(smooth)), np.inf)
            for i, k in enumerate(smooth):
                sp = self.spec(k)
                se_u = math.sqrt(max(cov[i, i], 0.0)) or 1e-300
                out[k] = 1.0 / se_u if sp.log else abs(fit.values[k]) / (se_u * sp.scale)
        for k in rough:
            e0 = self.sse(effects, {**fit.values, k: 0.0})
            out[k] = math.sqrt(max(e0 - fit.sse_train, 0.0) / (s2 * ti))
        return out

    def lr_t(self, without: Fit, fit: Fit) -> float:
        """Likelihood-ratio significance sqrt(dSSE / (s^2 tau_int)) of an effect: the training
        SSE of the refitted model without it minus that with it, over the residual variance of
        ``fit`` inflated by its autocorrelation time. Used for the size of an effect that has a
        shape parameter (Dahl alpha, the hysteresis transition width): the shape is undefined
        at size zero (Davies' problem), so a Wald t of the size from the Jacobian, which the
        correlated shape inflates, does not test "is the effect there"."""
        rt = fit.residual[self.train]
        s2 = fit.sse_train / max(len(rt) - fit.k, 1)
        return math.sqrt(max(without.sse_train - fit.sse_train, 0.0) / (s2 * tau_int(rt)))
