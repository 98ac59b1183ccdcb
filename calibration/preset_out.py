"""A calibrated device preset: the base preset with the fitted parameters and the named effects,
written as YAML that :func:`hapticgym.envs.presets.load_preset` reads (``gym.make(...,
preset="FILE.yaml")``, ``hapticgym evaluate/zwidth/train --preset FILE.yaml``).

Every number the calibration changed carries a comment naming the recording, the fit and the
held-out gap; every other number is the base preset's (its own file gives their sources). The
calibration's fitting model replaces some of the preset's forms, and the preset says so:

- the coil is the first-order lag plus its eddy-current flux lag (``coil_model: first_order``);
- on the brake rig the rated current is the largest commanded current of the recording, and
  ``rated_torque`` the torque there (the fitted quasi-static curve covers the data);
- the effects switched on are exactly the calibrated model's (the base effects, minus any
  removed, plus those found).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import yaml
from hapticgym.envs.presets import DevicePreset, _devices_dir, load_yaml
from hapticgym.envs.validation import ConfigError

SECTIONS = ("mechanics", "brake", "motor", "sensors")


def _fmt(v) -> str:
    if isinstance(v, float):
        if v == 0.0:
            return "0.0"
        return repr(float(v))  # exact: the preset must reproduce the fit
    return yaml.safe_dump(v, default_flow_style=True, width=10**6).strip().removesuffix(
        "\n...").removesuffix("...").strip()


def _close(a, b) -> bool:
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, (int, float)):
        return math.isclose(a, float(b), rel_tol=1e-9, abs_tol=1e-15)
    return a == b


def calibrated_preset(cal) -> DevicePreset:
    """The preset of a finished :class:`~hapticgym.calibration.workflow.Calibration`'s final
    model (its fitted values and effects), with the sensor as the base preset has it."""
    fit = cal.final_fit
    p = cal.model.model_preset(fit.effects, fit.values)
    # the rig model's sensor settings are the rig's, not the device's: keep the base preset's
    # sensor type and noise
    s = dataclasses.replace(p.sensors, torque_sensor=cal.preset.sensors.torque_sensor,
                            torque_sensor_noise=cal.preset.sensors.torque_sensor_noise)
    return dataclasses.replace(p, sensors=s)


def rig_only_forms(p: DevicePreset) -> list[str]:
    """The forms of ``p`` that only the prescribed-motion brake rig models (the device, and so
    every env, refuses a preset with them): a Stribeck drag, a rotor that keeps its strain
    inside the dead band."""
    from hapticgym.envs.device.brake import Brake

    b = Brake(p.brake, p.dt)
    return ([f"drag_stribeck (drag_breakaway {p.brake.drag_breakaway:g} N·m)"]
            if b.has_stribeck else []) + \
        ([f"backlash_release {p.brake.backlash_release:g}"] if b.keeps_strain else [])


def write_preset(path: str | Path, cal, rep: dict, base_source: str | None = None) -> Path:
    """Write the calibrated preset of ``cal`` (its report ``rep``) to ``path`` (YAML)."""
    path = Path(path)
    if path.suffix not in (".yaml", ".yml"):
        raise ConfigError(f"--write-preset {path}: the file name must end in .yaml or .yml")
    base = cal.preset
    src = Path(base_source) if base_source and Path(base_source).suffix in (".yaml", ".yml") \
        else _devices_dir() / f"{base.name}.yaml"
    raw = load_yaml(src)
    new = calibrated_preset(cal)
    how = (f"calibrated on {rep['data']} ({rep['rig']} rig): held-out NRMSE "
           f"{rep['gap_before']:.4f} -> {rep['gap_after']:.4f}")
    fitted = set(rep["parameters"])
    lines = [f"# Calibrated device preset, derived from preset {base.name!r} ({src.name}).",
             f"# {how}; effects found: {', '.join(rep['missing_effects']) or 'none'}"
             + (f"; removed: {', '.join(rep['removed_effects'])}" if rep.get("removed_effects")
                else "") + ".",
             "# Numbers without a comment are the base preset's (see its file for their sources).",
             f"name: {_fmt(base.name + '_calibrated')}  # calibrated from {base.name}",
             f"description: {_fmt('Preset ' + base.name + ' ' + how + '.')}"]
    for key, val in raw.items():
        if key in ("name", "description") or key in SECTIONS:
            continue
        lines.append(f"{key}: {_fmt(val)}")
    for sec in SECTIONS:
        part_new = getattr(new, sec)
        part_old = getattr(base, sec)
        sraw = dict(raw.get(sec) or {})
        lines.append(f"{sec}:")
        names = list(sraw) + [f.name for f in dataclasses.fields(part_new)
                              if f.name not in sraw]
        for name in names:
            v_new = getattr(part_new, name, None)
            if v_new is None and name not in sraw:
                continue
            if not hasattr(part_new, name):  # a key the parameter class does not hold
                lines.append(f"  {name}: {_fmt(sraw[name])}")
                continue
            v_old = getattr(part_old, name)
            changed = not _close(v_new, v_old)
            if not changed and name not in sraw:
                continue
            v = list(v_new) if isinstance(v_new, tuple) else v_new
            comment = ""
            if changed:
                key = f"{sec}.{name}"
                if name == "effects":
                    comment = "  # calibrated model's effects (base, found, removed: see header)"
                elif key in fitted or (name == "qs_poly" and "brake.qs_a1" in fitted) or \
                        (name == "eddy_time_constant" and "brake.eddy_ratio" in fitted):
                    comment = f"  # fitted ({how}); base preset: {_fmt(v_old)}"
                elif name == "rated_current":
                    comment = ("  # the recording's largest current command (rated_torque is "
                               f"the torque there); base preset: {_fmt(v_old)}")
                elif name == "coil_model":
                    comment = ("  # the calibration's coil: first-order lag + eddy-current flux "
                               f"lag; base preset: {_fmt(v_old)}")
                else:
                    comment = f"  # set by the calibration's model; base preset: {_fmt(v_old)}"
            lines.append(f"  {name}: {_fmt(v)}{comment}")
    text = "\n".join(lines) + "\n"
    tmp = path.with_name("." + path.name + ".tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(text)
    # check that it loads before it replaces anything
    from hapticgym.envs.presets import preset_from_mapping
    preset_from_mapping(yaml.safe_load(text), str(path))
    tmp.replace(path)
    return path
