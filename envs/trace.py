"""Per-tick recording of an interaction (numpy arrays), for metrics, plots and CSV."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

FIELDS = ("t", "theta", "theta_meas", "omega", "omega_est", "tau_d", "tau_brake", "tau_motor",
          "tau_user", "tau_grip", "brake_cmd", "motor_cmd", "brake_capacity", "brake_current",
          "motor_current", "brake_meas", "contact")


class TraceRecorder:
    """Append one row per control tick from an :class:`~hapticgym.envs.interaction.Interaction`."""

    def __init__(self):
        self.rows: list[tuple] = []

    def record(self, it, brake_cmd: float, motor_cmd: float, tau_d: float) -> None:
        d = it.device
        s = d.sensors
        contact = 1.0 if it.user.phase in ("press", "hold", "release") or tau_d != 0.0 else 0.0
        self.rows.append((d.t, d.theta, s.theta, d.omega, s.velocity, tau_d, d.tau_brake,
                          d.tau_motor, it.user.force, d.tau_grip, brake_cmd, motor_cmd,
                          d.brake.capacity, d.brake.current, d.motor.current, s.brake_torque,
                          contact))

    def arrays(self) -> dict[str, np.ndarray]:
        a = np.asarray(self.rows, dtype=float).reshape(-1, len(FIELDS))
        return {k: a[:, i] for i, k in enumerate(FIELDS)}


def write_csv(path: str | Path, data: dict[str, np.ndarray]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(data)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for row in zip(*(data[k] for k in keys)):
            w.writerow([f"{v:.9g}" for v in row])
    tmp.replace(path)


def plot_trace(path: str | Path, data: dict[str, np.ndarray], title: str = "") -> None:
    """PNG of position, desired, brake and motor torque against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = data["t"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    ax1.plot(t, data["theta"], label="θ (true)")
    ax1.set_ylabel("position [rad]")
    ax1.legend(loc="best")
    ax2.plot(t, data["tau_d"], "k--", label="τ_d desired")
    ax2.plot(t, data["tau_brake"], label="τ_b brake")
    ax2.plot(t, data["tau_motor"], label="τ_m motor")
    ax2.plot(t, data["tau_brake"] + data["tau_motor"], ":", label="τ_b + τ_m")
    ax2.set_ylabel("torque [N·m]")
    ax2.set_xlabel("time [s]")
    ax2.legend(loc="best", fontsize=8)
    if title:
        ax1.set_title(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
