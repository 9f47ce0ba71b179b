"""Discharge through an opening in the base: one discharge, the repeated protocol, and
parallel jamming ensembles (one discharge per steady-state packing per opening)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _core, tapping
from ._checks import as_count, as_real, as_seed
from .model import Model, as_model
from .packing import BASE, Packing
from .stats import block_sem
from .tapping import Ensemble, steady_state

__all__ = [
    "PAPER_APERTURES",
    "Discharge",
    "discharge",
    "discharge_repeated",
    "discharges",
    "FirstLayerOpening",
    "first_layer_opening",
    "jamming",
    "mean_avalanche",
    "opening_of",
]

PAPER_APERTURES = (2.0, 2.25, 2.5, 2.75)
"""The openings of the paper's Table 1."""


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


@dataclass(frozen=True, eq=False)
class FirstLayerOpening:
    """What an opening leaves of the first layer (:func:`first_layer_opening`).

    The disks on the base over the opening leave at once; those just outside stay where
    they are, so a disk can reach the bottom only between the nearest two of them: the
    effective opening is set by the first layer, not by D alone
    (``docs/model.md``, "Discharge").

    Attributes
    ----------
    aperture, center : float
        The opening.
    freed : numpy.ndarray
        Indices of the disks on the base whose centres lie in
        ``[center - aperture/2, center + aperture/2]``, left to right: they leave first.
    left, right : int
        The disk on the base nearest the opening on each side that stays, or -1 where
        there is none (a wall bounds the gap instead).
    gap : float
        Width left between the surfaces of ``left`` and ``right`` (or the walls), in
        diameters.
    every_landing_exits : bool
        Whether every centre that can reach the base between ``left`` and ``right`` is
        in the interval, so that every disk reaching the bottom there leaves.
    """

    aperture: float
    center: float
    freed: np.ndarray
    left: int
    right: int
    gap: float
    every_landing_exits: bool

    def same_scene(self, other: FirstLayerOpening) -> bool:
        """True when this opening and ``other`` (of the same packing) free the same disks
        and every landing exits at both. With the same model and seed the two discharges
        are then the same flow, bit for bit: the same disks leave in the same order and
        the same packing is left. (The blocking arch is looked for over each opening's
        own interval, so it may still differ.)"""
        return (
            np.array_equal(self.freed, other.freed)
            and self.left == other.left
            and self.right == other.right
            and self.every_landing_exits
            and other.every_landing_exits
        )


def first_layer_opening(packing: Packing, aperture: float, center: float | None = None) -> FirstLayerOpening:
    """What an opening of width ``aperture`` centred at ``center`` (default: the middle
    of the base) leaves of ``packing``'s first layer.

    Parameters
    ----------
    packing : Packing
        A deposited packing.
    aperture : float
        The opening's width D (> 0), in diameters.
    center : float, optional
        The opening's centre on the base ``[0, width]``.

    Returns
    -------
    FirstLayerOpening

    Examples
    --------
    Two openings whose :meth:`FirstLayerOpening.same_scene` is true give the same
    flow; on ordered packings of the paper's box D = 2.0 to 2.75 usually do
    (``docs/rules-study.md``, "The opening the first layer leaves"):

    >>> import granjam
    >>> p = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0, seed=1)
    >>> o = granjam.first_layer_opening(p, 2.0)
    >>> bool(o.gap > 0) and bool((p.supports[o.freed, 0] == granjam.BASE).all())
    True
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    d, c = opening_of(packing, aperture, center)
    lo, hi = c - 0.5 * d, c + 0.5 * d
    on_base = np.flatnonzero(packing.supports[:, 0] == BASE)
    on_base = on_base[np.argsort(packing.positions[on_base, 0], kind="stable")]
    x = packing.positions[on_base, 0]
    inside = (x >= lo) & (x <= hi)
    left_of, right_of = on_base[x < lo], on_base[x > hi]
    left = int(left_of[-1]) if len(left_of) else -1
    right = int(right_of[0]) if len(right_of) else -1
    # A wall bounds the gap like a disk centred half a diameter behind it.
    x_left = packing.positions[left, 0] if left >= 0 else -0.5
    x_right = packing.positions[right, 0] if right >= 0 else packing.width + 0.5
    return FirstLayerOpening(
        aperture=d,
        center=c,
        freed=on_base[inside],
        left=left,
        right=right,
        gap=float(x_right - x_left - 1.0),
        every_landing_exits=bool(x_left + 1.0 >= lo and x_right - 1.0 <= hi),
    )


def checked_discharge_args(packing, aperture, center, remove) -> tuple[float, float, list[int]]:
    """The checked opening ``(D, center)`` and disks to remove (sorted, unique) of a
    discharge; shared with the reference kernel."""
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    d, c = opening_of(packing, aperture, center)
    remove = np.asarray(remove)
    if remove.size and not np.issubdtype(remove.dtype, np.integer):
        raise TypeError(f"remove must be disk indices, got dtype {remove.dtype}")
    if remove.size and (remove.min() < 0 or remove.max() >= len(packing)):
        raise ValueError(f"remove must be indices in [0, {len(packing)})")
    return d, c, [int(i) for i in np.unique(remove)]


def discharge(
    packing: Packing,
    aperture: float,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    remove: object = (),
) -> Discharge:
    """Open a gap of width ``aperture`` in the base under a deposited packing and let it
    flow until every remaining disk is stable (a jam, or nothing left that can reach the
    opening).

    Disks that reach the bottom with their centre inside the opening interval
    ``[center - D/2, center + D/2]`` fall through (even if their surface touches the
    edge) and leave the box, at once or after falling on through the opening
    (:attr:`Model.exit_rule`); everything else follows the same pseudo-dynamics as
    :func:`granjam.deposit`, at the model's discharge step
    (:attr:`Model.discharge_step`). Only the disks that move cost anything.

    Parameters
    ----------
    packing : Packing
        A deposited packing (checked with :meth:`Packing.check_deposited`).
    aperture : float
        Width D of the opening, in diameters (> 0). An opening as wide as the box opens
        the whole base.
    center : float, optional
        Centre of the opening (default: the middle of the base).
    model : Model, optional
        The rules and step (default: ``Model()``).
    seed : int
        Seed of the random stream.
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
    d, c, remove = checked_discharge_args(packing, aperture, center, remove)
    exited, kept, pos, sup, jammed, blocking, span, info = _core.discharge(
        (packing.positions, packing.supports, packing.width), (d, c), as_model(model).to_dict(), as_seed(seed), remove
    )
    return Discharge(
        avalanche_size=len(exited),
        jammed=bool(jammed),
        packing=Packing._trusted(pos, sup, packing.width),
        blocking_arch=blocking,
        blocking_span=float(span),
        exited=exited,
        kept=kept,
        aperture=d,
        center=c,
        moves=int(info["moves"]),
    )


def discharge_repeated(
    packing: Packing,
    aperture: float,
    avalanches: int,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    break_with: str = "arch",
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
    avalanches = as_count(avalanches, "avalanches")
    model = as_model(model)
    out: list[Discharge] = []
    current, remove = packing, np.array([], dtype=np.int64)
    for i in range(avalanches):
        r = discharge(current, aperture, center, model, seed + i, remove=remove)
        out.append(r)
        if not r.jammed:
            break
        arch = r.blocking_arch
        if break_with == "lowest":
            arch = arch[[int(np.argmin(r.packing.positions[arch, 1]))]]
        remove = arch
        current = r.packing
    return out


def discharges(
    packings: Sequence[Packing],
    apertures: Iterable[float] = PAPER_APERTURES,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    threads: int | None = None,
    first_packing: int = 0,
) -> pd.DataFrame:
    """One discharge of every packing through every opening (the paper's fresh-deposit
    protocol), run in parallel at the model's discharge step. Discharge
    ``k = packing * len(apertures) + aperture`` uses random stream ``k`` of ``seed``, so
    results do not depend on the threads. ``first_packing = i`` says the packings are a
    batch that starts at packing ``i`` of a larger set: their discharges then use the
    streams the whole set's call would, so a set can be discharged in batches.

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``packing`` (index in ``packings``), ``D``, ``s``
        (avalanche size), ``jammed``, ``k`` and ``span`` of the blocking arch (0 and NaN
        when not jammed), ``moves``.
    """
    packings = list(packings)
    if not packings:
        raise ValueError("discharges needs at least one packing")
    for p in packings:
        if not isinstance(p, Packing):
            raise TypeError(f"packings must be Packing objects, got {type(p).__name__}")
    width, n = packings[0].width, len(packings[0])
    if any(p.width != width or len(p) != n for p in packings):
        raise ValueError("all packings must have the same width and number of disks")
    apertures = [as_real(d, "aperture") for d in apertures]
    if not apertures or min(apertures) <= 0:
        raise ValueError(f"apertures must be > 0, got {apertures}")
    c = width / 2 if center is None else as_real(center, "center")
    if not 0 <= c <= width:
        raise ValueError(f"the opening's center must lie on the base [0, {width}], got {c}")
    threads = tapping._num_threads if threads is None else as_count(threads, "threads")
    first_packing = as_count(first_packing, "first_packing")
    pos = np.stack([p.positions for p in packings])
    sup = np.stack([p.supports for p in packings])
    s, jammed, k, span, moves = _core.discharge_batch(
        (pos, sup, width),
        apertures,
        c,
        as_model(model).to_dict(),
        (as_seed(seed), first_packing * len(apertures)),
        threads,
    )
    P, A = s.shape
    return pd.DataFrame(
        {
            "packing": np.repeat(np.arange(P), A),
            "D": np.tile(apertures, P),
            "s": s.ravel(),
            "jammed": jammed.ravel().astype(bool),
            "k": k.ravel(),
            "span": np.where(jammed.ravel() > 0, span.ravel(), np.nan),
            "moves": moves.ravel(),
        }
    )


def jamming(
    gamma: float | None = None,
    apertures: Iterable[float] = PAPER_APERTURES,
    n: int = 1500,
    width: float = 24.78,
    equilibration_taps: int = 1000,
    production_taps: int = 5000,
    save_every: int = 10,
    replicas: int = 1,
    seed: int = 0,
    *,
    model: Model | None = None,
    ensemble: Ensemble | None = None,
    center: float | None = None,
    threads: int | None = None,
    initial_packing: float = 0.35,
    margin: float = 2.0,
) -> pd.DataFrame:
    """Steady-state packings at tap intensity ``gamma`` and one discharge per packing per
    opening (the paper's protocol).

    Parameters
    ----------
    gamma, n, width, equilibration_taps, production_taps, save_every, replicas, seed
        The steady state, as in :func:`granjam.steady_state` (ignored with ``ensemble``,
        but for ``seed``, which also seeds the discharges).
    apertures : iterable of float
        Opening widths D (default: the paper's 2.0, 2.25, 2.5 and 2.75).
    model : Model, optional
        The rules; discharges run at its :attr:`Model.discharge_step`. Default:
        ``ensemble.model`` with an ensemble, else ``Model()``.
    ensemble : Ensemble, optional
        Discharge the packings of this ensemble instead of running a new one.
    center : float, optional
        Centre of the openings (default: the middle of the base).
    threads : int, optional
        Threads of the steady state and the discharges.
    initial_packing, margin : float
        As in :func:`granjam.steady_state`.

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``gamma``, ``D``, ``packing``, ``replica``, ``tap``,
        ``seed``, ``s``, ``jammed``, ``k``, ``span``, ``moves``, ``discharge_delta``.
    """
    if ensemble is None:
        ensemble = steady_state(
            gamma,
            n,
            width,
            equilibration_taps,
            production_taps,
            save_every,
            replicas,
            seed,
            model=as_model(model),
            threads=threads,
            initial_packing=initial_packing,
            margin=margin,
        )
    elif not isinstance(ensemble, Ensemble):
        raise TypeError(f"ensemble must be an Ensemble, got {type(ensemble).__name__}")
    model = ensemble.model if model is None else as_model(model)
    table = discharges(ensemble.packings, apertures, center, model, seed, threads=threads)
    table = table.join(ensemble.saved, on="packing")
    table.insert(0, "gamma", ensemble.gamma)
    table.insert(len(table.columns) - 1, "seed", seed)
    table["discharge_delta"] = model.discharge_step
    return table


def mean_avalanche(table: pd.DataFrame, by: Sequence[str] = ("gamma", "D"), block: int = 1) -> pd.DataFrame:
    """⟨s⟩ with its standard error, the number of discharges and the fraction that
    jammed, grouped by ``by``.

    ``block=1`` treats the discharges as independent. Packings saved in succession from
    one chain are correlated; with the ``replica`` and ``tap`` columns of
    :func:`jamming`, ``block=b`` takes the error from means of ``b`` successive packings
    of each replica (:func:`granjam.block_sem`).
    """
    rows = []
    for key, g in table.groupby(list(by)):
        key = key if isinstance(key, tuple) else (key,)
        sem = (
            block_sem(g, "s", block) if block > 1 else (g["s"].std(ddof=1) / np.sqrt(len(g)) if len(g) > 1 else np.nan)
        )
        rows.append(
            {
                **dict(zip(by, key)),
                "s_mean": g["s"].mean(),
                "s_sem": sem,
                "discharges": len(g),
                "jam_fraction": g["jammed"].mean(),
            }
        )
    return pd.DataFrame(rows)
