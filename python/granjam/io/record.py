"""What every file granjam writes records beside its disks, in one place for every format: the
scene (its canonical JSON, and the fixed bodies a format also holds as particles), the
box's height, the arch ids, and the checksum of what a reader gives back; the warnings a
reader gives when a file lacks the supports or the checksum; and how a file is written
(whole, by a rename, its floats in the shortest text that reads back as the same
float64). The names each format gives the record are here too (:data:`CHECKSUM_FIELD`,
:data:`GSD_SCENE`, :data:`GSD_CHECKSUM`); see :mod:`granjam.io`, "The scene" and
"Checksums"."""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import struct
import tempfile
import warnings
from collections.abc import Iterator

import numpy as np

from .. import _core
from .._checks import as_real
from ..arch_analysis import arches as _arches
from ..packing import NONE, Packing
from ..scene import Scene
from .checks import (
    _check_packing,
)


class MissingSupportsWarning(UserWarning):
    """A file read holds no supports: the packing's supports are all :data:`granjam.NONE`.
    Also raised when :func:`write_lammps_data` writes, by default, a file without the
    supports a packing has.

    Such a packing has no arches (:func:`granjam.arches` finds none) and is not a deposit.
    A warning of its own class rather than a silent attribute, so that a study of
    arches cannot run on it unnoticed, and so it can be silenced by class where
    positions alone are wanted.
    """


class UnverifiedFileWarning(UserWarning):
    """A file read carries no checksum of granjam's, so nothing shows that it holds what was
    written: another program's file, or one granjam wrote before it wrote checksums
    (0.2.0 and earlier). It is read as it is, with every check a reader makes, and this
    warning says so once per file read.

    A warning of its own class, as :class:`MissingSupportsWarning`, so that a pipeline that
    must read only granjam's verified files can turn it into an error
    (``warnings.simplefilter("error", UnverifiedFileWarning)``), and one that reads other
    programs' files can silence it by class.
    """


CHECKSUM_FIELD = "checksum"
"""The name of the checksum record: an extended XYZ key, a LAMMPS title's ``checksum=``,
and (as :data:`GSD_CHECKSUM`) a GSD log chunk."""


_CHECKSUM = re.compile(r"^sha256:[0-9a-f]{64}$")


GSD_SCENE = "granjam/scene"
"""The GSD log chunk holding the scene's JSON, as uint8 bytes."""


GSD_CHECKSUM = "granjam/checksum"
"""The GSD log chunk holding a frame's checksum (``sha256:`` and 64 hex digits), as uint8 bytes."""


# ------------------------------------------------------------------ checksums


def _checksum(packing: Packing, frame: int, n_frames: int, supports: np.ndarray | None = None) -> str:
    """The checksum of what a reader gives back for frame ``frame`` of ``n_frames``: the
    positions as float64, the supports (``supports``, else the packing's), the radii (as a
    reader gives them: exactly 0.5 for sizes within the contact tolerance of it) and the
    scene's canonical JSON, with the frame's place in its file (so that a lost, repeated or
    reordered frame is seen). SHA-256 of their little-endian bytes, as ``sha256:<hex>``."""
    sup = packing.supports if supports is None else supports
    radii = packing.radii
    if np.all(np.abs(radii - 0.5) <= _core.CONTACT_TOL):
        radii = np.full(len(radii), 0.5)
    digest = hashlib.sha256(b"granjam packing checksum 1\0")
    digest.update(struct.pack("<qqq", frame, n_frames, len(packing)))
    digest.update(np.ascontiguousarray(packing.positions, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(sup, dtype="<i8").tobytes())
    digest.update(np.ascontiguousarray(radii, dtype="<f8").tobytes())
    digest.update(packing.scene.to_json().encode("utf-8"))
    return "sha256:" + digest.hexdigest()


def _verify(frames: list[tuple[Packing, str | None, int, str]], n_frames: int, path: str) -> None:
    """Check each frame read against the checksum it records; a frame without one is read
    as it is, and one :class:`UnverifiedFileWarning` for the file says so."""
    unverified = []
    for packing, stored, index, where in frames:
        if stored is None:
            unverified.append(index)
            continue
        if not _CHECKSUM.match(stored):
            raise ValueError(
                f"{where}: the {CHECKSUM_FIELD} record {stored[:80]!r} is not 'sha256:' and 64 hex digits: "
                "the file was damaged"
            )
        if _checksum(packing, index, n_frames) != stored:
            raise ValueError(
                f"{where}: the file was damaged: what it holds (positions, supports, radii, scene, or its frames) "
                f"does not match the {CHECKSUM_FIELD} granjam wrote in it. If another program changed it on "
                f"purpose, remove the {CHECKSUM_FIELD} record to read it as that program's file, unverified"
            )
    if unverified:
        said = "it" if len(unverified) == len(frames) else f"frame(s) {unverified[:5]}"
        warnings.warn(
            f"{path}: {said} carries no granjam checksum (another program's file, or one granjam 0.2.0 or "
            "earlier wrote): read as it is, unverified",
            UnverifiedFileWarning,
            stacklevel=3,
        )


# ------------------------------------------ the scene, the box and the arches


def _scene_of(scene_json: str | None, width: float | None, where: str) -> Scene:
    """The scene a file records (its JSON), else the closed box of the file's width."""
    if scene_json is not None:
        try:
            return Scene.from_json(scene_json)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{where}: the scene record is not a granjam scene: {exc}") from None
    if width is None:
        raise ValueError(f"{where}: no box: the file gives no width for the packing's box")
    return Scene(width)


def _obstacle_centres(scene: Scene) -> np.ndarray:
    """The centres of the scene's obstacles, (M, 2)."""
    return np.array([[o.x, o.y] for o in scene.obstacles], dtype=np.float64).reshape(-1, 2)


def _wall_ends(scene: Scene) -> np.ndarray:
    """Each segment's ends a and b in turn, (2K, 2): the scene's walls, then its polygons'
    faces (:attr:`Scene.segments`, segment k the support code ``wall_code(k)``)."""
    return np.array([end for wall in scene.segments for end in (wall.a, wall.b)], dtype=np.float64).reshape(-1, 2)


def _check_obstacles(centres: np.ndarray, scene: Scene, where: str, exact: bool) -> None:
    """The obstacle particles of a file are its scene's obstacles (exactly, or to the
    float32 of GSD positions when ``exact`` is False)."""
    want = _obstacle_centres(scene)
    same = len(centres) == len(want) and (
        np.array_equal(centres, want) if exact else np.allclose(centres, want, rtol=0, atol=1e-5 * scene.width)
    )
    if not same:
        raise ValueError(
            f"{where}: the file's {len(centres)} obstacle particles are not the {len(want)} obstacles of its scene"
        )


def _packing(
    positions: np.ndarray,
    supports: np.ndarray | None,
    scene: Scene,
    where: str,
    hint: str = "",
    radii: np.ndarray | None = None,
) -> Packing:
    """The Packing of a frame read, checked; no supports is a MissingSupportsWarning."""
    if supports is None:
        warnings.warn(
            f"{where} holds no supports: every support is NONE, so the packing has no arches and is no deposit",
            MissingSupportsWarning,
            stacklevel=3,
        )
        supports = np.full((len(positions), 2), NONE, dtype=np.int64)
    try:
        return Packing(positions, supports, scene, radii=radii)
    except (ValueError, TypeError) as exc:
        # The hint is on how rounding in another program's file can cause an overlap.
        said = str(exc)
        raise ValueError(f"{where}: {said}{hint if 'overlap' in said else ''}") from None


def _top(packing: Packing) -> float:
    pos = packing.positions
    top = float((pos[:, 1] + packing.radii).max()) if len(pos) else 1.0
    # A wall's ends (and a polygon's vertices, its faces' ends) are particles of the GSD
    # file: its box reaches the highest (a scene without them keeps the top of its disks,
    # and its files are as before).
    walls = packing.scene.segments
    return max([top] + [end[1] for wall in walls for end in (wall.a, wall.b)]) if walls else top


def box_height(packing: Packing, height: float | None = None) -> float:
    """The height ``H`` of the box a packing is exported in.

    Parameters
    ----------
    packing : Packing
    height : float, optional
        The height wanted. Default: the top of the highest disk, ``max(y + r)``
        (``max(y) + 0.5`` for equal disks; 1.0 for a packing without disks), or the
        highest end of a wall or vertex of a polygon of the scene where that is higher (a
        hopper's walls reach up to the box's walls, and the files hold their ends).

    Raises
    ------
    TypeError
        If ``packing`` is not a Packing or ``height`` not a real number.
    ValueError
        If ``height`` is not finite or is below the top of the highest disk (or wall end).
    """
    top = _top(_check_packing(packing))
    if height is None:
        return top
    h = as_real(height, "height")
    if not h >= top:
        what = (
            "disk or wall end"
            if packing.scene.walls
            else "disk or polygon vertex"
            if packing.scene.polygons
            else "disk"
        )
        raise ValueError(f"height must be at least the top of the highest {what}, {top!r}, got {h!r}")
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


# -------------------------------------------------------------- atomic writes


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
