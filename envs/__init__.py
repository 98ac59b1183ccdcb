"""hapticgym environments: ``import hapticgym.envs`` registers the ``hapticgym/`` env ids."""

from .registration import register_envs

register_envs()

__all__ = ["register_envs"]
