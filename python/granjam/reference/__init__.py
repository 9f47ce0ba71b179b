"""The pure-Python reference kernel: the executable specification of the model.

It mirrors the Rust core file for file, written for reading rather than speed:

- :mod:`granjam.reference.rng` — the documented random stream (SplitMix64), the
  same draws in the same order as ``rust/rng.rs``;
- :mod:`granjam.reference.geometry` — where a falling or rolling disk first touches
  something (``rust/geometry/``), with the same formulas evaluated in the same order;
- :mod:`granjam.reference.contact` — the fixed bodies as one list of contact primitives
  (an obstacle a circle, a wall its face and its two ends), each answering the query of
  a move, asked in one loop per move (``rust/contact/``);
- :mod:`granjam.reference.deposition` — the Manna–Khakhar moves, move orders and
  support rules, and the flow through an opening (``rust/kernel/``,
  ``rust/model.rs``), with a hook to watch a deposition move by move
  (:class:`DepositionTrace`, the reference's own);
- :mod:`granjam.reference.tapping` — expansion, Monte Carlo disordering and a new
  deposit (``rust/tap.rs``);

Every function takes the same ``model=`` as the core (a :class:`granjam.Model`), with
the plain kernel, the only one the reference runs (default :data:`DEFAULT_MODEL`).
- :mod:`granjam.reference.arch_analysis` — chains of mutually stable disks
  (``rust/arches.rs``);
- :mod:`granjam.reference.discharging` — discharge through an opening in the base and
  the blocking arch (``rust/discharge.rs``); with ``recirculate=`` (a seed) every disk
  out comes back at once above the free surface and the openings close after
  ``stop_after`` disks out, the continuous recirculation of ``rust/kernel/recirculation.rs``
  (:class:`granjam.reference.deposition.Reinsertion`), bit for bit the plain
  kernel's (``tests/test_reference_recirculation.py``).

Because every floating-point operation is the same IEEE operation as in Rust (plain
Python floats and :mod:`math`, which call the same libm), :func:`deposit`,
:func:`tap`, :func:`arches` and :func:`discharge` return the same results as
:func:`granjam.deposit`, :func:`granjam.tap`, :func:`granjam.arches` and
:func:`granjam.discharge` for the same arguments: positions to round-off
(well within 1e-9) and identical supports, exit orders and arches. The reference only
searches for obstacles by brute force instead of a cell list, so it costs O(N) per
move: use it on tens of disks, to check the fast kernel or to read how the model
works.
"""

from . import geometry
from .arch_analysis import arches
from .deposition import DEFAULT_MODEL, DepositionStuckError, DepositionTrace, deposit
from .discharging import discharge
from .rng import Rng
from .tapping import tap

__all__ = [
    "DEFAULT_MODEL",
    "DepositionStuckError",
    "DepositionTrace",
    "Rng",
    "arches",
    "deposit",
    "discharge",
    "geometry",
    "tap",
]
