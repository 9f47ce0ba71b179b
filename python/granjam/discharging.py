"""Discharge through an opening in the base: one discharge, the repeated protocol, and
parallel batches (one discharge per packing per opening), each discharge drawing from
the random stream of its identity (:func:`discharge_stream`). The ensembles of the
paper's protocol, steady states and their discharges, are composed above this, in
:mod:`granjam.jamming`."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_count, as_seed
from .model import Model, as_model
from .packing import BASE, Packing
from .paper import APERTURES as PAPER_APERTURES
from .records import (
    DISCHARGE_STREAMS,
    Discharge,
    as_streams,
    checked_discharge_args,
    opening_for,
    openings_for,
)
from .scene import Opening
from .threads import threads_for

__all__ = [
    "DISCHARGE_STREAMS",
    "PAPER_APERTURES",
    "Discharge",
    "discharge",
    "discharge_repeated",
    "discharge_stream",
    "discharges",
    "FirstLayerOpening",
    "first_layer_opening",
]


@dataclass(frozen=True, eq=False)
class FirstLayerOpening:
    """What an opening leaves of the first layer (:func:`first_layer_opening`).

    The disks on the base over the opening leave at once; those just outside stay where
    they are, so a disk can reach the bottom only between the nearest two of them: the
    effective opening is set by the first layer, not by D alone
    (``docs/reference/model.md``, "Discharge").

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
        and every landing exits at both. With the same model and random stream (one
        ``stream=`` for both: by identity, each opening has a stream of its own) the two
        discharges are then the same flow, bit for bit: the same disks leave in the same order and
        the same packing is left. (The blocking arch is looked for over each opening's
        own interval, so it may still differ.)"""
        return (
            np.array_equal(self.freed, other.freed)
            and self.left == other.left
            and self.right == other.right
            and self.every_landing_exits
            and other.every_landing_exits
        )


def first_layer_opening(
    packing: Packing, aperture: float | None = None, center: float | None = None, *, opening: Opening | None = None
) -> FirstLayerOpening:
    """What an opening of width ``aperture`` centred at ``center`` (default: the middle
    of the base) leaves of ``packing``'s first layer.

    Parameters
    ----------
    packing : Packing
        A deposited packing.
    aperture : float, optional
        The opening's width D (> 0), in diameters (or give ``opening``; with neither,
        the packing's scene's one opening).
    center : float, optional
        The opening's centre on the base ``[0, width]`` (default: the middle).
    opening : Opening, optional
        The opening, instead of ``aperture`` and ``center``.

    Returns
    -------
    FirstLayerOpening

    Examples
    --------
    Two openings whose :meth:`FirstLayerOpening.same_scene` is true give the same
    flow; on ordered packings of the paper's box D = 2.0 to 2.75 usually do
    (``docs/notebook/rules-study.md``, "The opening the first layer leaves"):

    >>> import granjam
    >>> p = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0, seed=1)
    >>> o = granjam.first_layer_opening(p, 2.0)
    >>> bool(o.gap > 0) and bool((p.supports[o.freed, 0] == granjam.BASE).all())
    True
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    placed = opening_for(packing.scene, aperture, center, opening)
    d, c = placed.width, placed.center
    lo, hi = placed.interval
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


def _as_group(item: object) -> tuple[Opening, ...]:
    """An item of a call's openings as the group it opens at once: an :class:`Opening`
    alone, or a tuple or list of them."""
    if isinstance(item, Opening):
        return (item,)
    if isinstance(item, (tuple, list)) and item and all(isinstance(o, Opening) for o in item):
        return tuple(item)
    raise TypeError(f"an opening must be a granjam.Opening or a tuple of them (opened at once), got {item!r}")


def discharge_stream(
    seed: int,
    packing_index: int,
    opening: Opening | Sequence[Opening],
    *,
    openings: Sequence[Opening | Sequence[Opening]] | None = None,
    streams: str = "by_identity",
) -> int:
    """The state the random stream of a discharge starts from: that of packing
    ``packing_index`` of a set through ``opening`` in :func:`discharges`, and in
    :func:`discharge` and :func:`granjam.animation.discharge_frames` given that
    packing index (or this state as ``stream=``).

    By identity (``streams="by_identity"``, the default), the seed, the packing's index
    in its set and the opening's exact width and centre decide it, and nothing else:
    not the other openings, not their order, not the batch (``rust/streams.rs``; two
    different discharges share a stream with a chance of about 2⁻⁶⁴). A discharge
    through several openings at once (``opening`` a tuple of them, left to right) is
    named by every one's width and centre in order; through one, by that one's alone,
    as before several could be opened. By index (``"by_index"``, the scheme of studies
    recorded before December 2026), it is stream ``packing_index * len(openings) + i``
    of ``seed``, ``i`` being the opening's first place in ``openings``.

    Parameters
    ----------
    seed : int
        The seed of the discharges, in ``[0, 2**64)``.
    packing_index : int
        The packing's index in its set (a study's ``packing`` column).
    opening : Opening or tuple of Opening
        The opening, placed (with its centre: :meth:`Opening.placed`), or the openings
        open at once.
    openings : sequence of Opening (or tuples of them), optional
        The openings of the call (needed ``"by_index"``).
    streams : {"by_identity", "by_index"}
        The scheme (:data:`DISCHARGE_STREAMS`).

    Returns
    -------
    int
        The stream's state, in ``[0, 2**64)``.
    """
    streams = as_streams(streams)
    if not isinstance(opening, (Opening, tuple, list)):
        raise TypeError(f"opening must be a granjam.Opening (or a tuple of them), got {type(opening).__name__}")
    group = _as_group(opening)
    if any(o.center is None for o in group):
        raise ValueError("the opening has no centre yet; place it in a scene (Opening.placed)")
    position = 0
    if streams == "by_index":
        if openings is None:
            raise ValueError("streams='by_index' numbers a discharge by its opening's place: give openings=")
        items = [_as_group(o) for o in openings]
        if group not in items:
            raise ValueError(f"{opening} is not among the openings {list(openings)}")
        position = items.index(group)
    else:
        items = [group]
    index = as_count(packing_index, "packing_index")
    if index >= 2**64:
        raise ValueError(f"packing_index must be < 2**64, got {index}")
    dicts = [[o.to_dict() for o in g] for g in items]
    return _core.discharge_stream(as_seed(seed), index, dicts, position, streams)


def stream_of(seed: int, packing_index: int, placed: Opening | tuple[Opening, ...], stream: int | None) -> int:
    """The state a single discharge's stream starts from: ``stream`` when given (then
    ``seed`` and ``packing_index`` must be left at 0), else packing ``packing_index``'s
    through ``placed`` (an opening, or the openings open at once) by identity
    (:func:`discharge_stream`)."""
    if stream is None:
        return discharge_stream(seed, packing_index, placed)
    if packing_index != 0 or seed != 0:
        raise ValueError("give the stream as stream= or as seed= and packing_index=, not both")
    state = as_count(stream, "stream")
    if state >= 2**64:
        raise ValueError(f"stream must be < 2**64, got {state}")
    return state


def discharge(
    packing: Packing,
    aperture: float | None = None,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    opening: Opening | None = None,
    openings: Sequence[Opening | float] | None = None,
    remove: object = (),
    packing_index: int = 0,
    stream: int | None = None,
) -> Discharge:
    """Open an opening in the base under a deposited packing (or several at once) and
    let it flow until every remaining disk is stable (a jam, or nothing left that can
    reach an opening).

    Disks that reach the bottom with their centre inside the opening interval
    ``[center - D/2, center + D/2]`` fall through (even if their surface touches the
    edge) and leave the box, at once or after falling on through the opening
    (:attr:`Model.exit_rule`); everything else follows the same pseudo-dynamics as
    :func:`granjam.deposit`, at the model's discharge step
    (:attr:`Model.discharge_step`). Only the disks that move cost anything.

    The discharge is, bit for bit, row ``packing_index`` of
    ``discharges(packings, [opening], seed=seed)`` when ``packing`` is
    ``packings[packing_index]``, whatever other openings that call lists: its random
    stream is that of its identity (:func:`discharge_stream`).

    Parameters
    ----------
    packing : Packing
        A deposited packing (checked with :meth:`Packing.check_deposited`).
    aperture : float, optional
        Width D of the opening, in diameters (> 0). An opening as wide as the box opens
        the whole base. Shorthand for ``opening=Opening(aperture, center)``; with
        neither (nor ``openings``), every opening of the packing's scene is opened, at
        once.
    center : float, optional
        Centre of the opening (default: the middle of the base).
    model : Model, optional
        The rules and step (default: ``Model()``).
    seed : int
        Seed of the random stream.
    opening : Opening, optional
        The opening (:class:`granjam.Opening`), instead of ``aperture`` and ``center``.
    openings : sequence of Opening, optional
        Several openings open at once, instead of ``opening``: left to right, not
        overlapping, each on the base (a ValueError otherwise). The exit rule holds at
        each; the discharge records which opening each disk left by
        (:attr:`Discharge.exit_openings`, :attr:`Discharge.avalanche_by_opening`) and
        each opening's blocking arch (:attr:`Discharge.blocking_arches`), and it has
        jammed when every opening is blocked (``docs/reference/model.md``, "Several
        openings").
    remove : array_like of int
        Disks to take out before the flow starts (how :func:`discharge_repeated` breaks a
        blocking arch); they are not counted in the avalanche.
    packing_index : int
        The packing's index in its set, which with ``seed`` and the opening names the
        stream (default 0).
    stream : int, optional
        The state the random stream starts from, instead of ``seed`` and
        ``packing_index`` (:func:`discharge_stream`: a discharge of a study recorded
        with ``streams="by_index"`` is replayed this way).

    Returns
    -------
    Discharge

    Raises
    ------
    ValueError
        For a bad opening (D <= 0, NaN, centre off the base), openings that overlap or
        are not left to right, or a packing that is not deposited.
    """
    placed, remove = checked_discharge_args(packing, aperture, center, remove, opening, openings)
    arrays = _core.discharge(
        packing.positions,
        packing.supports,
        packing.scene.with_openings(placed).to_dict(),
        as_model(model).to_dict(),
        stream_of(seed, packing_index, placed if len(placed) > 1 else placed[0], stream),
        remove,
        packing._core_radii,
    )
    return discharge_record(packing, placed, arrays)


def discharge_record(packing: Packing, placed: tuple[Opening, ...], arrays: tuple) -> Discharge:
    """The :class:`Discharge` of ``packing`` through the openings ``placed`` (open at
    once) from the core's arrays (``_core.discharge``'s result)."""
    exited, kept, pos, sup, jammed, blocking, span, info, (by, at, members, offsets, spans) = arrays
    one = len(placed) == 1
    radii = packing._core_radii
    return Discharge(
        avalanche_size=len(exited),
        jammed=bool(jammed),
        packing=Packing._trusted(pos, sup, packing.scene, None if radii is None else radii[kept]),
        blocking_arch=blocking,
        blocking_span=float(span),
        exited=exited,
        kept=kept,
        aperture=placed[0].width if one else float("nan"),
        center=placed[0].center if one else float("nan"),  # type: ignore[arg-type]
        moves=int(info["moves"]),
        openings=tuple(placed),
        exit_openings=by,
        exit_positions=at,
        blocking_arches=[members[offsets[i] : offsets[i + 1]] for i in range(len(placed))],
        blocking_spans=spans,
    )


def discharge_repeated(
    packing: Packing,
    aperture: float | None,
    avalanches: int,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    opening: Opening | None = None,
    break_with: str = "arch",
) -> list[Discharge]:
    """The repeated protocol of a silo that empties: after each jam, break the blocking
    arch and let the flow go on from the same packing, up to ``avalanches`` avalanches or
    until the flow no longer jams.

    ``break_with="arch"`` removes every disk of the blocking arch; ``"lowest"`` removes
    only its lowest disk (as Manna & Herrmann do). Removed disks are not counted in any
    avalanche. Avalanche ``i`` uses seed stream ``seed + i``.

    It is a flow (:func:`granjam.flow`) with ``unjam="remove"`` and ``refill="none"``,
    run by the same engine, keeping its own streams (seed ``seed + i``, packing index 0:
    the discharges it has always given) and returning every discharge; a flow draws
    avalanche ``i`` from packing index ``i`` of ``seed`` instead, so that two seeds never
    share an avalanche's stream.
    """
    if break_with not in ("arch", "lowest"):
        raise ValueError(f"break_with must be 'arch' or 'lowest', got {break_with!r}")
    avalanches = as_count(avalanches, "avalanches")
    model = as_model(model)
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    placed = opening_for(packing.scene, aperture, center, opening)
    seed = as_seed(seed)
    if avalanches and seed + avalanches - 1 >= 2**64:
        raise ValueError(f"seed + avalanches - 1 must be < 2**64, got {seed + avalanches - 1}")
    from .flowing import repeated

    return repeated(packing, placed, model, seed, avalanches, break_with)


def discharges(
    packings: Sequence[Packing],
    apertures: Iterable[float | Opening | Sequence[Opening]] = PAPER_APERTURES,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    threads: int | None = None,
    first_packing: int = 0,
    streams: str = "by_identity",
) -> pd.DataFrame:
    """One discharge of every packing through every opening (the paper's fresh-deposit
    protocol), run in parallel at the model's discharge step. ``apertures`` are the
    openings' widths, centred at ``center`` (default: the middle of the base), or
    :class:`granjam.Opening` values, or groups of openings opened at once (a tuple or
    list of :class:`granjam.Opening`, left to right, not overlapping: one discharge
    through all of them, as ``discharge(p, openings=group)``).

    Each discharge draws from the random stream of its identity
    (:func:`discharge_stream`): of ``seed``, the packing's index in its set and the
    opening, so its result depends neither on the threads nor on which other openings
    are listed or in what order, and it is :func:`discharge` of that packing with the
    same ``seed`` and ``packing_index``. ``first_packing = i`` says the packings are a
    batch that starts at packing ``i`` of a larger set: packing ``j`` of the batch is
    packing ``i + j`` of the set, so a set can be discharged in batches.
    ``streams="by_index"`` draws as granjam 0.1 did, pair
    ``k = (first_packing + packing) * len(apertures) + aperture`` from stream ``k``
    (what studies recorded before December 2026 need to resume).

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``packing`` (index in ``packings``), ``D``, ``s``
        (avalanche size), ``jammed``, ``k`` and ``span`` of the blocking arch (0 and NaN
        when not jammed), ``moves``. When some item is a group of several openings the
        table also has ``item`` (the item's index in ``apertures``), ``openings`` (the
        item named as ``"D@centre"`` joined by ``"+"``, left to right), and, for
        ``i`` below the largest group's size, ``s_i`` (disks out by the item's opening
        ``i``) and ``blocked_i`` (whether it is blocked), -1 past an item's openings;
        ``D`` is the openings' width when they share one (else NaN), ``jammed`` means
        every opening of the item is blocked, and ``k`` and ``span`` are those of
        :attr:`Discharge.blocking_arch` and :attr:`Discharge.blocking_span`.
    """
    packings = list(packings)
    if not packings:
        raise ValueError("discharges needs at least one packing")
    for p in packings:
        if not isinstance(p, Packing):
            raise TypeError(f"packings must be Packing objects, got {type(p).__name__}")
    scene, n = packings[0].scene.closed(), len(packings[0])
    # The discharges run in the first packing's scene: every packing must be in it (its
    # fixed bodies, polygons included; the openings are the discharge's own).
    if any(p.scene.closed() != scene or len(p) != n for p in packings):
        raise ValueError("all packings must have the same width, obstacles, walls, polygons and number of disks")
    if isinstance(apertures, (str, bytes)) or not isinstance(apertures, Iterable):
        raise TypeError(f"apertures must be an iterable of widths or openings, got {type(apertures).__name__}")
    groups: list[tuple[Opening, ...]] = []
    for d in apertures:
        if isinstance(d, Opening):
            groups.append((opening_for(scene, opening=d),))
        elif isinstance(d, (tuple, list)):
            groups.append(openings_for(scene, openings=_as_group(d)))
        else:
            groups.append((opening_for(scene, d, center),))
    if not groups:
        raise ValueError("discharges needs at least one opening")
    threads = threads_for(threads)
    streams = as_streams(streams)
    first_packing = as_count(first_packing, "first_packing")
    if first_packing >= 2**32:
        raise ValueError(f"first_packing must be < 2**32, got {first_packing}")
    pos = np.stack([p.positions for p in packings])
    sup = np.stack([p.supports for p in packings])
    # Among disks of several sizes one (P, N) array of radii; equal disks hand in none
    # (the paper's box keeps its path).
    sized = any(p._core_radii is not None for p in packings)
    radii = np.stack([p.radii for p in packings]) if sized else None
    s, jammed, k, span, moves, by_opening, blocked = _core.discharge_batch(
        pos,
        sup,
        scene.to_dict(),
        [[o.to_dict() for o in g] for g in groups],
        as_model(model).to_dict(),
        (as_seed(seed), first_packing, streams),
        threads,
        radii,
    )
    P, A = s.shape
    several = any(len(g) > 1 for g in groups)
    widths = [g[0].width if len({o.width for o in g}) == 1 else np.nan for g in groups]
    table: dict[str, object] = {"packing": np.repeat(np.arange(P), A)}
    if several:
        table["item"] = np.tile(np.arange(A), P)
        table["openings"] = np.tile(["+".join(f"{o.width!r}@{o.center!r}" for o in g) for g in groups], P)
    table |= {
        "D": np.tile(widths, P),
        "s": s.ravel(),
        "jammed": jammed.ravel().astype(bool),
        "k": k.ravel(),
        "span": np.where(k.ravel() > 0, span.ravel(), np.nan),
        "moves": moves.ravel(),
    }
    if several:
        for i in range(by_opening.shape[2]):
            table[f"s_{i}"] = by_opening[:, :, i].ravel()
            table[f"blocked_{i}"] = blocked[:, :, i].ravel()
    return pd.DataFrame(table)
