"""Packings to and from the files the field's tools read: extended XYZ (OVITO, ASE), GSD
(HOOMD-blue, OVITO) and LAMMPS data files (``atom_style sphere``, for DEM cross-checks;
``atomic`` for ASE), and ASE's ``Atoms`` in memory.

Each writer has a reader (:func:`read_extxyz`, :func:`read_gsd`, :func:`read_lammps_data`)
that gives back a :class:`Packing` with its scene and supports. They read granjam's own
files exactly, and other programs' files of 2D disks (see "Reading").

One module per format, as ASE's ``ase.io``: :mod:`granjam.io.extxyz`,
:mod:`granjam.io.gsd`, :mod:`granjam.io.lammpsdata` and :mod:`granjam.io.ase`. What every
file records beside its disks (the scene, the box's height, the arch ids, the checksum),
and how a file is written whole, is :mod:`granjam.io.record`'s; the checks every writer
and reader makes of its arguments and of what it reads are :mod:`granjam.io.checks`'s.
Every name below is imported from ``granjam.io``.

Coordinates
-----------
granjam's box is ``[0, W] x [0, H]``: the flat base is the line ``y = 0``, the walls are the
lines ``x = 0`` and ``x = W`` (``W`` = :attr:`Packing.width`), a disk has diameter 1 (the
paper's) or the radius :attr:`Packing.radii` gives it, and the box is open at the top. No
format has an open box, so each file is given a height ``H``: by default the top of the
highest disk of that packing, ``max(y + r)`` (1 for a packing without disks), so that frames of a sequence may differ in H; or the
``height`` you pass, used for every frame (it must reach the top of each).

- extended XYZ and LAMMPS data keep granjam's coordinates as they are, with ``z = 0``:
  the box is ``[0, W] x [0, H]`` in x and y (LAMMPS: ``zlo zhi = -0.5 0.5``; XYZ: a third
  cell vector ``(0, 0, 1)`` from the origin).
- GSD follows HOOMD, whose box is centred on the origin: a disk at ``(x, y)`` is written
  at ``(x - W/2, y - H/2, 0)``; the exact granjam coordinates are logged beside them.

Every writer writes to a temporary file in the destination's folder and renames it
(:func:`os.replace`), so a reader never sees a half-written file and an interrupted
write leaves any earlier file in place.

Supports and arches
-------------------
A disk's two supports are written as they are in :attr:`Packing.supports`: a disk index
(0-based), or one of the codes :data:`granjam.NONE` (-1), :data:`granjam.BASE` (-2),
:data:`granjam.LEFT_WALL` (-3), :data:`granjam.RIGHT_WALL` (-4); the LAMMPS section
alone turns disk indices into LAMMPS atom IDs (index + 1). A disk's arch id is the row of
its arch in :func:`granjam.arches` of that packing (arches are chains, so a disk is in at
most one), or -1 when it is in no arch.

The scene
---------
Each file also holds the packing's scene (:class:`granjam.Scene`: the box's width and the
openings in its base) as its canonical JSON (:meth:`granjam.Scene.to_json`): the
``scene`` key of an extended XYZ frame, the ``granjam/scene`` log chunk of a GSD frame
(the JSON's bytes, uint8), and ``scene=...`` at the end of a LAMMPS data file's title
line, which LAMMPS and ASE skip. The scene's fixed obstacles are in that JSON, and GSD and
LAMMPS files also hold them as particles of their own type after the disks (GSD type
``"obstacle"``, LAMMPS atom type 2, diameter 2R), so that OVITO or LAMMPS see them; the
readers take those back into the scene (checked against its JSON), not as disks. Extended
XYZ keeps them in the JSON only: its species are chemical symbols to ASE, which refuses a
made-up one, and a real element would misname them.

The scene's inclined walls are in that JSON too, and GSD files also hold each wall as two
particles of type ``"wall"`` at its ends a and b (diameter 0: a wall has no thickness),
after the disks and the obstacles, joined by a bond of type ``"wall"``, so that OVITO
draws the segment; :func:`read_gsd` takes them back into the scene, checked against its
JSON (or, in a file without one, builds the scene's walls from them). LAMMPS data and
extended XYZ keep the walls in the JSON only: ``atom_style sphere`` has no bonds, and
atoms at a wall's ends would act in a LAMMPS run that loads the file without stopping a
disk between them; extended XYZ has no segments. A scene's polygons are in that JSON,
and GSD files hold their faces the same way, as walls after the scene's walls (in the
order of :attr:`granjam.Scene.segments`, so that bond k is the body of support code
``granjam.wall_code(k)``), checked against the record on reading; LAMMPS data and extended
XYZ keep them in the JSON only. A scene without walls or polygons writes no bonds, so its
files are as before. (``docs/reference/io.md``, "Obstacles and walls".)

Reading
-------
A reader gives one :class:`Packing` per frame. What a file does not hold is filled in
and said:

- no scene record (another program's file, or one an earlier granjam wrote): the closed
  box of the file's width (``Lx``, ``xhi - xlo``, the first cell vector);
- no supports (a LAMMPS file written without ``supports=True``, another program's
  file): every support is :data:`granjam.NONE` and a :class:`MissingSupportsWarning`
  says so, since such a packing has no arches and is no deposit
  (:meth:`Packing.is_deposited` is False); ``warnings.simplefilter("ignore",
  MissingSupportsWarning)`` silences it where that is expected.

Checksums: every file granjam writes records, for each frame, the checksum of what a
reader gives back (SHA-256 of the positions as float64, the supports, the radii, the
scene's JSON, and the frame's place among the file's frames): the ``checksum`` key of an
extended XYZ frame, the ``granjam/checksum`` log chunk of a GSD frame, ``checksum=`` before
``scene=`` on a LAMMPS title line. A reader checks it, so a file granjam wrote comes back
exactly or is refused ("the file was damaged"). A file without one (another program's, or
one granjam 0.2.0 or earlier wrote) is read as before, and an
:class:`UnverifiedFileWarning` says so.

Bounds: a reader checks every count and size a file gives against the file itself before
it allocates (a GSD chunk must lie inside the file, a GSD frame's particles/N must be held
by its positions, an XYZ or LAMMPS count by the rows present) and against
:data:`MAX_DISKS`, so that what it allocates follows the file's size
(``docs/reference/limits.md``, "Reading files"). What a file states twice (its scene
record's width and its box, a granjam title's counts and the rows, GSD's box and granjam's
logged width and height) must agree.

A file that holds no granjam packing is a ValueError naming the file, the frame and the
reason: a particle off the plane (z not 0) or a 3D frame, more than one kind of particle,
a radius and a diameter that disagree, sizes the core refuses (a diameter below 1/16, a
size ratio above 10), no box, a tilted box, a disk outside the box or two disks that
overlap, obstacle or wall particles that are not the scene's, wall ends and bonds that
make no walls (an odd end, a ``"wall"`` bond not joining two wall ends), or text that is
not the format at all.

Sizes: every writer writes each disk's radius or diameter (extended XYZ ``radius`` and
``diameter``, GSD ``particles.diameter`` with the exact radii logged in
``particles/granjam/radius`` for disks of several sizes, LAMMPS ``sphere``'s diameter
column; ``atom_style atomic`` has none and refuses disks of several sizes); the readers
give the file's radii back exactly. Sizes within the contact tolerance (1e-9) of diameter 1
read as the paper's equal disks, radius exactly 0.5, so another program's rounding of
equal disks reads as before. Arch ids in a file are not read:
:func:`granjam.arches` finds them again from the supports.
"""

from .ase import from_ase, to_ase
from .checks import MAX_DISKS as MAX_DISKS
from .extxyz import XYZ_SPECIES as XYZ_SPECIES
from .extxyz import read_extxyz, write_extxyz
from .gsd import GSD_OBSTACLE_TYPE as GSD_OBSTACLE_TYPE
from .gsd import GSD_TYPE as GSD_TYPE
from .gsd import GSD_WALL_TYPE as GSD_WALL_TYPE
from .gsd import read_gsd, write_gsd
from .lammpsdata import LAMMPS_OBSTACLE_TYPE as LAMMPS_OBSTACLE_TYPE
from .lammpsdata import LAMMPS_STYLES as LAMMPS_STYLES
from .lammpsdata import read_lammps_data, write_lammps_data
from .record import CHECKSUM_FIELD as CHECKSUM_FIELD
from .record import GSD_CHECKSUM as GSD_CHECKSUM
from .record import GSD_SCENE as GSD_SCENE
from .record import MissingSupportsWarning, UnverifiedFileWarning, arch_ids, box_height

__all__ = [
    "MissingSupportsWarning",
    "UnverifiedFileWarning",
    "arch_ids",
    "box_height",
    "from_ase",
    "read_extxyz",
    "read_gsd",
    "read_lammps_data",
    "to_ase",
    "write_extxyz",
    "write_gsd",
    "write_lammps_data",
]
