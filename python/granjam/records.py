"""What the kernels return, and the checks of their arguments that the Rust front end
and the pure-Python reference kernel share: the :class:`Discharge` record, the arch
table, and the opening and disks a discharge takes. A value module: it imports only the
other values (:mod:`granjam.packing`, :mod:`granjam.scene`), so the reference kernel,
the executable specification, depends on no part of the production front end."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .packing import Packing
from .scene import Opening, Scene, _as_opening

__all__ = ["DISCHARGE_STREAMS", "Discharge", "arch_frame", "as_streams", "checked_discharge_args", "opening_for"]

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
        Number of disks that left the box (s).
    jammed : bool
        Whether a structure over the opening stopped the flow.
    packing : Packing
        The disks left in the box, at rest (re-indexed; see ``kept``), in the input's scene.
    blocking_arch : numpy.ndarray
        Indices in ``packing`` of the blocking arch, left to right (empty if not jammed):
        the arch containing the lowest disk whose centre is over the opening, or that
        disk alone when it belongs to no arch.
    blocking_span : float
        Horizontal span of the blocking arch (0 for a single disk).
    exited : numpy.ndarray
        Indices in the input packing of the disks that left, in the order they left.
    kept : numpy.ndarray
        Indices in the input packing of the disks left: ``packing`` disk ``k`` is input
        disk ``kept[k]``.
    aperture, center : float
        The opening (:attr:`opening`).
    moves : int
        Moves of the dynamics.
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

    @property
    def opening(self) -> Opening:
        """The opening the disks left through."""
        return Opening(self.aperture, self.center)

    @property
    def blocking_k(self) -> int:
        """Number of disks in the blocking arch (0 if not jammed)."""
        return len(self.blocking_arch)

    def __repr__(self) -> str:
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


def checked_discharge_args(
    packing: object, aperture: object, center: object, remove: object, opening: object = None
) -> tuple[Opening, list[int]]:
    """The checked opening and the disks to remove (sorted, unique) of a discharge of
    ``packing``."""
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    placed = opening_for(packing.scene, aperture, center, opening)
    remove = np.asarray(remove)
    if remove.size and not np.issubdtype(remove.dtype, np.integer):
        raise TypeError(f"remove must be disk indices, got dtype {remove.dtype}")
    if remove.size and (remove.min() < 0 or remove.max() >= len(packing)):
        raise ValueError(f"remove must be indices in [0, {len(packing)})")
    return placed, [int(i) for i in np.unique(remove)]


def arch_frame(members: np.ndarray, offsets: np.ndarray, spans: np.ndarray) -> pd.DataFrame:
    """The table of :func:`granjam.arches` from flat members, offsets and spans (as the
    core returns them; the reference kernel builds the same arrays)."""
    groups = [members[offsets[i] : offsets[i + 1]] for i in range(len(spans))]
    return pd.DataFrame(
        {
            "k": np.diff(offsets).astype(np.int64),
            "span": spans,
            "members": groups,
            "left": [g[0] for g in groups] if groups else np.array([], dtype=np.int64),
            "right": [g[-1] for g in groups] if groups else np.array([], dtype=np.int64),
        }
    )
