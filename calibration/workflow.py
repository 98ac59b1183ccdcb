"""The calibration workflow: fit the base model, find where it disagrees, name the missing
effect, add it, show the gap shrink.

1. **Fit** the preset's model restricted to the base effects: the quasi-static current-torque
   curve (always; started from a linear regression on steady sliding samples) and every base
   effect's parameter, on the *training* samples, refitted from its optimum until it gains
   less than 1 % (:meth:`Calibration.converge`; likewise after every accepted effect). The
   held-out samples are every 4th block of 0.5 s (or 1/40 of the recording, whichever is
   longer), so that every excitation segment is represented in both sets; ``seed`` shifts which
   blocks are held out.
2. **Find** where it disagrees (:mod:`.regimes`).
3. **Name** the missing effect: each candidate not in the model is switched on and all free
   parameters refitted (candidates in parallel processes). A candidate passes when
   (a) the held-out mean squared error falls by at least ``heldout_margin`` (relative),
   (b) ``dBIC = N_eff ln(SSE_new/SSE_old) + dk ln(N_eff) < -bic_threshold`` with the effective
       sample size ``N_eff = N / tau_int`` of the more autocorrelated of the two training
       residuals (an honest N for autocorrelated residuals), and
   (c) its parameter is clearly non-zero: ``t >= t_min`` (standard error from the Jacobian,
       variance inflated by tau_int; likelihood-ratio equivalent for non-smooth parameters and
       for effects with a shape parameter, :meth:`.fit.Fitter.lr_t`) and its size above the
       floor the data can resolve (:func:`.fit.param_spec`).
   The passing candidate with the lowest held-out error is added; when several pass they are
   compared at their converged fits (a trial fit may stop a tick short on a delay, where a
   smooth stand-in does not). Then each effect found
   earlier is judged the same way as if it were added last (:meth:`Calibration.prune`,
   backward elimination): one that no longer passes only stood in for the new one and is
   removed, and not tried again. Repeat until no candidate passes. Then the early choices are
   checked on the final model (:meth:`Calibration.swap`): each named effect is replaced by each
   contender (a candidate that passed in some round and was not chosen); a swap that lowers the
   held-out MSE by the margin, with the contender passing as if added last, is made and the
   search resumes.
4. **Show** the held-out NRMSE before/after each addition and the fitted parameters.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from hapticgym.envs.effects import check_effects
from hapticgym.envs.presets import DevicePreset
from hapticgym.envs.validation import ConfigError
from tqdm import tqdm

from .blas import single_thread
from .data import Recording
from .fit import EFFECT_PARAMS, QS_KEYS, Fit, Fitter, Scales, n_eff, param_spec
from .regimes import analyse, regime_masks
from .rigs import BrakeRigModel, DeviceRigModel, preset_values, torque_scale
from .separability import segments, verdicts

LIBRARY = ("coulomb_drag", "viscous_damping", "dahl_hysteresis", "electrical_lag",
           "magnetic_hysteresis", "backlash", "transport_delay", "sensor_offset",
           "torque_sensor_delay", "encoder_delay", "encoder_backlash", "external_torque_offset")
# generalised forms of the base effects: tried, and judged like the others, when the model
# the library search ends with is still bent (a structural misfit, :meth:`Calibration.structural`)
GENERALIZED = ("coil_saturation", "drag_stribeck", "presliding_scaling")
# generalised forms of one base effect: tried only on a model that has it
EXTENDS = {"presliding_scaling": "dahl_hysteresis"}
# effects only one rig's model carries: the Stribeck drag is a form of the prescribed-motion
# brake (the device rig's holds balance the rest within the Coulomb-level capacity)
RIG_ONLY = {"drag_stribeck": "brake"}
FITTABLE = LIBRARY + ("sensor_lowpass", "torque_saturation") + GENERALIZED
# the device rig records no brake torque: the brake-torque sensor's effects cannot show in its
# data; the brake rig has no external-torque transducer
UNOBSERVABLE = {"device": {"sensor_offset", "sensor_lowpass"},
                "brake": {"external_torque_offset"}}
# where a delay, a dead band or an offset can sit in a rig: each placement is a candidate of
# its own, and the report says which were tried
PLACEMENTS = {
    "delay": (("transport_delay", "brake command -> coil"),
              ("torque_sensor_delay", "torque measurement (sensor, DAQ)"),
              ("encoder_delay", "angle measurement (encoder)")),
    "dead band": (("backlash", "shaft -> brake rotor"),
                  ("encoder_backlash", "shaft -> encoder")),
    "offset": (("sensor_offset", "brake-torque sensor (brake rig)"),
               ("external_torque_offset", "external-torque transducer (device rig)")),
}

HARD_PAIRS = [
    ("coulomb_drag", "sensor_offset",
     "identical under one-sided motion (both a constant torque); separated by reversals and "
     "by rest at zero current (offset stays, drag flips sign with the motion)"),
    ("coulomb_drag", "dahl_hysteresis",
     "under one-sided motion Dahl only shows as a slower rise after current steps, which a "
     "drag offset partly absorbs; separated by reversals of several amplitudes (Dahl's "
     "amplitude-dependent rounding at reversals)"),
    ("dahl_hysteresis", "backlash",
     "both soften the torque at reversals; separated by small reversals (a few counts): "
     "backlash gives zero torque across the dead band, Dahl a smooth ramp from the start; on "
     "the device rig by slow reversals at low brake current (a stiff drive that reverses fast "
     "crosses the band within the inverse dynamics' 20 ms smoothing)"),
    ("electrical_lag", "transport_delay",
     "both late after current steps; separated by steps up and down of several sizes "
     "(delay: a shifted jump; lag: an exponential of the same time constant for every size)"),
    ("electrical_lag", "dahl_hysteresis",
     "under one-sided motion a current step raises the Dahl torque over a displacement, i.e. "
     "over a time that depends on the speed; separated by steps at several speeds and at rest"),
    ("magnetic_hysteresis", "electrical_lag",
     "both make falling-current torque higher than rising; separated by a slow current "
     "triangle or by current levels held from below and from above (rate independent: "
     "hysteresis stays, a lag has settled)"),
    ("viscous_damping", "coulomb_drag",
     "at one speed the same; separated by the speed sweep (viscous grows with speed)"),
    ("transport_delay", "torque_sensor_delay",
     "both shift the torque after current steps; separated by reversals at constant current "
     "(a measurement delay shifts the torque flip too, a command delay does not)"),
    ("backlash", "encoder_backlash",
     "both a dead band at reversals; separated by reversals at constant current (a brake-rotor "
     "band carries no torque across it; behind an encoder band the torque flips before the "
     "encoder turns)"),
    ("encoder_delay", "torque_sensor_delay",
     "both make the torque lead or lag the angle; separated by current steps during motion "
     "(a torque-channel delay shifts the current's effect too, an encoder delay does not)"),
]


def rig_hard_pairs(rig: str) -> list[tuple[str, str, str]]:
    """The :data:`HARD_PAIRS` whose effects both show in ``rig``'s data."""
    return [h for h in HARD_PAIRS if not {h[0], h[1]} & UNOBSERVABLE[rig]]


@dataclass(frozen=True)
class Criteria:
    heldout_margin: float = 0.10  # ASSUMPTION: >= 10 % lower held-out MSE (~5 % NRMSE)
    bic_threshold: float = 10.0   # Kass & Raftery (1995): dBIC > 10 is "very strong" evidence
    t_min: float = 5.0            # ASSUMPTION: parameter at least 5 standard errors from zero


def heldout_mask(n: int, dt: float, seed: int = 0) -> np.ndarray:
    block = max(round(0.5 / dt), n // 40, 1)
    b = np.arange(n) // block
    return (b % 4) == (1 + seed) % 4


def initial_quasistatic(model, base: set, T: float) -> dict[str, float]:
    """Linear least-squares start of the quasi-static curve (and of the linear base effects,
    and on the device rig of the inertia) from steady sliding samples."""
    w = model.omega
    i = model.i_cmd
    dt = model.dt
    x = i / model.rated_current
    masks = regime_masks(w, i, dt, Scales.from_model(model, T).q)
    ok = ~masks["rest"] & ~masks["reversal"] & ~masks["current_step"]
    y = model.measured
    if model.rig == "device":
        ok &= model.valid
        y = y + model.motor_cmd  # tau_ext + tau_motor = J alpha + b omega + f
    if ok.sum() < 20:
        return {}
    s = np.sign(w[ok])
    cols = [s * x[ok], s * x[ok] ** 2, s * x[ok] ** 3]
    names = ["c1", "c2", "c3"]
    if "coulomb_drag" in base:
        cols.append(s), names.append("drag")
    if "sensor_offset" in base and model.rig == "brake":
        cols.append(np.ones(ok.sum())), names.append("offset")
    if "viscous_damping" in base:
        cols.append(w[ok]), names.append("b")
    if model.rig == "device":
        cols.append(model.alpha[ok]), names.append("J")
    A = np.column_stack(cols)
    c, *_ = np.linalg.lstsq(A, y[ok], rcond=None)
    d = dict(zip(names, c))
    Tq = d["c1"] + d["c2"] + d["c3"]
    if not Tq > 0:
        return {}
    out = {"brake.rated_torque": Tq, "brake.qs_a1": d["c1"] / Tq, "brake.qs_a2": d["c2"] / Tq}
    if "drag" in d:
        out["brake.drag_torque"] = max(d["drag"], 0.0)
    if "offset" in d:
        out["sensors.torque_sensor_offset"] = d["offset"]
    if "b" in d:
        out["mechanics.viscous_damping"] = max(d["b"], 0.0)
    if "J" in d and d["J"] > 0:
        out["mechanics.inertia"] = d["J"]
    return out


def _job(args):
    fitter, effects, values, free, new, alt, ref = args
    return fitter.fit(effects, values, free, new, alt, ref)


class Calibration:
    """One run of the workflow on one recording; :meth:`run` returns the report dict."""

    def __init__(self, rec: Recording, preset: DevicePreset, base_effects=None, candidates=None,
                 seed: int = 0, workers: int | None = None, progress: bool = True,
                 criteria: Criteria = Criteria(), max_rounds: int = 3):
        self.rec = rec
        self.rig = rec.rig
        self.preset = preset
        base = set(check_effects(base_effects if base_effects is not None
                                 else preset.effects, "--base-effects"))
        cands = list(check_effects(candidates, "--candidates")) if candidates is not None \
            else [c for c in LIBRARY if c not in UNOBSERVABLE[self.rig]]
        for c in cands:
            if c not in FITTABLE:
                raise ConfigError(f"--candidates: effect {c!r} cannot be fitted by the workflow; "
                                  "fittable: " + ", ".join(FITTABLE))
            if RIG_ONLY.get(c, self.rig) != self.rig:
                raise ConfigError(f"--candidates: effect {c!r} is modelled on the "
                                  f"{RIG_ONLY[c]} rig only")
            if c in UNOBSERVABLE[self.rig]:
                raise ConfigError(f"--candidates: effect {c!r} does not show in {self.rig}-rig "
                                  "data (no brake-torque column)")
        self.base = base
        self.candidates = [c for c in FITTABLE if c in cands]
        # the generalised forms join the candidates once the library search ends bent (named
        # in --candidates they are ordinary candidates from the start)
        self.generalized = [] if candidates is not None else \
            [g for g in GENERALIZED if g not in base and RIG_ONLY.get(g, self.rig) == self.rig]
        self.seed = seed
        self.workers = workers if workers is not None else min(2, os.cpu_count() or 1)
        self.progress = progress
        self.crit = criteria
        self.max_rounds = max_rounds
        if self.rig == "brake":
            self.model = BrakeRigModel(preset, rec)
            self.T = torque_scale(rec)
        else:
            self.model = DeviceRigModel(preset, rec)
            self.T = preset.brake.rated_torque
        self.scales = Scales.from_model(self.model, self.T)
        valid = getattr(self.model, "valid", np.ones(rec.n, bool))
        if valid.sum() < 100:
            raise ConfigError(f"{rec.source}: the shaft hardly moves (only {int(valid.sum())} "
                              "samples of sliding motion); nothing to calibrate")
        self.ho = heldout_mask(rec.n, rec.dt, seed) & valid
        self.train = ~heldout_mask(rec.n, rec.dt, seed) & valid
        self.fitter = Fitter(self.model, self.train, self.scales)
        i_cmd = rec["brake_current_cmd"]
        self.masks = regime_masks(self.model.omega, i_cmd, rec.dt, self.scales.q)
        self.norm_ho = self.model_norm(self.ho)
        self.child_sims = 0
        self.removed: set[str] = set()  # effects found, then removed by :meth:`prune`
        self._alpha_noise: float | None = None  # [rad/s²], computed when first needed

    # -------------------------------------------------------------- measures
    def model_norm(self, mask) -> float:
        return float(np.std(self.model.measured[mask])) or 1e-12

    def gap(self, fit: Fit) -> float:
        r = fit.residual[self.ho]
        return float(np.sqrt(np.mean(r * r)) / self.norm_ho)

    def noise_floor(self, fit: Fit | None = None) -> float:
        """Held-out NRMSE a perfect model would reach: the white measurement noise, robustly
        estimated from first differences (MAD), through the model's smoothing; on the device
        rig together with the encoder's quantisation through ``J alpha``
        (:meth:`DeviceRigModel.alpha_noise`, ``J`` the fit's inertia, default the base fit's),
        over the held-out normaliser."""
        y = getattr(self.model, "raw_measured", self.model.measured)
        d = np.diff(y)
        sig = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2)
        if sig == 0:  # quantised, nearly noiseless: the ADC step
            nz = np.abs(d[d != 0])
            sig = float(nz.min()) / math.sqrt(12) if nz.size else 0.0
        sig *= getattr(self.model, "noise_gain", 1.0)
        fit = fit or getattr(self, "base_fit", None)
        if self.rig == "device" and fit is not None:
            if self._alpha_noise is None:
                self._alpha_noise = self.model.alpha_noise(self.ho)
            sig = math.hypot(sig, fit.values["mechanics.inertia"] * self._alpha_noise)
        return sig / self.norm_ho

    def analysis(self, fit: Fit) -> dict:
        rec = self.rec
        inputs = {"brake_current_cmd": rec["brake_current_cmd"], "omega": self.model.omega}
        if self.rig == "device":
            inputs["motor_cmd"] = rec["motor_cmd"]
        valid = getattr(self.model, "valid", None)
        r = fit.residual if valid is None else np.where(valid, fit.residual, 0.0)
        return analyse(r, self.masks, inputs, rec.dt)

    # -------------------------------------------------------------- steps
    def fit_base(self) -> Fit:
        values = preset_values(self.preset)
        values.update(initial_quasistatic(self.model, self.base, self.T))
        self.init_values = dict(values)
        free = list(QS_KEYS) + [k for e in sorted(self.base) for k in self.effect_keys(e, self.base)]
        if self.rig == "device":
            free.append("mechanics.inertia")
        return self.fitter.fit(self.base, values, free)

    def converge(self, fit: Fit, rel_tol: float = 0.01, max_refits: int = 3) -> Fit:
        """Refit a model from its own optimum until its training SSE improves by less than
        ``rel_tol``: every candidate's refit gets a fresh optimiser budget, so a model left
        short of its optimum would credit each candidate with the same gain (all candidates
        then pass together, the best of them spuriously)."""
        for _ in range(max_refits):
            again = self.fitter.fit(fit.effects, fit.values, list(fit.free))
            if again.sse_train >= fit.sse_train:
                break
            gain = 1.0 - again.sse_train / fit.sse_train
            fit = again
            if gain < rel_tol:
                break
        return fit

    def prune(self, cur: Fit, found: list[str], pbar=None) -> tuple[Fit, list[dict]]:
        """Backward elimination after an addition: an effect found earlier may only have
        stood in for the one just added (Dahl's ramp for a backlash traversal, say). Each
        earlier one is judged as if it were added last (:meth:`judge` of the model without it
        against the current one); the weakest that no longer passes is removed, the model
        refitted, and the check repeated. Returns the model and the removal steps."""
        removed: list[dict] = []
        while len(found) > 1:
            trials = []
            for e in found[:-1]:
                keys = set(self.effect_keys(e, cur.effects))
                eff = tuple(x for x in cur.effects if x != e)
                free = [k for k in cur.free if k not in keys]
                if pbar is not None:  # these refits are not in the initial total
                    pbar.total += 1
                without = self.converge(self.fitter.fit(eff, cur.values, free))
                trials.append((self.judge(without, e, cur), without))
                if pbar is not None:
                    pbar.update(1)
            weak = [t for t in trials if not t[0]["accepted"]]
            if not weak:
                break
            t, without = min(weak, key=lambda t: t[0]["heldout_mse_drop"])
            removed.append({"effect": t["effect"], "removed": True, "gap_before": self.gap(cur),
                            "gap_after": self.gap(without), "delta_bic": t["delta_bic"],
                            "n_eff": t["n_eff"], "heldout_mse_drop": t["heldout_mse_drop"],
                            "significance": t["significance"], "passes": t["passes"],
                            "parameters": self._params(without)})
            found = [e for e in found if e != t["effect"]]
            self.removed.add(t["effect"])
            cur = without
        return cur, removed

    def swap(self, cur: Fit, found: list[str], contenders: list[str], tried: set,
             pbar=None) -> tuple[Fit, dict] | None:
        """A choice made on a smaller model, checked on the final one: an effect chosen early
        may fit best alone only because it also absorbs an effect found later (Dahl's lag for
        a transport delay), while the contender it beat (a candidate that passed in some round
        and was not chosen) fits better beside that later effect. Each named effect is
        replaced by each contender, all parameters refitted from the current optimum (and
        from the initial values). The swap with the lowest held-out error is made when it
        lowers the held-out MSE by the held-out margin and the contender passes all three
        tests as if added last to the model without the replaced effect. Returns the new model
        and the report step, or None."""
        pairs = [(e, c) for e in found for c in contenders
                 if (e, c) not in tried and c not in found and c not in self.removed
                 and (c not in EXTENDS or EXTENDS[c] in cur.effects and EXTENDS[c] != e)
                 and not any(EXTENDS.get(x) == e for x in found)]
        if not pairs:
            return None
        tried.update(pairs)
        alt = self._second_start(cur)
        jobs = []
        for e, c in pairs:
            eff = (set(cur.effects) - {e}) | {c}
            out = set(self.effect_keys(e, cur.effects))
            new = self.effect_keys(c, eff)
            free = [k for k in cur.free if k not in out] + new
            jobs.append((self.fitter, eff, cur.values, free, new,
                         {k: v for k, v in alt.items() if k not in out}, None))
        if pbar is not None:
            pbar.total += len(jobs)
        fits = self._map(jobs, pbar)
        mse_cur = float(np.mean(cur.residual[self.ho] ** 2))

        def drop(f: Fit) -> float:
            return 1.0 - float(np.mean(f.residual[self.ho] ** 2)) / mse_cur

        better = [(e, c, f) for (e, c), f in zip(pairs, fits)
                  if drop(f) >= self.crit.heldout_margin]
        if not better:
            return None
        e, c, new = min(better, key=lambda x: self.gap(x[2]))
        new = self.converge(new)
        keys = set(self.effect_keys(e, cur.effects))
        eff = tuple(x for x in cur.effects if x != e)
        without = self.converge(self.fitter.fit(eff, cur.values,
                                                [k for k in cur.free if k not in keys]))
        t = self.judge(without, c, new)
        gain = drop(new)
        if not t["accepted"] or gain < self.crit.heldout_margin:
            return None
        step = {"effect": c, "replaces": e, "gap_before": self.gap(cur),
                "gap_after": self.gap(new), "delta_bic": t["delta_bic"], "n_eff": t["n_eff"],
                "heldout_mse_drop": gain, "significance": t["significance"],
                "parameters": self._params(new)}
        return new, step

    def _second_start(self, cur: Fit) -> dict[str, float]:
        """The initial values of ``cur``'s effect parameters: a refit's second start (the
        current optimum may have absorbed what a new effect explains)."""
        return {k: v for k, v in self.init_values.items()
                if k in cur.free and k not in QS_KEYS and k != "mechanics.inertia"}

    def _map(self, jobs, pbar=None) -> list[Fit]:
        """Run fit jobs, in parallel processes when there are several workers."""
        fits: list[Fit] = []
        nsim0 = self.fitter.nsim
        if self.workers > 1 and len(jobs) > 1:
            with ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork")) as ex:
                for f in ex.map(_job, jobs):
                    fits.append(f)
                    if pbar is not None:
                        pbar.update(1)
        else:
            for j in jobs:
                fits.append(_job(j))
                if pbar is not None:
                    pbar.update(1)
        if self.fitter.nsim == nsim0:  # fitted in child processes
            self.child_sims += sum(f.nfev for f in fits)
        return fits

    def try_candidates(self, cur: Fit, pbar=None, only=None) -> list[dict]:
        cands = [c for c in (only or self.candidates)
                 if c not in cur.effects and c not in self.removed
                 and (c not in EXTENDS or EXTENDS[c] in cur.effects)]
        jobs = []
        for c in cands:
            eff = set(cur.effects) | {c}
            new = self.effect_keys(c, eff)
            alt = self._second_start(cur)
            if "brake.backlash_release" in new:  # the second start: a rotor that keeps it
                alt["brake.backlash_release"] = 0.0
            jobs.append((self.fitter, eff, cur.values, list(cur.free) + new, new, alt, cur))
        fits = self._map(jobs, pbar)
        return [self.judge(cur, c, f) for c, f in zip(cands, fits)]

    def effect_keys(self, name: str, effects) -> list[str]:
        """The parameters an effect brings to a model with ``effects``: its own
        (:data:`EFFECT_PARAMS`, size first), and on the brake rig a backlash behind a Dahl
        brake also its strain's form (``brake.backlash_release``: released or kept inside
        the band)."""
        keys = list(EFFECT_PARAMS.get(name, ()))
        if name == "backlash" and self.rig == "brake" and "dahl_hysteresis" in effects:
            keys.append("brake.backlash_release")
        return keys

    def judge(self, cur: Fit, name: str, new: Fit) -> dict:
        c = self.crit
        mse_old = float(np.mean(cur.residual[self.ho] ** 2))
        mse_new = float(np.mean(new.residual[self.ho] ** 2))
        rel = 1.0 - mse_new / mse_old if mse_old > 0 else 0.0
        ne = min(n_eff(cur.residual[self.train]), n_eff(new.residual[self.train]))
        dk = new.k - cur.k
        ratio = new.sse_train / cur.sse_train if cur.sse_train > 0 else 1.0
        dbic = ne * math.log(max(ratio, 1e-300)) + dk * math.log(ne)
        sig = {}
        keys = self.effect_keys(name, new.effects)
        for k in keys[:1]:  # the effect's size (shape params follow)
            sp = param_spec(k, self.scales)
            mag = sp.magnitude(new.values[k], self.T)
            # with a shape parameter: likelihood ratio against the model without the effect
            t = self.fitter.lr_t(cur, new) if len(keys) > 1 else new.t_stats.get(k, 0.0)
            sig[k] = {"value": new.values[k], "t": t, "size": mag, "floor": sp.floor,
                      "ok": bool(t >= c.t_min and mag >= sp.floor)}
        ok_ho = rel >= c.heldout_margin
        ok_bic = dbic < -c.bic_threshold
        ok_sig = all(s["ok"] for s in sig.values())
        return {"effect": name, "fit": new, "gap": self.gap(new), "heldout_mse_drop": rel,
                "delta_bic": dbic, "n_eff": ne, "significance": sig,
                "passes": {"heldout": ok_ho, "bic": ok_bic, "significant": ok_sig},
                "accepted": bool(ok_ho and ok_bic and ok_sig)}

    # -------------------------------------------------------------- run
    def run(self) -> dict:
        with single_thread():  # many small problems in parallel processes: one BLAS thread
            return self._run()

    def _run(self) -> dict:
        t0 = time.perf_counter()
        n_c = len([c for c in self.candidates if c not in self.base])
        total = 1 + sum(max(n_c - r, 0) for r in range(self.max_rounds + 1))
        pbar = tqdm(total=total, desc="calibrate", unit="fit", file=sys.stderr,
                    disable=not self.progress, leave=False)
        base = self.converge(self.fit_base())
        pbar.update(1)
        cur = base
        before = self.analysis(base)
        steps, rounds = [], []
        found: list[str] = []  # in the order found, without those removed again
        self.removed = set()
        generalized = {"tried": False, "candidates": list(self.generalized), "round": None}
        only = None
        limit = self.max_rounds
        contenders: list[str] = []  # candidates that passed in some round
        swaps_tried: set = set()
        for _ in range(2 * self.max_rounds + 3):
            pbar.set_postfix_str("+".join(found) or "base")
            trials = self.try_candidates(cur, pbar, only)
            only = None
            rounds.append([{k: v for k, v in t.items() if k != "fit"} for t in trials])
            ok = [t for t in trials if t["accepted"]]
            contenders += [t["effect"] for t in ok if t["effect"] not in contenders]
            if not ok and len(found) > 1:  # the search ends: check its early choices
                sw = self.swap(cur, found, contenders, swaps_tried, pbar)
                if sw is not None:
                    cur, step = sw
                    steps.append(step)
                    self.removed.add(step["replaces"])
                    found = [e for e in found if e != step["replaces"]] + [step["effect"]]
                    cur, removed = self.prune(cur, found, pbar)
                    steps += removed
                    found = [e for e in found if e not in self.removed]
                    continue
            if not ok or len(found) >= limit:
                if generalized["tried"] or not self.generalized or \
                        not self.structural(base, cur, self.analysis(cur))["misfit"]:
                    break
                # the library could not fit it: try the generalised base forms, then (if one
                # is added) the library again around it
                generalized.update(tried=True, round=len(rounds) + 1,
                                   gap_over_floor=self.gap(cur) / max(
                                       self.noise_floor(cur), 1e-300))
                self.candidates = self.candidates + [g for g in self.generalized
                                                     if g not in self.candidates]
                only = self.generalized
                limit = len(found) + 2  # the generalised form and one library effect more
                pbar.total += len(self.generalized)
                continue
            if len(ok) > 1:  # compare the contenders at their converged fits: a trial fit
                # stops early, and a non-smooth parameter (a delay in ticks) may still be a
                # tick short, which a smooth stand-in (a second lag) need not be
                for t in ok:
                    t["fit"] = self.converge(t["fit"])
                    t["gap"], t["converged"] = self.gap(t["fit"]), True
            best = min(ok, key=lambda t: t["gap"])
            steps.append({"effect": best["effect"], "gap_before": self.gap(cur),
                          "gap_after": best["gap"], "delta_bic": best["delta_bic"],
                          "n_eff": best["n_eff"], "heldout_mse_drop": best["heldout_mse_drop"],
                          "significance": best["significance"],
                          "parameters": self._params(best["fit"])})
            cur = best["fit"] if best.get("converged") else self.converge(best["fit"])
            steps[-1].update(gap_after=self.gap(cur), parameters=self._params(cur))
            found.append(best["effect"])
            cur, removed = self.prune(cur, found, pbar)
            steps += removed
            found = [e for e in found if e not in self.removed]
        pbar.close()
        after = self.analysis(cur)
        self.base_fit, self.final_fit = base, cur
        seg = self.segments()
        return {
            "rig": self.rig, "preset": self.preset.name, "data": self.rec.source,
            "samples": self.rec.n, "dt": self.rec.dt, "seed": self.seed,
            "base_effects": sorted(self.base), "candidates": self.candidates,
            "missing_effects": found,
            "removed_effects": [s["effect"] for s in steps if s.get("removed")]
            + [s["replaces"] for s in steps if s.get("replaces")],
            "parameters": self._params(cur), "parameters_base": self._params(base),
            "gap_before": self.gap(base), "gap_after": self.gap(cur),
            "noise_floor": self.noise_floor(cur),
            "steps": steps, "rounds": rounds,
            "regions": before, "regions_after": after,
            "criteria": {"heldout_margin": self.crit.heldout_margin,
                         "bic_threshold": self.crit.bic_threshold, "t_min": self.crit.t_min},
            "heldout": {"fraction": float(self.ho.mean()), "rule": "every 4th block of "
                        f"{max(0.5, self.rec.n * self.rec.dt / 40):g} s"},
            "segments": seg,
            "hard_pairs": verdicts(seg, rig_hard_pairs(self.rig), self.rig),
            "placements": self.placements(rounds),
            "generalized": generalized,
            "structural": self.structural(base, cur, after),
            "at_resolution_limit": self.at_resolution_limit(cur, found),
            "simulations": self.fitter.nsim + self.child_sims,
            "seconds": time.perf_counter() - t0,
        }

    MISFIT_RATIO = 2.0  # ASSUMPTION: a model within 2x the noise floor fits; above, it is bent
    # ASSUMPTION: a named effect whose fitted size is below twice its significance floor (the
    # smallest size the recording resolves: one sample of a delay, two encoder counts of a dead
    # band, the torque noise's sensitivity for a drag) is at the recording's resolution limit
    RESOLUTION_MARGIN = 2.0

    def at_resolution_limit(self, fit: Fit, found) -> list[dict]:
        """The named effects whose fitted size is within :attr:`RESOLUTION_MARGIN` of their
        significance floor. A latency of one sample or a dead band of a count or two passes
        the tests as readily by standing in for the sampling phase, the encoder's counts or
        what the base model leaves as by being there; the report says so, and that a faster or
        finer recording tells the two apart."""
        out = []
        for e in found:
            keys = self.effect_keys(e, fit.effects)
            if not keys or keys[0] not in fit.values:
                continue
            sp = param_spec(keys[0], self.scales)
            size = sp.magnitude(fit.values[keys[0]], self.T)
            if sp.floor > 0 and size < self.RESOLUTION_MARGIN * sp.floor:
                out.append({"effect": e, "parameter": keys[0],
                            "value": float(fit.values[keys[0]]), "size": float(size),
                            "floor": float(sp.floor)})
        return out

    def bounds_hit(self, fit: Fit) -> list[dict]:
        """Fitted parameters on (within 0.1 % of the range of) a bound of their search range,
        except a size at zero (that effect is simply absent)."""
        out = []
        for k in fit.free:
            sp = param_spec(k, self.scales)
            v = float(fit.values[k])
            if sp.log:
                lo, hi, x = math.log(sp.lo), math.log(sp.hi), math.log(max(v, 1e-300))
            else:
                lo, hi, x = sp.lo, sp.hi, v
            tol = 1e-3 * (hi - lo)
            if x <= lo + tol and not (not sp.log and sp.lo == 0.0):
                out.append({"parameter": k, "value": v, "bound": "lower", "limit": sp.lo})
            elif x >= hi - tol:
                out.append({"parameter": k, "value": v, "bound": "upper", "limit": sp.hi})
        return out

    def structural(self, base: Fit, cur: Fit, after: dict) -> dict:
        """Is the model bent rather than fitted? Its held-out gap against the noise floor, the
        regimes where the residual concentrates, and the parameters that sit on a bound."""
        floor = self.noise_floor(cur)
        ratio = self.gap(cur) / floor if floor > 0 else math.inf
        regs = after["regions"]
        blamed = sorted((k for k, r in regs.items() if r["excess"] > 1.5
                         and r["time_share"] > 0.005), key=lambda k: -regs[k]["excess"])
        hit_base, hit = self.bounds_hit(base), self.bounds_hit(cur)
        misfit = bool(ratio > self.MISFIT_RATIO or hit)
        return {"misfit": misfit, "gap_over_floor": ratio, "ratio_limit": self.MISFIT_RATIO,
                "regimes": [{"regime": k, "excess": regs[k]["excess"]} for k in blamed],
                "bounds_hit": hit, "bounds_hit_base": hit_base}

    def placements(self, rounds) -> dict:
        """Per kind of effect (delay, dead band, offset) the placements tried, with their
        first-round held-out gap and verdict (or why not tried)."""
        first = {t["effect"]: t for t in rounds[0]} if rounds else {}
        out = {}
        for kind, places in PLACEMENTS.items():
            rows = []
            for name, where in places:
                t = first.get(name)
                if name in self.base:
                    status = "in the base model"
                elif name in UNOBSERVABLE[self.rig]:
                    status = f"not observable on the {self.rig} rig"
                elif name not in self.candidates:
                    status = "not a candidate (--candidates)"
                elif t is None:
                    status = "not tried"
                else:
                    status = (f"tried: held-out NRMSE {t['gap']:.4f}, "
                              f"{'accepted' if t['accepted'] else 'rejected'}")
                rows.append({"effect": name, "where": where, "status": status})
            out[kind] = rows
        return out

    def segments(self) -> dict:
        """The separating segments this recording contains (:mod:`.separability`)."""
        return segments(self.model.theta, self.model.omega, self.rec["brake_current_cmd"],
                        self.rec.dt, self.scales.q)

    def _params(self, fit: Fit) -> dict[str, float]:
        return {k: float(fit.values[k]) for k in fit.free}

    def predictions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(measured, simulated before, simulated after) for the plots."""
        y = self.model.measured
        return y, self.base_fit.residual + y, self.final_fit.residual + y


def calibrate(rec: Recording, preset: DevicePreset, **kw) -> dict:
    """Run the workflow; returns the report dict (see :class:`Calibration`)."""
    return Calibration(rec, preset, **kw).run()
