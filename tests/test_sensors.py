"""Torque-sensor dynamics (``sensor_lowpass``): the sampled response is the exact zero-order-hold
solution of the continuous filter H(s) = 1/(1 + s tau + r (s tau)^2), tau = 1/(2 pi bandwidth)."""

import math

import numpy as np
import pytest
from hapticgym.envs.device.sensors import SensorParams, Sensors

DT = 1e-3
BW = 150.0  # [Hz]
TAU = 1.0 / (2 * math.pi * BW)


def _response(r: float, u) -> np.ndarray:
    p = SensorParams(counts_per_rev=0, torque_sensor="brake_torque", torque_sensor_bandwidth=BW,
                     torque_sensor_second_order=r, effects=("sensor_lowpass",))
    s = Sensors(p, DT)
    s.reset(0.0, np.random.default_rng(0))
    out = []
    for x in u:
        s.measure(0.0, float(x), 0.0)
        out.append(s.brake_torque)
    return np.asarray(out)


def _analytic_step(r: float, t: np.ndarray) -> np.ndarray:
    """Unit-step response of H(s) at times t [s] (textbook second-order forms)."""
    if r == 0:
        return 1 - np.exp(-t / TAU)
    wn, z = 1 / (TAU * math.sqrt(r)), 1 / (2 * math.sqrt(r))
    if z < 1:
        wd = wn * math.sqrt(1 - z * z)
        return 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z)
                                           * np.sin(wd * t))
    s1, s2 = -wn * (z - math.sqrt(z * z - 1)), -wn * (z + math.sqrt(z * z - 1))
    return 1 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2)


@pytest.mark.parametrize("r", [0.0, 0.1, 0.5, 2.0])
def test_step_response_is_exact_at_the_samples(r):
    k = np.arange(300)
    y = _response(r, np.ones(k.size))
    # the k-th output has seen the step for (k + 1) sample periods
    assert np.max(np.abs(y - _analytic_step(r, (k + 1) * DT))) < 1e-9


def test_resonant_sensor_overshoots_and_settles_to_unit_gain():
    y = _response(2.0, np.ones(400))  # zeta = 0.354: overshoot exp(-pi z / sqrt(1 - z^2))
    z = 1 / (2 * math.sqrt(2.0))
    peak = math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert 0.5 * peak < y.max() - 1 <= peak + 1e-12
    assert abs(y[-1] - 1) < 1e-6


@pytest.mark.parametrize("r", [0.25, 0.5, 2.0])
def test_second_order_keeps_the_first_order_ramp_lag_tau(r):
    """H(s) = 1 - s tau + O(s^2): every r lags a ramp by tau in continuous time; sampled, the
    lag differs from tau by less than a sample period (the held input)."""
    k = np.arange(400)
    y = _response(r, k * DT)
    lag = float(np.mean((k * DT - y)[-100:]))
    assert abs(lag - TAU) < DT
