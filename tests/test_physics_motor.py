"""DC motor and amplifier: the current limit acts through the voltage, so the armature equation
and the energy books hold at saturation (voltage drive, the ge_cam SG90 numbers of Ge et al.
eq. 5-6 with the preset's 0.8 A driver limit)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hapticgym.envs.device.device import HybridDevice
from hapticgym.envs.presets import load_preset
from hapticgym.envs.users import HandParams


@pytest.mark.parametrize("substeps", [4, 16])  # the preset's and a fine one
def test_voltage_drive_books_close_at_the_current_limit(substeps):
    """Full-voltage reversals of a spinning SG90 drive the armature past its limit. The current
    stays within it, and the electrical energy v·i equals copper loss + magnetic energy + the
    mechanical work over the efficiency (C_e = C_m) within 1 % (0.3 % at 4 substeps, 0.05 % at
    16; clipping the current after the step left the voltage at the supply and overstated v·i by
    1.2 % at any substep count)."""
    p = load_preset("ge_cam")
    p = dataclasses.replace(p, substeps=substeps, mechanics=dataclasses.replace(
        p.mechanics, max_angle=1e6, max_speed=1e6))
    hand = HandParams(inertia=1e-6, grip_stiffness=0.0, grip_damping=0.0, arm_damping=0.0,
                      arm_stiffness=0.0)
    dev = HybridDevice(p, hand)
    dev.reset(0.0, np.random.default_rng(0), hand=hand)
    m = p.motor
    assert m.drive == "voltage" and m.torque_constant == m.back_emf_constant
    peak = 0.0
    for k in range(3000):  # 3 s of +-4.8 V square wave at 2 Hz
        v = m.max_voltage if math.sin(2 * math.pi * 2.0 * k * dev.dt) >= 0 else -m.max_voltage
        dev.tick(0.0, v)
        peak = max(peak, abs(dev.motor.current))
    assert peak == pytest.approx(m.max_current, rel=1e-9)  # the limit was reached, not passed
    i = dev.motor.current
    books = dev.motor_copper + 0.5 * m.inductance * i * i + dev.work_motor / m.efficiency
    assert dev.motor_electrical == pytest.approx(books, rel=0.01)


@pytest.mark.parametrize("drive, scale", [("current", 0.5), ("current", 3.0), ("voltage", 1.0)])
def test_torque_series_is_the_per_tick_motor(drive, scale):
    """:meth:`DCMotor.torque_series` (a recorded motion replayed, the calibration's device rig)
    is :meth:`DCMotor.command` then ``substeps`` x :meth:`DCMotor.torque` per tick, bit for
    bit, through the voltage and current limits too (``scale`` 3: commands beyond them)."""
    from hapticgym.envs.device.motor import DCMotor

    p = dataclasses.replace(load_preset("rossa_loadcell").motor, drive=drive)
    rng = np.random.default_rng(3)
    n = 3000
    t = np.arange(n) * 1e-3
    cmd = scale * p.max_output_torque * np.sin(2 * np.pi * 3 * t) * (1 + 0.3 * rng.normal(size=n))
    if drive == "voltage":
        cmd = 2 * p.max_voltage * np.sin(2 * np.pi * 3 * t)
    w = 20.0 * np.sin(2 * np.pi * 1.1 * t)
    th = np.cumsum(w) * 1e-3
    ref = DCMotor(p)
    exp = []
    for c, wk, x in zip(cmd.tolist(), w.tolist(), th.tolist()):
        ref.command(c)
        exp.append((ref.torque(5e-4, wk, x) + ref.torque(5e-4, wk, x)) / 2)
    got = DCMotor(p).torque_series(cmd.tolist(), w.tolist(), th.tolist(), 1e-3, 2)
    assert got == exp
