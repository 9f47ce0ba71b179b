"""Bulk measures of a packing: the packing fraction in a window away from the boundaries."""

from __future__ import annotations

from . import _core
from ._checks import as_real
from .packing import Packing

__all__ = ["bulk_window", "free_surface", "packing_fraction"]

DEFAULT_MARGIN = 2.0
"""Diameters left out next to the base, the walls and the free surface."""


def free_surface(packing: Packing) -> float:
    """Height of the free surface: the lowest of the highest centres in ``floor(width)``
    equal columns across the box (so the window never reaches into a dip of the surface).
    An obstacle counts in every column it reaches as a centre at its top less 0.5, a wall
    in every column it reaches as a centre at its highest point there less 0.5."""
    window = _core.bulk_window(packing.positions, packing.scene.to_dict(), 0.0)
    return float("nan") if window is None else window[3]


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
    window = _core.bulk_window(packing.positions, packing.scene.to_dict(), margin)
    if window is None:
        raise ValueError(
            f"the packing ({len(packing)} disks, width {packing.width}) is too small for a bulk window with margin {margin}"
        )
    return window


def packing_fraction(
    packing: Packing, margin: float = DEFAULT_MARGIN, window: tuple[float, float, float, float] | None = None
) -> float:
    """Fraction of the bulk window covered by disks, counting the exact area of the disk
    parts inside it, over the window's free area: its area less the parts of the
    scene's obstacles inside it (exact circle-rectangle areas) and the regions its walls
    close off from the container (a wall from the base to a side of the box cuts off the
    triangle under it; exact polygon-rectangle areas).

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

    Raises
    ------
    ValueError
        If the window has no area, or the obstacles or walls fill it, or the walls meet at
        their ends or close off an obstacle (no rule for those yet).
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    if window is None:
        window = bulk_window(packing, margin)
    x0, x1, y0, y1 = (as_real(v, "window") for v in window)
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"window must have x1 > x0 and y1 > y0, got {window}")
    phi = _core.packing_fraction(packing.positions, packing.scene.to_dict(), x0, x1, y0, y1, packing._core_radii)
    if phi != phi:
        raise ValueError(
            f"the window {window} has no free area: the scene's obstacles or the regions its walls close off fill it"
        )
    return phi
