"""Discharge through an opening in the base, and the blocking arch that stops it.
A mirror of ``rust/discharge.rs``.

The opening of width ``D`` centred at ``c`` is the interval of centres
``[c - D/2, c + D/2]`` (ends included): a disk that falls onto the base with its
centre there leaves the box, even if its surface touches the edge. The flow is the
ordinary deposition (:mod:`granjam.reference.deposition`) with that one change, set
going by clearing the supports of the disks that rest on the base over the opening;
everything else moves only when a support of its own moves.

When the flow stops with disks over the opening, the lowest of them (ties to the
lower index) rests on the structure under which the gap is empty: the blocking arch
is the arch containing that disk, or the disk alone if it is in no arch.
"""

from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import as_count, as_seed
from ..model import Model
from ..packing import BASE, NONE, Packing
from ..records import Discharge, checked_discharge_args
from ..scene import Opening
from .arch_analysis import find_arches
from .deposition import flow_through_opening_timed, obstacles_of, plain_model, walls_of
from .geometry import Point
from .rng import Rng, discharge_stream_through

__all__ = ["blocking_arch", "discharge", "opening_interval"]


def opening_interval(aperture: float, center: float) -> Tuple[float, float]:
    """The interval of centres that fall through (``Opening::interval``)."""
    return (center - 0.5 * aperture, center + 0.5 * aperture)


def _contains(interval: Tuple[float, float], x: float) -> bool:
    lo, hi = interval
    return x >= lo and x <= hi


def blocking_arch(
    positions: Sequence[Point], supports: Sequence[Sequence[int]], interval: Tuple[float, float]
) -> Tuple[List[int], float]:
    """The blocking arch of a packing at rest over the opening ``interval``: its
    members left to right and its span; ``([], 0.0)`` when no centre is over the
    opening (``blocking_arch`` in Rust).

    The lowest disk whose centre is over the opening (least ``y``, ties to the lower
    index) is held, through its supports, by a structure spanning the opening; that
    structure is the arch containing it, or the disk alone (span 0).
    """
    over = [(y, i) for i, (x, y) in enumerate(positions) if _contains(interval, x)]
    if not over:
        return [], 0.0
    lowest = min(over)[1]
    xs = [x for x, _ in positions]
    for members, span in find_arches(xs, supports):
        if lowest in members:
            return members, span
    return [lowest], 0.0


def discharge(
    packing: Packing,
    aperture: Optional[float] = None,
    center: Optional[float] = None,
    model: Optional[Model] = None,
    seed: int = 0,
    *,
    opening: Optional[Opening] = None,
    openings: Optional[Sequence[Opening]] = None,
    remove: object = (),
    packing_index: int = 0,
    stream: Optional[int] = None,
    recirculate: Optional[int] = None,
    stop_after: Optional[int] = None,
    info: bool = False,
) -> Union[Discharge, Tuple[Discharge, Dict[str, object]]]:
    """Open a gap of width ``aperture`` (or ``opening``, or the scene's one opening) under a deposited packing and let it flow until
    every remaining disk is stable, with the pure-Python reference kernel.

    Same signature, checks and result as :func:`granjam.discharge` with a plain-kernel
    model, at its discharge step
    (Rust's ``discharge`` with ``DischargeOptions::remove``): the disks ``remove`` are taken out first
    (in increasing index, duplicates ignored) and are counted neither in the
    avalanche nor among the kept disks. The random stream is that of the discharge's
    identity (``rng.discharge_stream(seed, packing_index, D, centre)``), or starts from
    the state ``stream``.

    With ``recirculate`` (a seed), continuous recirculation
    (``_core.discharge(..., recirculate=, stop_after=)``, ``rust/kernel/recirculation.rs``):
    every disk out, and every disk of ``remove``, comes back at once above the free
    surface, drawn from ``Rng(recirculate)``, and nothing is gone: ``kept`` is every
    index and the final packing keeps the indices (a disk may leave several times).
    After ``stop_after`` disks out (an integer >= 1, only with ``recirculate``) the
    openings close: the flow ends at rest, not jammed, and names no blocking arch.

    Returns
    -------
    Discharge
        The same as the core's for the same arguments: avalanche size, exit order,
        kept disks, final packing (positions to round-off, supports exactly),
        blocking arch and its span, and the number of moves.
    dict
        With ``info=True``, also the core's ``info`` dict: the counts of
        :func:`granjam.reference.deposit` (``stats=True``), ``exit_sweeps`` (the sweep
        each disk left in, an int64 array aligned with ``exited``; 0 under
        ``move_order="random"``), ``elapsed_sweeps`` and ``stopped`` (the openings
        closed after ``stop_after`` disks out).
    """
    placed, removed = checked_discharge_args(packing, aperture, center, remove, opening, openings)
    pairs = [(o.width, float(o.center)) for o in placed]  # type: ignore[arg-type]
    model = plain_model(model)
    if stream is None:
        rng = discharge_stream_through(as_seed(seed), as_seed(packing_index), pairs)
    elif seed != 0 or packing_index != 0:
        raise ValueError("give the stream as stream= or as seed= and packing_index=, not both")
    else:
        rng = Rng(stream)
    packing.check_deposited()
    if recirculate is not None:
        recirculate = as_count(recirculate, "recirculate")
        if recirculate >= 2**64:
            raise ValueError(f"recirculate must be a seed < 2**64, got {recirculate}")
    if stop_after is not None:
        if recirculate is None:
            raise ValueError("stop_after needs recirculate (a seed): only a recirculating flow may never jam")
        stop_after = as_count(stop_after, "stop_after")
    if not isinstance(info, bool):
        raise TypeError(f"info must be a bool, got {type(info).__name__}")

    width = packing.width
    intervals = [opening_interval(d, c) for d, c in pairs]
    positions: List[Point] = [(x, y) for x, y in packing.positions.tolist()]
    supports: List[List[int]] = packing.supports.tolist()
    # Open the gaps: the disks resting on the base over one lose the base.
    for (x, _), s in zip(positions, supports):
        if s[0] == BASE and any(_contains(interval, x) for interval in intervals):
            s[0] = s[1] = NONE
    flow = flow_through_opening_timed(
        positions,
        supports,
        width,
        model.discharge_step,
        intervals,
        removed,
        rng,
        model,
        obstacles_of(packing.scene),
        walls_of(packing.scene),
        None if packing._core_radii is None else packing.radii.tolist(),
        recirculate=recirculate,
        stop_after=stop_after,
    )
    exited = flow.exited
    # Each disk left where it stood over an opening, and the openings are apart.
    exit_openings = [_opening_of(intervals, x) for x, _ in flow.exit_positions]

    # Re-index the disks left in the box and remap their supports (under recirculation
    # every disk is still in, under its index).
    gone = set() if recirculate is not None else set(exited) | set(removed)
    kept = [i for i in range(len(positions)) if i not in gone]
    new_index = {i: k for k, i in enumerate(kept)}
    final_positions = [positions[i] for i in kept]
    final_supports = [[new_index[s] if s >= 0 else s for s in supports[i]] for i in kept]
    if flow.stopped:
        # Closed, not blocked: nothing over an opening is an arch that stopped it.
        arches: List[Tuple[List[int], float]] = [([], 0.0) for _ in intervals]
    else:
        arches = [blocking_arch(final_positions, final_supports, interval) for interval in intervals]
    members: List[int] = []
    for arch, _ in arches:
        members += [m for m in arch if m not in members]
    span = max(sp for _, sp in arches)
    one = len(pairs) == 1

    n = len(kept)
    final = Packing(
        np.array(final_positions, dtype=np.float64).reshape(n, 2),
        np.array(final_supports, dtype=np.int64).reshape(n, 2),
        packing.scene,
        packing.radii[kept],
    )
    record = Discharge(
        avalanche_size=len(exited),
        jammed=not flow.stopped and all(arch for arch, _ in arches),
        packing=final,
        blocking_arch=np.array(members, dtype=np.int64),
        blocking_span=float(span),
        exited=np.array(exited, dtype=np.int64),
        kept=np.array(kept, dtype=np.int64),
        aperture=pairs[0][0] if one else float("nan"),
        center=pairs[0][1] if one else float("nan"),
        moves=int(flow.stats["moves"]),
        openings=tuple(placed),
        exit_openings=np.array(exit_openings, dtype=np.int64),
        exit_positions=np.array(flow.exit_positions, dtype=np.float64).reshape(len(exited), 2),
        blocking_arches=[np.array(arch, dtype=np.int64) for arch, _ in arches],
        blocking_spans=np.array([sp for _, sp in arches], dtype=np.float64),
    )
    if not info:
        return record
    details: Dict[str, object] = dict(flow.stats)
    details.update(
        exit_sweeps=np.array(flow.exit_sweeps, dtype=np.int64),
        elapsed_sweeps=flow.elapsed_sweeps,
        stopped=flow.stopped,
    )
    return record, details


def _opening_of(intervals: Sequence[Tuple[float, float]], x: float) -> int:
    """The index of the interval a centre at ``x`` stands over (the nearest, should
    none hold it), as ``opening_of`` in Rust."""
    best = 0
    for k, (lo, hi) in enumerate(intervals):
        if max(lo - x, x - hi, 0.0) < max(intervals[best][0] - x, x - intervals[best][1], 0.0):
            best = k
    return best
