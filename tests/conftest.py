import os
import sys

import pytest

FULL = bool(os.environ.get("HAPTICGYM_FULL"))


@pytest.fixture(scope="session")
def full() -> bool:
    """True under HAPTICGYM_FULL=1 (long versions of the marked checks)."""
    return FULL


sys.path.insert(0, os.path.dirname(__file__))
