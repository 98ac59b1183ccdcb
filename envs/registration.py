"""Registration of the hapticgym environments with Gymnasium (lazy, idempotent).

String entry points only: nothing heavy is imported until ``gym.make``. ``import hapticgym.envs``
calls :func:`register_envs`; ``gym.make("hapticgym.envs:hapticgym/HybridWall-v0")`` works too.

| id                                  | preset         | virtual object                      |
|-------------------------------------|----------------|-------------------------------------|
| hapticgym/HybridWall-v0             | rossa_loadcell | unilateral wall, K log-U(0.4, 0.8)  |
|                                     |                | N·m/rad (Load-cell paper §III walls)       |
| hapticgym/HybridSpring-v0           | rossa_loadcell | bilateral spring, same K range      |
| hapticgym/HybridButton-v0           | dills_particle | button of Dills et al. Fig. 10 (that    |
|                                     |                | paper's own demonstration device)   |
| hapticgym/HybridUnknownStiffness-v0 | rossa_loadcell | wall of unknown K, log-U(0.2, 2.0)  |
|                                     |                | N·m/rad (Dills et al. appendix B)       |
| hapticgym/HybridFreeSpace-v0        | rossa_loadcell | free space, sinusoidal user motion  |
|                                     |                | (transparency)                      |
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

_HYBRID = "hapticgym.envs.hybrid:"

ENVS: dict[str, dict] = {
    "hapticgym/HybridWall-v0": {"entry_point": _HYBRID + "HybridWallEnv"},
    "hapticgym/HybridSpring-v0": {"entry_point": _HYBRID + "HybridSpringEnv"},
    "hapticgym/HybridButton-v0": {"entry_point": _HYBRID + "HybridButtonEnv"},
    "hapticgym/HybridUnknownStiffness-v0": {"entry_point": _HYBRID + "HybridUnknownStiffnessEnv"},
    "hapticgym/HybridFreeSpace-v0": {"entry_point": _HYBRID + "HybridFreeSpaceEnv"},
}

# --- wearable cam device (Ge et al.; envs/cam_forearm.py) -------------------------
# Kept apart from ENVS: the tests parametrised over ENVS exercise the HybridEnv API (its reward
# terms, ``interaction``, brake passivity); the cam envs have their own tests (tests/test_cam.py).
CAM_ENVS: dict[str, dict] = {
    "hapticgym/CamForearm-v0": {"entry_point": "hapticgym.envs.cam_forearm:CamForearmEnv"},
    "hapticgym/CamForearmHybrid-v0": {
        "entry_point": "hapticgym.envs.cam_forearm:CamForearmHybridEnv"},
}
# --- end wearable cam device --------------------------------------------------------------


def register_envs() -> None:
    """Register every hapticgym env id (a no-op for ids already registered)."""
    for env_id, spec in {**ENVS, **CAM_ENVS}.items():
        if env_id not in registry:
            register(id=env_id, **spec)
