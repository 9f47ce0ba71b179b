"""Deposition by the Manna–Khakhar pseudo-dynamics (the Rust kernel)."""

from __future__ import annotations

from typing import Any, overload

import numpy as np

from . import _core
from ._checks import as_count, as_positions, as_real, as_seed
from .model import Model, as_model
from .packing import NONE, Packing
from .scene import Scene, scene_or_width
from .sizes import Bidisperse, diameters_of

__all__ = ["random_initial", "deposit"]


@overload
def random_initial(
    n: int,
    scene: Scene | float | None = None,
    seed: int = 0,
    packing: float = 0.35,
    *,
    width: float | None = None,
    sizes: None = None,
) -> np.ndarray: ...


@overload
def random_initial(
    n: int,
    scene: Scene | float | None = None,
    seed: int = 0,
    packing: float = 0.35,
    *,
    width: float | None = None,
    sizes: Bidisperse | object,
) -> Packing: ...


def random_initial(
    n: int,
    scene: Scene | float | None = None,
    seed: int = 0,
    packing: float = 0.35,
    *,
    width: float | None = None,
    sizes: object = None,
) -> np.ndarray | Packing:
    """A loose random placement of ``n`` disks to deposit from.

    Disks are placed by random sequential addition (uniform centres, overlapping tries
    rejected) in the scene's box, up to just the height at which they cover the area
    fraction ``packing`` of it. With ``sizes``, each disk has its own diameter; the disks
    are placed largest first (ties by index), each centre at least its radius inside the
    box and no closer to a placed disk than the sum of their radii; the height makes the
    areas ``π r_i²`` cover the fraction ``packing``.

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
    sizes : Bidisperse or array_like, optional
        The disks' diameters: a bidisperse mixture (:class:`granjam.Bidisperse`: small
        disks of diameter 1, large ones of diameter ``ratio``), or an explicit array of
        ``n`` diameters. Default: all of diameter 1, the paper's equal disks.

    Returns
    -------
    numpy.ndarray or Packing
        Without ``sizes``, the (n, 2) float64 array of non-overlapping centres inside the
        box; with ``sizes``, a :class:`Packing` of those centres with no supports and the
        disks' radii (``Packing.radii``), which :func:`deposit` takes as it is.
    """
    n = as_count(n, "n")
    scene = scene_or_width(scene, width)
    seed = as_seed(seed)
    packing = as_real(packing, "packing")
    if sizes is None:
        return _core.random_initial(n, scene.to_dict(), seed, packing)
    radii = 0.5 * diameters_of(sizes, n)
    positions = _core.random_initial(n, scene.to_dict(), seed, packing, radii)
    return Packing._trusted(positions, np.full((n, 2), NONE, dtype=np.int64), scene, radii)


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
    positions : array_like, shape (N, 2), or Packing
        Starting centres, inside the box and not overlapping; or a :class:`Packing`
        (say :func:`random_initial` with ``sizes``), whose centres and radii are taken
        (its supports are not) and whose scene is the default.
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
    radii = None
    if isinstance(positions, Packing):
        if scene is None and width is None:
            scene = positions.scene
        positions, radii = positions.positions, positions._core_radii
    scene = scene_or_width(scene, width)
    positions = as_positions(positions)
    model = as_model(model)
    seed = as_seed(seed)
    if max_moves_per_disk is not None:
        max_moves_per_disk = as_count(max_moves_per_disk, "max_moves_per_disk", minimum=1)
    pos, sup, info = _core.deposit(positions, scene.to_dict(), model.to_dict(), seed, max_moves_per_disk, radii)
    packing = Packing._trusted(pos, sup, scene, None if radii is None else radii.copy())
    return (packing, info) if stats else packing
