"""What the kernels return, and the checks of their arguments that the Rust front end
and the pure-Python reference kernel share: the :class:`Discharge` record, the arch
table, and the opening and disks a discharge takes. A value module: it imports only the
other values (:mod:`granjam.packing`, :mod:`granjam.scene`), so the reference kernel,
the executable specification, depends on no part of the production front end."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .packing import Packing
from .scene import Opening, Scene, _as_opening

__all__ = [
    "DISCHARGE_STREAMS",
    "Discharge",
    "arch_frame",
    "arch_reach",
    "as_streams",
    "checked_discharge_args",
    "opening_for",
    "openings_for",
]

DISCHARGE_STREAMS = ("by_identity", "by_index")
"""How discharges pick their random streams (``rust/streams.rs``): ``"by_identity"``
(the default), by the packing's index in its set and the opening's exact width and
centre, whatever else is listed; ``"by_index"``, by the position ``packing *
len(openings) + i`` in the lists, the scheme of granjam 0.1 that studies recorded before
December 2026 drew from, kept so that they resume and replay bit for bit."""


def as_streams(value: object) -> str:
    """A name of :data:`DISCHARGE_STREAMS`, checked."""
    if not isinstance(value, str):
        raise TypeError(f"discharge streams must be a string, one of {DISCHARGE_STREAMS}, got {type(value).__name__}")
    if value not in DISCHARGE_STREAMS:
        raise ValueError(f"discharge streams must be one of {DISCHARGE_STREAMS}, got {value!r}")
    return value


@dataclass(eq=False)
class Discharge:
    """The outcome of one discharge.

    Attributes
    ----------
    avalanche_size : int
        Number of disks that left the box (s), by every opening.
    jammed : bool
        Whether the flow was stopped by a structure over the opening; with several
        openings, over every one of them (:attr:`blocked`).
    packing : Packing
        The disks left in the box, at rest (re-indexed; see ``kept``), in the input's scene.
    blocking_arch : numpy.ndarray
        Indices in ``packing`` of the blocking arch, left to right (empty if not jammed):
        the arch containing the lowest disk whose centre is over the opening, or that
        disk alone when it belongs to no arch. With several openings, the disks of every
        opening's blocking arch (:attr:`blocking_arches`), each once, in the openings'
        order: what must be removed to unblock them all (not empty when only some
        openings are blocked).
    blocking_span : float
        Horizontal span of the blocking arch (0 for a single disk); with several
        openings, the largest of :attr:`blocking_spans`.
    exited : numpy.ndarray
        Indices in the input packing of the disks that left, in the order they left.
    kept : numpy.ndarray
        Indices in the input packing of the disks left: ``packing`` disk ``k`` is input
        disk ``kept[k]``.
    aperture, center : float
        The opening (:attr:`opening`); NaN when several openings were open.
    moves : int
        Moves of the dynamics.
    openings : tuple of Opening
        Every opening open in the discharge, left to right (one, usually).
    exit_openings : numpy.ndarray
        Aligned with ``exited``: the index in :attr:`openings` of the opening each disk
        left by.
    exit_positions : numpy.ndarray
        Aligned with ``exited``, shape (s, 2): where each disk was on its last move,
        its centre over its opening and within one step above the level it leaves at
        (``y = 0.5`` under ``exit_rule="at_base"``, ``-0.5`` under ``"fall_through"``).
    blocking_arches : list of numpy.ndarray
        One per opening: its blocking arch, indices in ``packing`` left to right (the
        arch containing the lowest disk whose centre is over that opening, or that disk
        alone), empty when nothing is over it (it is not blocked).
    blocking_spans : numpy.ndarray
        One per opening: the span of its blocking arch (0 when none).
    """

    avalanche_size: int
    jammed: bool
    packing: Packing
    blocking_arch: np.ndarray
    blocking_span: float
    exited: np.ndarray
    kept: np.ndarray
    aperture: float
    center: float
    moves: int = 0
    openings: tuple[Opening, ...] = ()
    exit_openings: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    exit_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    blocking_arches: list[np.ndarray] = field(default_factory=list)
    blocking_spans: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def opening(self) -> Opening:
        """The opening the disks left through (a ValueError when several were open:
        see :attr:`openings`)."""
        if len(self.openings) > 1:
            raise ValueError(f"the discharge opened {len(self.openings)} openings; see Discharge.openings")
        return Opening(self.aperture, self.center)

    @property
    def avalanche_by_opening(self) -> np.ndarray:
        """How many disks left by each opening (of :attr:`openings`); they sum to
        :attr:`avalanche_size`."""
        return np.bincount(self.exit_openings, minlength=max(len(self.openings), 1)).astype(np.int64)

    @property
    def blocked(self) -> np.ndarray:
        """Per opening, whether a structure over it stopped the flow there (its
        blocking arch is not empty); :attr:`jammed` is that every one is."""
        return np.array([len(a) > 0 for a in self.blocking_arches], dtype=bool)

    @property
    def blocking_k(self) -> int:
        """Number of disks in the blocking arch (0 if not jammed)."""
        return len(self.blocking_arch)

    def __repr__(self) -> str:
        if len(self.openings) > 1:
            return (
                f"Discharge(openings={list(self.openings)}, s={self.avalanche_size} "
                f"{self.avalanche_by_opening.tolist()}, jammed={self.jammed}, blocked={self.blocked.tolist()})"
            )
        return (
            f"Discharge(D={self.aperture}, s={self.avalanche_size}, jammed={self.jammed}, "
            f"blocking k={self.blocking_k}, span={self.blocking_span:.3f})"
        )


def opening_for(scene: Scene, aperture: object = None, center: object = None, opening: object = None) -> Opening:
    """The opening a call opens in ``scene``, placed and checked: ``opening`` (an
    :class:`Opening` or a width), or the shorthand ``aperture`` and ``center``
    (``None``: the middle of the base), or else the scene's one opening. The one place
    a shorthand becomes an :class:`Opening`."""
    if opening is not None:
        if aperture is not None or center is not None:
            raise ValueError("give the opening as opening= or as aperture= and center=, not both")
        return _as_opening(opening).placed(scene.width)
    if aperture is None:
        if center is not None:
            raise ValueError("center= needs aperture= (the opening's width)")
        return scene.opening
    from ._checks import as_real

    d = as_real(aperture, "aperture")
    if d <= 0:
        raise ValueError(f"aperture must be > 0, got {d}")
    c = None if center is None else as_real(center, "center")
    return Opening(d, c).placed(scene.width)


def openings_for(
    scene: Scene, aperture: object = None, center: object = None, opening: object = None, openings: object = None
) -> tuple[Opening, ...]:
    """The openings a discharge opens at once in ``scene``, placed and checked:
    ``openings`` (left to right, not overlapping, each on the base; checked as a
    scene's openings), or the one of :func:`opening_for` when ``opening`` or
    ``aperture`` is given, or else every opening of the scene."""
    if openings is not None:
        if aperture is not None or center is not None or opening is not None:
            raise ValueError("give the openings as openings= alone, not with opening=, aperture= or center=")
        if isinstance(openings, (str, bytes, Opening)) or not hasattr(openings, "__iter__"):
            raise TypeError(f"openings must be a list of openings, got {type(openings).__name__}")
        placed = tuple(_as_opening(o).placed(scene.width) for o in openings)  # type: ignore[attr-defined]
        if not placed:
            raise ValueError("openings= must hold at least one opening")
        # The scene's rules: on the base, left to right, not overlapping (the core's message).
        return scene.with_openings(placed).openings
    if opening is None and aperture is None and center is None:
        if not scene.openings:
            raise ValueError(
                "a discharge needs an opening: the scene has 0 openings; give opening=, aperture= or openings="
            )
        return scene.openings
    return (opening_for(scene, aperture, center, opening),)


def checked_discharge_args(
    packing: object,
    aperture: object,
    center: object,
    remove: object,
    opening: object = None,
    openings: object = None,
) -> tuple[tuple[Opening, ...], list[int]]:
    """The checked openings (open at once) and the disks to remove (sorted, unique) of
    a discharge of ``packing``."""
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    placed = openings_for(packing.scene, aperture, center, opening, openings)
    remove = np.asarray(remove)
    if remove.size and not np.issubdtype(remove.dtype, np.integer):
        raise TypeError(f"remove must be disk indices, got dtype {remove.dtype}")
    if remove.size and (remove.min() < 0 or remove.max() >= len(packing)):
        raise ValueError(f"remove must be indices in [0, {len(packing)})")
    return placed, [int(i) for i in np.unique(remove)]


def arch_frame(
    members: np.ndarray, offsets: np.ndarray, spans: np.ndarray, radii: np.ndarray | None = None
) -> pd.DataFrame:
    """The table of :func:`granjam.arches` from flat members, offsets and spans (as the
    core returns them; the reference kernel builds the same arrays), and the disks'
    ``radii`` (``None``: all 0.5) for each arch's ``reach``."""
    groups = [members[offsets[i] : offsets[i + 1]] for i in range(len(spans))]
    left = np.array([g[0] for g in groups], dtype=np.int64)
    right = np.array([g[-1] for g in groups], dtype=np.int64)
    return pd.DataFrame(
        {
            "k": np.diff(offsets).astype(np.int64),
            "span": spans,
            "members": groups,
            "left": left,
            "right": right,
            "reach": arch_reach(spans, left, right, radii),
        }
    )


def arch_reach(spans: np.ndarray, left: np.ndarray, right: np.ndarray, radii: np.ndarray | None) -> np.ndarray:
    """The widest opening each arch can bridge: its span plus the radii of its two end
    disks (``docs/reference/model.md``, "Arches"): the paper's "an arch of span x can jam
    an opening of width x + d" among disks of several sizes, ``span + 1`` among equal
    disks."""
    spans = np.asarray(spans, dtype=np.float64)
    if radii is None:
        return spans + 1.0
    return spans + radii[left] + radii[right]
