"""Wall segments at any angle: a line-by-line mirror of ``rust/wall.rs``.

A disk of radius r touches a wall at centre distance r (1/2 for the paper's disks): the
centres that touch it form a capsule, the band of half-width r about the segment (its
*face*) and the half-disks of radius r about its two ends, each a support like a point.
This module holds the segment's geometry; the moves meet a wall as three contact
primitives, its face and its two ends (:mod:`granjam.reference.contact`). Every
expression is written as Rust writes it (see :mod:`granjam.reference.geometry`): the unit
vectors are made once, from the ends, by the same operations, so both kernels take the
same decisions bit for bit.
"""

from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

Point = Tuple[float, float]

__all__ = ["Wall", "holds_alone", "straight_to_circle", "walls_of"]


class Wall:
    """The segment from ``a`` to ``b`` (``Wall::new``), with its length, its unit vector
    ``along`` (from ``a`` to ``b``) and its unit ``normal`` on the upper side."""

    __slots__ = ("a", "b", "length", "along", "normal")

    def __init__(self, a: Point, b: Point) -> None:
        ax, ay = a
        bx, by = b
        dx = bx - ax
        dy = by - ay
        length = math.sqrt(dx * dx + dy * dy)
        ex, ey = dx / length, dy / length
        if ex > 0.0:
            normal = (-ey, ex)
        elif ex < 0.0:
            normal = (ey, -ex)
        else:
            normal = (1.0, 0.0)
        self.a = (float(ax), float(ay))
        self.b = (float(bx), float(by))
        self.length = length
        self.along = (ex, ey)
        self.normal = normal

    def signed(self, p: Point) -> float:
        """Signed distance of ``p`` from the wall's line, positive on the upper side."""
        return self.normal[0] * (p[0] - self.a[0]) + self.normal[1] * (p[1] - self.a[1])

    def along_of(self, p: Point) -> float:
        """Position of ``p``'s projection along the wall, from ``a``."""
        return self.along[0] * (p[0] - self.a[0]) + self.along[1] * (p[1] - self.a[1])

    def nearest(self, p: Point) -> Point:
        """The point of the segment nearest to ``p``."""
        u = self.along_of(p)
        if u <= 0.0:
            return self.a
        if u >= self.length:
            return self.b
        return (self.a[0] + u * self.along[0], self.a[1] + u * self.along[1])

    def distance(self, p: Point) -> float:
        """Distance from ``p`` to the segment."""
        qx, qy = self.nearest(p)
        dx = p[0] - qx
        dy = p[1] - qy
        return math.sqrt(dx * dx + dy * dy)

    def on_face(self, u: float, r: float = 0.5) -> Point:
        """The centre of a disk of radius ``r`` on the upper face's parallel at distance
        ``r``, at ``u`` along it (``Wall::on_face``)."""
        return (
            self.a[0] + u * self.along[0] + r * self.normal[0],
            self.a[1] + u * self.along[1] + r * self.normal[1],
        )

    def downhill(self) -> Point:
        """The downhill unit vector along the wall."""
        if self.along[1] < 0.0:
            return self.along
        return (-self.along[0], -self.along[1])

    def ends(self) -> Tuple[Point, Point]:
        """The two ends."""
        return (self.a, self.b)


def straight_to_circle(p: Point, d: Point, q: Point, r: float) -> Optional[float]:
    """How far a disk at ``p`` moves along ``d`` before its centre is ``r`` from ``q``
    (``straight_to_circle`` in Rust): met at 0 if already within ``r`` and moving
    towards ``q``; never if moving away or only grazing it."""
    wx = q[0] - p[0]
    wy = q[1] - p[1]
    b = wx * d[0] + wy * d[1]
    c = wx * wx + wy * wy - r * r
    if c <= 0.0:
        return 0.0 if b > 0.0 else None
    if b <= 0.0:
        return None
    disc = b * b - c
    if disc <= 0.0:
        return None
    return max(b - math.sqrt(disc), 0.0)


def walls_of(scene: object) -> List[Wall]:
    """The scene's wall segments as the kernel takes them: its walls, then each polygon's
    faces in order (``Scene.segments``; ``FixedBodies::with_polygons``)."""
    walls: Sequence = getattr(scene, "segments", None) or getattr(scene, "walls", ())
    return [Wall(w.a, w.b) for w in walls]


def holds_alone(w: Wall, p: Point) -> bool:
    """True when the horizontal face ``w`` (a polygon's) holds a disk centred at ``p``
    alone: below the centre, the foot of the contact on it, ends included
    (``FixedBodies::holds_alone``)."""
    if w.a[1] != w.b[1] or p[1] <= w.a[1]:
        return False
    u = w.along_of(p)
    return 0.0 <= u <= w.length
