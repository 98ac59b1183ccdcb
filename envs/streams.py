"""Independent random streams for one episode.

An episode draws its scenario (user, stiffness, virtual object) from the env's ``np_random`` and
its measurement noise from a second generator spawned from the same seed
(:meth:`numpy.random.SeedSequence.spawn`). Spawning draws nothing from the scenario stream, so
switching sensor noise on or off, or changing how much noise a sensor draws, leaves every
episode's users and stiffness unchanged.
"""

from __future__ import annotations

import numpy as np


def spawn_stream(rng: np.random.Generator) -> np.random.Generator:
    """A generator independent of ``rng``, the next child of its seed sequence (deterministic
    for a seeded ``rng``). A generator without a seed sequence (restored from a raw state) falls
    back to one 63-bit draw from ``rng``."""
    seq = rng.bit_generator.seed_seq
    if isinstance(seq, np.random.SeedSequence):
        return np.random.default_rng(seq.spawn(1)[0])
    return np.random.default_rng(int(rng.integers(2**63)))
