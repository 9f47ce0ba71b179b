"""The :class:`Packing`: disk centres, radii and supporting contacts in a scene (:class:`granjam.Scene`)."""

from __future__ import annotations

import numpy as np

from . import _core
from ._checks import as_positions, as_width
from .scene import Scene, as_scene

NONE: int = _core.NONE
"""Support code: no support."""
BASE: int = _core.BASE
"""Support code: the flat base at ``y = 0``."""
LEFT_WALL: int = _core.LEFT_WALL
"""Support code: the wall at ``x = 0``."""
RIGHT_WALL: int = _core.RIGHT_WALL
"""Support code: the wall at ``x = width``."""
FIRST_OBSTACLE: int = _core.FIRST_OBSTACLE
"""Support code of the scene's obstacle 0; obstacle ``k`` is ``FIRST_OBSTACLE - k``
(:func:`obstacle_code`)."""
FIRST_WALL: int = _core.FIRST_WALL
"""Support code of the scene's wall 0 (``-2**33``); wall ``k`` is ``FIRST_WALL - k``
(:func:`wall_code`), a range below every obstacle code."""

__all__ = [
    "NONE",
    "BASE",
    "LEFT_WALL",
    "RIGHT_WALL",
    "FIRST_OBSTACLE",
    "FIRST_WALL",
    "Packing",
    "as_positions",
    "as_width",
    "as_radii",
    "obstacle_code",
    "wall_code",
]


def obstacle_code(k: int) -> int:
    """The support code of the scene's obstacle ``k`` (``-5 - k``)."""
    return FIRST_OBSTACLE - int(k)


def wall_code(k: int) -> int:
    """The support code of the scene's wall ``k`` (``-2**33 - k``)."""
    return FIRST_WALL - int(k)


def _as_supports(supports: object, n: int, obstacles: int = 0, walls: int = 0) -> np.ndarray:
    arr = np.asarray(supports)
    if arr.dtype == object or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"supports must be an integer array, got dtype {arr.dtype}")
    if arr.shape != (n, 2):
        if not (n == 0 and arr.size == 0):
            raise ValueError(f"supports must have shape ({n}, 2) to match positions, got {arr.shape}")
        arr = arr.reshape(0, 2)
    arr = np.array(arr, dtype=np.int64, order="C", copy=True)
    is_wall = (arr <= FIRST_WALL) & (arr > FIRST_WALL - walls)
    bad = (arr >= n) | ((arr < RIGHT_WALL) & (arr <= FIRST_OBSTACLE - obstacles) & ~is_wall)
    if bad.any():
        i = int(np.flatnonzero(bad.any(axis=1))[0])
        named = f", or an obstacle's {FIRST_OBSTACLE} - k for k in [0, {obstacles})" if obstacles else ""
        named += f", or a wall's {FIRST_WALL} - k for k in [0, {walls})" if walls else ""
        raise ValueError(
            f"supports[{i}] = {arr[i].tolist()}: a support is a disk index in [0, {n}) "
            f"or NONE={NONE}, BASE={BASE}, LEFT_WALL={LEFT_WALL}, RIGHT_WALL={RIGHT_WALL}{named}"
        )
    return arr


UNIT_RADIUS = 0.5
"""The radius of equal disks (diameter 1, the paper's)."""


def as_radii(radii: object, n: int) -> np.ndarray:
    """``radii`` as a C-contiguous float64 array of shape ``(n,)`` (a copy); ``None``
    gives all :data:`UNIT_RADIUS`. Values are checked by the core (finite, a diameter of at
    least 1/16, at most the box's width, largest over smallest at most 10)."""
    if radii is None:
        return np.full(n, UNIT_RADIUS, dtype=np.float64)
    arr = np.asarray(radii)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"radii must be a real array, got dtype {arr.dtype}")
    if arr.shape != (n,):
        raise ValueError(f"radii must have shape ({n},) to match positions, got {arr.shape}")
    return np.array(arr, dtype=np.float64, order="C", copy=True)


class Packing:
    """Disks in a scene (a box with a flat base at ``y = 0`` and walls at ``x = 0`` and
    ``x = width``, and the scene's obstacles and inclined walls in it), with each disk's
    first and second supporting contact.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Disk centres ``(x, y)``; each must lie inside the box
        (``0.5 <= x <= width - 0.5``, ``y >= 0.5``) and no two disks may overlap by more
        than the contact tolerance (1e-9 diameters).
    supports : array_like of int, shape (N, 2)
        First and second supporting contact of each disk: a disk index, one of
        :data:`NONE`, :data:`BASE`, :data:`LEFT_WALL`, :data:`RIGHT_WALL`, or the
        scene's obstacle ``k`` as :func:`obstacle_code` ``(k)`` (``-5 - k``), or its
        wall ``k`` as :func:`wall_code` ``(k)`` (``-2**33 - k``).
    scene : Scene or float
        The scene the disks stand in (:class:`granjam.Scene`), or the width of its box
        in diameters (at least 1).
    radii : array_like, shape (N,), optional
        The radius of each disk; default all 0.5 (diameter 1, the paper's equal disks).
        A centre must then lie at least its radius inside the box, and two disks no
        closer than the sum of their radii (``docs/reference/model.md``, "Disks of
        several sizes": each diameter at least 1/16, the largest at most 10 times the
        smallest).

    Raises
    ------
    TypeError
        If an argument has the wrong type or dtype.
    ValueError
        If shapes disagree, a value is not finite, a centre is outside the box, two disks
        overlap, or a support names no disk.

    Notes
    -----
    The arrays are stored as read-only copies. A packing need not be deposited; use
    :meth:`check_deposited` to verify the invariants of a deposit.
    """

    __slots__ = ("_positions", "_supports", "_scene", "_radii", "_equal")

    def __init__(self, positions: object, supports: object, scene: Scene | float, radii: object = None) -> None:
        self._scene = as_scene(scene)
        self._positions = as_positions(positions)
        self._supports = _as_supports(
            supports, len(self._positions), len(self._scene.obstacles), len(self._scene.segments)
        )
        self._radii = as_radii(radii, len(self._positions))
        self._equal = bool(np.all(self._radii == UNIT_RADIUS))
        _core.check_packing(self._positions, self._supports, self._scene.to_dict(), False, self._core_radii)
        self._positions.setflags(write=False)
        self._supports.setflags(write=False)
        self._radii.setflags(write=False)

    @classmethod
    def _trusted(
        cls, positions: np.ndarray, supports: np.ndarray, scene: Scene, radii: np.ndarray | None = None
    ) -> "Packing":
        """A packing from arrays the core produced in ``scene`` (no copies, no checks;
        ``radii`` None for equal disks of diameter 1)."""
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a granjam.Scene, got {type(scene).__name__}")
        self = object.__new__(cls)
        if radii is None:
            radii = np.full(len(positions), UNIT_RADIUS, dtype=np.float64)
        positions.setflags(write=False)
        supports.setflags(write=False)
        radii.setflags(write=False)
        self._positions, self._supports, self._scene = positions, supports, scene
        self._radii, self._equal = radii, bool(np.all(radii == UNIT_RADIUS))
        return self

    @property
    def radii(self) -> np.ndarray:
        """The radius of each disk, a read-only (N,) float64 array (all 0.5 for the
        paper's equal disks of diameter 1)."""
        return self._radii

    @property
    def _core_radii(self) -> np.ndarray | None:
        """The radii as the core takes them: ``None`` when every disk has radius 0.5
        (the paper's path, which then takes no array), else :attr:`radii`."""
        return None if self._equal else self._radii

    @property
    def positions(self) -> np.ndarray:
        """Disk centres, a read-only (N, 2) float64 array."""
        return self._positions

    @property
    def supports(self) -> np.ndarray:
        """First and second supporting contacts, a read-only (N, 2) int64 array."""
        return self._supports

    @property
    def width(self) -> float:
        """Width of the box, in diameters (``scene.width``)."""
        return self._scene.width

    @property
    def scene(self) -> Scene:
        """The scene the disks stand in."""
        return self._scene

    def __len__(self) -> int:
        return len(self._positions)

    def __repr__(self) -> str:
        top = float(self._positions[:, 1].max()) if len(self) else 0.0
        openings = f", openings={list(self._scene.openings)!r}" if self._scene.openings else ""
        obstacles = f", obstacles={len(self._scene.obstacles)}" if self._scene.obstacles else ""
        walls = f", walls={len(self._scene.walls)}" if self._scene.walls else ""
        walls += f", polygons={len(self._scene.polygons)}" if self._scene.polygons else ""
        sizes = "" if self._equal else f", diameters={2 * self._radii.min():g}..{2 * self._radii.max():g}"
        return f"Packing(n={len(self)}, width={self._scene.width}{openings}{obstacles}{walls}{sizes}, top={top:.3f})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Packing):
            return NotImplemented
        return (
            self._scene == other._scene
            and np.array_equal(self._positions, other._positions)
            and np.array_equal(self._supports, other._supports)
            and np.array_equal(self._radii, other._radii)
        )

    __hash__ = None  # type: ignore[assignment]

    def check_deposited(self) -> None:
        """Raise ValueError unless this is a valid deposit.

        A deposit has every disk stable (on the base, or on two supports on opposite
        sides of its centre, the first a disk strictly below it), every support touching
        its disk within 1e-9 (at the sum of the radii), every centre inside the box, and
        no overlaps.
        """
        _core.check_packing(self._positions, self._supports, self._scene.to_dict(), True, self._core_radii)

    def to_ase(self, *, arches: bool = True, height: float | None = None):  # -> ase.Atoms
        """This packing as an ``ase.Atoms`` (:func:`granjam.io.to_ase`: one atom ``X`` per
        disk at ``(x, y, 0)``, the supports, radii and scene as arrays and info).

        Parameters
        ----------
        arches : bool, default True
            Also set each disk's arch id (``arrays["arch_id"]``).
        height : float, optional
            The cell's height; default the top of the highest disk.

        Returns
        -------
        ase.Atoms
            The atoms; :meth:`from_ase` gives this packing back exactly.

        Raises
        ------
        ImportError
            If ASE is not installed (``pip install ase``).
        """
        from .io import to_ase

        return to_ase(self, arches=arches, height=height)

    @classmethod
    def from_ase(cls, atoms: object) -> "Packing":
        """The packing an ``ase.Atoms`` holds (:func:`granjam.io.from_ase`).

        Parameters
        ----------
        atoms : ase.Atoms
            Atoms of one kind at ``z = 0``, as :meth:`to_ase` makes them or ASE reads
            them from a granjam file.

        Returns
        -------
        Packing
            The packing, its supports from ``arrays["supports"]`` (all NONE, with a
            :class:`granjam.io.MissingSupportsWarning`, when there are none). The
            errors are :func:`granjam.io.from_ase`'s: ImportError without ASE,
            ValueError for atoms that are no granjam packing.
        """
        from .io import from_ase

        return from_ase(atoms)

    def is_deposited(self) -> bool:
        """True when :meth:`check_deposited` passes."""
        try:
            self.check_deposited()
        except ValueError:
            return False
        return True
