"""Bulk measures of a packing: the packing fraction in a window away from the boundaries."""

from __future__ import annotations

import numpy as np

from . import _core
from ._checks import as_real
from .packing import Packing

__all__ = ["bulk_window", "packing_fraction"]

DEFAULT_MARGIN = 2.0
"""Diameters left out next to the base, the walls and the free surface."""


def free_surface(packing: Packing) -> float:
    """Height of the free surface: the lowest of the highest centres in one-diameter-wide
    columns across the box (so the window never reaches into a dip of the surface)."""
    pos = packing.positions
    if len(pos) == 0:
        return 0.0
    ncols = max(1, int(np.floor(packing.width)))
    col = np.minimum((pos[:, 0] / packing.width * ncols).astype(np.int64), ncols - 1)
    tops = np.full(ncols, -np.inf)
    np.maximum.at(tops, col, pos[:, 1])
    return float(tops.min()) if np.all(np.isfinite(tops)) else float(pos[:, 1].max())


def bulk_window(packing: Packing, margin: float = DEFAULT_MARGIN) -> tuple[float, float, float, float]:
    """The bulk window ``(x0, x1, y0, y1)``: ``margin`` diameters in from each wall, up
    from the base, and down from the free surface (:func:`free_surface`).

    Raises
    ------
    ValueError
        If the packing is too small for the window to have a positive area.
    """
    margin = as_real(margin, "margin")
    if margin < 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    x0, x1 = margin, packing.width - margin
    y0, y1 = margin, free_surface(packing) - margin
    if x1 <= x0 or y1 <= y0:
        raise ValueError(
            f"the packing is too small for a bulk window with margin {margin}: "
            f"window [{x0}, {x1}] x [{y0}, {y1:.3f}]"
        )
    return x0, x1, y0, y1


def packing_fraction(packing: Packing, margin: float = DEFAULT_MARGIN, window: tuple[float, float, float, float] | None = None) -> float:
    """Fraction of the bulk window covered by disks, counting the exact area of the disk
    parts inside it.

    Parameters
    ----------
    packing : Packing
    margin : float
        Diameters left out next to the base, walls and free surface (see
        :func:`bulk_window`); ignored if ``window`` is given.
    window : (x0, x1, y0, y1), optional
        An explicit window.

    Returns
    -------
    float
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    if window is None:
        window = bulk_window(packing, margin)
    x0, x1, y0, y1 = (as_real(v, "window") for v in window)
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"window must have x1 > x0 and y1 > y0, got {window}")
    return _core.packing_fraction(packing.positions, x0, x1, y0, y1)
