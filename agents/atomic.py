"""Atomic file writes: write to a temporary name beside the target, then ``os.replace`` it into
place, so a reader (or an interrupted run) never sees a half-written file."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` writes the content to ``tmp`` (``<name>.tmp`` beside ``path``, parent
    folders created); then it replaces ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    """``text`` into ``path``, flushed to disk before the rename."""
    def write(tmp: Path) -> None:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    atomic_write(path, write)


def atomic_write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON with sorted keys."""
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def atomic_save_model(model, path: Path) -> None:
    """An SB3 model's ``save`` into ``path``."""
    atomic_write(path, lambda tmp: model.save(str(tmp)))


def atomic_save_replay(model, path: Path) -> None:
    """An off-policy SB3 model's replay buffer into ``path``."""
    atomic_write(path, lambda tmp: model.save_replay_buffer(str(tmp)))
