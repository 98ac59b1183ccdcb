"""Named physical effects (docs/design.md, named effects): switchable, parameterized model components.

The simulator is built from these components and the calibration workflow switches them on one
at a time, so the names are stable API. Each effect lives in exactly one physical part
(``brake``, ``motor``, ``mechanics`` or ``sensor``) and owns named parameters of that part's
parameter object; a part with the effect switched off behaves as if the effect did not exist
(for example, without ``dahl_hysteresis`` the brake is an ideal Coulomb/Karnopp friction element).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import ConfigError


@dataclass(frozen=True)
class Effect:
    name: str
    part: str
    parameters: tuple[str, ...]
    description: str


EFFECTS: dict[str, Effect] = {e.name: e for e in (
    Effect("coulomb_drag", "brake", ("drag_torque",),
           "off-state (latent) Coulomb drag of the brake and bearings, present at zero current"),
    Effect("viscous_damping", "mechanics", ("viscous_damping",),
           "viscous friction b*omega of the rotor and transmission"),
    Effect("dahl_hysteresis", "brake", ("dahl_stiffness", "dahl_alpha"),
           "mechanical hysteresis at velocity reversals: modified Dahl model (Dills et al. eq. 1)"),
    Effect("electrical_lag", "brake", ("coil_time_constant",),
           "coil current dynamics of the brake amplifier (Dills et al. eq. 2; Load-cell paper eq. 5 beta)"),
    Effect("coil_saturation", "brake", ("coil_saturation",),
           "saturating magnetic circuit: the flux follows tanh(k x)/tanh(k) of the coil current "
           "(a generalised quasi-static curve)"),
    Effect("drag_stribeck", "brake", ("drag_breakaway", "drag_stribeck_speed"),
           "Stribeck drag: a breakaway drag above the Coulomb level at rest, decaying as "
           "exp(-(w/w_s)^2) with speed (a generalised drag's velocity shape; prescribed motion)"),
    Effect("presliding_scaling", "brake", ("dahl_stiffness_exponent",),
           "Dahl presliding stiffness growing with the torque level as (capacity/rated)^beta "
           "(a generalised Dahl form; beta = 1: a presliding length independent of the current)"),
    Effect("magnetic_hysteresis", "brake", ("magnetic_hysteresis_width",),
           "rising/falling quasi-static current-torque branches (Dills et al. Fig. 12)"),
    Effect("backlash", "brake", ("backlash",),
           "dead band between the output shaft and the brake rotor"),
    Effect("transport_delay", "brake", ("transport_delay",),
           "pure delay between the brake command and the coil"),
    Effect("sensor_offset", "sensor", ("torque_sensor_offset",),
           "constant offset (pretension) of the brake-torque sensor / drum load cell"),
    Effect("torque_sensor_delay", "sensor", ("torque_sensor_delay",),
           "latency of the torque measurement (sensor electronics, DAQ), not of the command"),
    Effect("encoder_delay", "sensor", ("encoder_delay",),
           "latency of the encoder reading"),
    Effect("encoder_backlash", "sensor", ("encoder_backlash",),
           "dead band between the output shaft and the encoder (not the brake rotor)"),
    Effect("external_torque_offset", "sensor", ("user_torque_offset",),
           "constant offset of the external/user torque transducer (device rig's tau_ext)"),
    Effect("sensor_lowpass", "sensor", ("torque_sensor_bandwidth",),
           "first-order bandwidth of the brake-torque sensor (Load-cell paper: 140 Hz)"),
    Effect("cogging", "motor", ("cogging_torque",),
           "motor cogging torque ripple, amplitude at the output"),
    Effect("torque_saturation", "brake", ("rated_torque",),
           "brake torque capacity clipped at its rated torque"),
)}

EFFECT_NAMES: tuple[str, ...] = tuple(EFFECTS)


def check_effects(names, where: str) -> frozenset[str]:
    """Validate a list of effect names; raise ConfigError naming the first unknown one."""
    if isinstance(names, str):
        names = [n for n in names.split(",") if n.strip()]
    out = []
    for n in names:
        n = str(n).strip()
        if n not in EFFECTS:
            raise ConfigError(f"{where}: unknown effect {n!r}; known effects: "
                              + ", ".join(EFFECT_NAMES))
        out.append(n)
    return frozenset(out)
