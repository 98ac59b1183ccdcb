"""The batched engine: N hybrid devices in one pymunk space, stepped as numpy arrays.

:class:`~hapticgym.envs.batched.env.HybridVectorEnv` is the Gymnasium vector env behind
``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` for every hybrid env
id; :class:`~hapticgym.envs.batched.device.BatchedDevice` is its device physics (docs/batched.md).
"""

from __future__ import annotations

__all__ = ["BatchedDevice", "HybridVectorEnv"]


def __getattr__(name):  # lazy: importing the package pulls in neither module
    if name == "BatchedDevice":
        from .device import BatchedDevice
        return BatchedDevice
    if name == "HybridVectorEnv":
        from .env import HybridVectorEnv
        return HybridVectorEnv
    raise AttributeError(name)
