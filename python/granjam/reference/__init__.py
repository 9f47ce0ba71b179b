"""The pure-Python reference kernel: the executable specification of the deposition.

It mirrors the Rust core file for file, written for reading rather than speed:

- :mod:`granjam.reference.rng` — the documented random stream (SplitMix64), the
  same draws in the same order as ``rust/rng.rs``;
- :mod:`granjam.reference.geometry` — where a falling or rolling disk first touches
  something (``rust/geometry/``), with the same formulas evaluated in the same order;
- :mod:`granjam.reference.deposit` — the Manna–Khakhar sweeps and support rules
  (``rust/deposit.rs``).

Because every floating-point operation is the same IEEE operation as in Rust (plain
Python floats and :mod:`math`, which call the same libm), :func:`deposit` returns the
same packing as :func:`granjam.deposit` for the same arguments: positions to
round-off (well within 1e-9) and identical supports. It only searches for obstacles
by brute force instead of a cell list, so it costs O(N) per move: use it on tens of
disks, to check the fast kernel or to read how the model works.
"""

from . import geometry
from .deposit import DEFAULT_DELTA, DepositionStuckError, deposit
from .rng import Rng

__all__ = ["DEFAULT_DELTA", "DepositionStuckError", "Rng", "deposit", "geometry"]
