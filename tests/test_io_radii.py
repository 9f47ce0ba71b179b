"""Disks of several sizes through every file granjam writes and reads (issue 23): extended
XYZ, GSD, LAMMPS data (``sphere``) and ASE's Atoms give the radii back bit for bit with the
positions, supports and scene; ``atomic`` refuses them by name; foreign files' diameters
become radii, equal disks within the contact tolerance read as the paper's; a radius and a
diameter that disagree, or a GSD file whose diameters were changed, are refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
import granjam.io as gio

ase = pytest.importorskip("ase")
gsd_hoomd = pytest.importorskip("gsd.hoomd")

MODEL = granjam.Model(kernel="plain", delta=0.05)


@pytest.fixture(scope="module")
def bidisperse() -> granjam.Packing:
    """A bidisperse deposit (ratio 1.4, half large) among an obstacle, with an opening."""
    scene = granjam.Scene(8.0, openings=[2.5], obstacles=[granjam.Obstacle(4.0, 3.0, 0.7)])
    start = granjam.random_initial(50, scene, seed=4, sizes=granjam.Bidisperse(ratio=1.4))
    return granjam.deposit(start, scene, MODEL, seed=4)


@pytest.fixture(scope="module")
def polydisperse() -> granjam.Packing:
    rng = np.random.default_rng(9)
    start = granjam.random_initial(40, 7.0, seed=9, sizes=rng.uniform(0.8, 1.6, 40))
    return granjam.deposit(start, 7.0, MODEL, seed=9)


def test_the_fixtures_have_several_sizes(bidisperse, polydisperse):
    assert set(np.unique(bidisperse.radii)) == {0.5, 0.7} and bidisperse.is_deposited()
    assert len(np.unique(polydisperse.radii)) == 40 and polydisperse.is_deposited()


@pytest.mark.parametrize("which", ["bidisperse", "polydisperse"])
def test_extxyz_and_gsd_round_trips_keep_the_radii_exactly(which, request, tmp_path):
    p = request.getfixturevalue(which)
    gio.write_extxyz(p, tmp_path / "p.xyz")
    gio.write_gsd(p, tmp_path / "p.gsd")
    for back in (gio.read_extxyz(tmp_path / "p.xyz", frame=0), gio.read_gsd(tmp_path / "p.gsd", frame=0)):
        assert back == p  # positions, supports, scene and radii, bit for bit
        np.testing.assert_array_equal(back.radii, p.radii)
        assert back.is_deposited()


def test_lammps_sphere_keeps_the_radii_and_atomic_refuses_them(bidisperse, tmp_path):
    path = tmp_path / "p.data"
    gio.write_lammps_data(bidisperse, path, supports=True)
    title = path.read_text().splitlines()[0]
    assert "50 disks of diameters 1.0 to 1.4" in title
    assert gio.read_lammps_data(path) == bidisperse
    with pytest.raises(ValueError, match="atom_style atomic has no diameter column.*several sizes"):
        gio.write_lammps_data(bidisperse, path, atom_style="atomic")


def test_ase_atoms_carry_the_radii(polydisperse):
    atoms = gio.to_ase(polydisperse)
    np.testing.assert_array_equal(atoms.arrays["radius"], polydisperse.radii)
    np.testing.assert_array_equal(atoms.arrays["diameter"], 2 * polydisperse.radii)
    assert gio.from_ase(atoms) == polydisperse
    assert gio.from_ase(polydisperse.to_ase()) == polydisperse


def test_equal_disks_files_are_unchanged_and_read_as_the_papers(tmp_path):
    p = granjam.deposit(granjam.random_initial(30, 6.0, seed=2), 6.0, MODEL, seed=2)
    gio.write_extxyz(p, tmp_path / "p.xyz", arches=False)
    rows = tmp_path.joinpath("p.xyz").read_text().splitlines()[2:]
    assert all(r.split()[4:6] == ["0.5", "1.0"] for r in rows)
    gio.write_gsd(p, tmp_path / "p.gsd")
    with gsd_hoomd.open(tmp_path / "p.gsd", "r") as traj:
        assert "particles/granjam/radius" not in traj[0].log
    # Another program's rounding of diameter 1 reads as the paper's equal disks.
    text = tmp_path.joinpath("p.xyz").read_text().replace(" 0.5 1.0 ", " 0.5000000001 1.0000000002 ")
    tmp_path.joinpath("q.xyz").write_text(text)
    back = gio.read_extxyz(tmp_path / "q.xyz", frame=0)
    assert back == p and np.all(back.radii == 0.5)


def test_sizes_that_disagree_or_the_core_refuses_are_named(bidisperse, tmp_path):
    gio.write_extxyz(bidisperse, tmp_path / "p.xyz", arches=False)
    lines = tmp_path.joinpath("p.xyz").read_text().splitlines()
    first = lines[2].split()
    first[5] = "3.0"  # diameter no longer twice the radius
    tmp_path.joinpath("a.xyz").write_text("\n".join([*lines[:2], " ".join(first), *lines[3:]]) + "\n")
    with pytest.raises(ValueError, match=r"a\.xyz.*particle 0 has radius .* but diameter 3\.0"):
        gio.read_extxyz(tmp_path / "a.xyz")
    first = lines[2].split()
    first[4], first[5] = "0.01", "0.02"  # below the smallest diameter the core serves
    tmp_path.joinpath("b.xyz").write_text("\n".join([*lines[:2], " ".join(first), *lines[3:]]) + "\n")
    with pytest.raises(ValueError, match=r"b\.xyz"):
        gio.read_extxyz(tmp_path / "b.xyz")


def test_gsd_whose_diameters_were_changed_is_refused(bidisperse, tmp_path):
    path = tmp_path / "p.gsd"
    gio.write_gsd(bidisperse, path)
    with gsd_hoomd.open(path, "r") as traj:
        frame = traj[0]
    frame.particles.diameter[0] = 1.2
    with gsd_hoomd.open(path, "w") as traj:
        traj.append(frame)
    with pytest.raises(ValueError, match="diameter disagrees with the exact radii"):
        gio.read_gsd(path)


def test_box_height_reaches_the_top_of_the_largest_disk(bidisperse):
    top = float((bidisperse.positions[:, 1] + bidisperse.radii).max())
    assert gio.box_height(bidisperse) == top
