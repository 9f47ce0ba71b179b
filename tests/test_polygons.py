"""Polygonal obstacles and inserts (issue 31, item 3): ``granjam.Polygon`` wherever an
obstacle goes, its refusals by name, the contact rules it adds (a horizontal face holds a
disk alone; a roll over a shared vertex stops on the next face), valid packings on many
seeds under both kernels, the reference kernel's agreement bit for bit, and the exact
area it takes from the packing fraction (``docs/reference/model.md``, "Polygonal
obstacles")."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib
from reference_agreement import assert_same_discharge, assert_same_packing

import granjam
from granjam import FIRST_WALL, Model, Obstacle, Polygon, Scene, reference

PLATE = Polygon([(4.5, 3.0), (7.5, 3.0), (7.5, 3.4), (4.5, 3.4)])
TRIANGLE = Polygon([(5.0, 3.0), (7.0, 3.0), (6.0, 4.5)])
# Non-convex, given clockwise: a notch in its top.
NOTCHED = Polygon([(6.0, 4.0), (6.0, 6.0), (4.0, 5.0), (2.0, 6.0), (2.0, 4.0)])
SCENES = {
    "plate": Scene(12.0, openings=[2.5], obstacles=[PLATE]),
    "triangle": Scene(12.0, openings=[2.5], obstacles=[TRIANGLE]),
    "notched": Scene(12.0, openings=[2.0], obstacles=[NOTCHED]),
    "insert_on_base": Scene(
        12.0, openings=[2.5], obstacles=[Polygon([(0, 0), (3, 0), (3, 2), (0, 3)]), (9.0, 3.0, 1.0)]
    ),
    "diamond_in_hopper": Scene.hopper(
        60, opening=3.0, width=12.0, obstacles=[Polygon([(6, 5), (7, 6), (6, 7), (5, 6)])]
    ),
}
PLAIN = Model(delta=0.02, kernel="plain")


def test_a_polygon_goes_where_an_obstacle_goes_and_the_circles_keep_their_codes():
    circle = Obstacle(9.0, 3.0, 1.0)
    s = Scene(12.0, openings=[2.5], obstacles=[PLATE, circle, {"vertices": [[1, 5], [2, 5], [1.5, 6]]}])
    assert s.obstacles == (circle,)
    assert s.polygons == (PLATE, Polygon([(1, 5), (2, 5), (1.5, 6)]))
    # The polygons' faces follow the scene's walls as segments: face j of polygon m.
    assert len(s.segments) == 4 + 3
    assert s.face_code(0, 2) == FIRST_WALL - 2 and s.face_code(1, 0) == FIRST_WALL - 4
    assert s.segments[2] == granjam.Wall((7.5, 3.4), (4.5, 3.4))
    with pytest.raises(ValueError, match="no face 4 of polygon 0"):
        s.face_code(0, 4)
    # dict, JSON, TOML and the key round-trip; a scene without polygons keeps its dict.
    assert Scene.from_dict(s.to_dict()) == s
    assert Scene.from_toml(s.to_toml()) == s
    assert tomllib.loads(s.to_toml())["polygons"][0]["vertices"][1] == [7.5, 3.0]
    assert "polygons" not in Scene(12.0, obstacles=[circle]).to_dict()
    assert s.key != Scene(12.0, openings=[2.5], obstacles=[circle]).key
    assert PLATE.area == pytest.approx(1.2) and len(PLATE.faces) == 4


@pytest.mark.parametrize(
    ("vertices", "error", "why"),
    [
        ([(1, 1), (2, 1)], ValueError, "at least 3 vertices"),
        ("abc", TypeError, "iterable of points"),
        ([(1, 1), (2, 1), (2, "x")], TypeError, "polygon vertex 2 y"),
        ([(1, 1), (2, 1), (2, 2, 3)], ValueError, "polygon vertex 2"),
        ([(1, 1), (3, 3), (3, 1), (1, 3)], ValueError, "cross or touch"),
        ([(1, 1), (2, 1), (3, 1)], ValueError, "cross or touch"),
        ([(1, 1), (1, 1), (2, 2)], ValueError, "1e-6 apart"),
        ([(1, -0.1), (2, 1), (2, 2)], ValueError, "inside the box"),
        ([(1, 0.2), (2, 1), (2, 2)], ValueError, "y >= 0.5"),
        ([(0.5, 1), (11.5, 1), (6, 2)], ValueError, "no room for a disk"),
        ([(1, 1), (math.nan, 1), (2, 2)], ValueError, "finite"),
    ],
)
def test_a_bad_polygon_is_refused_by_name(vertices, error, why):
    with pytest.raises(error, match=why):
        Scene(12.0, obstacles=[Polygon(vertices)])


@pytest.mark.parametrize(
    ("scene", "why"),
    [
        (
            dict(obstacles=[PLATE], walls=[((3, 6), (7, 2))]),
            "polygon 0's face .* and wall 0 cross|wall 0 and polygon 0's face . cross",
        ),
        (dict(obstacles=[PLATE, (6.0, 3.8, 0.5)]), "cuts the obstacle"),
        (dict(obstacles=[Polygon([(3, 2), (9, 2), (9, 6), (3, 6)]), (6.0, 4.0, 0.5)]), "encloses a body"),
        (dict(obstacles=[PLATE, Polygon([(5, 2), (6, 2), (6, 3.2)])]), "cross"),
        (dict(obstacles=[Polygon([(3, 2), (9, 2), (9, 6), (3, 6)]), Polygon([(5, 3), (6, 3), (6, 4)])]), "encloses"),
        (dict(openings=[2.0], obstacles=[Polygon([(4, 0), (8, 0), (8, 1), (4, 1)])]), "lies under polygon 0"),
        (dict(openings=[2.0], obstacles=[Polygon([(5, 1), (7, 1), (6, 0)])]), "passes under polygon 0's face"),
    ],
)
def test_a_polygon_that_crosses_or_holds_a_body_or_covers_an_opening_is_refused(scene, why):
    with pytest.raises(ValueError, match=why):
        Scene(12.0, **scene)


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_a_disk_dropped_on_a_flat_plate_rests_on_its_top_face(kernel):
    scene = Scene(12.0, obstacles=[PLATE])
    p = granjam.deposit([[6.2, 8.0]], scene, Model(delta=0.02, kernel=kernel))
    p.check_deposited()
    assert p.positions[0, 1] == pytest.approx(3.9, abs=1e-12)
    assert p.supports[0].tolist() == [scene.face_code(0, 2), granjam.NONE]


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_a_disk_on_a_triangle_slides_off_and_one_on_its_apex_rolls_off_to_the_base(kernel):
    scene = Scene(12.0, obstacles=[TRIANGLE])
    for x in (6.0, 6.3, 5.2):
        p = granjam.deposit([[x, 9.0]], scene, Model(delta=0.02, kernel=kernel), seed=3)
        p.check_deposited()
        # Off the triangle (its base from x = 5 to 7), resting on the box's base.
        assert p.supports[0, 0] == granjam.BASE and p.positions[0, 1] == 0.5
        assert p.positions[0, 0] <= 5.0 - 0.5 or p.positions[0, 0] >= 7.0 + 0.5


def test_a_disk_in_a_notch_rests_against_its_two_faces():
    # The notch of NOTCHED: faces from (6, 6) down to (4, 5) and up to (2, 6), at 26.6°:
    # a disk dropped over the bottom of the notch rests in it touching both, on the
    # bisector 0.5 / cos(26.57°) above the vertex.
    scene = Scene(12.0, obstacles=[NOTCHED])
    p = granjam.deposit([[4.0, 9.0]], scene, PLAIN)
    p.check_deposited()
    assert sorted(p.supports[0].tolist()) == sorted([scene.face_code(0, 1), scene.face_code(0, 2)])
    assert p.positions[0] == pytest.approx([4.0, 5.0 + 0.5 / math.cos(math.atan(0.5))], abs=1e-9)


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_a_disk_dropped_over_an_apex_of_two_faces_comes_off_it(kernel):
    # A roof of two walls meeting at an apex (a polygon's corner behaves the same): a disk
    # that rolls over the apex stops on the other face's normal through it, then slides
    # down that face, tangent to the shared vertex. Round-off alone decided whether the
    # slide "moved into" the other wall's end there, handing the disk back and forth
    # until the move cap in 241 of 847 drops (slopes 0.5 to 1.6) before the shared vertex
    # was left out of the slide's contacts.
    stuck = 0
    for slope in (0.85, 1.0, 1.1):
        scene = Scene(12.0, walls=[((8.5, 5 - slope), (9.5, 5.0)), ((9.5, 5.0), (10.5, 5 - slope))])
        for x in np.linspace(9.05, 9.95, 7):
            try:
                p = granjam.deposit([[x, 8.0]], scene, Model(delta=0.05, kernel=kernel), max_moves_per_disk=3000)
            except granjam.DepositionStuckError:
                stuck += 1
                continue
            p.check_deposited()
            assert p.supports[0, 0] == granjam.BASE
    assert stuck == 0


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_every_packing_among_polygons_is_valid(name, kernel):
    scene = SCENES[name]
    model = Model(delta=0.02, kernel=kernel)
    for seed in range(3):
        for sizes in (None, granjam.Bidisperse(ratio=1.4, fraction=0.5)):
            extra = {} if sizes is None else {"sizes": sizes}
            pos = granjam.random_initial(120, scene.closed(), seed=seed, **extra)
            p = granjam.deposit(pos, scene.closed(), model, seed=seed)
            p.check_deposited()
            t = granjam.tap(p, 0.8, model=model, seed=seed)
            t.check_deposited()
            d = granjam.discharge(t, model=model, seed=seed, opening=scene.openings[0])
            d.packing.check_deposited()
    # The polygons hold disks (the test is not vacuous).
    assert (p.supports <= FIRST_WALL - len(scene.walls)).any() or (t.supports <= FIRST_WALL - len(scene.walls)).any()


@pytest.mark.validation
@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_packing_among_polygons_is_valid_on_many_seeds(name):
    scene = SCENES[name]
    for kernel in ("plain", "fast"):
        model = Model(delta=0.02, kernel=kernel)
        for seed in range(40):
            for sizes in (None, granjam.Bidisperse(ratio=1.4, fraction=0.5)):
                extra = {} if sizes is None else {"sizes": sizes}
                pos = granjam.random_initial(150, scene.closed(), seed=seed, **extra)
                t = granjam.tap(granjam.deposit(pos, scene.closed(), model, seed=seed), 0.8, model=model, seed=seed)
                t.check_deposited()
                granjam.discharge(t, model=model, seed=seed, opening=scene.openings[0]).packing.check_deposited()


@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_reference_and_the_plain_kernel_agree_among_polygons(name):
    scene = SCENES[name]
    model = Model(delta=0.04, kernel="plain")
    for seed, sizes in ((1, None), (2, granjam.Bidisperse(ratio=1.4, fraction=0.5))):
        extra = {} if sizes is None else {"sizes": sizes}
        pos = granjam.random_initial(60, scene.closed(), seed=seed, **extra)
        rust = granjam.tap(granjam.deposit(pos, scene.closed(), model, seed=seed), 0.8, model=model, seed=seed)
        ref = reference.tap(reference.deposit(pos, scene.closed(), model, seed=seed), 0.8, model=model, seed=seed)
        assert_same_packing(rust, ref)
        opening = scene.openings[0]
        assert_same_discharge(
            granjam.discharge(rust, model=model, seed=seed, opening=opening),
            reference.discharge(ref, model=model, seed=seed, opening=opening),
        )


def test_the_packing_fraction_leaves_a_polygon_out_exactly():
    # Disks laid on the base, a window over them and the triangle: the free area is the
    # window's less the triangle's part in it (here all of it, 1.5).
    scene = Scene(12.0, obstacles=[TRIANGLE])
    xs = np.arange(0.5, 12.0, 1.0)
    p = granjam.Packing(np.c_[xs, np.full_like(xs, 0.5)], np.tile([granjam.BASE, granjam.NONE], (len(xs), 1)), scene)
    window = (1.0, 11.0, 0.0, 5.0)
    disks = 10 * math.pi / 4  # the ten disks from x = 1.5 to 10.5 (those at 0.5 and 11.5 only touch it)
    phi = granjam.packing_fraction(p, window=window)
    assert phi == pytest.approx(disks / (10 * 5 - 1.5), rel=1e-12)
