"""A scene's polygons in the exports (issue 31, item 3): every file records them in the
scene's JSON (read back to the same Scene, the checksum over it); GSD also holds each face
as a wall (two "wall" particles joined by a "wall" bond) after the scene's walls, in the
order of Scene.segments, so that OVITO draws the outline and bond k is the body of support
code wall_code(k); LAMMPS data's title counts the polygons; a file whose walls leave the
faces out, or whose title miscounts the polygons, is refused by name."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import granjam
import granjam.io as gio
from granjam import FIRST_WALL, Polygon, Scene, Wall

gsd_hoomd = pytest.importorskip("gsd.hoomd")

# The plain kernel: the fast one sticks a disk on the apex of DIAMOND (see the report of
# issue 31, item 3); what a file holds does not depend on the kernel.
MODEL = granjam.Model(delta=0.05, kernel="plain")
PLATE = Polygon([(4.5, 3.0), (7.5, 3.0), (7.5, 3.4), (4.5, 3.4)])
# No horizontal face: its faces alone make walls a scene takes (a file without a record).
DIAMOND = Polygon([(9.5, 3.0), (10.5, 4.0), (9.5, 5.0), (8.5, 4.0)])


def deposit(scene: Scene, n: int, seed: int) -> granjam.Packing:
    p = granjam.deposit(granjam.random_initial(n, scene, seed=seed), scene, MODEL, seed=seed)
    assert p.is_deposited()
    return p


@pytest.fixture(scope="module")
def among() -> granjam.Packing:
    """A wall, a circle and two polygons: the faces follow the wall as segments 1 to 8,
    and some disk rests on a face (its support code is a segment's past the wall)."""
    scene = Scene(
        12.0, openings=[2.5], walls=[Wall((0.0, 5.0), (2.0, 3.0))], obstacles=[PLATE, (2.5, 7.0, 0.6), DIAMOND]
    )
    p = deposit(scene, 80, 3)
    assert len(scene.segments) == 1 + 4 + 4
    faces = set(range(FIRST_WALL - 8, FIRST_WALL))  # wall_code(1) .. wall_code(8)
    assert faces & set(p.supports.ravel().tolist()), "no disk rests on a polygon's face: the case is vacuous"
    return p


def same(a: granjam.Packing, b: granjam.Packing) -> None:
    assert b.scene == a.scene and b.scene.polygons == a.scene.polygons
    assert np.array_equal(b.positions, a.positions) and np.array_equal(b.supports, a.supports)


def test_gsd_holds_each_face_as_a_wall_bond_after_the_walls_and_reads_back_exactly(among, tmp_path):
    path = tmp_path / "p.gsd"
    gio.write_gsd(among, path)
    same(among, gio.read_gsd(path, frame=0))
    with gsd_hoomd.open(path, "r") as traj:
        frame = traj[0]
    n, m, segments = len(among), len(among.scene.obstacles), among.scene.segments
    assert frame.bonds.N == len(segments) == 9 and frame.bonds.types == [gio.GSD_WALL_TYPE]
    xy = frame.log["particles/granjam/position"]
    # Bond k joins segment k's ends a and b: the wall, then each polygon's faces in order.
    for k, (i0, i1) in enumerate(frame.bonds.group.tolist()):
        assert (i0, i1) == (n + m + 2 * k, n + m + 2 * k + 1)
        assert tuple(xy[i0]) == segments[k].a and tuple(xy[i1]) == segments[k].b
    assert tuple(xy[n + m + 2]) == PLATE.vertices[0] and tuple(xy[n + m + 2 * 5 + 1]) == DIAMOND.vertices[1]
    types = [frame.particles.types[t] for t in frame.particles.typeid]
    assert types.count(gio.GSD_WALL_TYPE) == 18 and types.count(gio.GSD_OBSTACLE_TYPE) == 1


def _drop_last_bonds(path, keep: int, out) -> None:
    """``path`` rewritten with its first ``keep`` wall bonds and their end particles only."""
    with gsd_hoomd.open(path, "r") as traj:
        read = traj[0]
    frame = gsd_hoomd.Frame()
    frame.configuration.step = read.configuration.step
    frame.configuration.dimensions = read.configuration.dimensions
    frame.configuration.box = read.configuration.box
    first = int(read.bonds.group[0, 0])
    rows = first + 2 * keep
    for field in ("types",):
        setattr(frame.particles, field, getattr(read.particles, field))
    frame.particles.N = rows
    for field in ("typeid", "diameter", "position"):
        setattr(frame.particles, field, getattr(read.particles, field)[:rows])
    frame.bonds.N, frame.bonds.types = keep, read.bonds.types
    frame.bonds.typeid, frame.bonds.group = read.bonds.typeid[:keep], read.bonds.group[:keep]
    frame.log = {k: (v[:rows] if k.startswith("particles/") else v) for k, v in read.log.items()}
    with gsd_hoomd.open(out, "w") as traj:
        traj.append(frame)


def test_a_gsd_file_whose_walls_leave_the_faces_out_is_refused(among, tmp_path):
    # What granjam wrote before the faces were exported: the scene's one wall only, its
    # record naming two polygons. The walls held are not the scene's nine segments.
    gio.write_gsd(among, tmp_path / "p.gsd")
    _drop_last_bonds(tmp_path / "p.gsd", 1, tmp_path / "walls_only.gsd")
    with pytest.raises(ValueError, match=r"file's 1 walls .* are not the 9 walls of its scene \(its walls, then its"):
        gio.read_gsd(tmp_path / "walls_only.gsd")


def test_a_gsd_file_without_a_scene_record_reads_the_faces_back_as_walls(tmp_path):
    # The supports name the same segments either way: face j of the polygon is wall j.
    scene = Scene(12.0, openings=[2.5], obstacles=[DIAMOND])
    p = deposit(scene, 60, 1)
    gio.write_gsd(p, tmp_path / "p.gsd")
    with gsd_hoomd.open(tmp_path / "p.gsd", "r") as traj:
        frame = traj[0]
    del frame.log[gio.GSD_SCENE], frame.log[gio.GSD_CHECKSUM]
    with gsd_hoomd.open(tmp_path / "bare.gsd", "w") as traj:
        traj.append(frame)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gio.UnverifiedFileWarning)
        back = gio.read_gsd(tmp_path / "bare.gsd", frame=0)
    assert back.scene == Scene(12.0, walls=DIAMOND.faces) and back.scene.segments == scene.segments
    assert np.array_equal(back.supports, p.supports)


def test_the_box_reaches_a_polygon_above_the_disks(tmp_path):
    # Eight disks on the base, a triangle's apex at 9: the GSD file's particles include
    # its vertices, so its box must reach them.
    scene = Scene(12.0, obstacles=[Polygon([(5.0, 6.0), (7.0, 6.0), (6.0, 9.0)])])
    p = deposit(scene, 8, 2)
    assert float(p.positions[:, 1].max()) < 2.0
    assert gio.box_height(p) == 9.0
    with pytest.raises(ValueError, match="highest disk or polygon vertex, 9.0"):
        gio.box_height(p, 5.0)
    gio.write_gsd(p, tmp_path / "p.gsd")
    same(p, gio.read_gsd(tmp_path / "p.gsd", frame=0))


def test_lammps_data_keeps_the_polygons_in_the_record_and_its_title_counts_them(among, tmp_path):
    path = tmp_path / "p.data"
    gio.write_lammps_data(among, path, supports=True)
    title = path.read_text().splitlines()[0]
    assert " with 1 inclined wall (not atoms: see scene=) and 2 polygons (not atoms: see scene=) (atom_style" in title
    same(among, gio.read_lammps_data(path))
    # Only the circle is an atom (type 2): the polygons are no atoms.
    assert "81 atoms" in path.read_text()
    text = path.read_text()
    path.write_text(text.replace(" and 2 polygons (not atoms", " and 3 polygons (not atoms", 1))
    with pytest.raises(ValueError, match=r"the title line says '3' polygons, the file holds '2'"):
        gio.read_lammps_data(path)
    # A title that names no polygon where the scene record has two contradicts it too.
    path.write_text(re.sub(r" and 2 polygons \(not atoms: see scene=\)", "", text, count=1))
    with pytest.raises(ValueError, match=r"says '0' polygons, the file holds '2'"):
        gio.read_lammps_data(path)


def test_lammps_title_without_walls_says_with(tmp_path):
    p = deposit(Scene(12.0, openings=[2.5], obstacles=[PLATE]), 40, 1)
    gio.write_lammps_data(p, tmp_path / "p.data", supports=True)
    title = (tmp_path / "p.data").read_text().splitlines()[0]
    assert " in a box of width 12.0 with 1 polygon (not atoms: see scene=) (atom_style sphere" in title
    same(p, gio.read_lammps_data(tmp_path / "p.data"))


def test_extxyz_and_ase_keep_the_polygons_in_the_scene_record(among, tmp_path):
    gio.write_extxyz(among, tmp_path / "p.xyz")
    same(among, gio.read_extxyz(tmp_path / "p.xyz")[0])
    pytest.importorskip("ase")
    same(among, gio.from_ase(gio.to_ase(among)))


def test_the_checksum_covers_the_polygons(among, tmp_path):
    # A record whose polygon was moved after granjam wrote the file is refused as damaged.
    path = tmp_path / "p.xyz"
    gio.write_extxyz(among, path)
    text = path.read_text()
    moved = text.replace("[4.5,3.0],[7.5,3.0]", "[4.5,2.9],[7.5,3.0]", 1)
    assert moved != text
    path.write_text(moved)
    with pytest.raises(ValueError, match="the file was damaged"):
        gio.read_extxyz(path)


def test_a_file_whose_support_names_a_face_past_the_scenes_is_refused(among, tmp_path):
    # The faces count among the segments a support may name: wall_code(8), the diamond's
    # last face, is read; wall_code(9) names no segment of the scene's nine.
    path = tmp_path / "p.data"
    gio.write_lammps_data(among, path, supports=True)
    lines = path.read_text().splitlines()
    lines[0] = re.sub(r" checksum=sha256:[0-9a-f]{64}", "", lines[0])  # edited on purpose: unverified
    row = lines.index("Supports") + 2
    for code, ok in ((FIRST_WALL - 8, True), (FIRST_WALL - 9, False)):
        edited = list(lines)
        edited[row] = f"1 {code} -1 -1"
        path.write_text("\n".join(edited) + "\n")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", gio.UnverifiedFileWarning)
            if ok:
                assert gio.read_lammps_data(path).supports[0, 0] == code
            else:
                with pytest.raises(ValueError, match=r"or a wall's -8589934592 - k for k in \[0, 9\)"):
                    gio.read_lammps_data(path)
