"""The suite's run mode: ``HAPTICGYM_FULL=1`` (``make test-full``) selects the long versions of
the checks (more seeds, finer grids, longer training); unset, their short versions run."""

import os

FULL = bool(os.environ.get("HAPTICGYM_FULL"))
