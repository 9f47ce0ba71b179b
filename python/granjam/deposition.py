"""Deposition by the Manna–Khakhar pseudo-dynamics (the Rust kernel)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._checks import as_count, as_positions, as_real, as_seed
from .model import Model, as_model
from .packing import Packing
from .scene import Scene, scene_or_width

__all__ = ["random_initial", "deposit"]


def random_initial(
    n: int, scene: Scene | float | None = None, seed: int = 0, packing: float = 0.35, *, width: float | None = None
) -> np.ndarray:
    """A loose random placement of ``n`` disks to deposit from.

    Disks are placed by random sequential addition (uniform centres, overlapping tries
    rejected) in the scene's box, up to just the height at which they cover the area
    fraction ``packing`` of it.

    Parameters
    ----------
    n : int
        Number of disks (>= 0).
    scene : Scene or float
        The scene (:class:`granjam.Scene`), or the width of its box in diameters (>= 1);
        default: the paper's box.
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
    scene = scene_or_width(scene, width)
    seed = as_seed(seed)
    packing = as_real(packing, "packing")
    return _core.random_initial(n, scene.to_dict(), seed, packing)


def deposit(
    positions: object,
    scene: Scene | float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    width: float | None = None,
    max_moves_per_disk: int | None = None,
    stats: bool = False,
) -> Packing | tuple[Packing, dict[str, Any]]:
    """Deposit disks from ``positions`` until every disk is stable.

    Every disk starts with no support; disks fall a length δ or roll an arc δ over
    their one supporting disk, in sweeps (or one at a time, as the model says), until
    each rests on the base or on two supports on opposite sides of its centre. The
    rules are stated in ``docs/reference/model.md``.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Starting centres, inside the box and not overlapping.
    scene : Scene or float
        The scene (:class:`granjam.Scene`; its base stays closed), or the width of its
        box in diameters (>= 1); ``width=`` is a keyword shorthand for the latter.
    model : Model, optional
        The rules, step δ and kernel (default: ``Model()``).
    seed : int
        Seed of the random stream that orders the moves, in [0, 2**64).
    max_moves_per_disk : int, optional
        Cap on the moves of one disk; ``None`` picks one far above what the dynamics
        needs. Reaching it raises :class:`DepositionStuckError`.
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
    scene = scene_or_width(scene, width)
    positions = as_positions(positions)
    model = as_model(model)
    seed = as_seed(seed)
    if max_moves_per_disk is not None:
        max_moves_per_disk = as_count(max_moves_per_disk, "max_moves_per_disk", minimum=1)
    pos, sup, info = _core.deposit(positions, scene.to_dict(), model.to_dict(), seed, max_moves_per_disk)
    packing = Packing._trusted(pos, sup, scene)
    return (packing, info) if stats else packing
