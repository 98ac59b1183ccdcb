"""Rendering of :class:`~hapticgym.envs.hybrid.HybridEnv`: rgb_array frames and trace PNGs.

Frames are drawn with numpy only (no matplotlib, no pygame) so ``render()`` stays cheap:

- top: the handle's angle on a track magnified around the virtual object's surface
  (+-``VIEW`` rad), the object as a grey block (wall, button, unknown stiffness) or a rest mark
  (spring), the handle as a dark bar, the user's hand as a thin green bar;
- bottom: torque bars from a centre line, scaled by rated brake + peak motor torque: desired
  ``tau_d`` (black), brake (orange), motor (blue), rendered ``tau_b + tau_m`` (grey).
"""

from __future__ import annotations

import numpy as np

from .trace import plot_trace

WIDTH, HEIGHT = 320, 240
VIEW = 0.12  # rad each side of the surface shown on the track

_BG = (255, 255, 255)
_WALL = (170, 170, 170)
_HANDLE = (40, 40, 40)
_HAND = (40, 160, 60)
_COLORS = {"tau_d": (0, 0, 0), "brake": (230, 130, 20), "motor": (30, 90, 220),
           "rendered": (140, 140, 140)}


def _rect(img: np.ndarray, x0: float, x1: float, y0: int, y1: int, color) -> None:
    a, b = int(round(min(x0, x1))), int(round(max(x0, x1)))
    a, b = max(a, 0), min(b, img.shape[1] - 1)
    if b >= a:
        img[max(y0, 0):min(y1, img.shape[0]), a:b + 1] = color


def draw_frame(env) -> np.ndarray:
    """One uint8 RGB frame (HEIGHT x WIDTH x 3) of the env's current state."""
    it = env.interaction
    dev = it.device
    vp = it.virtual_params
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = _BG
    x_of = lambda th: WIDTH / 2 + (th - vp.position) / VIEW * (WIDTH / 2 - 10)  # noqa: E731
    # track
    _rect(img, 0, WIDTH - 1, 58, 62, (220, 220, 220))
    if vp.kind in ("wall", "button", "unknown_stiffness"):
        _rect(img, x_of(vp.position), WIDTH - 1, 20, 100, _WALL)
    elif vp.kind == "spring":
        _rect(img, x_of(vp.position) - 1, x_of(vp.position) + 1, 20, 100, _WALL)
    th = dev.theta
    th_h = dev.mech.hand.angle
    if np.isfinite(th_h):
        _rect(img, x_of(th_h) - 1, x_of(th_h) + 1, 15, 45, _HAND)
    if np.isfinite(th):
        _rect(img, x_of(th) - 3, x_of(th) + 3, 30, 90, _HANDLE)
    # torque bars
    scale = env.preset.brake.rated_torque + env.preset.motor.max_output_torque
    half = WIDTH / 2 - 10
    bars = (("tau_d", it.tau_d), ("brake", dev.tau_brake), ("motor", dev.tau_motor),
            ("rendered", dev.tau_brake + dev.tau_motor))
    _rect(img, WIDTH / 2, WIDTH / 2, 120, 230, (0, 0, 0))
    for k, (name, tau) in enumerate(bars):
        if not np.isfinite(tau):
            continue
        frac = max(-1.0, min(1.0, tau / scale))
        y0 = 125 + 26 * k
        _rect(img, WIDTH / 2, WIDTH / 2 + frac * half, y0, y0 + 18, _COLORS[name])
    return img


def save_trace_png(env, path, title: str | None = None) -> None:
    """PNG of the recorded episode (``record_trace=True``) via :func:`trace.plot_trace`."""
    data = env._trace.arrays()
    if title is None:
        vp = env.interaction.virtual_params
        title = (f"{env.preset.name}: {vp.kind}, K = {env.episode_stiffness:.3g} N·m/rad")
    plot_trace(path, data, title)
