"""The calibration workflow (docs/design.md, named effects): find where simulation and a recording
disagree, name the missing physical effect, add it, refit, show the held-out gap shrink.

- :mod:`.data` — the CSV formats (brake rig, device rig), loading and validation;
- :mod:`.rigs` — rig models built from the simulator's own parts (Brake, Sensors, DCMotor,
  MechanicsParams): no second copy of the physics;
- :mod:`.fit` — parameter specs per named effect and the least-squares fitter;
- :mod:`.regimes` — residuals split by regime, autocorrelation, input cross-correlation;
- :mod:`.workflow` — effect selection (held-out margin + BIC with N_eff + significance);
- :mod:`.report` — report.json / report.md / PNGs;
- :mod:`.excitation` — the brake-rig excitation and simulated measurements;
- :mod:`.confusion` — the proof: confusion matrix over hidden effects.

Command line: ``hapticgym calibrate`` and ``hapticgym excitation``.
"""
