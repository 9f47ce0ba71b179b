"""Exports of packings to the files the field's tools read: extended XYZ (OVITO, ASE), GSD
(HOOMD-blue, OVITO) and LAMMPS data files (``atom_style sphere``, for DEM cross-checks).

Coordinates
-----------
granjam's box is ``[0, W] x [0, H]``: the flat base is the line ``y = 0``, the walls are the
lines ``x = 0`` and ``x = W`` (``W`` = :attr:`Packing.width`), every disk has diameter 1,
and the box is open at the top. No format has an open box, so each file is given a
height ``H``: by default the top of the highest disk of that packing, ``max(y) + 0.5``
(1 for a packing without disks), so that frames of a sequence may differ in H; or the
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
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator

import numpy as np

from ._checks import as_real
from .arch_analysis import arches as _arches
from .packing import Packing

__all__ = ["arch_ids", "box_height", "write_extxyz", "write_gsd", "write_lammps_data"]

GSD_TYPE = "disk"
"""The particle type name in GSD files."""
XYZ_SPECIES = "X"
"""The species of every disk in extended XYZ files (ASE's dummy element, atomic number 0)."""


# ----------------------------------------------------------------------------- checks


def _check_packing(packing: object, what: str = "packing") -> Packing:
    if not isinstance(packing, Packing):
        raise TypeError(f"{what} must be a granjam.Packing, got {type(packing).__name__}")
    return packing


def _as_frames(packings: object) -> list[Packing]:
    """A Packing, or an iterable of Packings (at least one), as a list."""
    if isinstance(packings, Packing):
        return [packings]
    if isinstance(packings, (str, bytes)) or not isinstance(packings, Iterable):
        raise TypeError(f"packing must be a granjam.Packing or a sequence of them, got {type(packings).__name__}")
    frames = [_check_packing(p, f"packing[{i}]") for i, p in enumerate(packings)]
    if not frames:
        raise ValueError("no packings to write: the sequence is empty")
    return frames


def _as_path(path: object) -> str:
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    path = os.fspath(path)
    if not path:
        raise ValueError("path must not be empty")
    if os.path.isdir(path):
        raise ValueError(f"path {path!r} is a directory")
    return path


def _as_flag(value: object, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__}")
    return bool(value)


def _top(packing: Packing) -> float:
    pos = packing.positions
    return float(pos[:, 1].max()) + 0.5 if len(pos) else 1.0


def box_height(packing: Packing, height: float | None = None) -> float:
    """The height ``H`` of the box a packing is exported in.

    Parameters
    ----------
    packing : Packing
    height : float, optional
        The height wanted. Default: the top of the highest disk, ``max(y) + 0.5``
        (1.0 for a packing without disks).

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or ``height`` not a real number.
    ValueError
        If ``height`` is not finite or is below the top of the highest disk.
    """
    top = _top(_check_packing(packing))
    if height is None:
        return top
    h = as_real(height, "height")
    if not h >= top:
        raise ValueError(f"height must be at least the top of the highest disk, {top!r}, got {h!r}")
    return h


def arch_ids(packing: Packing) -> np.ndarray:
    """Arch membership of each disk: an (N,) int64 array holding the row of the disk's arch
    in :func:`granjam.arches` of the packing, or -1 for a disk in no arch."""
    table = _arches(_check_packing(packing))
    ids = np.full(len(packing), -1, dtype=np.int64)
    for i, members in enumerate(table["members"]):
        members = np.asarray(members, dtype=np.int64)
        if (ids[members] != -1).any():  # arches are chains; a disk in two would be a core bug
            raise RuntimeError(f"arch {i} shares a disk with an earlier arch")
        ids[members] = i
    return ids


# ----------------------------------------------------------------------------- atomic writes


@contextlib.contextmanager
def _atomic(path: str) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"the folder of {path!r} does not exist: {folder}")
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def _f(x: float) -> str:
    """The shortest text that reads back as the same float64."""
    return repr(float(x))


# ----------------------------------------------------------------------------- extended XYZ


def write_extxyz(
    packing: Packing | Iterable[Packing], path: str | os.PathLike, *, arches: bool = True, height: float | None = None
) -> None:
    """Write packings as an extended XYZ file, one frame per packing (OVITO, ASE).

    Parameters
    ----------
    packing : Packing or sequence of Packing
        One packing, or several written as consecutive frames (e.g. ``ensemble.packings``).
    path : str or os.PathLike
        The file to write (replaced if it exists); ``.xyz`` or ``.extxyz`` by convention.
    arches : bool, default True
        Find the arches of each packing and write the ``arch_id`` column and ``n_arches``.
    height : float, optional
        Box height ``H`` for every frame; default each packing's :func:`box_height`.

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or a sequence of them, or an argument has the wrong type.
    ValueError
        If the sequence is empty, ``height`` is below a packing's top, or ``path`` is a folder.

    Notes
    -----
    Each frame is a line with the number of disks, a comment line of ``key=value`` pairs::

        Lattice="W 0.0 0.0 0.0 H 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:radius:R:1:diameter:R:1:supports:I:2:arch_id:I:1 pbc="F F F" width=W height=H frame=i n_arches=A

    and one line per disk: species ``X`` (ASE's dummy element), ``x y 0.0`` in granjam's
    coordinates (the cell is ``[0, W] x [0, H] x [0, 1]`` with its corner at the origin,
    open boundaries), radius 0.5, diameter 1.0, the two supports (disk indices or the
    negative codes, as in :attr:`Packing.supports`) and the arch id (:func:`arch_ids`).
    With ``arches=False`` the ``arch_id`` column and ``n_arches`` are left out.
    Floats are written in the shortest form that reads back as the same float64, so
    positions and the box round-trip exactly.

    ``ase.io.read(path, index=":")`` gives one Atoms per frame with ``positions``, ``cell``,
    ``pbc``, ``arrays["radius"]``, ``arrays["diameter"]``, ``arrays["supports"]`` (N, 2),
    ``arrays["arch_id"]`` and ``info["width"]``, ``info["height"]``, ``info["frame"]``.
    OVITO maps ``radius`` to its Radius property and keeps the other columns as
    particle properties of the same names.
    """
    frames = _as_frames(packing)
    path = _as_path(path)
    arches = _as_flag(arches, "arches")
    heights = [box_height(p, height) for p in frames]
    lines: list[str] = []
    props = "species:S:1:pos:R:3:radius:R:1:diameter:R:1:supports:I:2"
    if arches:
        props += ":arch_id:I:1"
    for i, (p, h) in enumerate(zip(frames, heights)):
        w = p.width
        comment = (
            f'Lattice="{_f(w)} 0.0 0.0 0.0 {_f(h)} 0.0 0.0 0.0 1.0" Properties={props} pbc="F F F" '
            f"width={_f(w)} height={_f(h)} frame={i}"
        )
        ids = None
        if arches:
            ids = arch_ids(p)
            comment += f" n_arches={int(ids.max()) + 1 if len(ids) else 0}"
        lines.append(str(len(p)))
        lines.append(comment)
        sup = p.supports
        for j, (x, y) in enumerate(p.positions):
            row = f"{XYZ_SPECIES} {_f(x)} {_f(y)} 0.0 0.5 1.0 {sup[j, 0]} {sup[j, 1]}"
            if ids is not None:
                row += f" {ids[j]}"
            lines.append(row)
    with _atomic(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.write("\n".join(lines) + "\n")


# ----------------------------------------------------------------------------- GSD


def write_gsd(
    packing: Packing | Iterable[Packing], path: str | os.PathLike, *, arches: bool = True, height: float | None = None
) -> None:
    """Write packings as a HOOMD-schema GSD file, one frame per packing (HOOMD-blue, OVITO).

    Parameters
    ----------
    packing : Packing or sequence of Packing
        One packing, or several written as consecutive frames (e.g. ``ensemble.packings``).
    path : str or os.PathLike
        The file to write (replaced if it exists); ``.gsd`` by convention.
    arches : bool, default True
        Find the arches of each packing and log ``particles/granjam/arch_id``.
    height : float, optional
        Box height ``H`` for every frame; default each packing's :func:`box_height`.

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or a sequence of them, or an argument has the wrong type.
    ValueError
        If the sequence is empty, ``height`` is below a packing's top, or ``path`` is a folder.
    ImportError
        If the ``gsd`` package is not installed (it is in the ``test`` extra).

    Notes
    -----
    Frame ``i`` (written with :mod:`gsd.hoomd`) holds:

    - ``configuration.step`` = i, ``configuration.dimensions`` = 2,
      ``configuration.box`` = ``[W, H, 1, 0, 0, 0]`` (HOOMD-blue reads a 2D box's Lz as 0);
    - ``particles.N``, ``particles.types`` = ``["disk"]``, ``particles.typeid`` all 0,
      ``particles.diameter`` all 1;
    - ``particles.position``: ``(x - W/2, y - H/2, 0)``, HOOMD's box being centred on
      the origin. The schema stores float32, so these carry about 7 significant digits
      (an error below ``2**-24 * max(W, H)``).

    and, in ``frame.log`` (chunks ``log/...`` in the file):

    - ``particles/granjam/position``: (N, 2) float64, the exact granjam coordinates;
    - ``particles/granjam/supports``: (N, 2) int64, as :attr:`Packing.supports`;
    - ``particles/granjam/arch_id``: (N,) int64, :func:`arch_ids` (only with ``arches``);
    - ``granjam/width`` and ``granjam/height``: (1,) float64, ``W`` and ``H`` as float64
      (the box holds them as float32);
    - ``granjam/n_arches``: (1,) int64 (only with ``arches``).

    OVITO shows the ``log/particles/...`` chunks as particle properties.
    """
    frames = _as_frames(packing)
    path = _as_path(path)
    arches = _as_flag(arches, "arches")
    heights = [box_height(p, height) for p in frames]
    try:
        import gsd.hoomd  # type: ignore[import-untyped]
    except ImportError as exc:
        raise ImportError("write_gsd needs the gsd package (pip install gsd, or granjam's test extra)") from exc

    out = []
    for i, (p, h) in enumerate(zip(frames, heights)):
        n, w = len(p), p.width
        frame = gsd.hoomd.Frame()
        frame.configuration.step = i
        frame.configuration.dimensions = 2
        frame.configuration.box = np.array([w, h, 1.0, 0.0, 0.0, 0.0], dtype=np.float32)
        frame.particles.N = n
        frame.particles.types = [GSD_TYPE]
        frame.particles.typeid = np.zeros(n, dtype=np.uint32)
        frame.particles.diameter = np.ones(n, dtype=np.float32)
        centred = np.zeros((n, 3), dtype=np.float64)
        centred[:, 0] = p.positions[:, 0] - 0.5 * w
        centred[:, 1] = p.positions[:, 1] - 0.5 * h
        frame.particles.position = centred.astype(np.float32)
        log = {
            "particles/granjam/position": np.array(p.positions, dtype=np.float64),
            "particles/granjam/supports": np.array(p.supports, dtype=np.int64),
            "granjam/width": np.array([w], dtype=np.float64),
            "granjam/height": np.array([h], dtype=np.float64),
        }
        if arches:
            ids = arch_ids(p)
            log["particles/granjam/arch_id"] = ids
            log["granjam/n_arches"] = np.array([int(ids.max()) + 1 if n else 0], dtype=np.int64)
        frame.log = log
        out.append(frame)
    with _atomic(path) as tmp:
        with gsd.hoomd.open(tmp, "w") as traj:
            traj.extend(out)


# ----------------------------------------------------------------------------- LAMMPS data


def write_lammps_data(
    packing: Packing,
    path: str | os.PathLike,
    *,
    density: float = 1.0,
    height: float | None = None,
    supports: bool = False,
) -> None:
    """Write a packing as a 2D LAMMPS data file for ``atom_style sphere``.

    Parameters
    ----------
    packing : Packing
        The packing (one; a data file holds one configuration).
    path : str or os.PathLike
        The file to write (replaced if it exists); ``.data`` by convention.
    density : float, default 1.0
        The ``density`` column, > 0, from which LAMMPS sets each particle's mass (as mass
        per volume of a sphere of that diameter; whether a 2D run takes it per disc area
        instead depends on the LAMMPS version, see its ``read_data`` and ``set`` pages).
        Where the mass matters, set it in the input script (``set type 1 mass ...`` or
        ``set type 1 density/disc ...``).
    height : float, optional
        Box height ``H`` (``yhi``); default :func:`box_height`, the top of the highest disk.
    supports : bool, default False
        Append a ``Supports`` section with each disk's supports and arch id, read by LAMMPS
        through ``fix property/atom`` and ``read_data ... fix`` (see Notes). Off by
        default, since ``read_data`` without the ``fix`` keyword refuses unknown sections.

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or an argument has the wrong type.
    ValueError
        If ``density`` is not a positive finite number, ``height`` is below the top of
        the highest disk, or ``path`` is a folder.

    Notes
    -----
    The file is::

        granjam packing: N disks of diameter 1 in a box of width W (atom_style sphere, dimension 2)

        N atoms
        1 atom types

        0.0 W xlo xhi
        0.0 H ylo yhi
        -0.5 0.5 zlo zhi

        Atoms # sphere

        id 1 1.0 density x y 0.0
        ...

    with ``id`` = disk index + 1 and granjam's coordinates unchanged (``z = 0``, inside the
    thin z slab a 2D LAMMPS run needs). Floats are written in the shortest form that reads
    back as the same float64. The box boundaries (``f f p`` for the walls and base) are
    set in the input script, not here. With ``supports=True`` the file ends with::

        Supports

        id support1 support2 arch

    where a support that is a disk is given as its LAMMPS atom ID (index + 1), the codes
    NONE, BASE, LEFT_WALL, RIGHT_WALL stay -1, -2, -3, -4, and ``arch`` is :func:`arch_ids`
    (-1 for none). Read it with::

        fix props all property/atom i_support1 i_support2 i_arch
        read_data packing.data fix props NULL Supports
    """
    p = _check_packing(packing)
    path = _as_path(path)
    rho = as_real(density, "density")
    if not rho > 0:
        raise ValueError(f"density must be > 0, got {rho!r}")
    supports = _as_flag(supports, "supports")
    h = box_height(p, height)
    n, w = len(p), p.width
    lines = [
        f"granjam packing: {n} disks of diameter 1 in a box of width {_f(w)} (atom_style sphere, dimension 2)",
        "",
        f"{n} atoms",
        "1 atom types",
        "",
        f"0.0 {_f(w)} xlo xhi",
        f"0.0 {_f(h)} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    rho_text = _f(rho)
    lines += [f"{j + 1} 1 1.0 {rho_text} {_f(x)} {_f(y)} 0.0" for j, (x, y) in enumerate(p.positions)]
    if supports:
        sup = np.where(p.supports >= 0, p.supports + 1, p.supports)
        ids = arch_ids(p)
        lines += ["", "Supports", ""]
        lines += [f"{j + 1} {sup[j, 0]} {sup[j, 1]} {ids[j]}" for j in range(n)]
    with _atomic(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.write("\n".join(lines) + "\n")
