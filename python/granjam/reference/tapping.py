"""The tap: a vertical expansion by ``A``, Monte Carlo disordering, and a new
deposition. A mirror of ``rust/tap.rs`` (``docs/model.md``, "Tap").

One random stream, ``Rng(seed)``, serves the whole tap: the Monte Carlo loops draw
from it first and the deposition then continues the same stream. That is what the
core does, so the reference must do it too to reach the same packing.

The Monte Carlo overlap test asks Rust's cell list for the disks near the trial
centre and rejects the move if any other disk's centre is closer than 1. Every disk
left out by the cell list is at least one diameter away in x or in y, so it cannot
fail the test; this kernel simply tests every disk.
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional

from .._checks import as_choice, as_count, as_delta, as_seed
from ..packing import NONE, Packing
from ..tapping import amplitude_of, as_scale_from
from .deposition import DEFAULT_DELTA, run_deposition, to_packing
from .geometry import Point
from .rng import Rng

__all__ = ["tap", "tap_in_place"]

_U32_MAX = 2**32 - 1


def _accept(positions: List[Point], i: int, q: Point, width: float) -> bool:
    """True when disk ``i`` may move to ``q``: inside the box and no other centre
    closer than 1 (``accept`` in Rust).

    The distance is compared squared, ``dx*dx + dy*dy >= 1.0``, as nalgebra's
    ``norm_squared`` computes it (no square root, so no extra rounding).
    """
    qx, qy = q
    if qx < 0.5 or qx > width - 0.5 or qy < 0.5:
        return False
    for k, (x, y) in enumerate(positions):
        if k == i:
            continue
        dx = x - qx
        dy = y - qy
        if not dx * dx + dy * dy >= 1.0:
            return False
    return True


def tap_in_place(
    positions: List[Point],
    supports: List[List[int]],
    width: float,
    amplitude: float,
    mc_loops: int,
    scale_from: float,
    delta: float,
    rng: Rng,
    *,
    move_order: str = "sweeps",
    support_loss: str = "keep",
) -> Dict[str, int]:
    """Tap the disks in place (``tap`` in Rust): expand, disorder, clear all
    supports, deposit. Returns the counts of the deposition plus ``mc_accepted`` and
    ``mc_rejected``. Arguments are taken as checked.

    1. Expansion: ``y -> s + A (y - s)`` with ``s = scale_from``.
    2. Disordering: ``mc_loops`` loops; in each, every disk in increasing index draws
       a length ``(A - 1) u1`` and a direction ``2π u2`` (two uniform draws, in that
       order) and moves by it unless the new centre overlaps a disk, a wall or the
       base. Both numbers are drawn whether or not the move is accepted, so every
       loop consumes exactly ``2 N`` draws.
    3. All supports cleared; deposition from the same stream.
    """
    a = amplitude
    base = scale_from
    for k, (x, y) in enumerate(positions):
        positions[k] = (x, base + a * (y - base))
    accepted = rejected = 0
    max_step = a - 1.0
    for _ in range(mc_loops):
        for i in range(len(positions)):
            r = max_step * rng.uniform()
            angle = 2.0 * math.pi * rng.uniform()
            px, py = positions[i]
            q = (px + r * math.cos(angle), py + r * math.sin(angle))
            if _accept(positions, i, q, width):
                positions[i] = q
                accepted += 1
            else:
                rejected += 1
    for s in supports:
        s[0] = s[1] = NONE
    counts = run_deposition(positions, supports, width, delta, rng, move_order=move_order, support_loss=support_loss)
    return dict(counts, mc_accepted=accepted, mc_rejected=rejected)


def tap(
    packing: Packing,
    gamma: Optional[float] = None,
    *,
    amplitude: Optional[float] = None,
    mc_loops: int = 20,
    delta: float = DEFAULT_DELTA,
    seed: int = 0,
    scale_from: float = 0.0,
    move_order: str = "sweeps",
    support_loss: str = "keep",
) -> Packing:
    """Tap a packing once and deposit it again, with the pure-Python reference kernel.

    Same signature, checks and result as :func:`granjam.tap`: every height is scaled
    by ``A = 1 + gamma**2`` (from ``y = scale_from``), ``mc_loops`` Monte Carlo loops
    displace each disk in turn, then all supports are cleared and the disks deposited
    (see :func:`tap_in_place` for the exact steps). The supports of ``packing`` are
    ignored.

    Returns
    -------
    Packing
        The deposited packing: the same as ``granjam.tap`` with the same arguments
        (positions to round-off, supports exactly).
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    a = amplitude_of(gamma, amplitude)
    mc_loops = as_count(mc_loops, "mc_loops")
    if mc_loops > _U32_MAX:
        # The core takes a u32 (PyO3 raises OverflowError for a larger int).
        raise OverflowError(f"mc_loops must be < 2**32, got {mc_loops}")
    delta = as_delta(delta)
    scale_from = as_scale_from(scale_from)
    seed = as_seed(seed)
    move_order = as_choice(move_order, "move_order")
    support_loss = as_choice(support_loss, "support_loss")
    width = packing.width
    positions: List[Point] = [(x, y) for x, y in packing.positions.tolist()]
    supports: List[List[int]] = [[NONE, NONE] for _ in positions]
    tap_in_place(
        positions, supports, width, a, mc_loops, scale_from, delta, Rng(seed),
        move_order=move_order, support_loss=support_loss,
    )
    return to_packing(positions, supports, width)
