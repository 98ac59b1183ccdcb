"""The energy- and stiffness-bounding partitioner (Rossa, Lozada & Micaelli 2013, from its
abstract; baselines/rossa2013_bounding.py): the motor's stiffness stays under the sampled-data
passivity bound with the brake's damping, the motor never returns more energy than the device
port absorbed, and on the simulated device it renders walls stably where the motor alone is
unstable."""

from __future__ import annotations

import pytest
from hapticgym.baselines import BASELINES, make_baseline, supports
from hapticgym.envs import zwidth as Z
from hapticgym.envs.presets import PRESET_NAMES, load_preset

LC = load_preset("rossa_loadcell")
NAME = "energy_stiffness_bounding"


def obs(theta, omega, tau_d):
    return {"theta": theta, "omega": omega, "tau_d": tau_d, "brake_current": 0.0,
            "motor_current": 0.0, "last_brake": -1.0, "last_motor": 0.0}


def test_the_bound_is_colgate_schenkel_with_the_brake_damping():
    p = make_baseline(NAME, LC, brake_damping=0.01, margin=1.0)
    b = LC.mechanics.viscous_damping
    assert p.k_bound == pytest.approx(2.0 * (b + 0.01) / LC.dt)  # b > K T / 2


@pytest.mark.parametrize("k_factor", [0.5, 4.0, 40.0])
def test_pressing_into_a_wall_bounds_the_motor_stiffness(k_factor):
    """A wall tau_d = -K theta, the handle moving in at 0.5 rad/s (resistive, P > 0): the motor
    renders min(K, K_bound) theta, the brake the rest plus its damping."""
    p = make_baseline(NAME, LC)
    k = k_factor * p.k_bound
    w = 0.5
    th = 0.0
    for _ in range(20):
        th += w * LC.dt
        brake, motor = p.partition(obs(th, w, -k * th))
    assert p.k_hat == pytest.approx(k, rel=1e-9)
    assert abs(motor) == pytest.approx(min(k, p.k_bound) * th, rel=1e-9)
    assert motor <= 0.0  # against the motion, with tau_d
    assert brake == pytest.approx(max(0.0, k - p.k_bound) * th + p.brake_damping * w, rel=1e-9)


def test_the_motor_returns_no_more_energy_than_the_port_absorbed():
    """Press in, then an active object pushes the handle out (tau_d along the motion, P < 0).
    The torque decided at one tick acts over the next (zero-order hold), so the port's energy is
    E = sum of -tau_r(k-1) * omega(k) * T with tau_r the brake (against the motion) plus the
    motor: it never goes negative (the device stays passive), and once it is spent the motor
    stops."""
    p = make_baseline(NAME, LC)
    k, th, tau_prev, port, lowest = 5.0, 0.0, 0.0, 0.0, 0.0
    motions = [(0.5, None)] * 50 + [(-0.5, -0.05)] * 400  # (omega, tau_d override)
    motors = []
    for w, tau in motions:
        th += w * LC.dt
        port += -tau_prev * w * LC.dt
        lowest = min(lowest, port)
        tau_d = -k * th if tau is None else tau
        brake, motor = p.partition(obs(th, w, tau_d))
        if tau is not None:
            assert brake == 0.0  # no brake while the motion goes with tau_d (no stiction)
        tau_prev = -min(brake, LC.brake.rated_torque) * (1 if w > 0 else -1) + motor
        motors.append(motor)
    assert lowest >= -1e-15, lowest
    assert abs(motors[50]) > 0.0  # the motor did push the handle out
    assert motors[-1] == 0.0 and port == pytest.approx(0.0, abs=1e-12)  # the tank is spent


def test_it_runs_on_every_current_driven_preset():
    assert NAME in BASELINES
    for name in PRESET_NAMES:
        pr = load_preset(name)
        assert supports(NAME, pr) == (pr.motor.drive == "current")


def test_it_renders_stiff_walls_the_motor_alone_cannot():
    """Z-width probe (press-hold and tap, B = 0) on rossa_loadcell: at 40 and 160 N·m/rad the
    motor alone is unstable, the bounded hybrid stable."""
    ks = (40.0, 160.0)
    for name, want in (("motor_only", False), (NAME, True)):
        smap = Z.stability_map(Z.run_jobs(Z.grid_jobs(name, "rossa_loadcell", ks, (0.0,),
                                                      factory=make_baseline), max_workers=1))
        assert all(smap[(k, 0.0)] is want for k in ks), (name, smap)
