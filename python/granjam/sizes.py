"""Disks of several sizes: the diameters a placement (:func:`granjam.random_initial`) gives
its disks, as an explicit array or a bidisperse mixture (:class:`Bidisperse`).

The length unit stays the small disk's diameter: a mixture's small disks have diameter 1
and its large ones ``ratio``, so the paper's lengths (δ, the box's width, an opening's
aperture) keep their meaning in small diameters. The rules are those of equal disks with
each contact at the sum of the two radii (``docs/reference/model.md``, "Disks of several
sizes").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["Bidisperse", "as_sizes", "diameters_of", "sizes_from_dict"]


@dataclasses.dataclass(frozen=True)
class Bidisperse:
    """A bidisperse mixture: small disks of diameter 1 and large disks of diameter
    ``ratio``, the large ones a number fraction ``fraction`` of all.

    Of ``n`` disks, ``round(fraction * n)`` (halves rounded up) are large: the disks
    ``0 .. n_large - 1`` (which index a size has plays no part in the dynamics: a
    deposition's sweeps shuffle the disks). :func:`granjam.random_initial` places any
    sizes largest first, while there is room for them.

    Parameters
    ----------
    ratio : float
        Diameter of the large disks over that of the small ones, ``1 < ratio <= 10``
        (the limit of the cell list, :data:`granjam.packing.MAX_SIZE_RATIO`).
    fraction : float
        Number fraction of large disks, in ``[0, 1]`` (default 0.5: equal numbers).

    Examples
    --------
    >>> import granjam
    >>> start = granjam.random_initial(60, 8.0, seed=1, sizes=granjam.Bidisperse(ratio=1.4))
    >>> sorted(set((2 * start.radii).tolist()))
    [1.0, 1.4]
    """

    ratio: float
    fraction: float = 0.5

    def __post_init__(self) -> None:
        for name in ("ratio", "fraction"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise TypeError(f"Bidisperse.{name} must be a real number, got {type(v).__name__}")
            object.__setattr__(self, name, float(v))
        if not math.isfinite(self.ratio) or self.ratio <= 1.0 or self.ratio > MAX_SIZE_RATIO:
            raise ValueError(
                f"Bidisperse.ratio must be in (1, {MAX_SIZE_RATIO:g}] (the cell list is sized to the largest "
                f'disk; docs/reference/model.md, "Disks of several sizes"), got {self.ratio}'
            )
        if not (0.0 <= self.fraction <= 1.0):
            raise ValueError(f"Bidisperse.fraction must be in [0, 1], got {self.fraction}")

    def large(self, n: int) -> int:
        """How many of ``n`` disks are large: ``round(fraction * n)``, halves up."""
        return int(math.floor(self.fraction * n + 0.5))

    def diameters(self, n: int) -> np.ndarray:
        """The diameters of ``n`` disks: ``ratio`` for the first :meth:`large`, 1 after."""
        d = np.ones(n, dtype=np.float64)
        d[: self.large(n)] = self.ratio
        return d


MAX_SIZE_RATIO = 10.0
"""Largest diameter over smallest a packing may have (``MAX_SIZE_RATIO`` in
``rust/packing.rs``): the cell list is sized to the largest disk, so beyond it a small
disk's move visits too many disks."""


def diameters_of(sizes: object, n: int) -> np.ndarray:
    """The diameters ``sizes`` gives ``n`` disks: a :class:`Bidisperse` mixture, or an
    explicit array of ``n`` diameters (a float64 copy; the core checks its values)."""
    if isinstance(sizes, Bidisperse):
        return sizes.diameters(n)
    arr = np.asarray(sizes)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"sizes must be a granjam.Bidisperse or an array of diameters, got {type(sizes).__name__}")
    if arr.shape != (n,):
        raise ValueError(f"sizes must hold one diameter per disk, shape ({n},), got {arr.shape}")
    return np.array(arr, dtype=np.float64, copy=True)


MIN_DIAMETER = 1.0 / 16.0
"""Smallest diameter a disk may have (``MIN_DIAMETER`` in ``rust/packing.rs``): the
contact tolerances are absolute lengths."""


def as_sizes(sizes: object, n: int) -> Bidisperse | tuple[float, ...] | None:
    """``sizes`` as a :class:`granjam.Protocol` keeps them: ``None``, a
    :class:`Bidisperse`, or a tuple of ``n`` diameters, each checked as the core checks
    a packing's (finite, at least :data:`MIN_DIAMETER`, the largest at most
    :data:`MAX_SIZE_RATIO` times the smallest); the box's width is checked where the
    chain meets its scene."""
    if sizes is None or isinstance(sizes, Bidisperse):
        return sizes
    if isinstance(sizes, (str, bytes, Mapping)):
        raise TypeError(f"sizes must be a granjam.Bidisperse or a sequence of diameters, got {type(sizes).__name__}")
    d = diameters_of(sizes, n)
    if not np.all(np.isfinite(d)) or d.min() < MIN_DIAMETER:
        bad = int(np.flatnonzero(~np.isfinite(d) | (d < MIN_DIAMETER))[0])
        raise ValueError(f"sizes: the diameter of disk {bad} must be finite and at least 1/16, got {d[bad]}")
    if d.max() > MAX_SIZE_RATIO * d.min():
        raise ValueError(
            f"sizes: the largest diameter ({d.max()}) is more than {MAX_SIZE_RATIO:g} times the smallest "
            f'({d.min()}); docs/reference/model.md, "Disks of several sizes"'
        )
    return tuple(float(v) for v in d)


def sizes_from_dict(data: Any) -> Bidisperse | tuple[float, ...] | None:
    """The sizes of a recorded protocol: ``{"ratio", "fraction"}`` is a
    :class:`Bidisperse`, a list is diameters (checked by :func:`as_sizes`)."""
    if isinstance(data, Mapping):
        unknown = set(data) - {"ratio", "fraction"}
        if unknown or "ratio" not in data:
            raise ValueError(f"sizes as a mapping is a bidisperse mixture {{ratio, fraction}}, got keys {sorted(data)}")
        return Bidisperse(**data)
    return data
