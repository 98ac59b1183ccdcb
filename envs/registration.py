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
_BATCHED = "hapticgym.envs.batched.env:"


def _hybrid(name: str) -> dict:
    """The single env class and its batched twin (``gym.make_vec(...,
    vectorization_mode="vector_entry_point")``, docs/batched.md)."""
    return {"entry_point": _HYBRID + name + "Env",
            "vector_entry_point": _BATCHED + name + "VectorEnv"}


ENVS: dict[str, dict] = {
    "hapticgym/HybridWall-v0": _hybrid("HybridWall"),
    "hapticgym/HybridSpring-v0": _hybrid("HybridSpring"),
    "hapticgym/HybridButton-v0": _hybrid("HybridButton"),
    "hapticgym/HybridUnknownStiffness-v0": _hybrid("HybridUnknownStiffness"),
    "hapticgym/HybridFreeSpace-v0": _hybrid("HybridFreeSpace"),
}

# --- wearable cam device (Ge et al.; envs/cam_forearm.py) -------------------------
# Kept apart from ENVS: the tests parametrised over ENVS exercise the HybridEnv API (its reward
# terms, ``interaction``, brake passivity); the cam envs have their own tests (tests/test_cam.py)
# and no batched twin (their contact table is a per-device polygon query).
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
