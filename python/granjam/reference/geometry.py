"""Contact geometry: where a falling or rolling disk first touches something.

A line-by-line mirror of ``rust/geometry/{mod,fall,roll,tolerance}.rs``. The two
kernels take the same decisions bit for bit only if every formula is evaluated with
the same IEEE operations in the same order, so this module works on plain Python
floats with the :mod:`math` functions (the same libm Rust calls) and writes each
expression exactly as the Rust code does. Do not "simplify" an expression here (say
``sqrt(1 - dx*dx)`` into ``sqrt((1 - dx)*(1 + dx))``, or a norm into
:func:`math.hypot`): the result would be as good, but no longer the same.

Points are ``(x, y)`` tuples of floats. What a move hits is a support code (see
:mod:`granjam.packing`): a disk index ``>= 0``, ``BASE``, ``LEFT_WALL``,
``RIGHT_WALL``, a fixed obstacle's ``FIRST_OBSTACLE - k`` or a wall's ``FIRST_WALL - k``.
The fixed bodies are handed to the searches as one list of contact primitives
(:data:`Parts`, :mod:`granjam.reference.contact`), each asked its own query in one loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, NamedTuple, Optional, Sequence, Tuple

from ..packing import BASE, FIRST_OBSTACLE, FIRST_WALL, LEFT_WALL, NONE, RIGHT_WALL

if TYPE_CHECKING:  # contact.py builds on this module's Roll and travel helpers
    from .contact import Primitive

__all__ = [
    "CONTACT_TOL",
    "LEVEL_TOL",
    "ZERO_MOVE",
    "Point",
    "Candidates",
    "Hit",
    "earliest",
    "rank",
    "touching",
    "norm",
    "fall_to_contact",
    "lift_to_contact",
    "NO_PART",
    "Parts",
    "Roll",
    "wrap",
    "roll_to_contact",
]

Point = Tuple[float, float]
"""A disk centre ``(x, y)``."""

Candidates = Iterable[Tuple[int, Point]]
"""Index and centre of each disk that may be in the way (a superset is fine)."""

Parts = Iterable[Tuple[int, "Primitive"]]
"""Index (in the scene's list, :func:`granjam.reference.contact.primitives`) and contact
primitive of each fixed body's part that may be in the way (a superset is fine)."""

NO_PART = -1
"""The :attr:`Hit.part` of a contact with no primitive: a disk, the base or a box's wall."""

# ---------------------------------------------------------------------------
# Tolerances (rust/contact/tolerance.rs)
# ---------------------------------------------------------------------------

CONTACT_TOL = 1e-9
"""Two disks touch when their centres are ``1 ± CONTACT_TOL`` apart; a disk touches
the base or a wall when its centre is within ``CONTACT_TOL`` of 0.5 from it.
Contacts are placed exactly by construction, so the only errors are round-off of a
few 1e-16: the tolerance is far above that and far below any physical length."""

ZERO_MOVE = 1e-12
"""A move shorter than this is a zero-length move: the disk gains the contact but is
not displaced, so the disks it supports keep it as their support. Without it a
round-off move of 1e-16 would wake every dependent, and two disks could wake each
other forever."""


LEVEL_TOL = 1e-12
"""A wall's face or end holds a disk from below only when its point nearest the centre is
more than this below it (``LEVEL_TOL`` in ``rust/contact/tolerance.rs``)."""


def norm(dx: float, dy: float) -> float:
    """Length of ``(dx, dy)`` as nalgebra computes it: ``sqrt(dx*dx + dy*dy)``.

    (Not :func:`math.hypot`, which rounds differently.)
    """
    return math.sqrt(dx * dx + dy * dy)


def touching(a: Point, b: Point) -> bool:
    """True when two disk centres are in contact within :data:`CONTACT_TOL`."""
    return abs(norm(a[0] - b[0], a[1] - b[1]) - 1.0) <= CONTACT_TOL


# ---------------------------------------------------------------------------
# Hits and their tie-break (rust/geometry/mod.rs)
# ---------------------------------------------------------------------------


class Hit(NamedTuple):
    """The first contact along a move."""

    travel: float
    """Distance travelled before the contact: a length for falls, an angle (equal to
    the arc length of the centre's path, whose radius is 1) for rolls."""
    obstacle: int
    """What is touched, as a support code."""
    part: int = NO_PART
    """The contact primitive touched (its index in the scene's list), for a fixed body;
    :data:`NO_PART` otherwise. It places the disk after the move
    (``landing_after_fall``) and breaks exact ties between the parts of one body."""


def rank(obstacle: int) -> int:
    """Order of equal-travel ties: base, left wall, right wall, fixed obstacles by
    index, wall segments by index, then disks by index.

    Exact ties happen only in hand-built, symmetric scenes; a fixed rule makes both
    kernels resolve them the same way whatever order the candidates come in, which
    is what lets this kernel test every disk where Rust tests only its cell-list
    neighbours.
    """
    if obstacle == BASE:
        return 0
    if obstacle == LEFT_WALL:
        return 1
    if obstacle == RIGHT_WALL:
        return 2
    if obstacle >= 0:
        return 3 + 2**33 + obstacle
    if obstacle <= FIRST_WALL:
        return 3 + 2**32 + (FIRST_WALL - obstacle)
    if obstacle <= FIRST_OBSTACLE:
        return 3 + (FIRST_OBSTACLE - obstacle)
    assert obstacle == NONE, obstacle
    return 2**64 - 1


def earliest(best: Optional[Hit], candidate: Hit) -> Hit:
    """Keeps the earlier of two hits: less travel, then lower :func:`rank`, then (between
    the parts of one body) lower part."""
    if best is not None and (
        best.travel < candidate.travel
        or (
            best.travel == candidate.travel
            and (rank(best.obstacle), best.part) <= (rank(candidate.obstacle), candidate.part)
        )
    ):
        return best
    return candidate


# ---------------------------------------------------------------------------
# Fall to contact (rust/geometry/fall.rs)
# ---------------------------------------------------------------------------


def fall_to_contact(
    p: Point,
    max_travel: float,
    candidates: Candidates,
    base: bool = True,
    parts: Parts = (),
    radius: float = 0.5,
    radii: Optional[Sequence[float]] = None,
) -> Optional[Hit]:
    """The first contact of a disk at ``p`` falling straight down by at most
    ``max_travel``, along the whole path (no tunnelling at any step length), against
    the base and the ``candidates``; ``None`` if the path is free.

    A disk counts only when its centre is strictly below ``p`` and less than one
    diameter away horizontally: a disk level with ``p`` is grazed, not hit, which
    keeps a disk that has just rolled off its support to the horizontal from landing
    on it again. A disk already in contact (or overlapping by round-off) from above
    is hit at travel 0. With ``base=False`` there is no base under the disk (over the
    opening of a discharge whose disks fall through it). A fixed body's part counts as
    its primitive says (:meth:`Circle.fall <granjam.reference.contact.Circle.fall>`,
    ``FallSearch::consider_part``).

    Among disks of several sizes the falling disk has radius ``radius`` and disk ``j``
    the radius ``radii[j]`` (``None``: all 0.5): contact at ``d = radius + radii[j]``,
    the base at ``radius`` (``FallSearch::consider``).
    """
    px, py = p
    best: Optional[Hit] = None
    to_base = max(py - radius, 0.0)
    if base and to_base <= max_travel:
        best = earliest(best, Hit(to_base, BASE))
    for j, (qx, qy) in candidates:
        d = radius + (0.5 if radii is None else radii[j])
        dx = px - qx
        above = py - qy
        if abs(dx) >= d or above <= 0.0:
            continue
        # Height above q at which the two disks touch: sqrt(d^2 - dx^2).
        travel = max(above - math.sqrt(d * d - dx * dx), 0.0)
        if travel <= max_travel:
            best = earliest(best, Hit(travel, j))
    for m, part in parts:
        fall = part.fall(p, radius)
        if fall is not None and fall <= max_travel:
            best = earliest(best, Hit(fall, part.owner, m))
    return best


def _straight_travel(gap: float, dx: float, r: float) -> Optional[float]:
    """How far a disk moves straight towards a body ``gap`` ahead of it (centre to
    centre, along the move) and ``dx`` beside it before they are ``r`` apart; ``None``
    if it passes beside it (``|dx| >= r``) or the body is not ahead (``gap <= 0``)."""
    if abs(dx) >= r or gap <= 0.0:
        return None
    return max(gap - math.sqrt(r * r - dx * dx), 0.0)


def lift_to_contact(
    p: Point,
    max_rise: float,
    candidates: Candidates,
    parts: Parts = (),
    radius: float = 0.5,
    radii: Optional[Sequence[float]] = None,
) -> Optional[Hit]:
    """The first contact of a disk at ``p`` rising straight up by at most ``max_rise``
    with a disk or a fixed body's part (``lift_to_contact`` in Rust, the tap's expansion
    among fixed bodies): the mirror image of :func:`fall_to_contact`, without the base
    (the disk of radius ``radius``, disk ``j`` of ``radii[j]``)."""
    px, py = p
    best: Optional[Hit] = None
    for m, part in parts:
        rise = part.lift(p, radius)
        if rise is not None and rise <= max_rise:
            best = earliest(best, Hit(rise, part.owner, m))
    for j, (qx, qy) in candidates:
        rise = _straight_travel(qy - py, px - qx, radius + (0.5 if radii is None else radii[j]))
        if rise is not None and rise <= max_rise:
            best = earliest(best, Hit(rise, j))
    return best


# ---------------------------------------------------------------------------
# Roll to contact (rust/geometry/roll.rs)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Roll:
    """One roll step about a pivot: the centre of the rolling disk moves on the
    circle of radius ``radius`` about the pivot's centre (1 about a disk, ``0.5 + R``
    about an obstacle), turning by an angle.

    Build it with :meth:`Roll.start`; the circle is recomputed from the pivot at
    every step, so a disk never rolls on a circle of the wrong radius, however its
    position was rounded.
    """

    pivot: Point
    """Centre of the supporting disk."""
    theta0: float
    """Polar angle of the rolling centre about the pivot at the start, in ``(0, π)``."""
    dir: float
    """``-1.0`` rolls clockwise (the disk is right of the pivot and moves right and
    down); ``+1.0`` rolls anticlockwise (left and down)."""
    max_angle: float
    """Largest angle of the step, cut at the horizontal through the pivot (the disk
    then loses the pivot and falls; it never rolls underneath it)."""
    radius: float = 1.0
    """Radius of the circle rolled on: 1 about a disk, ``0.5 + R`` about an obstacle
    (``r_i + r_j`` about a disk among disks of several sizes)."""
    own: float = 0.5
    """The rolling disk's radius: it touches disk ``k`` at ``own + r_k``, the box's walls
    and the base at ``own``."""
    rel: Optional[Point] = None
    """The rolling centre relative to the pivot at the start (``p − pivot``), whose polar
    angle is ``theta0`` (set by :meth:`start`): a face's roll query takes the rolling
    centre as ``pivot + rel``."""

    @classmethod
    def start(cls, pivot: Point, p: Point, dir: float, delta: float, radius: float = 1.0, own: float = 0.5) -> "Roll":
        """A roll step of angle at most ``delta`` of the disk at ``p`` about ``pivot``
        in the direction ``dir``, on the circle of radius ``radius`` (``Roll::new`` in
        Rust). ``p`` must be above the pivot's centre."""
        rel_x = p[0] - pivot[0]
        rel_y = p[1] - pivot[1]
        theta0 = math.atan2(rel_y, rel_x)
        to_horizontal = theta0 if dir < 0.0 else math.pi - theta0
        return cls(pivot, theta0, dir, max(min(delta, to_horizontal), 0.0), radius, own, (rel_x, rel_y))

    def _to_horizontal(self) -> float:
        return self.theta0 if self.dir < 0.0 else math.pi - self.theta0

    def reaches_horizontal(self) -> bool:
        """True when the step ends on the horizontal through the pivot."""
        return self.max_angle >= self._to_horizontal()

    def position(self, angle: float) -> Point:
        """The centre after rolling by ``angle``."""
        theta = self.theta0 + self.dir * angle
        return (self.pivot[0] + self.radius * math.cos(theta), self.pivot[1] + self.radius * math.sin(theta))

    def horizontal_position(self) -> Point:
        """The centre on the horizontal through the pivot, exactly (not via cos/sin,
        so the fall that follows sees the pivot exactly level and grazes it)."""
        return (self.pivot[0] - self.dir * self.radius, self.pivot[1])

    def contact_half_angle(self, dist: float, rk: float) -> float:
        """The half-width ``α`` of the arc of the rolling circle inside the contact
        circle (radius ``rk``) of a body ``dist`` from the pivot: ``cos α = (dist² + r²
        − rk²) / (2 r dist)``, or ``dist / 2`` between two disks, as Rust writes it."""
        r = self.radius
        if r == 1.0 and rk == 1.0:
            return math.acos(0.5 * dist)
        return math.acos(min(max((dist * dist + r * r - rk * rk) / (2.0 * r * dist), -1.0), 1.0))


def wrap(a: float) -> float:
    """Wraps an angle into ``(-π, π]``.

    Rust's ``a % b`` on floats is C's ``fmod`` (the sign of ``a``), not Python's
    ``%`` (the sign of ``b``).
    """
    a = math.fmod(a, 2.0 * math.pi)
    if a <= -math.pi:
        a += 2.0 * math.pi
    elif a > math.pi:
        a -= 2.0 * math.pi
    return a


def _wall_hit(roll: Roll, width: float) -> Optional[Hit]:
    """Contact with the wall the disk rolls towards, within the step, if any.

    The rolling centre reaches the wall where ``cos θ = c``. A disk already at (or,
    by round-off, past) the wall hits it at once.
    """
    if roll.dir < 0.0:
        wall, c = RIGHT_WALL, (width - roll.own - roll.pivot[0]) / roll.radius
    else:
        wall, c = LEFT_WALL, (roll.own - roll.pivot[0]) / roll.radius
    cos0 = math.cos(roll.theta0)
    already_there = cos0 >= c if roll.dir < 0.0 else cos0 <= c
    if already_there:
        travel = 0.0
    elif abs(c) < 1.0:
        travel = max((math.acos(c) - roll.theta0) * roll.dir, 0.0)
    else:
        return None  # beyond the reach of this circle
    if travel <= roll.max_angle:
        return Hit(travel, wall)
    return None


def _base_hit(roll: Roll) -> Optional[Hit]:
    """Contact with the base, below the pivot's centre by less than the rolling disk's
    radius (a disk larger than its pivot): the rolling centre comes down to ``own`` where
    ``sin θ = s``. Never among equal disks (every pivot is at least 0.5 up)."""
    if not roll.own > roll.pivot[1]:
        return None
    s = (roll.own - roll.pivot[1]) / roll.radius
    if math.sin(roll.theta0) <= s:
        travel = 0.0
    elif roll.dir < 0.0:
        travel = max(roll.theta0 - math.asin(s), 0.0)
    else:
        travel = max((math.pi - math.asin(s)) - roll.theta0, 0.0)
    return Hit(travel, BASE) if travel <= roll.max_angle else None


def _travel_into(roll: Roll, dx: float, dy: float, alpha: float) -> Optional[float]:
    """``Roll::travel_into``: the travel into the arc ``|θ − φ| < alpha`` about the
    direction ``(dx, dy)``, within the step."""
    centre = wrap(roll.dir * (math.atan2(dy, dx) - roll.theta0))
    if abs(centre) < alpha:
        if centre > 0.0:
            travel = 0.0
        else:
            return None
    else:
        travel = centre - alpha
    return travel if (travel >= 0.0 and travel <= roll.max_angle) else None


def _disk_travel(roll: Roll, q: Point, rk: float = 1.0) -> Optional[float]:
    """Angle the roll travels before touching the disk centred at ``q`` (at contact
    distance ``rk``), or ``None`` if it does not touch it going this way (a fixed
    circle's is :meth:`Circle.roll <granjam.reference.contact.Circle.roll>`).

    The arc of the rolling circle inside the body's contact circle is
    ``|θ - φ| < α``, with ``φ`` the direction of ``q`` from the pivot
    (:meth:`Roll.contact_half_angle`; ``cos α = |q - pivot| / 2`` between disks). A disk
    that already touches ``q`` (or overlaps it by round-off) hits it at angle 0 only if
    the step goes deeper into that arc; a disk rolling *away* from a neighbour it
    touches is not stopped by it.
    """
    dx = q[0] - roll.pivot[0]
    dy = q[1] - roll.pivot[1]
    dist = norm(dx, dy)
    if dist >= roll.radius + rk or dist <= abs(roll.radius - rk):
        return None
    alpha = roll.contact_half_angle(dist, rk)
    centre = wrap(roll.dir * (math.atan2(dy, dx) - roll.theta0))
    if abs(centre) < alpha:
        if centre > 0.0:
            return 0.0  # touching or overlapping by round-off, and moving in
        return None  # touching and moving away
    return centre - alpha


def roll_to_contact(
    roll: Roll,
    width: float,
    candidates: Candidates,
    parts: Parts = (),
    radii: Optional[Sequence[float]] = None,
) -> Optional[Hit]:
    """The first contact of a roll step with a disk among ``candidates``, a fixed body's
    part among ``parts`` (:meth:`Circle.roll <granjam.reference.contact.Circle.roll>`,
    :meth:`Face.roll <granjam.reference.contact.Face.roll>`) or the wall the disk rolls
    towards (the box is ``width`` wide); ``None`` if the step is free.

    ``candidates`` must not contain the rolling disk or its pivot, nor ``parts`` the
    pivot's own (the circle rolled on; about a wall's end, that end and the wall's face);
    a superset of the bodies within reach is fine. Among disks of several sizes disk
    ``k`` has the radius ``radii[k]`` (``None``: all 0.5) and is touched at ``roll.own +
    radii[k]``; the base is met as :func:`_base_hit` says.
    """
    best: Optional[Hit] = None
    for m, part in parts:
        travel = part.roll(roll)
        if travel is not None:
            best = earliest(best, Hit(travel, part.owner, m))
    wall = _wall_hit(roll, width)
    if wall is not None:
        best = earliest(best, wall)
    base = _base_hit(roll)
    if base is not None:
        best = earliest(best, base)
    for k, q in candidates:
        travel = _disk_travel(roll, q, roll.own + (0.5 if radii is None else radii[k]))
        if travel is not None and travel >= 0.0 and travel <= roll.max_angle:
            best = earliest(best, Hit(travel, k))
    return best
