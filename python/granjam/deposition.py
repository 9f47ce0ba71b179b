"""Deposition by the Manna–Khakhar pseudo-dynamics (the Rust kernel)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._checks import as_choice, as_kernel, as_count, as_delta, as_positions, as_real, as_seed, as_width
from .packing import Packing

__all__ = ["DEFAULT_DELTA", "random_initial", "deposit"]

DEFAULT_DELTA = 0.0062
"""The paper's step length, in diameters."""


def random_initial(n: int, width: float, seed: int = 0, packing: float = 0.35) -> np.ndarray:
    """A loose random placement of ``n`` disks to deposit from.

    Disks are placed by random sequential addition (uniform centres, overlapping tries
    rejected) in a box ``width`` wide and just tall enough that they cover the area
    fraction ``packing`` of it.

    Parameters
    ----------
    n : int
        Number of disks (>= 0).
    width : float
        Box width in diameters (>= 1).
    seed : int
        Seed of the random stream, in [0, 2**64).
    packing : float
        Area fraction of the placement, in (0, 0.5].

    Returns
    -------
    numpy.ndarray
        (n, 2) float64 array of non-overlapping centres inside the box.
    """
    n = as_count(n, "n")
    width = as_width(width)
    seed = as_seed(seed)
    packing = as_real(packing, "packing")
    return _core.random_initial(n, width, seed, packing)


def deposit(
    positions: object,
    width: float,
    delta: float | str = DEFAULT_DELTA,
    seed: int = 0,
    *,
    max_moves_per_disk: int | None = None,
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
    stats: bool = False,
) -> Packing | tuple[Packing, dict[str, Any]]:
    """Deposit disks from ``positions`` until every disk is stable.

    Every disk starts with no support; disks fall a length ``delta`` or roll an arc
    ``delta`` over their one supporting disk, one at a time in random sweeps, until each
    rests on the base or on two supports on opposite sides of its centre. The rules are
    stated in ``docs/model.md``.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Starting centres, inside the box and not overlapping.
    width : float
        Box width in diameters (>= 1).
    delta : float or str
        Step length in diameters (> 0). The paper uses 0.0062. Or an accuracy level,
        ``"draft"``, ``"standard"``, ``"paper"`` or ``"fine"`` (see
        :func:`granjam.delta_for`).
    seed : int
        Seed of the random stream that orders the moves, in [0, 2**64).
    max_moves_per_disk : int, optional
        Cap on the moves of one disk; ``None`` picks one far above what the dynamics
        needs. Reaching it raises :class:`DepositionStuckError`.
    move_order : {"sweeps", "random"}
        ``"sweeps"``: every unstable disk moves once per sweep in shuffled order (the
        default); ``"random"``: one random unstable disk at a time. See ``docs/model.md``.
    support_loss : {"keep", "fall"}
        What a disk does when one of its two supports moves away: keep the other as its
        first support (default), or lose both and fall.
    kernel : {"fast", "plain"}, optional
        ``"fast"`` (the default with ``move_order="sweeps"``): disks in free fall far
        from everything are advanced to where they may next meet something in one step,
        with the plain kernel's moves wherever disks meet; statistically equivalent to
        ``"plain"`` and 2 to 20 times faster. ``"plain"`` (the default with
        ``move_order="random"``): every unstable disk moves ``delta`` per sweep, the
        straightforward reading of the paper, bit-identical to :mod:`granjam.reference`.
        See ``docs/model.md``, "Fast kernel".
    stats : bool
        Also return a dict of move counts.

    Returns
    -------
    Packing or (Packing, dict)
        The deposited packing (and the counts if ``stats``).

    Raises
    ------
    TypeError, ValueError
        For bad arguments (the message names the problem).
    DepositionStuckError
        If a disk exceeds the move cap.
    KeyboardInterrupt
        On Ctrl-C; the call releases the GIL while it runs.
    """
    width = as_width(width)
    positions = as_positions(positions)
    delta = as_delta(delta)
    seed = as_seed(seed)
    if max_moves_per_disk is not None:
        max_moves_per_disk = as_count(max_moves_per_disk, "max_moves_per_disk", minimum=1)
    pos, sup, info = _core.deposit(
        positions, width, delta, seed, max_moves_per_disk, as_choice(move_order, "move_order"), as_choice(support_loss, "support_loss"),
        as_kernel(kernel, move_order),
    )
    packing = Packing._trusted(pos, sup, width)
    return (packing, info) if stats else packing
