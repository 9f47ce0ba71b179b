"""LAMMPS data files, ``atom_style sphere`` (DEM cross-checks) or ``atomic`` (ASE):
:func:`write_lammps_data` and :func:`read_lammps_data` (see :mod:`granjam.io`)."""

from __future__ import annotations

import math
import os
import re
import warnings

import numpy as np

from .._checks import as_real
from ..packing import NONE, Packing
from .checks import (
    MAX_DISKS,
    _as_flag,
    _as_path,
    _check_one_kind,
    _check_packing,
    _check_plane,
    _radii_of,
    _read_path,
)
from .record import (
    CHECKSUM_FIELD,
    MissingSupportsWarning,
    _atomic,
    _check_obstacles,
    _checksum,
    _f,
    _packing,
    _scene_of,
    _verify,
    arch_ids,
    box_height,
)

LAMMPS_OBSTACLE_TYPE = "2"
"""The LAMMPS atom type of a scene's fixed obstacles (diameter 2R), after the disks."""


LAMMPS_STYLES = ("sphere", "atomic")
"""The LAMMPS atom styles granjam writes and reads."""


def write_lammps_data(
    packing: Packing,
    path: str | os.PathLike,
    *,
    density: float | None = None,
    height: float | None = None,
    supports: bool | None = None,
    atom_style: str = "sphere",
) -> None:
    """Write a packing as a 2D LAMMPS data file for ``atom_style sphere`` (or ``atomic``).

    Parameters
    ----------
    packing : Packing
        The packing (one; a data file holds one configuration).
    path : str or os.PathLike
        The file to write (replaced if it exists); ``.data`` by convention.
    density : float, optional
        The ``density`` column of ``atom_style sphere``, > 0 (default 1.0), from which
        LAMMPS sets each particle's mass (as mass per volume of a sphere of that
        diameter; whether a 2D run takes it per disc area instead depends on the LAMMPS
        version, see its ``read_data`` and ``set`` pages). Where the mass matters, set
        it in the input script (``set type 1 mass ...`` or ``set type 1 density/disc
        ...``). ``atom_style atomic`` has no such column: giving one is a ValueError.
    height : float, optional
        Box height ``H`` (``yhi``); default :func:`box_height`, the top of the highest disk.
    supports : bool, optional
        ``True``: append a ``Supports`` section with each disk's supports and arch id, read
        by LAMMPS through ``fix property/atom`` and ``read_data ... fix`` (see Notes).
        ``False``: none. Left out (``None``), none either, since ``read_data`` without the
        ``fix`` keyword refuses unknown sections; but a packing that has supports (a
        deposit, a tapped packing) then loses them, as :func:`read_lammps_data` gives every
        support back as NONE, and a :class:`MissingSupportsWarning` says so when the file is
        written. Give ``supports=False`` where positions alone are wanted.
    atom_style : {"sphere", "atomic"}, default "sphere"
        ``sphere`` (``id type diameter density x y z``) for granular runs; ``atomic``
        (``id type x y z``) for tools that read no other, such as ASE's ``lammps-data``
        reader (the diameter 1 is then implied: a packing of several sizes is refused).

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or an argument has the wrong type.
    ValueError
        If ``density`` is not a positive finite number or is given with ``atomic``,
        ``atom_style`` is not one of the two, ``height`` is below the top of the highest
        disk, or ``path`` is a folder.

    Notes
    -----
    The file is::

        granjam packing: N disks of diameter 1 in a box of width W (atom_style sphere, dimension 2) checksum=sha256:... scene={...}

        N atoms
        1 atom types

        0.0 W xlo xhi
        0.0 H ylo yhi
        -0.5 0.5 zlo zhi

        Atoms # sphere

        id 1 d density x y 0.0
        ...

    with ``id`` = disk index + 1, ``d`` the disk's diameter (1.0 for the paper's equal disks;
    the title then says "of diameters a to b") and granjam's coordinates unchanged (``z = 0``, inside the
    thin z slab a 2D LAMMPS run needs). The title line ends with the scene's JSON
    (:meth:`granjam.Scene.to_json`), after the checksum of what :func:`read_lammps_data`
    gives back (the supports NONE without ``supports=True``); LAMMPS and ASE skip that line. A scene's M fixed
    obstacles follow the disks as atoms of type 2 (``2 atom types``; IDs N + 1 to N + M,
    diameter 2R, Supports rows ``-1 -1 -1``), which :func:`read_lammps_data` takes back
    into the scene; an input script keeps them still (``fix setforce`` or a group left
    out of the integrator). A scene's walls are no atoms (``atom_style sphere`` has no
    bonds, and atoms at a wall's ends would act in a run without stopping a disk between
    them): they are in the scene JSON, and the title says "with K inclined walls (not
    atoms: see scene=)" before the style; so are a scene's polygons (their faces are
    segments), the title saying "with P polygons (not atoms: see scene=)" ("and P
    polygons" after the walls). Floats are written
    in the shortest form that reads back as the same float64. The box boundaries
    (``f f p`` for the walls and base) are set in the input script, not here. With
    ``atom_style="atomic"`` the rows are ``id 1 x y 0.0``. With ``supports=True`` the
    file ends with::

        Supports

        id support1 support2 arch

    where a support that is a disk is given as its LAMMPS atom ID (index + 1), the codes
    NONE, BASE, LEFT_WALL, RIGHT_WALL stay -1, -2, -3, -4, and ``arch`` is :func:`arch_ids`
    (-1 for none). Read it with::

        fix props all property/atom i_support1 i_support2 i_arch
        read_data packing.data fix props NULL Supports

    :func:`read_lammps_data` reads the file back.
    """
    p = _check_packing(packing)
    path = _as_path(path)
    style = _as_style(atom_style)
    if density is None:
        rho = 1.0
    elif style == "atomic":
        raise ValueError("density is a column of atom_style sphere; atom_style atomic has none")
    else:
        rho = as_real(density, "density")
        if not rho > 0:
            raise ValueError(f"density must be > 0, got {rho!r}")
    lost = supports is None and bool(np.any(p.supports != NONE))
    supports = False if supports is None else _as_flag(supports, "supports")
    h = box_height(p, height)
    n, w, obstacles = len(p), p.width, p.scene.obstacles
    m = len(obstacles)
    said = f" and {m} fixed obstacles (atom type {LAMMPS_OBSTACLE_TYPE}, diameter 2R)" if m else ""
    # Walls are no atoms (a wall's end atoms would not stop a disk between them, and would
    # act in a run that loads the file): the title says they are in the scene record.
    k = len(p.scene.walls)
    walls = f" with {k} inclined wall{'s' * (k != 1)} (not atoms: see scene=)" if k else ""
    # Polygons neither: their faces are segments, as the walls.
    q = len(p.scene.polygons)
    walls += f" {'and' if k else 'with'} {q} polygon{'s' * (q != 1)} (not atoms: see scene=)" if q else ""
    equal = bool(np.all(p.radii == 0.5))
    if not equal and style == "atomic":
        raise ValueError(
            "atom_style atomic has no diameter column: a packing of disks of several sizes needs atom_style sphere"
        )
    sizes = "of diameter 1" if equal else f"of diameters {_f(2 * p.radii.min())} to {_f(2 * p.radii.max())}"
    lines = [
        f"granjam packing: {n} disks {sizes}{said} in a box of width {_f(w)}{walls} (atom_style {style}, dimension 2) "
        f"{CHECKSUM_FIELD}={_checksum(p, 0, 1, None if supports else np.full((n, 2), NONE))} scene={p.scene.to_json()}",
        "",
        f"{n + m} atoms",
        f"{2 if m else 1} atom types",
        "",
        f"0.0 {_f(w)} xlo xhi",
        f"0.0 {_f(h)} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        f"Atoms # {style}",
        "",
    ]
    if style == "sphere":
        sizes = [" 1.0" if r == 0.5 else f" {_f(2.0 * r)}" for r in p.radii]
        lines += [
            f"{j + 1} 1{d} {_f(rho)} {_f(x)} {_f(y)} 0.0" for j, (d, (x, y)) in enumerate(zip(sizes, p.positions))
        ]
    else:
        lines += [f"{j + 1} 1 {_f(x)} {_f(y)} 0.0" for j, (x, y) in enumerate(p.positions)]
    for k, o in enumerate(obstacles):
        size = f" {_f(2 * o.radius)} {_f(rho)}" if style == "sphere" else ""
        lines.append(f"{n + k + 1} {LAMMPS_OBSTACLE_TYPE}{size} {_f(o.x)} {_f(o.y)} 0.0")
    if supports:
        sup = np.where(p.supports >= 0, p.supports + 1, p.supports)
        ids = arch_ids(p)
        lines += ["", "Supports", ""]
        lines += [f"{j + 1} {sup[j, 0]} {sup[j, 1]} {ids[j]}" for j in range(n)]
        lines += [f"{n + k + 1} {NONE} {NONE} -1" for k in range(m)]
    with _atomic(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.write("\n".join(lines) + "\n")
    if lost:
        # Said at the write, not only at the read: the round trip gives back a packing with
        # no arches, and the place to keep them is this call.
        warnings.warn(
            f"{path}: written without the packing's supports (supports=True writes them as a Supports section, "
            "which LAMMPS reads with fix property/atom); read back, every support is NONE and the packing has no "
            "arches. supports=False writes positions alone without this warning",
            MissingSupportsWarning,
            stacklevel=2,
        )


def _as_style(atom_style: object) -> str:
    if not isinstance(atom_style, str):
        raise TypeError(f"atom_style must be a string, got {type(atom_style).__name__}")
    if atom_style not in LAMMPS_STYLES:
        raise ValueError(f"atom_style must be one of {LAMMPS_STYLES}, got {atom_style!r}")
    return atom_style


# -------------------------------------------------------------------- reading


_HEADER = {
    "atoms": re.compile(r"^(\S+)\s+atoms$"),
    "atom types": re.compile(r"^(\S+)\s+atom\s+types$"),
    "x": re.compile(r"^(\S+)\s+(\S+)\s+xlo\s+xhi$"),
    "y": re.compile(r"^(\S+)\s+(\S+)\s+ylo\s+yhi$"),
    "z": re.compile(r"^(\S+)\s+(\S+)\s+zlo\s+zhi$"),
    "tilt": re.compile(r"^(\S+)\s+(\S+)\s+(\S+)\s+xy\s+xz\s+yz$"),
}


_TITLE_SCENE = re.compile(r"\sscene=(\{.*\})\s*$")


_TITLE_CHECKSUM = re.compile(r"\s" + CHECKSUM_FIELD + r"=(\S*)")


# What a granjam title states (write_lammps_data), each checked against the file.
_TITLE_FACTS = {
    "disks": re.compile(r"^granjam packing: (\S+) disks "),
    "obstacles": re.compile(r" and (\S+) fixed obstacles \(atom type"),
    "width": re.compile(r" in a box of width (\S+?)(?: with | \(atom_style)"),
    "walls": re.compile(r" with (\S+) inclined walls? \(not atoms"),
    "polygons": re.compile(r" (?:with|and) (\S+) polygons? \(not atoms"),
    "style": re.compile(r"\(atom_style (\S+), dimension 2\)"),
}


_NUMBER = re.compile(r"^[-+]?(\d|\.\d)")


def _lammps_sections(
    lines: list[str], where: str
) -> tuple[dict[str, list[str]], dict[str, list[list[str]]], dict[str, str]]:
    """The header's matches, each section's rows (split) and the comment after each
    section's name, of a data file's lines (the title line excluded)."""
    header: dict[str, list[str]] = {}
    sections: dict[str, list[list[str]]] = {}
    comments: dict[str, str] = {}
    current = None
    for raw in lines:
        text, _, comment = raw.partition("#")
        text = text.strip()
        if not text:
            continue
        if _NUMBER.match(text):
            if current is None:
                for key, pattern in _HEADER.items():
                    m = pattern.match(" ".join(text.split()))
                    if m:
                        header[key] = list(m.groups())
                        break
            else:
                sections[current].append(text.split())
        else:
            current = " ".join(text.split())
            if current in sections:
                raise ValueError(f"{where}: the section {current!r} appears twice")
            sections[current], comments[current] = [], comment.strip()
    return header, sections, comments


def read_lammps_data(path: str | os.PathLike, *, atom_style: str | None = None) -> Packing:
    """Read a packing from a 2D LAMMPS data file (:func:`write_lammps_data`'s, LAMMPS's
    ``write_data``, ASE's).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    atom_style : {"sphere", "atomic"}, optional
        The style of the Atoms rows. Default: the comment after ``Atoms`` (``Atoms #
        sphere``), else told from the number of columns (5 or 8 is ``atomic``).

    Returns
    -------
    Packing
        Disk ``i`` is the atom of the i-th smallest ID.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not a LAMMPS data file, its atom style is neither of the two, or
        it holds no granjam packing (see the module's "Reading").
    TypeError
        If an argument has the wrong type.

    Warns
    -----
    MissingSupportsWarning
        If the file has no ``Supports`` section (``write_lammps_data(...,
        supports=True)`` writes one).
    UnverifiedFileWarning
        If the title line carries no ``checksum=``.

    Notes
    -----
    The box is ``xlo xhi`` and ``ylo yhi`` (both required; a tilted box is refused); a
    disk at ``(x, y)`` is at ``(x - xlo, y - ylo)`` in granjam's box, so the base is at
    ``ylo`` and the walls at ``xlo`` and ``xhi``. Every atom must have z = 0, one type
    (besides the obstacles' type 2 of a scene with obstacles),
    and (``sphere``) diameter 1, and no image flags other than 0 in x and y (the walls
    are not periodic). Other sections (Masses, Velocities, labels...) are ignored. The
    scene is the title line's ``scene=`` JSON, else the closed box of width
    ``xhi - xlo``. Files :func:`write_lammps_data` wrote come back exactly.
    """
    style = None if atom_style is None else _as_style(atom_style)
    path = _read_path(path)
    where = path
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a LAMMPS data file (not text)") from None
    if not lines:
        raise ValueError(f"{path}: the file is empty: not a LAMMPS data file")
    header, sections, comments = _lammps_sections(lines[1:], where)
    if "atoms" not in header or "Atoms" not in sections:
        raise ValueError(f"{where}: no 'N atoms' line or no Atoms section: not a LAMMPS data file")
    for key, label in (("x", "xlo xhi"), ("y", "ylo yhi")):
        if key not in header:
            raise ValueError(f"{where}: no box: the header has no '{label}' line")
    try:
        n = int(header["atoms"][0])
        n_types = int(header["atom types"][0]) if "atom types" in header else None
        xlo, xhi = (float(v) for v in header["x"])
        ylo, yhi = (float(v) for v in header["y"])
        tilt = [float(v) for v in header.get("tilt", ["0", "0", "0"])]
    except ValueError as exc:
        raise ValueError(f"{where}: a header value is not a number: {exc}") from None
    if any(tilt):
        raise ValueError(f"{where}: the box is tilted (xy xz yz = {tilt}); granjam's box is [0, W] x [0, H]")
    if not (math.isfinite(xlo) and math.isfinite(xhi) and xhi > xlo):
        raise ValueError(f"{where}: no box: xlo xhi = {xlo!r} {xhi!r}")
    if z := header.get("z"):
        try:
            zlo, zhi = (float(v) for v in z)
        except ValueError as exc:
            raise ValueError(f"{where}: a header value is not a number: {exc}") from None
        if not zlo <= 0.0 <= zhi:
            raise ValueError(f"{where}: zlo zhi = {zlo!r} {zhi!r} excludes z = 0, where a 2D packing's atoms are")
    rows = sections["Atoms"]
    if len(rows) != n:
        raise ValueError(f"{where}: the Atoms section has {len(rows)} rows, the header says {n} atoms")
    title = _TITLE_SCENE.search(lines[0])
    scene = _scene_of(title.group(1) if title else None, xhi - xlo, where)
    if n - len(scene.obstacles) > MAX_DISKS:
        raise ValueError(
            f"{where}: {n} atoms, more than the {MAX_DISKS} disks a packing holds (and its scene's obstacles)"
        )
    widths = {len(r) for r in rows}
    if style is None:
        named = comments["Atoms"].split()
        style = named[0] if named else None
        if style is None and widths <= {5, 8}:
            style = "atomic"
        if style is None and rows:
            raise ValueError(
                f"{where}: the Atoms section does not name its style and {sorted(widths)} columns do not tell it; "
                "pass atom_style='sphere' or 'atomic'"
            )
        if style is not None and style not in LAMMPS_STYLES:
            raise ValueError(f"{where}: atom style {style!r} is not read; granjam reads {LAMMPS_STYLES}")
    ncol = 7 if style == "sphere" else 5
    if rows and not widths <= {ncol, ncol + 3}:
        raise ValueError(
            f"{where}: atom style {style} has {ncol} columns (or {ncol + 3} with image flags), got {sorted(widths)}"
        )
    try:
        ids = np.array([int(r[0]) for r in rows], dtype=np.int64)
        types = [r[1] for r in rows]
        xyz = np.array([[float(v) for v in r[ncol - 3 : ncol]] for r in rows], dtype=np.float64).reshape(n, 3)
        diameter = np.array([float(r[2]) for r in rows]) if style == "sphere" else None
        images = np.array([[int(v) for v in r[ncol:]] or [0, 0, 0] for r in rows], dtype=np.int64).reshape(n, 3)
    except ValueError as exc:
        raise ValueError(f"{where}: an Atoms row is not numbers: {exc}") from None
    except OverflowError:
        raise ValueError(f"{where}: an Atoms row's ID or image flag is beyond int64") from None
    if len(set(ids.tolist())) != n:
        raise ValueError(f"{where}: atom IDs repeat in the Atoms section")
    order = np.argsort(ids, kind="stable")
    all_types = types
    # A scene with obstacles: its atoms of the obstacles' type go back into the scene.
    kept = [i for i in order if not (scene.obstacles and types[i] == LAMMPS_OBSTACLE_TYPE)]
    obstacle_ids = set(ids.tolist()) - {int(ids[i]) for i in kept}
    _check_obstacles(
        np.array([xyz[i, :2] - [xlo, ylo] for i in order if int(ids[i]) in obstacle_ids]).reshape(-1, 2),
        scene,
        where,
        exact=True,
    )
    ids, xyz, images = ids[kept], xyz[kept], images[kept]
    types = [types[i] for i in kept]
    _check_plane(xyz[:, 2], where)
    _check_one_kind(types, "types", where)
    if n_types is not None:
        # LAMMPS reads a type as an integer from 1 to the header's count.
        bad = [
            t
            for t in dict.fromkeys(all_types)
            if not (t.isascii() and t.isdigit() and len(t) < 20 and 1 <= int(t) <= n_types)
        ]
        if bad:
            raise ValueError(
                f"{where}: atom type {bad[0][:20]!r} is not one of the header's {n_types} atom types: "
                "the file contradicts itself"
            )
    radii = _radii_of(None, None if diameter is None else diameter[kept], where)
    if np.any(images[:, :2] != 0):
        raise ValueError(f"{where}: image flags in x or y: granjam's walls and base are not periodic")
    supports = None
    if "Supports" in sections:
        rows = [
            r
            for r in sections["Supports"]
            if not (r and r[0].isascii() and r[0].lstrip("+").isdigit() and int(r[0]) in obstacle_ids)
        ]
        supports = _lammps_supports(rows, ids, where)
    positions = np.stack([xyz[:, 0] - xlo, xyz[:, 1] - ylo], axis=1)
    if title and scene.width != xhi - xlo:
        raise ValueError(
            f"{where}: the scene record's width {scene.width!r} is not the box's xhi - xlo = {xhi - xlo!r}: "
            "the file contradicts itself"
        )
    if len(positions) and not np.all(xyz[:, 1] <= yhi):
        raise ValueError(f"{where}: an atom lies above the box's yhi = {yhi!r}: the file contradicts itself")
    packing = _packing(positions, supports, scene, where, radii=radii)
    if lines[0].startswith("granjam packing:"):
        _check_title(lines[0], packing, style, where)
    stored = _TITLE_CHECKSUM.search(lines[0])
    _verify([(packing, stored.group(1) if stored else None, 0, where)], 1, path)
    return packing


def _check_title(title: str, packing: Packing, style: str, where: str) -> None:
    """What a granjam title states (the number of disks, obstacles, walls and polygons, the width,
    the atom style) is what the file holds."""
    held = {
        "disks": str(len(packing)),
        "obstacles": str(len(packing.scene.obstacles)),
        "width": _f(packing.width),
        "walls": str(len(packing.scene.walls)),
        "polygons": str(len(packing.scene.polygons)),
        "style": style,
    }
    for fact, pattern in _TITLE_FACTS.items():
        m = pattern.search(title)
        said = m.group(1) if m else None
        if said is None and fact in ("obstacles", "walls", "polygons"):
            said = "0"  # the title names them only when there are some
        if said is not None and said != held[fact]:
            raise ValueError(
                f"{where}: the title line says {said[:20]!r} {fact}, the file holds {held[fact]!r}: "
                "the file contradicts itself"
            )


def _lammps_supports(rows: list[list[str]], ids: np.ndarray, where: str) -> np.ndarray:
    """The Supports section (``id support1 support2 arch``, disks as atom IDs) as disk
    indices and the negative codes, in the order of ``ids``."""
    index = {int(a): i for i, a in enumerate(ids)}
    out = np.full((len(ids), 2), NONE, dtype=np.int64)
    seen = np.zeros(len(ids), dtype=bool)
    for r in rows:
        try:
            atom, s1, s2 = int(r[0]), int(r[1]), int(r[2])
        except (ValueError, IndexError):
            raise ValueError(
                f"{where}: a Supports row must be 'id support1 support2 arch', got {' '.join(r)!r}"
            ) from None
        if atom not in index or seen[index[atom]]:
            raise ValueError(f"{where}: the Supports section names atom {atom} twice or an atom that is not in Atoms")
        for k, s in enumerate((s1, s2)):
            if s < -(2**63):
                raise ValueError(f"{where}: atom {atom} has support {s}, beyond int64: no code of granjam's")
            if s == 0:
                raise ValueError(
                    f"{where}: atom {atom} has support 0: a support is an atom ID (>= 1) or a negative code"
                )
            if s > 0 and s not in index:
                raise ValueError(f"{where}: atom {atom} is supported by atom {s}, which is not in Atoms")
            out[index[atom], k] = index[s] if s > 0 else s
        seen[index[atom]] = True
    if not seen.all():
        raise ValueError(f"{where}: the Supports section has {int(seen.sum())} rows for {len(ids)} atoms")
    return out
