"""The tap: a vertical expansion by ``A``, Monte Carlo disordering, and a new
deposition. A mirror of ``rust/tap.rs`` (``docs/reference/model.md``, "Tap").

One random stream, ``Rng(seed)``, serves the whole tap: the Monte Carlo loops draw
from it first and the deposition then continues the same stream. That is what the
core does, so the reference must do it too to reach the same packing.

The Monte Carlo overlap test asks Rust's cell list for the disks near the trial
centre and rejects the move if any other disk's centre is closer than 1. Every disk
left out by the cell list is at least one diameter away in x or in y, so it cannot
fail the test; this kernel simply tests every disk. The fixed bodies are one list of
contact primitives (:mod:`granjam.reference.contact`), asked in one loop each time: the
lift's first contact, and the trial centre's gap and path.
"""

from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple

from .._checks import amplitude_of, as_seed
from ..model import Model
from ..packing import NONE, Packing
from .contact import Primitive, primitives
from .deposition import obstacles_of, plain_model, run_deposition, to_packing
from .geometry import NO_PART, Point, lift_to_contact
from .rng import Rng
from .walls import Wall, walls_of

__all__ = ["expand", "tap", "tap_in_place"]


def _accept(positions: List[Point], radii: Sequence[float], i: int, q: Point, width: float) -> bool:
    """True when disk ``i`` (radius ``r_i``) may move to ``q``: inside the box by its
    radius and no other centre closer than ``d = r_i + r_k`` (``accept`` in Rust; 1 among
    equal disks).

    The distance is compared squared, ``dx*dx + dy*dy >= d * d``, as nalgebra's
    ``norm_squared`` computes it (no square root, so no extra rounding).
    """
    qx, qy = q
    r = radii[i]
    if qx < r or qx > width - r or qy < r:
        return False
    for k, (x, y) in enumerate(positions):
        if k == i:
            continue
        d = r + radii[k]
        dx = x - qx
        dy = y - qy
        if not dx * dx + dy * dy >= d * d:
            return False
    return True


def _clear_of_bodies(parts: Sequence[Primitive], p: Point, q: Point, r: float) -> bool:
    """True when a disk of radius ``r`` moving from ``p`` to ``q`` overlaps no fixed body's
    primitive at ``q`` (a negative gap is an overlap; touching is allowed) and its straight
    path crosses no face (``clear_of_bodies`` in Rust)."""
    return not any(part.gap(q, r) < 0.0 or part.crossed_by(p, q) for part in parts)


def expand(
    positions: List[Point],
    a: float,
    base: float,
    obstacles: Sequence[Tuple[float, float, float]],
    walls: Sequence[Wall] = (),
    radii: Optional[Sequence[float]] = None,
) -> None:
    """The expansion in place (``expand`` in Rust): ``y -> base + a (y - base)``; among
    obstacles (``(x, y, R)`` triples) and walls the disks (of ``radii``, ``None``: all
    0.5) are lifted one at a time, highest first (ties by index), each stopped at its
    first contact with a fixed body or a disk already lifted."""
    _expand(positions, a, base, primitives(obstacles, walls), radii)


def _expand(
    positions: List[Point], a: float, base: float, parts: Sequence[Primitive], radii: Optional[Sequence[float]]
) -> None:
    """:func:`expand` among the fixed bodies' contact primitives ``parts``."""
    if not parts:
        if radii is None or all(r == 0.5 for r in radii):
            for k, (x, y) in enumerate(positions):
                positions[k] = (x, base + a * (y - base))
        else:
            # A disk smaller than scale_from would go below the base: it stays on it.
            for k, ((x, y), r) in enumerate(zip(positions, radii)):
                positions[k] = (x, max(base + a * (y - base), r))
        return
    sizes = [0.5] * len(positions) if radii is None else radii
    order = sorted(range(len(positions)), key=lambda i: (-positions[i][1], i))
    for i in order:
        px, py = positions[i]
        r = sizes[i]
        target = base + a * (py - base)
        others = [(k, q) for k, q in enumerate(positions) if k != i]
        hit = lift_to_contact((px, py), target - py, others, enumerate(parts), radius=r, radii=sizes)
        if hit is None:
            y = target
        elif hit.part != NO_PART:
            # A fixed body's primitive stops it at its contact exactly.
            y = parts[hit.part].landing_after_lift((px, py), r, hit.travel)
        else:
            qx, qy = positions[hit.obstacle]
            d = r + sizes[hit.obstacle]
            dx = px - qx
            y = qy - math.sqrt(d * d - dx * dx)
        positions[i] = (px, max(y, py))


def displacement(mc_step: str, s: float, rng: Rng) -> Point:
    """One Monte Carlo displacement of largest length (or side) ``s`` (``displacement``
    in Rust), from two uniform draws ``u1, u2`` taken in that order: ``"length"`` moves
    a length ``s u1`` in the direction ``2π u2``, ``"area"`` a length ``s √u1`` in the
    direction ``2π u2``, ``"axes"`` by ``(s (2 u1 − 1), s (2 u2 − 1))``."""
    u1 = rng.uniform()
    u2 = rng.uniform()
    if mc_step == "axes":
        return (s * (2.0 * u1 - 1.0), s * (2.0 * u2 - 1.0))
    r = s * u1 if mc_step == "length" else s * math.sqrt(u1)
    angle = 2.0 * math.pi * u2
    return (r * math.cos(angle), r * math.sin(angle))


def tap_in_place(
    positions: List[Point],
    supports: List[List[int]],
    width: float,
    amplitude: float,
    model: Model,
    rng: Rng,
    obstacles: Sequence[Tuple[float, float, float]] = (),
    walls: Sequence[Wall] = (),
    radii: Optional[Sequence[float]] = None,
) -> Dict[str, int]:
    """Tap the disks (of ``radii``, ``None``: all 0.5) in place (``tap`` in Rust): expand, disorder, clear all
    supports, deposit. Returns the counts of the deposition plus ``mc_accepted`` and
    ``mc_rejected``. Arguments are taken as checked.

    1. Expansion: ``y -> s + A (y - s)`` with ``s = model.scale_from``; among the
       fixed ``obstacles`` (``(x, y, R)`` triples) a lift stopped at contact
       (:func:`expand`).
    2. Disordering: ``model.mc_loops`` loops; in each, every disk in turn (increasing
       index, or with ``mc_order="shuffled"`` the order of ``rng.shuffle`` applied to
       ``0..N`` afresh each loop) draws a displacement (:func:`displacement`) and moves
       by it unless the new centre overlaps a disk, a wall, the base, an obstacle or
       a wall segment, or its straight path crosses a wall segment. Both numbers
       are drawn whether or not the move is accepted, so every loop consumes exactly
       ``2 N`` draws (plus the shuffle's).
    3. All supports cleared; deposition from the same stream.
    """
    a = amplitude
    sizes = [0.5] * len(positions) if radii is None else list(radii)
    parts = primitives(obstacles, walls)
    _expand(positions, a, model.scale_from, parts, sizes)
    accepted = rejected = 0
    max_step = a - 1.0
    order = list(range(len(positions)))
    for _ in range(model.mc_loops):
        if model.mc_order == "shuffled":
            order = list(range(len(positions)))
            rng.shuffle(order)
        for i in order:
            dx, dy = displacement(model.mc_step, max_step, rng)
            px, py = positions[i]
            q = (px + dx, py + dy)
            if _accept(positions, sizes, i, q, width) and _clear_of_bodies(parts, (px, py), q, sizes[i]):
                positions[i] = q
                accepted += 1
            else:
                rejected += 1
    for s in supports:
        s[0] = s[1] = NONE
    counts = run_deposition(
        positions, supports, width, model.delta, rng, model, obstacles=obstacles, walls=walls, radii=radii
    )
    return dict(counts, mc_accepted=accepted, mc_rejected=rejected)


def tap(
    packing: Packing,
    gamma: Optional[float] = None,
    *,
    amplitude: Optional[float] = None,
    model: Optional[Model] = None,
    seed: int = 0,
) -> Packing:
    """Tap a packing once and deposit it again, with the pure-Python reference kernel.

    Same signature, checks and result as :func:`granjam.tap` with a plain-kernel model:
    every height is scaled by ``A = 1 + gamma**2`` (from ``y = model.scale_from``),
    ``model.mc_loops`` Monte Carlo loops displace each disk in turn, then all supports
    are cleared and the disks deposited (see :func:`tap_in_place` for the exact steps).
    The supports of ``packing`` are ignored.

    Returns
    -------
    Packing
        The deposited packing: the same as ``granjam.tap`` with the same arguments
        (positions to round-off, supports exactly).
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    a = amplitude_of(gamma, amplitude)
    model = plain_model(model)
    seed = as_seed(seed)
    width = packing.width
    positions: List[Point] = [(x, y) for x, y in packing.positions.tolist()]
    supports: List[List[int]] = [[NONE, NONE] for _ in positions]
    radii = None if packing._core_radii is None else packing.radii.tolist()
    scene = packing.scene
    tap_in_place(positions, supports, width, a, model, Rng(seed), obstacles_of(scene), walls_of(scene), radii)
    return to_packing(positions, supports, scene, radii)
