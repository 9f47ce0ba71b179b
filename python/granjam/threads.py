"""How many threads parallel calls use by default (replicas of a steady state, the
discharges of a batch). Results never depend on it: every replica and discharge draws
from its own random stream."""

from __future__ import annotations

import os

from ._checks import as_count

__all__ = ["get_num_threads", "set_num_threads", "threads_for"]

_default: int = 0  # 0: one per core (rayon's default)

MAX_THREADS = 1024
"""Most threads a call may ask for: checked before any is started (asking for thousands
would spend seconds starting them before the core refused)."""


def _checked(n: object, name: str) -> int:
    n = as_count(n, name, minimum=0)
    if n > MAX_THREADS:
        raise ValueError(f"{name} must be at most {MAX_THREADS}, got {n}")
    return n


def set_num_threads(n: int | None) -> None:
    """Set how many threads parallel calls use by default (``None`` or 0: one per core)."""
    global _default
    _default = 0 if n is None else _checked(n, "n")


def get_num_threads() -> int:
    """The number of threads parallel calls use by default."""
    return _default or (os.cpu_count() or 1)


def threads_for(threads: int | None) -> int:
    """The threads a call runs on: ``threads`` (checked; 0 is one per core), or the
    default of :func:`set_num_threads` for ``None``, as the core takes it."""
    return _default if threads is None else _checked(threads, "threads")
