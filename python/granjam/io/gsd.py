"""GSD, HOOMD's schema (HOOMD-blue, OVITO): :func:`write_gsd` (through the ``gsd`` package) and
:func:`read_gsd`, which reads the file itself, its index checked against the file's size
before any chunk is read (see :mod:`granjam.io`)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..packing import NONE, Packing
from ..scene import Scene, Wall
from .checks import (
    MAX_DISKS,
    _as_flag,
    _as_frame_index,
    _as_frames,
    _as_path,
    _check_one_kind,
    _check_plane,
    _pick,
    _radii_of,
    _read_path,
)
from .record import (
    GSD_CHECKSUM,
    GSD_SCENE,
    _atomic,
    _check_obstacles,
    _checksum,
    _obstacle_centres,
    _packing,
    _scene_of,
    _verify,
    _wall_ends,
    arch_ids,
    box_height,
)

GSD_TYPE = "disk"
"""The particle type name in GSD files."""


GSD_OBSTACLE_TYPE = "obstacle"
"""The particle type of a scene's fixed obstacles in GSD files (diameter 2R), after the
disks; the readers take them back into the scene, not as disks."""


GSD_WALL_TYPE = "wall"
"""The particle type of a wall's two ends in GSD files (diameter 0: a wall is a segment
without thickness), after the disks and the obstacles, and the type of the bond that
joins them (so that OVITO draws the segment); the readers take them back into the scene."""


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
      ``particles.diameter`` twice :attr:`Packing.radii` (all 1 for equal disks); a scene's M fixed obstacles follow the N disks as
      particles of type ``"obstacle"`` (``types`` = ``["disk", "obstacle"]``, typeid 1,
      diameter 2R; every per-particle array below has N + M rows, an obstacle's
      supports NONE and arch id -1), which :func:`read_gsd` takes back into the scene;
      a scene's K segments (its walls, then each polygon's faces: :attr:`Scene.segments`)
      follow as 2K particles of type ``"wall"`` (the last type; diameter 0), segment j's
      ends a and b at N + M + 2j and N + M + 2j + 1, each row of the log as for an
      obstacle;
    - ``bonds`` (only in a file where some frame has walls or polygons): ``N`` = K, ``types`` =
      ``["wall"]``, ``typeid`` all 0, ``group`` row j = (N + M + 2j, N + M + 2j + 1), so
      that OVITO draws each wall and each polygon's outline (bond j is the body of support
      code ``granjam.wall_code(j)``);
    - ``particles.position``: ``(x - W/2, y - H/2, 0)``, HOOMD's box being centred on
      the origin. The schema stores float32, so these carry about 7 significant digits
      (an error below ``2**-24 * max(W, H)``).

    and, in ``frame.log`` (chunks ``log/...`` in the file):

    - ``particles/granjam/position``: (N, 2) float64, the exact granjam coordinates;
    - ``particles/granjam/supports``: (N, 2) int64, as :attr:`Packing.supports`;
    - ``particles/granjam/radius``: (N,) float64, the exact radii (only for disks of
      several sizes; an obstacle's row is its radius);
    - ``particles/granjam/arch_id``: (N,) int64, :func:`arch_ids` (only with ``arches``);
    - ``granjam/width`` and ``granjam/height``: (1,) float64, ``W`` and ``H`` as float64
      (the box holds them as float32);
    - ``granjam/n_arches``: (1,) int64 (only with ``arches``);
    - ``granjam/scene``: (L,) uint8, the bytes of the scene's JSON
      (:meth:`granjam.Scene.to_json`);
    - ``granjam/checksum``: (71,) uint8, the frame's checksum, ``sha256:`` and 64 hex
      digits (see the module's "Checksums").

    :func:`read_gsd` reads the file back.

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

    # Bonds only in a file with walls or polygons (whose faces are written as walls, in
    # the order of Scene.segments: bond k is the body of support code wall_code(k)), so
    # that the files of scenes without them are as before; there every frame names the
    # bond type, even one without walls (gsd fails to write an empty list of types once
    # frame 0 has one).
    bonded = any(p.scene.segments for p in frames)
    out = []
    for i, (p, h) in enumerate(zip(frames, heights)):
        n, w, m, k = len(p), p.width, len(p.scene.obstacles), 2 * len(p.scene.segments)
        # The obstacles, then each wall's ends a and b, follow the disks as particles of
        # their own types (none: the file of a packing without them is as before).
        xy = np.concatenate([p.positions, _obstacle_centres(p.scene), _wall_ends(p.scene)])
        types = [GSD_TYPE] + [GSD_OBSTACLE_TYPE] * bool(m) + [GSD_WALL_TYPE] * bool(k)
        frame = gsd.hoomd.Frame()
        frame.configuration.step = i
        frame.configuration.dimensions = 2
        frame.configuration.box = np.array([w, h, 1.0, 0.0, 0.0, 0.0], dtype=np.float32)
        frame.particles.N = n + m + k
        frame.particles.types = types
        frame.particles.typeid = np.concatenate([np.zeros(n), np.ones(m), np.full(k, len(types) - 1)]).astype(np.uint32)
        frame.particles.diameter = np.concatenate(
            [2.0 * p.radii, [2 * o.radius for o in p.scene.obstacles], np.zeros(k)]
        ).astype(np.float32)
        centred = np.zeros((n + m + k, 3), dtype=np.float64)
        centred[:, 0] = xy[:, 0] - 0.5 * w
        centred[:, 1] = xy[:, 1] - 0.5 * h
        frame.particles.position = centred.astype(np.float32)
        if bonded:
            # Wall j is bond j, from its end a (particle n + m + 2j) to its end b.
            frame.bonds.N = k // 2
            frame.bonds.types = [GSD_WALL_TYPE]
            frame.bonds.typeid = np.zeros(k // 2, dtype=np.uint32)
            frame.bonds.group = (n + m + np.arange(k)).reshape(-1, 2).astype(np.uint32)
        log = {
            "particles/granjam/position": xy,
            "particles/granjam/supports": np.concatenate([p.supports, np.full((m + k, 2), NONE)]).astype(np.int64),
            "granjam/width": np.array([w], dtype=np.float64),
            "granjam/height": np.array([h], dtype=np.float64),
            GSD_SCENE: np.frombuffer(p.scene.to_json().encode("ascii"), dtype=np.uint8).copy(),
            GSD_CHECKSUM: np.frombuffer(_checksum(p, i, len(frames)).encode("ascii"), dtype=np.uint8).copy(),
        }
        if np.any(p.radii != 0.5):
            # Disks of several sizes: the exact radii (the schema's diameters are float32).
            log["particles/granjam/radius"] = np.concatenate(
                [p.radii, [o.radius for o in p.scene.obstacles], np.zeros(k)]
            )
        if arches:
            ids = arch_ids(p)
            log["particles/granjam/arch_id"] = np.concatenate([ids, np.full(m + k, -1)]).astype(np.int64)
            log["granjam/n_arches"] = np.array([int(ids.max()) + 1 if n else 0], dtype=np.int64)
        frame.log = log
        out.append(frame)
    with _atomic(path) as tmp:
        with gsd.hoomd.open(tmp, "w") as traj:
            traj.extend(out)


# -------------------------------------------------------------------- reading


_FLOAT32_HINT = (
    " (the file holds float32 positions only, about 7 significant digits: disks that touch can overlap"
    " by more than the tolerance of 1e-9 at that precision)"
)


# --------------------------------------------------- reading: the file itself


# The GSD layout (gsd's docs, "File layout", and gsd.h of gsd 5.0.1): a 256-byte header; an
# index of 32-byte entries (frame, N, location, M, id, type, flags), each locating one chunk of
# N x M values of a type; a name list (64-byte names in version 1, null-separated in version 2).
# It is read here, not by gsd, because gsd allocates what an entry says before it checks it
# against the file (one flipped bit asked for 4.3 GB), and gsd.hoomd fills the quantities a
# frame lacks with arrays of particles/N rows, however large that is.
_GSD_MAGIC = 0x65DF65DF65DF65DF


_GSD_HEADER = np.dtype(
    [
        ("magic", "<u8"),
        ("index_location", "<u8"),
        ("index_allocated_entries", "<u8"),
        ("namelist_location", "<u8"),
        ("namelist_allocated_entries", "<u8"),
        ("schema_version", "<u4"),
        ("gsd_version", "<u4"),
        ("application", "S64"),
        ("schema", "S64"),
        ("reserved", "V80"),
    ]
)


_GSD_ENTRY = np.dtype(
    [("frame", "<u8"), ("N", "<u8"), ("location", "<i8"), ("M", "<u4"), ("id", "<u2"), ("type", "u1"), ("flags", "u1")]
)


_GSD_TYPES = {
    1: np.dtype("<u1"),
    2: np.dtype("<u2"),
    3: np.dtype("<u4"),
    4: np.dtype("<u8"),
    5: np.dtype("<i1"),
    6: np.dtype("<i2"),
    7: np.dtype("<i4"),
    8: np.dtype("<i8"),
    9: np.dtype("<f4"),
    10: np.dtype("<f8"),
    11: np.dtype("<u1"),  # character
}


_GSD_NAME_SIZE = 64


def _gsd_version(major: int, minor: int) -> int:
    return major << 16 | minor


class _GsdFile:
    """A GSD file's index and name list, read and checked against the file's size before
    anything else is read: every chunk must lie inside the file, so that no chunk read
    allocates more than the file holds. ``read`` gives a chunk as gsd does, (N,) for one
    column, else (N, M)."""

    def __init__(self, f: Any, path: str) -> None:
        self.f, self.path = f, path
        size = os.fstat(f.fileno()).st_size
        self.size = size
        raw = f.read(_GSD_HEADER.itemsize)
        if len(raw) != _GSD_HEADER.itemsize:
            raise ValueError(f"{path}: not a GSD file (shorter than a GSD header, {_GSD_HEADER.itemsize} bytes)")
        head = np.frombuffer(raw, dtype=_GSD_HEADER)[0]
        if int(head["magic"]) != _GSD_MAGIC:
            raise ValueError(f"{path}: not a GSD file (no GSD magic number)")
        version = int(head["gsd_version"])
        if not (version == _gsd_version(0, 3) or _gsd_version(1, 0) <= version < _gsd_version(3, 0)):
            raise ValueError(
                f"{path}: not a GSD file granjam reads (file format version {version >> 16}.{version & 0xFFFF})"
            )
        self.v2 = version >= _gsd_version(2, 0)
        try:
            self.schema = bytes(head["schema"]).split(b"\0")[0].decode("utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"{path}: a corrupt GSD file: the header's schema is not text") from None
        names = self._block(head, "namelist", _GSD_NAME_SIZE)
        index = self._block(head, "index", _GSD_ENTRY.itemsize)
        self.names = self._names(names)
        self.allocated = int(head["index_allocated_entries"])
        self.index = self._entries(np.frombuffer(index, dtype=_GSD_ENTRY))
        self.nframes = int(self.index["frame"][-1]) + 1 if len(self.index) else 0
        self.ids = {name: i for i, name in enumerate(self.names)}
        self.chunks = {(int(e["frame"]), int(e["id"])): k for k, e in enumerate(self.index)}
        # HOOMD writes a chunk in every frame (at least its step): a frame without one can
        # only come from a damaged frame number, and would be read as frame 0 again.
        held = np.zeros(self.nframes, dtype=bool)
        held[self.index["frame"].astype(np.int64)] = True
        if not held.all():
            raise ValueError(
                f"{path}: a corrupt GSD file: frame {int(np.flatnonzero(~held)[0])} of {self.nframes} holds no chunk"
            )

    def _block(self, head: Any, what: str, item: int) -> bytes:
        """The bytes of the name list or the index, checked to lie inside the file."""
        location, count = int(head[f"{what}_location"]), int(head[f"{what}_allocated_entries"])
        if location < _GSD_HEADER.itemsize or location + count * item > self.size:
            raise ValueError(
                f"{self.path}: a corrupt GSD file: its {what} ({count} entries at byte {location}) "
                f"does not lie inside the file ({self.size} bytes)"
            )
        self.f.seek(location)
        data = self.f.read(count * item)
        if len(data) != count * item:
            raise ValueError(f"{self.path}: a corrupt GSD file: its {what} ends early (the file changed while read?)")
        return data

    def _names(self, block: bytes) -> list[str]:
        if block and block[-1] != 0:
            raise ValueError(f"{self.path}: a corrupt GSD file: its name list does not end in a null byte")
        if self.v2:
            parts = block.split(b"\0")
            raw = parts[: parts.index(b"")] if b"" in parts else parts
        else:
            segments = [block[i : i + _GSD_NAME_SIZE].split(b"\0")[0] for i in range(0, len(block), _GSD_NAME_SIZE)]
            raw = segments[: segments.index(b"")] if b"" in segments else segments
        try:
            names = [name.decode("utf-8") for name in raw]
        except UnicodeDecodeError:
            raise ValueError(f"{self.path}: a corrupt GSD file: a chunk name is not text") from None
        if len(set(names)) != len(names):
            raise ValueError(f"{self.path}: a corrupt GSD file: a chunk name appears twice in its name list")
        return names

    def _entries(self, entries: np.ndarray) -> np.ndarray:
        """The index entries in use (those before the first of location 0), each checked."""
        unused = np.flatnonzero(entries["location"] == 0)
        used = int(unused[0]) if len(unused) else len(entries)
        if np.any(entries["location"][used:] != 0):
            raise ValueError(f"{self.path}: a corrupt GSD file: index entries after the end of its index")
        entries = entries[:used]
        where = f"{self.path}: a corrupt GSD file: index entry"
        # A screen over the whole index in numpy (a trajectory has many entries), then the
        # exact checks, in Python integers, of the entries it flags: a float's rounding is
        # far below the margin, so an entry it passes is inside the file.
        item = np.zeros(256, dtype=np.float64)
        item[list(_GSD_TYPES)] = [t.itemsize for t in _GSD_TYPES.values()]
        size = item[entries["type"]]
        end = entries["location"].astype(np.float64) + entries["N"].astype(np.float64) * entries["M"] * size
        flagged = (
            (size == 0)
            | (entries["flags"] != 0)
            | (entries["id"] >= len(self.names))
            | (entries["frame"] >= self.allocated)
            | (entries["location"] < _GSD_HEADER.itemsize)
            | ~(end <= self.size * (1 - 1e-9))
        )
        for k in np.flatnonzero(flagged):
            e = entries[k]
            kind, n, m, location = int(e["type"]), int(e["N"]), int(e["M"]), int(e["location"])
            if kind not in _GSD_TYPES or int(e["flags"]) != 0:
                raise ValueError(f"{where} {k} has type {kind} and flags {int(e['flags'])}, which GSD does not define")
            if int(e["id"]) >= len(self.names):
                raise ValueError(f"{where} {k} names chunk {int(e['id'])} of a name list of {len(self.names)}")
            if int(e["frame"]) >= self.allocated:  # gsd's own rule
                raise ValueError(f"{where} {k} is of frame {int(e['frame'])}, beyond the index's {self.allocated}")
            end = location + n * m * _GSD_TYPES[kind].itemsize  # Python integers: no overflow
            if location < _GSD_HEADER.itemsize or end > self.size:
                raise ValueError(
                    f"{where} {k} ({self.names[int(e['id'])]!r}, frame {int(e['frame'])}): {n} x {m} values "
                    f"of {_GSD_TYPES[kind].itemsize} bytes at byte {location} do not lie inside the file ({self.size} bytes)"
                )
        # Frames are below the entries allocated (checked above, at most the file's size / 32),
        # so the key fits an int64. gsd 2 sorts its index by (frame, id) and finds chunks by
        # bisection: a file out of that order is one gsd would misread.
        keys = entries["frame"].astype(np.int64) * (1 << 16) + entries["id"].astype(np.int64)
        ordered = bool(np.all(np.diff(keys) > 0)) if self.v2 else len(np.unique(keys)) == len(keys)
        if not ordered or np.any(np.diff(entries["frame"].astype(np.int64)) < 0):
            raise ValueError(f"{self.path}: a corrupt GSD file: its index is out of order or names a chunk twice")
        return entries

    def exists(self, frame: int, name: str) -> bool:
        return name in self.ids and (frame, self.ids[name]) in self.chunks

    def read(self, frame: int, name: str) -> np.ndarray:
        e = self.index[self.chunks[frame, self.ids[name]]]
        dtype, n, m = _GSD_TYPES[int(e["type"])], int(e["N"]), int(e["M"])
        self.f.seek(int(e["location"]))
        data = self.f.read(n * m * dtype.itemsize)
        if len(data) != n * m * dtype.itemsize:
            raise ValueError(
                f"{self.path}: the chunk {name} of frame {frame} ends early (the file changed while read?)"
            )
        values = np.frombuffer(data, dtype=dtype).astype(dtype.newbyteorder("="))
        return values if m == 1 else values.reshape(n, m)


def _gsd_hoomd_frame(g: _GsdFile, idx: int, where: str) -> Any:
    """Frame ``idx`` of a HOOMD-schema file, as gsd.hoomd reads it, for the quantities
    granjam reads: a quantity the frame lacks is frame 0's (a per-particle or per-bond one
    only where frame 0 has as many rows), else HOOMD's default. Every array is checked to
    have the rows its ``N`` says, and ``N`` to be held by the frame's positions (or bond
    groups) before a default of N rows is made, so that no count allocates beyond the file."""
    from types import SimpleNamespace

    def chunk(name: str, rows: int | None = None, rows0: int | None = None) -> np.ndarray | None:
        if g.exists(idx, name):
            return g.read(idx, name)
        if idx != 0 and g.exists(0, name) and (rows is None or rows == rows0):
            return g.read(0, name)
        return None

    def scalar(name: str, default: int) -> int:
        value = chunk(name)
        if value is None:
            return default
        if value.size != 1 or not np.issubdtype(value.dtype, np.integer):
            raise ValueError(f"{where}: the chunk {name} is not one integer ({value.dtype} {value.shape})")
        return int(value.reshape(-1)[0])

    def rows(name: str, n: int, n0: int, width: int, dtype: type, default: float | None) -> np.ndarray:
        value = chunk(name, n, n0)
        if value is None:
            if default is None:
                if n == 0:
                    return np.zeros((0, width) if width > 1 else 0, dtype=dtype)
                raise ValueError(f"{where}: {name} is missing, for {n} rows: a frame's N must be held by the file")
            return np.full((n, width) if width > 1 else n, default, dtype=dtype)
        shape = (n, width) if width > 1 else (n,)
        if value.shape != shape:
            raise ValueError(f"{where}: the chunk {name} has shape {value.shape}, its frame's N = {n} asks for {shape}")
        return value.astype(dtype)

    def names(name: str, default: list[str]) -> list[str]:
        value = chunk(name)
        if value is None:
            return list(default)
        if value.dtype.itemsize != 1:
            raise ValueError(f"{where}: the chunk {name} is not text ({value.dtype})")
        value = value.reshape(value.shape[0], -1)
        try:
            return [bytes(row.astype(np.uint8)).split(b"\0")[0].decode("utf-8") for row in value]
        except UnicodeDecodeError:
            raise ValueError(f"{where}: the chunk {name} is not UTF-8 text") from None

    conf = SimpleNamespace(step=scalar("configuration/step", 0), dimensions=scalar("configuration/dimensions", 3))
    box = chunk("configuration/box")
    if box is not None and box.shape != (6,):
        raise ValueError(f"{where}: the chunk configuration/box has shape {box.shape}, not (6,)")
    conf.box = np.array([1, 1, 1, 0, 0, 0], dtype=np.float32) if box is None else box
    frame = SimpleNamespace(configuration=conf, log={})
    for group, width, data in (("particles", 3, "position"), ("bonds", 2, "group")):
        n0 = scalar(f"{group}/N", 0) if idx == 0 else _gsd_count(g, group)
        n = scalar(f"{group}/N", n0)
        # The positions (the bonds' groups) hold the count; the defaults below are then
        # no larger than what the file holds.
        held = rows(f"{group}/{data}", n, n0, width, np.float32 if group == "particles" else np.int64, None)
        part = SimpleNamespace(N=n, types=names(f"{group}/types", ["A"] if group == "particles" else []))
        setattr(part, data, held)
        part.typeid = rows(f"{group}/typeid", n, n0, 1, np.int64, 0)
        if group == "particles":
            part.diameter = rows("particles/diameter", n, n0, 1, np.float32, 1.0)
        setattr(frame, group, part)
    # granjam's logged quantities are each frame's own: its writer logs every one a frame
    # has in that frame. gsd.hoomd would take a quantity a frame lacks from frame 0 (the
    # exact radii of a frame of several sizes for a frame of equal disks after it), or fail
    # with a KeyError where frame 0 lacks it too.
    for name in g.names:
        if name.startswith(("log/granjam/", "log/particles/granjam/")) and g.exists(idx, name):
            frame.log[name[4:]] = g.read(idx, name)
    return frame


def _gsd_count(g: _GsdFile, group: str) -> int:
    """Frame 0's ``group/N`` (0 where it has none), as HOOMD's default for later frames."""
    if not g.exists(0, f"{group}/N"):
        return 0
    value = g.read(0, f"{group}/N")
    return int(value.reshape(-1)[0]) if value.size == 1 and np.issubdtype(value.dtype, np.integer) else -1


def _log_array(log: Mapping[str, Any], name: str, shape: tuple[int, ...], dtype: type, where: str) -> np.ndarray | None:
    """A logged quantity of a GSD frame with the shape its frame's N asks for, or None."""
    value = log.get(name)
    if value is None:
        return None
    value = np.asarray(value)
    if value.size != math.prod(shape):
        raise ValueError(f"{where}: the log chunk {name} has shape {value.shape}, the frame asks for {shape}")
    try:
        return value.astype(dtype, casting="same_kind" if np.issubdtype(dtype, np.floating) else "safe").reshape(shape)
    except TypeError:
        raise ValueError(f"{where}: the log chunk {name} is of type {value.dtype}, not {np.dtype(dtype)}") from None


def _check_gsd_budget(g: _GsdFile, indices: Iterable[int], path: str) -> None:
    """The frames to read hold at most as many particles as the file has bytes: HOOMD lets
    a frame reuse frame 0's positions, and a file of many frames reusing a large frame 0
    would otherwise be read as far more than it holds."""
    total = 0
    for i in indices:
        source = i if g.exists(i, "particles/N") else 0
        if g.exists(source, "particles/N"):
            value = g.read(source, "particles/N")
            if value.size == 1 and np.issubdtype(value.dtype, np.integer):
                total += int(value.reshape(-1)[0])
    if total > g.size:
        raise ValueError(
            f"{path}: the frames to read hold {total} particles (particles/N), more than the file's "
            f"{g.size} bytes: a corrupt GSD file, or frames that reuse frame 0 beyond what granjam reads"
        )


# -------------------------------------------------------- reading: the frames


def _gsd_frame(frame: Any, has_box: bool, path: str, index: int) -> tuple[Packing, Any]:
    """The packing of one HOOMD frame, and the checksum the frame records (or None)."""
    where = f"{path}: frame {index}"
    conf, parts, log = frame.configuration, frame.particles, frame.log
    if not has_box:
        raise ValueError(f"{where}: no box: the file has no configuration/box")
    if conf.dimensions != 2:
        raise ValueError(f"{where}: a {conf.dimensions}D frame (configuration.dimensions); a granjam packing is 2D")
    box = np.asarray(conf.box, dtype=np.float64)
    if np.any(box[3:] != 0):
        raise ValueError(
            f"{where}: the box is tilted (xy, xz, yz = {box[3:].tolist()}); granjam's box is [0, W] x [0, H]"
        )
    n = int(parts.N)
    pos32 = np.asarray(parts.position, dtype=np.float32).reshape(n, 3)
    _check_plane(pos32[:, 2], where)
    typeid = np.asarray(parts.typeid).reshape(n)
    types = list(parts.types or [])
    named = [types[t] if 0 <= t < len(types) else t for t in typeid.tolist()]
    obstacle = np.array([t == GSD_OBSTACLE_TYPE for t in named], dtype=bool).reshape(n)
    wall = np.array([t == GSD_WALL_TYPE for t in named], dtype=bool).reshape(n)
    disk = ~(obstacle | wall)
    if int(disk.sum()) > MAX_DISKS:
        raise ValueError(f"{where}: {int(disk.sum())} disks, more than the {MAX_DISKS} a packing holds")
    _check_one_kind([t for t, d in zip(named, disk) if d], "types", where)
    diameters = np.asarray(parts.diameter, dtype=np.float32).reshape(n)
    exact_radii = _log_array(log, "particles/granjam/radius", (n,), np.float64, where)
    if exact_radii is not None:
        # The writer's own arithmetic, as for the positions below.
        if not np.array_equal((2.0 * exact_radii).astype(np.float32), diameters):
            raise ValueError(
                f"{where}: particles.diameter disagrees with the exact radii logged in "
                "particles/granjam/radius: the file was changed after granjam wrote it"
            )
        radii = _radii_of(exact_radii[disk], None, where)
    else:
        radii = _radii_of(None, diameters[disk], where)
    scene_json = _log_text(log, GSD_SCENE, where)
    stored = _log_text(log, GSD_CHECKSUM, where)
    exact = [
        _log_array(log, "particles/granjam/position", (n, 2), np.float64, where),
        _log_array(log, "granjam/width", (1,), np.float64, where),
        _log_array(log, "granjam/height", (1,), np.float64, where),
    ]
    if all(x is not None for x in exact):
        xy, w, h = exact[0], float(exact[1][0]), float(exact[2][0])
        # What granjam wrote twice must agree: its box is the float32 of its width and
        # height, its step the frame's index.
        if not (box[0] == np.float32(w) and box[1] == np.float32(h)):
            raise ValueError(
                f"{where}: configuration.box {box[:2].tolist()} disagrees with granjam/width {w!r} and "
                f"granjam/height {h!r}: the file contradicts itself"
            )
        if conf.step != index:
            raise ValueError(
                f"{where}: configuration.step is {conf.step}, and granjam writes frame i at step i: "
                "the file contradicts itself"
            )
        # The writer's own arithmetic: a file whose float32 positions were changed by
        # another program after granjam wrote it no longer matches its exact coordinates.
        centred = np.stack([xy[:, 0] - 0.5 * w, xy[:, 1] - 0.5 * h], axis=1).astype(np.float32)
        if not np.array_equal(centred, pos32[:, :2]):
            raise ValueError(
                f"{where}: particles.position disagrees with the exact coordinates logged in "
                "particles/granjam/position: the file was changed after granjam wrote it"
            )
        hint = ""
    else:
        w, h = float(box[0]), float(box[1])
        xy = pos32[:, :2].astype(np.float64) + np.array([0.5 * w, 0.5 * h])
        hint = _FLOAT32_HINT
    supports = _log_array(log, "particles/granjam/supports", (n, 2), np.int64, where)
    if supports is not None:
        supports = supports[disk]
    ends = _gsd_walls(frame.bonds, wall, xy, where)
    tol = 0.0 if not hint else 1e-5 * max(w, h)  # float32 positions only: to their precision
    scene = _scene_of(scene_json, w, where) if scene_json is not None else _scene_of_walls(ends, w, tol, where)
    if scene_json is not None and not hint and scene.width != w:
        raise ValueError(
            f"{where}: the scene record's width {scene.width!r} is not granjam/width {w!r}: the file contradicts itself"
        )
    _check_obstacles(xy[obstacle], scene, where, exact=not hint)
    _check_walls(ends, scene, where, tol)
    return _packing(np.ascontiguousarray(xy[disk]), supports, scene, where, hint, radii), stored


def _log_text(log: Mapping[str, Any], name: str, where: str) -> str | None:
    """A log chunk of ASCII text (the scene's JSON, the checksum), or None."""
    value = log.get(name)
    if value is None:
        return None
    value = np.asarray(value)
    if value.dtype != np.uint8 or value.ndim != 1:
        raise ValueError(f"{where}: the log chunk {name} is not text (uint8 bytes), got {value.dtype} {value.shape}")
    try:
        return value.tobytes().decode("ascii")
    except UnicodeDecodeError:
        raise ValueError(f"{where}: the log chunk {name} is not ASCII text") from None


def _gsd_walls(bonds: Any, wall: np.ndarray, xy: np.ndarray, where: str) -> np.ndarray:
    """The walls a GSD frame holds, (K, 2, 2) ends a and b in the order of its bonds of
    type ``"wall"``: each joins two particles of type ``"wall"``, and each such particle
    is the end of one of them. Bonds of other types are not granjam's and are ignored."""
    n_ends = int(wall.sum())
    nb = int(bonds.N or 0)
    btypes = list(bonds.types or [])
    typeid = np.asarray(bonds.typeid if nb else [], dtype=np.int64).reshape(nb)
    group = np.asarray(bonds.group if nb else [], dtype=np.int64).reshape(nb, 2)
    rows = [j for j in range(nb) if typeid[j] < len(btypes) and btypes[typeid[j]] == GSD_WALL_TYPE]
    if n_ends % 2:
        raise ValueError(f"{where}: {n_ends} particles of type {GSD_WALL_TYPE!r}, an odd number: a wall has two ends")
    used = np.zeros(len(wall), dtype=np.int64)
    for j in rows:
        i0, i1 = (int(v) for v in group[j])
        if i0 == i1 or not all(0 <= i < len(wall) and wall[i] for i in (i0, i1)):
            raise ValueError(
                f"{where}: the {GSD_WALL_TYPE!r} bond {j} joins particles {i0} and {i1}, "
                f"not two ends of a wall (two particles of type {GSD_WALL_TYPE!r})"
            )
        used[[i0, i1]] += 1
    for i in np.flatnonzero(wall & (used != 1)):
        raise ValueError(
            f"{where}: the wall end particle {int(i)} is an end of {int(used[i])} {GSD_WALL_TYPE!r} bonds, "
            "not of one: each wall's two ends are joined by one bond"
        )
    return np.array([[xy[group[j, 0]], xy[group[j, 1]]] for j in rows], dtype=np.float64).reshape(-1, 2, 2)


def _check_walls(ends: np.ndarray, scene: Scene, where: str, tol: float) -> None:
    """The walls a file holds are its scene's segments (its walls, then its polygons'
    faces), end a to end b in the same order (exactly, or within ``tol`` for float32
    positions); a file holding none keeps its scene's (the walls of a file an earlier
    granjam wrote are in its scene record only)."""
    want = np.array([[w.a, w.b] for w in scene.segments], dtype=np.float64).reshape(-1, 2, 2)
    if not len(ends):
        return
    same = len(ends) == len(want) and (
        np.array_equal(ends, want) if not tol else np.allclose(ends, want, rtol=0, atol=tol)
    )
    if not same:
        raise ValueError(
            f"{where}: the file's {len(ends)} walls ({GSD_WALL_TYPE!r} particles joined by {GSD_WALL_TYPE!r} bonds) "
            f"are not the {len(want)} walls of its scene (its walls, then its polygons' faces), end a to end b in "
            "their order"
        )


def _scene_of_walls(ends: np.ndarray, width: float, tol: float, where: str) -> Scene:
    """A file without a scene record: the closed box of its width with the walls it holds
    (their ends within ``tol`` of the box's walls or base put on them, so that float32
    positions give back the ends a scene requires there)."""
    if not len(ends):
        return _scene_of(None, width, where)
    ends = ends.copy()
    if tol:
        for value, axis in ((0.0, 0), (width, 0), (0.0, 1)):
            near = np.abs(ends[..., axis] - value) <= tol
            ends[..., axis][near] = value
    try:
        return Scene(width, walls=[Wall(tuple(a), tuple(b)) for a, b in ends])
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}: the file's walls make no granjam scene: {exc}") from None


def read_gsd(path: str | os.PathLike, frame: int | None = None) -> list[Packing] | Packing:
    """Read packings from a HOOMD-schema GSD file (:func:`write_gsd`'s, or HOOMD-blue's).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    frame : int, optional
        The frame to read (negative counts from the end). Default: every frame.

    Returns
    -------
    list of Packing, or Packing
        One packing per frame, or the packing of ``frame``.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not GSD, or a frame holds no granjam packing (see the module's
        "Reading"), or ``frame`` does not exist.
    TypeError
        If ``path`` or ``frame`` has the wrong type.

    Warns
    -----
    MissingSupportsWarning
        For a frame without ``particles/granjam/supports`` in its log.
    UnverifiedFileWarning
        For a file whose frames carry no ``granjam/checksum`` (one warning per call).

    Notes
    -----
    A frame must be 2D (``configuration.dimensions`` 2, z = 0) with an untilted box and
    one particle type for its disks (besides ``"obstacle"`` and ``"wall"``). Where granjam logged the exact coordinates
    (``particles/granjam/position``, ``granjam/width``, ``granjam/height``) they are
    read, and checked against the float32 ``particles.position``; otherwise a disk at
    ``(x, y)`` of HOOMD's centred box is at ``(x + Lx/2, y + Ly/2)`` in granjam's, in
    float32 precision. The scene is the ``granjam/scene`` chunk, else the closed box of
    width ``granjam/width`` or ``Lx``. Particles of type ``"obstacle"`` and ``"wall"``
    are the scene's obstacles and walls, not disks: wall j is the j-th bond of type
    ``"wall"``, from its group's first particle (end a) to its second (end b). They must be
    the scene's segments, its walls then its polygons' faces (exactly where the float64
    coordinates are logged, else to float32 precision); a file without a scene record
    gets the segments it holds as walls (ends within float32 precision of the box's walls
    or base put on them), and one whose record has walls or polygons but that holds no
    wall particles (as granjam wrote before walls were exported) keeps the record's. Bonds
    of other types are ignored.

    The file is read by granjam itself, not by ``gsd`` (which is needed only to write): its
    index is checked against the file's size before any chunk is read, a quantity a frame
    lacks is frame 0's or HOOMD's default as ``gsd.hoomd`` gives it (granjam's logged
    quantities excepted: each frame's own), and a frame's ``particles/N`` must be held by
    its positions. A granjam frame's ``granjam/checksum`` is checked, and its box, scene
    width and step against ``granjam/width``, ``granjam/height`` and its index.
    """
    path = _read_path(path)
    frame = _as_frame_index(frame)
    packings, checks = [], []
    with open(path, "rb") as f:
        g = _GsdFile(f, path)
        if g.schema != "hoomd":
            raise ValueError(f"{path}: a GSD file of schema {g.schema!r}, not HOOMD's")
        has_box = g.nframes > 0 and g.exists(0, "configuration/box")
        if g.nframes and not has_box:
            raise ValueError(f"{path}: frame 0: no box: the file has no configuration/box")
        indices = range(g.nframes) if frame is None else [_pick(list(range(g.nframes)), frame, path)]
        _check_gsd_budget(g, indices, path)
        for i in indices:
            where = f"{path}: frame {i}"
            # A damaged value can be inf or NaN, or overflow the float32 cross-check: the
            # comparisons then fail and the core refuses what is not finite, so numpy's
            # warnings on the way would only be noise (an error, where warnings are errors).
            with np.errstate(all="ignore"):
                packing, stored = _gsd_frame(_gsd_hoomd_frame(g, i, where), has_box, path, i)
            packings.append(packing)
            checks.append((packing, stored, i, where))
    if not packings and frame is None:
        raise ValueError(f"{path}: the GSD file has no frames")
    _verify(checks, g.nframes, path)
    return packings if frame is None else packings[0]
