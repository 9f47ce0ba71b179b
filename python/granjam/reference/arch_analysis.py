"""Arches: chains of mutually stable disks. A mirror of ``rust/arches.rs``
(``docs/reference/model.md``, "Arches").

Disks A and B are mutually stable when A is the left supporting disk of B and B the
right supporting disk of A. "Left" and "right" are by the supports' centres relative
to the disk's centre, so a wall on one side does not stop the other side from
pairing. Since the left support of a disk lies strictly left of it, following right
partners strictly increases ``x``: the chains are simple paths, listed left to right.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

from ..packing import BASE, NONE, Packing
from ..records import arch_frame

__all__ = ["arches", "find_arches", "left_right"]

Arch = Tuple[List[int], float]
"""An arch: its members left to right, and its span."""


def left_right(xs: Sequence[float], supports: Sequence[Sequence[int]], i: int) -> Tuple[Optional[int], Optional[int]]:
    """The left and right disk supports of disk ``i`` (``None`` when absent).

    Only a disk resting on two supports has sides; a wall contributes nothing (so its
    side stays ``None``), and a disk support exactly level in ``x`` with the centre
    is on neither side. As in Rust, the second support wins if both lie on one side
    (which a deposit never has).
    """
    s1, s2 = supports[i]
    if s1 == NONE or s2 == NONE or s1 == BASE:
        return None, None
    x = xs[i]
    left = right = None
    for s in (s1, s2):
        if s >= 0:
            xj = xs[s]
            if xj < x:
                left = s
            elif xj > x:
                right = s
    return left, right


def find_arches(xs: Sequence[float], supports: Sequence[Sequence[int]]) -> List[Arch]:
    """All arches (chains of two or more mutually stable disks) of disks whose
    centres have abscissae ``xs``, ordered by their leftmost member's index
    (``find_arches`` in Rust)."""
    n = len(xs)
    lr = [left_right(xs, supports, i) for i in range(n)]
    # right_partner[a] = b when a and b are mutually stable with a left of b.
    right_partner: List[Optional[int]] = [None] * n
    has_left_partner = [False] * n
    for b in range(n):
        a = lr[b][0]
        if a is not None and lr[a][1] == b:
            right_partner[a] = b
            has_left_partner[b] = True
    found: List[Arch] = []
    for start in range(n):
        if has_left_partner[start] or right_partner[start] is None:
            continue
        members = [start]
        at = start
        while right_partner[at] is not None:
            at = right_partner[at]
            members.append(at)
        found.append((members, xs[at] - xs[start]))
    return found


def arches(packing: Packing) -> pd.DataFrame:
    """The arches of a packing, one row each, with the pure-Python reference kernel.

    Same result as :func:`granjam.arches`: columns ``k`` (number of disks), ``span``
    (horizontal distance between the end centres), ``members`` (disk indices left to
    right, an int64 array), ``left`` and ``right`` (the end disks), ``reach`` (the span
    plus the end disks' radii); rows ordered by the leftmost member's index.
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"expected a Packing, got {type(packing).__name__}")
    xs = [float(x) for x in packing.positions[:, 0].tolist()]
    supports = packing.supports.tolist()
    found = find_arches(xs, supports)
    # Built exactly as granjam.arches builds its frame from the core's flat arrays.
    members = np.array([m for group, _ in found for m in group], dtype=np.int64)
    offsets = np.array([0] + list(np.cumsum([len(group) for group, _ in found], dtype=np.int64)), dtype=np.int64)
    spans = np.array([span for _, span in found], dtype=np.float64)
    return arch_frame(members, offsets, spans, packing._core_radii)
