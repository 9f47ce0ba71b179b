"""Discharge through an opening in the base: avalanches and blocking arches."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._checks import as_choice, as_kernel, as_delta, as_real, as_seed
from .deposition import DEFAULT_DELTA
from .packing import Packing

__all__ = ["Discharge", "discharge", "discharge_repeated", "opening_of"]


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
        The disks left in the box, at rest (re-indexed; see ``kept``).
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
        The opening.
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
    def blocking_k(self) -> int:
        """Number of disks in the blocking arch (0 if not jammed)."""
        return len(self.blocking_arch)

    def __repr__(self) -> str:
        return (
            f"Discharge(D={self.aperture}, s={self.avalanche_size}, jammed={self.jammed}, "
            f"blocking k={self.blocking_k}, span={self.blocking_span:.3f})"
        )


def opening_of(packing: Packing, aperture: object, center: object) -> tuple[float, float]:
    """Checked ``(aperture, center)``: ``aperture > 0``; ``center`` on the base
    ``[0, width]`` (``None``: the middle)."""
    d = as_real(aperture, "aperture")
    if d <= 0:
        raise ValueError(f"aperture must be > 0, got {d}")
    c = packing.width / 2 if center is None else as_real(center, "center")
    if not 0.0 <= c <= packing.width:
        raise ValueError(f"the opening's center must lie on the base [0, {packing.width}], got {c}")
    return d, c


def checked_discharge_args(packing, aperture, center, delta, remove) -> tuple[float, float, float, list[int]]:
    """The checked opening ``(D, center)``, step and disks to remove (sorted, unique) of
    a discharge; shared with the reference kernel."""
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    d, c = opening_of(packing, aperture, center)
    delta = DEFAULT_DELTA if delta is None else as_delta(delta)
    remove = np.asarray(remove)
    if remove.size and not np.issubdtype(remove.dtype, np.integer):
        raise TypeError(f"remove must be disk indices, got dtype {remove.dtype}")
    if remove.size and (remove.min() < 0 or remove.max() >= len(packing)):
        raise ValueError(f"remove must be indices in [0, {len(packing)})")
    return d, c, delta, [int(i) for i in np.unique(remove)]


def discharge(
    packing: Packing,
    aperture: float,
    center: float | None = None,
    delta: float | str | None = None,
    seed: int = 0,
    *,
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
    remove: object = (),
) -> Discharge:
    """Open a gap of width ``aperture`` in the base under a deposited packing and let it
    flow until every remaining disk is stable (a jam, or nothing left that can reach the
    opening).

    Disks that reach the bottom with their centre inside the opening interval
    ``[center - D/2, center + D/2]`` fall through (even if their surface touches the
    edge) and leave the box; everything else follows the same pseudo-dynamics as
    :func:`granjam.deposit`. Only the disks that move cost anything.

    Parameters
    ----------
    packing : Packing
        A deposited packing (checked with :meth:`Packing.check_deposited`).
    aperture : float
        Width D of the opening, in diameters (> 0). An opening as wide as the box opens
        the whole base.
    center : float, optional
        Centre of the opening (default: the middle of the base).
    delta : float, optional
        Step length (default 0.0062).
    seed : int
        Seed of the random stream.
    move_order, support_loss, kernel : str
        Deposition rule options and kernel (see :func:`granjam.deposit`).
    remove : array_like of int
        Disks to take out before the flow starts (how :func:`discharge_repeated` breaks a
        blocking arch); they are not counted in the avalanche.

    Returns
    -------
    Discharge

    Raises
    ------
    ValueError
        For a bad opening (D <= 0, NaN, centre off the base) or a packing that is not
        deposited.
    """
    d, c, delta, remove = checked_discharge_args(packing, aperture, center, delta, remove)
    exited, kept, pos, sup, jammed, blocking, span, info = _core.discharge(
        packing.positions, packing.supports, packing.width, d, c, delta, as_seed(seed),
        as_choice(move_order, "move_order"), as_choice(support_loss, "support_loss"),
        as_kernel(kernel, move_order), remove,
    )
    return Discharge(
        avalanche_size=len(exited), jammed=bool(jammed), packing=Packing._trusted(pos, sup, packing.width),
        blocking_arch=blocking, blocking_span=float(span), exited=exited, kept=kept, aperture=d, center=c,
        moves=int(info["moves"]),
    )


def discharge_repeated(
    packing: Packing,
    aperture: float,
    avalanches: int,
    center: float | None = None,
    delta: float | str | None = None,
    seed: int = 0,
    *,
    break_with: str = "arch",
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
) -> list[Discharge]:
    """The repeated protocol of most experiments: after each jam, break the blocking arch
    and let the flow go on from the same packing, up to ``avalanches`` avalanches or
    until the flow no longer jams.

    ``break_with="arch"`` removes every disk of the blocking arch; ``"lowest"`` removes
    only its lowest disk (as Manna & Herrmann do). Removed disks are not counted in any
    avalanche. Avalanche ``i`` uses seed stream ``seed + i``.
    """
    if break_with not in ("arch", "lowest"):
        raise ValueError(f"break_with must be 'arch' or 'lowest', got {break_with!r}")
    out: list[Discharge] = []
    current, remove = packing, np.array([], dtype=np.int64)
    for i in range(avalanches):
        r = discharge(current, aperture, center, delta, seed + i, move_order=move_order, support_loss=support_loss, kernel=kernel, remove=remove)
        out.append(r)
        if not r.jammed:
            break
        arch = r.blocking_arch
        if break_with == "lowest":
            arch = arch[[int(np.argmin(r.packing.positions[arch, 1]))]]
        remove = arch
        current = r.packing
    return out


