"""Contact primitives: the fixed shapes a disk can touch, each answering the queries the
moves ask of it (a mirror of ``rust/contact/``).

A scene's fixed bodies are one list of primitives (:func:`primitives`), each with an
``owner``, the support code a move records when it touches it:

- :class:`Circle` — an obstacle of radius ``R > 0``, or a wall's end, a point (radius 0);
- :class:`Face` — a wall segment's interior, on either side (its line geometry is the
  :class:`~granjam.reference.walls.Wall`'s).

An obstacle is one circle; a wall is its face and its two ends. Every move asks each
primitive the one question it needs (``fall``, ``lift``, ``ray`` for a slide, ``roll`` for
a roll step, ``gap`` and ``crossed_by`` for the tap's Monte Carlo test) in one loop over
the list, and keeps the earliest hit by
:func:`granjam.reference.geometry.earliest`; the rules that depend on the kind of support
(a disk whose only support is a face slides on it, one on a circle rolls on it) are the
kernel's, by the owner's code. The box's base and walls are not primitives: they keep the
exact formulas of the paper's box.

Every query is the formula the moves used before the bodies became primitives, written
as Rust writes it (see :mod:`granjam.reference.geometry`), so both kernels take the same
decisions bit for bit. This kernel asks every primitive (a brute-force search); Rust first
filters them by ``near``, a superset, which the agreement of the two kernels tests.
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple, Union

from ..packing import FIRST_OBSTACLE, FIRST_WALL
from .geometry import CONTACT_TOL, Point, Roll, _straight_travel, _travel_into, norm, wrap
from .walls import Wall, straight_to_circle, walls_of

__all__ = ["Circle", "Face", "Primitive", "owner_table", "primitives", "primitives_of"]

DOWN: Point = (0.0, -1.0)
"""Straight down, the direction of a fall."""
UP: Point = (0.0, 1.0)
"""Straight up, the direction of the tap's lift."""


class Circle:
    """A fixed circle of radius ``radius`` about ``center`` (an obstacle), or a point
    (``radius = 0``: a wall's end), touched by a disk of radius ``r`` at centre distance
    ``r + radius``; ``owner`` is the support code a contact records."""

    __slots__ = ("center", "radius", "owner")

    def __init__(self, center: Point, radius: float, owner: int) -> None:
        self.center = (float(center[0]), float(center[1]))
        self.radius = float(radius)
        self.owner = owner

    def __repr__(self) -> str:
        return f"Circle({self.center}, {self.radius}, owner={self.owner})"

    def contact_distance(self, r: float) -> float:
        """The centre distance at which a disk of radius ``r`` touches it: ``r + R``."""
        return r + self.radius

    def near(self, x0: float, x1: float, y0: float, y1: float, r: float) -> bool:
        """True when a disk of radius ``r`` whose centre stays in ``[x0, x1] x [y0, y1]``
        may touch it: the box of its contact circle, widened by ``CONTACT_TOL``, meets the
        rectangle (``Primitive::near``; a superset)."""
        reach = self.contact_distance(r) + CONTACT_TOL
        cx, cy = self.center
        return cx + reach >= x0 and cx - reach <= x1 and cy + reach >= y0 and cy - reach <= y1

    # A point (a wall's end) is a circle like any other: the fall and the lift onto it take
    # the vertical formula of a fall onto a disk and place the disk on the contact circle.
    # Before issue 31 (item 2) a wall's end took the general ray and placed the disk at
    # p.y -/+ travel, which rounds differently: the one coordinated change of all kernels.

    def fall(self, p: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` falls straight down before it touches
        the circle (0 if it touches or overlaps it from above), if it does: only when the
        circle's centre is strictly below ``p`` and less than ``r + R`` beside it."""
        return _straight_travel(p[1] - self.center[1], p[0] - self.center[0], self.contact_distance(r))

    def landing_after_fall(self, p: Point, r: float, travel: float) -> float:
        """The height of the centre after a fall of ``travel`` onto the circle: on its
        contact circle exactly, ``sqrt(d² − dx²)`` above its centre."""
        d = self.contact_distance(r)
        dx = p[0] - self.center[0]
        return self.center[1] + math.sqrt(d * d - dx * dx)

    def lift(self, p: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` rises straight up before it touches the
        circle: the mirror image of :meth:`fall`."""
        return _straight_travel(self.center[1] - p[1], p[0] - self.center[0], self.contact_distance(r))

    def landing_after_lift(self, p: Point, r: float, travel: float) -> float:
        """The height of the centre after a rise of ``travel`` into the circle."""
        d = self.contact_distance(r)
        dx = p[0] - self.center[0]
        return self.center[1] - math.sqrt(d * d - dx * dx)

    def ray(self, p: Point, d: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` moves along the unit vector ``d``
        before it touches the circle (a slide), if it does."""
        return straight_to_circle(p, d, self.center, self.contact_distance(r))

    def roll(self, roll: Roll) -> Optional[float]:
        """The angle a roll step turns before the rolling disk (radius ``roll.own``)
        touches the circle, if it does within the step: the rolling circle enters the
        contact circle (radius ``roll.own + R``) over an arc about the circle's direction
        from the pivot; never for a circle out of its reach."""
        dx = self.center[0] - roll.pivot[0]
        dy = self.center[1] - roll.pivot[1]
        dist = norm(dx, dy)
        rk = self.contact_distance(roll.own)
        if dist >= roll.radius + rk or dist <= abs(roll.radius - rk):
            return None
        return _travel_into(roll, dx, dy, roll.contact_half_angle(dist, rk))

    def is_point_at(self, q: Point) -> bool:
        """True when the circle is a point (radius 0) at ``q``: a wall's end there."""
        return self.radius == 0.0 and self.center == q

    def gap(self, p: Point, r: float) -> float:
        """The gap between a disk of radius ``r`` centred at ``p`` and the circle, surface
        to surface (negative when they overlap)."""
        return norm(p[0] - self.center[0], p[1] - self.center[1]) - self.contact_distance(r)

    def support_point(self, p: Point) -> Point:
        """Where the circle touches a disk centred at ``p``: its centre."""
        return self.center

    def crossed_by(self, p: Point, q: Point) -> bool:
        """False: a circle is never jumped through (its overlap is tested at ``q``)."""
        return False


class Face:
    """The interior of the segment of ``wall``, on either side: touched by a disk of
    radius ``r`` whose centre is ``r`` from the segment's line with the foot of the
    contact on the segment (its ends are :class:`Circle` points of their own); ``owner``
    is the wall's support code."""

    __slots__ = ("wall", "owner")

    def __init__(self, wall: Wall, owner: int) -> None:
        self.wall = wall
        self.owner = owner

    def __repr__(self) -> str:
        return f"Face({self.wall.a}, {self.wall.b}, owner={self.owner})"

    def near(self, x0: float, x1: float, y0: float, y1: float, r: float) -> bool:
        """True when a disk of radius ``r`` whose centre stays in ``[x0, x1] x [y0, y1]``
        may touch the face: the segment's box, widened by ``r + CONTACT_TOL``, meets the
        rectangle (a superset)."""
        w = self.wall
        reach = r + CONTACT_TOL
        lx, hx = min(w.a[0], w.b[0]), max(w.a[0], w.b[0])
        ly, hy = min(w.a[1], w.b[1]), max(w.a[1], w.b[1])
        return hx + reach >= x0 and lx - reach <= x1 and hy + reach >= y0 and ly - reach <= y1

    def ray(self, p: Point, d: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` moves along the unit vector ``d``
        before its centre comes onto the face's parallel at ``r`` on its side, with the
        foot on the segment (0 if it is already closer and moves in); ``None`` if it moves
        parallel to the face or away from it, or passes beside it (``Wall::face_travel``)."""
        w = self.wall
        s0 = w.signed(p)
        side = 1.0 if s0 >= 0.0 else -1.0
        rate = side * (w.normal[0] * d[0] + w.normal[1] * d[1])
        if rate >= 0.0:
            return None
        gap = side * s0 - r
        t = 0.0 if gap <= 0.0 else gap / -rate
        u = w.along_of((p[0] + t * d[0], p[1] + t * d[1]))
        return t if (u >= 0.0 and u <= w.length) else None

    def fall(self, p: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` falls straight down onto the face."""
        return self.ray(p, DOWN, r)

    def landing_after_fall(self, p: Point, r: float, travel: float) -> float:
        """The height after a fall of ``travel`` onto the face: ``p.y − travel``."""
        return p[1] - travel

    def lift(self, p: Point, r: float) -> Optional[float]:
        """How far a disk of radius ``r`` at ``p`` rises straight up into the face."""
        return self.ray(p, UP, r)

    def landing_after_lift(self, p: Point, r: float, travel: float) -> float:
        """The height after a rise of ``travel`` into the face: ``p.y + travel``."""
        return p[1] + travel

    def roll(self, roll: Roll) -> Optional[float]:
        """The angle of a roll step to the face on the rolling disk's side: ``σ s(θ) = σ
        s(pivot) + R cos(θ − ψ)`` (``R`` the rolling circle's radius, ``ψ`` the direction
        of ``σ n``) is below the disk's radius where ``cos(θ − ψ) < c``, the arc of
        half-width ``acos(−c)`` about the direction ``−σ n``; taken only where the foot of
        the contact lies on the segment (``Wall::face_roll``)."""
        w = self.wall
        assert roll.rel is not None, "a roll onto a face needs the rolling centre (Roll.start)"
        # As Rust: the rolling centre as pivot + rel.
        p = (roll.pivot[0] + roll.rel[0], roll.pivot[1] + roll.rel[1])
        side = 1.0 if w.signed(p) >= 0.0 else -1.0
        c = (roll.own - side * w.signed(roll.pivot)) / roll.radius
        if c <= -1.0:
            return None
        alpha = math.acos(min(max(-c, -1.0), 1.0))
        band = _travel_into(roll, -side * w.normal[0], -side * w.normal[1], alpha)
        if band is not None:
            at = p if band == 0.0 else roll.position(band)
            u = w.along_of(at)
            band = band if (u >= 0.0 and u <= w.length) else None
        if roll.pivot != w.a and roll.pivot != w.b:
            return band
        # About one of the face's own ends (a vertex shared with the body rolled on): the
        # rolling circle meets the face's parallel only where the centre comes onto the
        # face's normal through that end; the band's arc sees it as a tangent.
        nx, ny = side * w.normal[0], side * w.normal[1]
        onto = wrap(roll.dir * (math.atan2(ny, nx) - roll.theta0))
        crossing = onto if (onto > 0.0 and onto <= roll.max_angle) else None
        if band is None:
            return crossing
        return band if crossing is None else min(band, crossing)

    def is_point_at(self, q: Point) -> bool:
        """A face is never a point."""
        return False

    def gap(self, p: Point, r: float) -> float:
        """The gap between a disk of radius ``r`` centred at ``p`` and the segment, surface
        to surface (negative when they overlap): to its whole segment, ends included, as
        the kernels measured a wall's overlap."""
        return self.wall.distance(p) - r

    def support_point(self, p: Point) -> Point:
        """Where the wall holds a disk centred at ``p``: its point nearest to ``p`` (the
        foot on the face, or an end)."""
        return self.wall.nearest(p)

    def crossed_by(self, p: Point, q: Point) -> bool:
        """True when the straight path from ``p`` to ``q`` crosses the segment (a Monte
        Carlo move must not jump through a thin wall): the boxes overlap (so that a
        collinear segment elsewhere on the line is no crossing), and each segment's ends
        are not strictly on one side of the other."""

        def orient(a: Point, b: Point, c: Point) -> float:
            return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

        a, b = self.wall.a, self.wall.b
        x0, x1, y0, y1 = min(p[0], q[0]), max(p[0], q[0]), min(p[1], q[1]), max(p[1], q[1])
        return (
            max(a[0], b[0]) >= x0
            and min(a[0], b[0]) <= x1
            and max(a[1], b[1]) >= y0
            and min(a[1], b[1]) <= y1
            and orient(a, b, p) * orient(a, b, q) <= 0.0
            and orient(p, q, a) * orient(p, q, b) <= 0.0
        )


Primitive = Union[Circle, Face]
"""A contact primitive."""


def primitives(obstacles: Sequence[Tuple[float, float, float]] = (), walls: Sequence[Wall] = ()) -> List[Primitive]:
    """The contact primitives of these fixed bodies, in the order of ``FixedBodies::parts``:
    each obstacle ``(x, y, R)`` a circle, in index order, then each wall its face, its end
    ``a`` and its end ``b`` (points), in index order. A primitive's index in the list breaks
    exact ties between primitives of one owner (:func:`granjam.reference.geometry.earliest`)."""
    parts: List[Primitive] = [Circle((x, y), radius, FIRST_OBSTACLE - k) for k, (x, y, radius) in enumerate(obstacles)]
    for k, w in enumerate(walls):
        owner = FIRST_WALL - k
        parts += [Face(w, owner), Circle(w.a, 0.0, owner), Circle(w.b, 0.0, owner)]
    return parts


def primitives_of(scene: object) -> List[Primitive]:
    """The contact primitives of a scene's obstacles and walls (:func:`primitives`)."""
    obstacles = [(o.x, o.y, o.radius) for o in getattr(scene, "obstacles", ())]
    return primitives(obstacles, walls_of(scene))


def owner_table(parts: Sequence[Primitive]) -> Dict[int, int]:
    """The index of each owner's first primitive, by its support code: an obstacle's
    circle, a wall's face (its ends are the next two)."""
    table: Dict[int, int] = {}
    for m, part in enumerate(parts):
        table.setdefault(part.owner, m)
    return table
