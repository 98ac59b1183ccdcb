"""The error types the ``hapticgym`` command line reports as one line with exit code 2.

No imports: every module can import these at its top without creating a cycle.
"""

from __future__ import annotations


class ConfigError(ValueError):
    """A bad parameter: the message is one line naming where, which key, and what is allowed."""


class UsageError(ValueError):
    """Bad command-line input (reported as one line, exit code 2)."""


__all__ = ["ConfigError", "UsageError"]
