"""The reference kernel's contact primitives (``granjam.reference.contact``): each query
of a circle (an obstacle, or a wall's end as a point) and of a face (a wall's interior)
on cases whose answer is known in closed form, the list a scene's fixed bodies make, and
the tie rule between the primitives of one body."""

from __future__ import annotations

import math

import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from granjam import Scene  # noqa: E402
from granjam.packing import FIRST_OBSTACLE, FIRST_WALL  # noqa: E402
from granjam.reference.contact import Circle, Face, owner_table, primitives, primitives_of  # noqa: E402
from granjam.reference.geometry import (  # noqa: E402
    CONTACT_TOL,
    NO_PART,
    Hit,
    Roll,
    _straight_travel,
    earliest,
    fall_to_contact,
    lift_to_contact,
    roll_to_contact,
)
from granjam.reference.walls import Wall, straight_to_circle  # noqa: E402

OBSTACLE = FIRST_OBSTACLE  # the support code of obstacle 0
WALL = FIRST_WALL  # the support code of wall 0


def distance(p, q):
    return math.hypot(p[0] - q[0], p[1] - q[1])


# -- circles ------------------------------------------------------------------


def test_a_fall_onto_a_circle_lands_at_its_contact_distance():
    c = Circle((3.0, 2.0), 2.0, OBSTACLE)
    p = (4.5, 9.0)
    # 1.5 beside a contact circle of radius 2.5: it touches 2 above the centre, at y = 4.
    assert c.fall(p, 0.5) == 5.0
    assert c.landing_after_fall(p, 0.5, 5.0) == 4.0
    assert distance((4.5, 4.0), c.center) == 2.5
    # Beside it (|dx| >= r + R) or below its centre: never met.
    assert c.fall((5.5, 9.0), 0.5) is None
    assert c.fall((5.6, 1.5), 0.5) is None
    # A disk already overlapping it from above is met at once.
    assert c.fall((3.0, 4.4), 0.5) == 0.0
    # In the search: the circle's owner and its index in the list.
    assert fall_to_contact(p, 100.0, [], base=False, parts=[(7, c)]) == Hit(5.0, OBSTACLE, 7)
    assert fall_to_contact(p, 4.9, [], base=False, parts=[(7, c)]) is None


def test_a_lift_into_a_circle_stops_at_its_contact_distance():
    c = Circle((3.0, 2.6), 0.5, OBSTACLE)
    p = (3.0, 0.5)
    travel = c.lift(p, 0.5)
    assert travel == pytest.approx(1.1, abs=1e-15)
    assert c.landing_after_lift(p, 0.5, travel) == 1.6  # 2.6 - 1: touching it from below
    assert c.lift((3.0, 3.0), 0.5) is None  # above its centre
    hit = lift_to_contact(p, 10.0, [], parts=[(0, c)])
    assert (hit.obstacle, hit.part) == (OBSTACLE, 0)


def test_a_roll_onto_a_circle_ends_at_contact():
    # A disk on a disk at (5, 0.5), right of it, rolls clockwise into an obstacle of
    # radius 0.5 at (6.6, 0.9): it stops where the centres are 1 apart.
    roll = Roll.start((5.0, 0.5), (5.6, 1.3), -1.0, 1.0)
    c = Circle((6.6, 0.9), 0.5, OBSTACLE)
    travel = c.roll(roll)
    assert travel is not None and 0.0 < travel <= roll.max_angle
    assert distance(roll.position(travel), c.center) == pytest.approx(1.0, abs=1e-12)
    assert roll_to_contact(roll, 20.0, [], parts=[(3, c)]) == Hit(travel, OBSTACLE, 3)
    # A step too short to reach it, and a circle out of the rolling circle's reach.
    assert c.roll(Roll.start((5.0, 0.5), (5.6, 1.3), -1.0, 0.5 * travel)) is None
    assert Circle((8.0, 0.9), 0.5, OBSTACLE).roll(roll) is None
    # Rolling away from it (anticlockwise) never meets it.
    assert c.roll(Roll.start((5.0, 0.5), (5.6, 1.3), 1.0, 1.0)) is None


def test_a_point_is_a_circle_of_radius_zero_touched_at_the_disks_radius():
    end = Circle((6.3, 0.6), 0.0, WALL)
    assert end.contact_distance(0.5) == 0.5 and end.contact_distance(0.7) == 0.7
    roll = Roll.start((5.0, 0.5), (5.6, 1.3), -1.0, 1.0)
    travel = end.roll(roll)
    assert travel is not None
    assert distance(roll.position(travel), end.center) == pytest.approx(0.5, abs=1e-12)
    # A fall onto it lands its radius from it.
    p = (6.5, 5.0)
    t = end.fall(p, 0.5)
    assert distance((6.5, end.landing_after_fall(p, 0.5, t)), end.center) == pytest.approx(0.5, abs=1e-12)
    # The point rolled about (at the pivot's centre) is never a contact of its own roll.
    assert Circle((5.0, 0.5), 0.0, WALL).roll(Roll.start((5.0, 0.5), (5.3, 0.9), -1.0, 1.0, radius=0.5)) is None


def test_a_fall_onto_a_point_takes_the_formula_of_a_fall_onto_an_obstacle():
    # Issue 31, item 2: a wall's end falls as onto an obstacle of radius 0 (the vertical
    # formula, placed on the contact circle), not by the general ray it took before; the
    # two round differently, here in the last bit, so the case tells them apart.
    p, c = (4.707, 8.024), (5.0, 2.0)
    point = Circle(c, 0.0, WALL)
    ray = straight_to_circle(p, (0.0, -1.0), c, 0.5)
    vertical = _straight_travel(p[1] - c[1], p[0] - c[0], 0.5)
    assert ray != vertical
    assert point.fall(p, 0.5) == vertical
    assert point.landing_after_fall(p, 0.5, vertical) == c[1] + math.sqrt(0.25 - (p[0] - c[0]) ** 2)
    obstacle = Circle(c, 0.25, OBSTACLE)
    assert obstacle.fall(p, 0.25) == vertical
    lift = point.lift((p[0], -p[1]), 0.5)
    assert lift == _straight_travel(c[1] + p[1], p[0] - c[0], 0.5)


def test_the_gap_is_surface_to_surface_negative_on_overlap():
    c = Circle((0.0, 0.0), 1.5, OBSTACLE)
    assert c.gap((3.0, 4.0), 0.5) == 3.0
    assert c.gap((1.2, 1.6), 0.5) == 0.0  # touching
    assert c.gap((0.6, 0.8), 0.5) == -1.0
    face = Face(Wall((2.0, 0.0), (2.0, 4.0)), WALL)
    assert face.gap((3.0, 1.0), 0.5) == 0.5
    assert face.gap((2.25, 1.0), 0.5) == -0.25
    assert face.gap((1.5, 1.0), 0.5) == 0.0  # on the other side, touching
    # Beyond an end the gap is to the end (the whole segment's, as the kernels measure).
    assert face.gap((2.0, 6.0), 0.5) == 1.5


def test_support_points():
    c = Circle((3.0, 2.0), 1.0, OBSTACLE)
    assert c.support_point((9.0, 9.0)) == (3.0, 2.0)
    face = Face(Wall((2.0, 0.0), (2.0, 4.0)), WALL)
    assert face.support_point((3.0, 1.0)) == (2.0, 1.0)  # the foot
    assert face.support_point((3.0, 7.0)) == (2.0, 4.0)  # the end


def test_nearness_is_the_contact_region_widened_by_the_tolerance():
    c = Circle((5.0, 3.0), 1.0, OBSTACLE)
    # The contact circle of a disk of radius 0.5 reaches x = 6.5.
    assert c.near(6.5, 7.0, 0.0, 9.0, 0.5)
    assert c.near(6.5 + 0.5 * CONTACT_TOL, 7.0, 0.0, 9.0, 0.5)
    assert not c.near(6.6, 7.0, 0.0, 9.0, 0.5)
    assert c.near(6.6, 7.0, 0.0, 9.0, 0.6)  # a larger disk reaches further
    face = Face(Wall((2.0, 1.0), (4.0, 3.0)), WALL)
    assert face.near(4.5, 5.0, 0.0, 1.0, 0.5)
    assert not face.near(4.6, 5.0, 0.0, 1.0, 0.5)
    assert not face.near(0.0, 1.0, 3.6, 4.0, 0.5)


# -- faces --------------------------------------------------------------------


def test_a_fall_onto_a_face_from_above_lands_on_its_parallel():
    w = Wall((2.0, 1.0), (6.0, 5.0))  # 45°, its normal up and to the left
    face = Face(w, WALL)
    p = (4.0, 8.0)
    travel = face.fall(p, 0.5)
    # 5/√2 above the line: the fall to the parallel at 1/2 is 5 − √2/2 long.
    assert travel == pytest.approx(5.0 - math.sqrt(0.5), abs=1e-14)
    landed = (p[0], face.landing_after_fall(p, 0.5, travel))
    assert w.signed(landed) == pytest.approx(0.5, abs=1e-14)
    assert 0.0 <= w.along_of(landed) <= w.length
    # A larger disk lands on its own parallel.
    landed = (p[0], face.landing_after_fall(p, 0.8, face.fall(p, 0.8)))
    assert w.signed(landed) == pytest.approx(0.8, abs=1e-14)
    # Where the foot of the contact is off the segment the face is not met (its end is).
    assert face.fall((7.0, 9.0), 0.5) is None
    # Moving away from it (below the face, falling): never.
    assert face.fall((5.0, 1.0), 0.5) is None
    # A lift from below stops on the lower parallel.
    q = (5.0, 1.0)
    up = (5.0, face.landing_after_lift(q, 0.5, face.lift(q, 0.5)))
    assert w.signed(up) == pytest.approx(-0.5, abs=1e-14)


def test_a_ray_along_a_face_is_not_a_contact_with_it():
    w = Wall((2.0, 1.0), (6.0, 5.0))
    face = Face(w, WALL)
    on_parallel = w.on_face(1.0, 0.5)
    assert face.ray(on_parallel, w.downhill(), 0.5) is None  # parallel to the face
    # Towards it along its normal, from 2 away: 1.5 to the parallel.
    start = w.on_face(2.0, 2.0)
    assert face.ray(start, (-w.normal[0], -w.normal[1]), 0.5) == pytest.approx(1.5, abs=1e-14)


def test_a_roll_onto_a_face_ends_on_its_parallel():
    # A disk on a disk at (5, 0.5) rolls clockwise towards a vertical wall at x = 6.2: it
    # stops where its centre is 1/2 from the wall, at x = 5.7, cos θ = 0.7.
    roll = Roll.start((5.0, 0.5), (5.6, 1.3), -1.0, 1.0)
    face = Face(Wall((6.2, 0.0), (6.2, 3.0)), WALL)
    travel = face.roll(roll)
    assert travel == pytest.approx(math.acos(0.6) - math.acos(0.7), abs=1e-14)
    assert roll.position(travel)[0] == pytest.approx(5.7, abs=1e-14)
    assert roll_to_contact(roll, 20.0, [], parts=[(0, face)]) == Hit(travel, WALL, 0)
    # A wall whose segment ends above the contact is not met by its face.
    assert Face(Wall((6.2, 2.5), (6.2, 3.0)), WALL).roll(roll) is None
    # A roll needs its rolling centre, which Roll.start records.
    with pytest.raises(AssertionError, match="rolling centre"):
        face.roll(Roll(roll.pivot, roll.theta0, roll.dir, roll.max_angle))


def test_a_path_crosses_a_face_not_a_circle():
    face = Face(Wall((2.0, 0.0), (2.0, 4.0)), WALL)
    assert face.crossed_by((1.5, 1.0), (2.5, 1.5))
    assert face.crossed_by((1.5, 1.0), (2.0, 1.0))  # ending on it
    assert not face.crossed_by((1.5, 1.0), (1.9, 1.0))
    assert not face.crossed_by((1.5, 5.0), (2.5, 5.0))  # above its end
    assert not face.crossed_by((2.0, 5.0), (2.0, 6.0))  # on its line, beyond it
    assert not Circle((2.0, 1.0), 1.0, OBSTACLE).crossed_by((0.0, 1.0), (4.0, 1.0))


# -- a scene's list and the tie rule -------------------------------------------


def test_a_scenes_primitives_obstacles_first_then_each_walls_face_and_ends():
    s = Scene(12.0, walls=[((0.5, 9.0), (5.0, 3.0)), ((9.0, 4.0), (11.0, 7.0))], obstacles=[(6.0, 2.0, 1.0)])
    parts = primitives_of(s)
    kinds = [(type(p).__name__, p.owner) for p in parts]
    assert kinds == [
        ("Circle", FIRST_OBSTACLE),
        ("Face", FIRST_WALL),
        ("Circle", FIRST_WALL),
        ("Circle", FIRST_WALL),
        ("Face", FIRST_WALL - 1),
        ("Circle", FIRST_WALL - 1),
        ("Circle", FIRST_WALL - 1),
    ]
    assert (parts[0].center, parts[0].radius) == ((6.0, 2.0), 1.0)
    assert (parts[2].center, parts[2].radius, parts[3].center) == ((0.5, 9.0), 0.0, (5.0, 3.0))
    assert (parts[1].wall.a, parts[1].wall.b) == ((0.5, 9.0), (5.0, 3.0))
    # Each owner's first primitive: the obstacle's circle, each wall's face.
    assert owner_table(parts) == {FIRST_OBSTACLE: 0, FIRST_WALL: 1, FIRST_WALL - 1: 4}
    assert primitives() == [] and primitives_of(Scene(5.0)) == []


def test_ties_go_by_owner_then_by_part_whatever_the_order():
    a, b = Hit(1.0, WALL, 3), Hit(1.0, WALL, 2)
    assert earliest(a, b) == b and earliest(b, a) == b
    # Between owners the rank decides (obstacles before walls, walls before disks).
    o, d = Hit(1.0, OBSTACLE, 0), Hit(1.0, 4)
    assert earliest(a, o) == o and earliest(o, a) == o
    assert earliest(d, a) == a and d.part == NO_PART
    # A face and its end met at once from above: one contact, the wall's, either way.
    w = Wall((2.0, 1.0), (6.0, 5.0))
    parts = primitives((), [w])
    p = (2.0 - math.sqrt(0.125), 9.0)  # over the end, on the normal through it
    hit = fall_to_contact(p, 100.0, [], base=False, parts=list(enumerate(parts)))
    assert hit.obstacle == WALL
    assert hit == fall_to_contact(p, 100.0, [], base=False, parts=list(enumerate(parts))[::-1])
