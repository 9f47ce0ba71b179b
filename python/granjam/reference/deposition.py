"""The Manna–Khakhar pseudo-dynamics: disks fall a length δ or roll an arc δ over
their one supporting disk until every disk is stable.

A mirror of ``rust/kernel/`` (and of the rule options of ``rust/model.rs``),
written to be read. It takes every decision the Rust kernel takes, in the same
order, and draws the same random numbers at the same moments, so from the same input
and seed both end in the same configuration. The one deliberate difference is the
search for obstacles: Rust asks its cell list for the disks near a move, this kernel
offers every other disk still in the box. The geometry functions pick the contact of
least travel with a fixed tie-break and ignore disks out of reach, so a superset of
candidates gives the same contact (at O(N) cost per move, which is fine for the
small systems a specification is checked on).

(The module is called ``deposition`` rather than ``deposit`` so that the function
:func:`granjam.reference.deposit` does not shadow its own module, as
``granjam.deposition`` / :func:`granjam.deposit` do for the Rust kernel.)

Move order (``move_order``, ``MoveOrder`` in Rust):

- ``"sweeps"`` (the default): the deposition runs in sweeps. A sweep takes the
  unstable disks in increasing index, shuffles them with the documented random
  stream (:meth:`Rng.shuffle`) and moves each once (skipping any that became stable
  in the meantime). Disks made unstable during a sweep (a support of theirs moved)
  join the next sweep, so none is ever lost. Deposition ends after the first sweep
  that leaves no disk unstable.
- ``"random"`` (``RandomPick``): one disk at a time, drawn uniformly among the
  unstable disks. They are kept in a pool (initially in increasing index); each move
  draws ``below(len(pool))``; a disk that becomes stable is swap-removed, a disk
  woken by the move is appended.

Support rules:

- a falling disk's first contact (base or disk) becomes its first support; the base
  makes it stable;
- a rolling disk's first contact (disk or wall) becomes its second support if it lies
  on the other side of the centre from the first support and one of the two is below
  the centre (the disk is then stable, even when that contact is above its centre: a
  wedge); otherwise the lower of the two becomes the first support (ties to the new
  contact) and the disk goes on rolling. A disk exactly above its pivot rolls the way
  the coin sent it, so the pivot counts as behind it: a contact that stops it is on
  the other side, and holds it;
- a disk whose sole support is a wall, or a disk whose centre is not strictly below
  its own, loses it and falls;
- when a disk is displaced, every disk it supported loses it (``support_loss``,
  ``SupportLoss`` in Rust): with ``"keep"`` (the default) a first support is
  replaced by the second (if any) and the disk moves again; with ``"fall"`` it loses
  both and falls.

Discharge (``deposit_through_opening``): with a gap ``[lo, hi]`` in the base, a disk
that falls onto the base with its centre in the gap leaves the box instead of landing
(see :mod:`granjam.reference.discharging`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import as_count, as_seed
from .._core import DepositionStuckError
from ..model import Model, as_model
from ..packing import BASE, FIRST_OBSTACLE, FIRST_WALL, LEFT_WALL, NONE, RIGHT_WALL, Packing, as_positions
from ..scene import Scene, scene_or_width
from .contact import Circle, Face, Primitive, owner_table, primitives
from .geometry import (
    CONTACT_TOL,
    LEVEL_TOL,
    NO_PART,
    ZERO_MOVE,
    Hit,
    Point,
    Roll,
    earliest,
    fall_to_contact,
    norm,
    roll_to_contact,
    wrap,
)
from .rng import MASK64, Rng
from .walls import Wall, holds_alone, straight_to_circle, walls_of

__all__ = [
    "DEFAULT_MODEL",
    "DepositionStuckError",
    "DepositionTrace",
    "Reinsertion",
    "TimedFlow",
    "deposit",
    "deposit_through_opening",
    "flow_through_opening_timed",
    "highest_point",
    "move_cap",
    "obstacles_of",
    "plain_model",
    "roll_angle",
    "roll_angle_on",
    "roll_angle_about",
    "walls_of",
]


def is_obstacle(s: int) -> bool:
    """True for an obstacle's support code (``FIRST_WALL < s <= FIRST_OBSTACLE``)."""
    return FIRST_WALL < s <= FIRST_OBSTACLE


def is_wall(s: int) -> bool:
    """True for a wall segment's support code (``s <= FIRST_WALL``)."""
    return s <= FIRST_WALL


DEFAULT_MODEL = Model(kernel="plain")
"""The reference's default model: ``Model()`` with the plain kernel, the only one it runs."""


def plain_model(model: object) -> Model:
    """``model`` checked for the reference kernel (``None``: :data:`DEFAULT_MODEL`): it
    runs the plain kernel, so a model naming another one is a ValueError."""
    model = DEFAULT_MODEL if model is None else as_model(model)
    if model.kernel != "plain":
        raise ValueError(
            f"the reference kernel runs kernel='plain' only, got kernel={model.kernel!r}; "
            "pass model.replace(kernel='plain')"
        )
    return model


def roll_angle(delta: float, roll_arc: str) -> float:
    """The angle one roll step on a disk turns the centre by (``Rules::roll_angle``):
    ``delta`` for an arc of the centre's path, ``2 delta`` for an arc on the support's
    surface."""
    return delta if roll_arc == "centre" else 2.0 * delta


def roll_angle_on(delta: float, radius: float, roll_arc: str) -> float:
    """The angle one roll step on a fixed obstacle of radius ``radius`` turns the centre
    by (``Rules::roll_angle_on``): ``delta / (0.5 + R)`` for an arc of the centre's path,
    ``delta / R`` for an arc on the obstacle's surface."""
    return delta / (0.5 + radius) if roll_arc == "centre" else delta / radius


def roll_angle_about(delta: float, own: float, radius: float, roll_arc: str) -> float:
    """The angle one roll step of a disk of radius ``own`` on a body of radius ``radius``
    turns the centre by (``Rules::roll_angle_about``): ``delta / (own + radius)`` for an
    arc of the centre's path, ``delta / radius`` for an arc on the support's surface."""
    return delta / (own + radius) if roll_arc == "centre" else delta / radius


def obstacles_of(scene: Scene) -> List[Tuple[float, float, float]]:
    """The scene's obstacles as ``(x, y, R)`` triples, what the kernel takes."""
    return [(o.x, o.y, o.radius) for o in scene.obstacles]


def move_cap(top: float, delta: float, max_moves_per_disk: Optional[int] = None) -> int:
    """Moves one disk may make before the deposition is declared stuck.

    Unless given, 50 times the steps of a fall from the highest centre ``top`` plus
    a full turn of rolling (``DepositParams::move_cap``): a disk needs about
    ``top / delta`` moves to fall and a few hundred more to roll into place.

    Rust computes ``(steps as u64).saturating_add(100).saturating_mul(50)``: the
    cast saturates at ``2**64 - 1`` (infinity included) and so do the additions, so a
    tiny ``delta`` gives the largest cap rather than a wrapped, small one.
    """
    if max_moves_per_disk is not None:
        return max_moves_per_disk
    steps = _ceil(top / delta) + _ceil(2.0 * math.pi / delta)  # the f64 sum Rust forms
    steps_u64 = MASK64 if steps >= 2.0**64 else int(steps)  # `as u64` saturates
    return min(min(steps_u64 + 100, MASK64) * 50, MASK64)


def _ceil(v: float) -> float:
    """Rust's ``f64::ceil``: a float, and infinity stays infinity."""
    return float(math.ceil(v)) if math.isfinite(v) else v


class DepositionTrace:
    """A hook into a reference deposition, for reading how it goes (``lab/limit_trace.py``
    traces where two move orders part ways): pass an instance of a subclass as
    ``trace=`` to :func:`deposit`, and the kernel calls its methods as it moves. The
    trace only watches: what it does changes neither the deposition nor its random
    stream. Each method does nothing here; override the ones wanted. (The Rust kernel
    has no such hook: it is a reading aid of the specification.)
    """

    def supports_set(self, sweep: int, disk: int, first: int, second: int, centre: Point) -> None:
        """Disk ``disk``, its centre at ``centre``, takes the supports ``first`` and
        ``second`` (disk indices or the codes of :attr:`granjam.Packing.supports`), in
        sweep ``sweep`` (counted from 1; 0 throughout with ``move_order="random"``).

        Called for every pair of supports a move of the disk gives it, including
        ``(NONE, NONE)`` when it loses them and falls; not when a disk it rests on moves
        away and it keeps what is left (``support_loss``), which the disk's next move
        then reports."""

    def coin_tossed(self, sweep: int) -> None:
        """A disk exactly above its pivot tossed a coin for the direction of its roll (a
        roll's only draw from the random stream), in sweep ``sweep``."""


@dataclasses.dataclass
class Reinsertion:
    """The working state of a continuous recirculation during one flow (``Reinsertion``
    in ``rust/kernel/recirculation.rs``): every disk out comes back at once above the
    free surface (:meth:`_Deposition.reinsert`).

    ``entry`` is the entry level, the highest point of the contents when the flow
    started (of a disk, an obstacle, a wall or a polygon) plus 0.5; ``rng`` the
    recirculation's own stream (``Rng(seed)``), one uniform per disk out, so that the
    dynamics' stream is the same as without. ``stop_after``: the openings close once
    that many disks are out (``None``: only a jam ends the flow; it is ``None`` too
    while the disks removed first come back, which are not counted); ``closed``: they
    have closed.
    """

    rng: Rng
    entry: float
    stop_after: Optional[int] = None
    closed: bool = False


def _as_trace(trace: object) -> Optional[DepositionTrace]:
    if trace is not None and not isinstance(trace, DepositionTrace):
        raise TypeError(f"trace must be a granjam.reference.DepositionTrace or None, got {type(trace).__name__}")
    return trace


class _Deposition:
    """The working state of one deposition (``Deposition`` in Rust).

    Positions are ``(x, y)`` tuples of floats and supports ``[first, second]`` lists
    of support codes, so that all arithmetic is on Python floats, IEEE-identical to
    Rust's ``f64``. Both lists are updated in place: the caller reads the result from
    them.
    """

    def __init__(
        self,
        positions: List[Point],
        supports: List[List[int]],
        width: float,
        delta: float,
        model: Model,
        max_moves_per_disk: Optional[int] = None,
        obstacles: Sequence[Tuple[float, float, float]] = (),
        walls: Sequence[Wall] = (),
        radii: Optional[Sequence[float]] = None,
        trace: Optional[DepositionTrace] = None,
    ) -> None:
        n = len(positions)
        self.trace = trace
        # The radius of each disk (all 0.5: the paper's equal disks), and whether every
        # disk has 0.5, when the roll angles are the ones computed once (as Rust).
        self.radii: List[float] = [0.5] * n if radii is None else [float(r) for r in radii]
        self.monodisperse = all(r == 0.5 for r in self.radii)
        self.roll_arc = model.roll_arc
        # The fixed bodies as one list of contact primitives, each with its index (what
        # every move queries), and the first primitive of each by its support code.
        self.parts: List[Tuple[int, Primitive]] = list(enumerate(primitives(obstacles, walls)))
        self.part_of = owner_table([part for _, part in self.parts])
        self.positions = positions
        self.supports = supports
        self.width = width
        self.delta = delta
        self.roll_angle = roll_angle(delta, model.roll_arc)
        self.move_order = model.move_order
        self.support_loss = model.support_loss
        self.exit_rule = model.exit_rule
        top = max([0.5] + [p[1] for p in positions])
        # A disk may slide the length of every wall on its way down, beyond its fall.
        slides = sum(part.wall.length for _, part in self.parts if isinstance(part, Face))
        self.cap = move_cap(top + slides, delta, max_moves_per_disk)
        # dependents[i]: the disks that have disk i as a support, in the order Rust
        # builds and updates them (it decides the order disks are woken in, which the
        # "random" move order sees).
        self.dependents: List[List[int]] = [[] for _ in range(n)]
        for i, pair in enumerate(supports):
            for s in pair:
                if s >= 0:
                    self.dependents[s].append(i)
        self.moves_of = [0] * n
        self.woken: List[int] = []
        self.stats = {
            "moves": 0,
            "falls": 0,
            "lazy_falls": 0,
            "long_falls": 0,
            "rolls": 0,
            "zero_moves": 0,
            "sweeps": 0,
            "max_moves_of_a_disk": 0,
        }
        # The gaps [lo, hi] in the base (apart; none in a deposit), and the disks that left
        # through it, in order. A disk that left is out of the box: Rust takes it out
        # of its cell list, so it is no obstacle to anyone (in_box[i] is False).
        self.openings: List[Tuple[float, float]] = []
        self.exited: List[int] = []
        self.in_box = [True] * n
        # Aligned with `exited`: where each disk was as it left, and the sweep it left in
        # (the sweeps done when the sweep it left in ended; 0 under "random").
        self.exit_positions: List[Point] = []
        self.exit_sweeps: List[int] = []
        self.elapsed_sweeps = 0
        # Continuous recirculation, when the flow puts its disks out back in.
        self.reinsertion: Optional[Reinsertion] = None

    # -- state ---------------------------------------------------------------

    def is_stable(self, i: int) -> bool:
        """A disk rests on the base, or on two supporting contacts."""
        s1, s2 = self.supports[i]
        if s1 == BASE or (s1 != NONE and s2 != NONE):
            return True
        # A horizontal face (a polygon's) holds a disk alone, as the base does.
        return s2 == NONE and is_wall(s1) and holds_alone(self.wall(FIRST_WALL - s1), self.positions[i])

    def part(self, s: int) -> Primitive:
        """The first contact primitive of the fixed body of support code ``s``: an
        obstacle's circle, a wall's face."""
        return self.parts[self.part_of[s]][1]

    def parts_but(self, *skipped: int) -> List[Tuple[int, Primitive]]:
        """The contact primitives with their index, but those of index ``skipped``."""
        return [(m, part) for m, part in self.parts if m not in skipped]

    def others(self, *excluded: int) -> Iterator[Tuple[int, Point]]:
        """Every disk in the box but ``excluded``, as candidates for a contact (the
        brute-force stand-in for the cell list: a superset of the disks within reach)."""
        for k, q in enumerate(self.positions):
            if self.in_box[k] and k not in excluded:
                yield k, q

    # -- move orders ---------------------------------------------------------

    def run(self, rng: Rng) -> None:
        """Move unstable disks until none is left (``Deposition::run``)."""
        if self.move_order == "sweeps":
            self.run_sweeps(rng)
        else:
            self.run_random_picks(rng)
        self.stats["max_moves_of_a_disk"] = max(self.moves_of, default=0)

    def run_sweeps(self, rng: Rng) -> None:
        """Sweep until no disk is unstable (``run_sweeps``, the default move order)."""
        n = len(self.positions)
        sweep = [i for i in range(n) if not self.is_stable(i)]
        clock = 0
        while sweep:
            self.stats["sweeps"] += 1
            rng.shuffle(sweep)
            for i in sweep:
                # As in Rust, a disk is moved only if still unstable (a defensive
                # check: no move of another disk makes a disk stable).
                if not self.is_stable(i):
                    self.move_disk(i, rng)
            clock += 1
            # The disks that left in this sweep left at its clock (a flow's exit times).
            self.exit_sweeps += [clock] * (len(self.exited) - len(self.exit_sweeps))
            # The next sweep: this sweep's disks still unstable and the disks woken
            # meanwhile, each once, in increasing index.
            following = {i for i in sweep + self.woken if not self.is_stable(i)}
            self.woken.clear()
            sweep = sorted(following)
        self.elapsed_sweeps = clock

    def run_random_picks(self, rng: Rng) -> None:
        """One uniformly drawn unstable disk at a time (``run_random_picks``).

        The pool and the slot of each disk in it are kept exactly as in Rust (swap
        removal, appends in the order disks were woken), because the drawn index
        ``below(len(pool))`` names a slot, so the pool's order is part of the stream.
        """
        n = len(self.positions)
        out = -1  # u32::MAX in Rust: not in the pool
        pool = [i for i in range(n) if not self.is_stable(i)]
        slot = [out] * n
        for k, i in enumerate(pool):
            slot[i] = k
        while pool:
            i = pool[rng.below(len(pool))]
            self.move_disk(i, rng)
            if self.is_stable(i):
                # Vec::swap_remove(k): the last element takes slot k.
                k = slot[i]
                last = pool.pop()
                if k < len(pool):
                    pool[k] = last
                    slot[pool[k]] = k
                slot[i] = out
            for m in self.woken:
                if slot[m] == out and not self.is_stable(m):
                    slot[m] = len(pool)
                    pool.append(m)
            self.woken.clear()

    def move_disk(self, i: int, rng: Rng) -> None:
        """One move of the unstable disk ``i``: fall if it has no support, roll if it
        has one disk."""
        self.stats["moves"] += 1
        self.moves_of[i] += 1
        if self.moves_of[i] > self.cap:
            x, y = self.positions[i]
            raise DepositionStuckError(
                f"deposition did not settle: disk {i} made {self.moves_of[i]} moves "
                f"(cap {self.cap}) and is still unstable at ({x}, {y})"
            )
        first = self.supports[i][0]
        if first == NONE:
            self.fall(i)
        elif first >= 0 or is_obstacle(first):
            self.roll(i, first, rng)
        elif is_wall(first):
            self.on_wall(i, FIRST_WALL - first, rng)
        else:
            # Not reached: a wall is never left as a sole support (see lose_support).
            self.set_supports(i, NONE, NONE)
            self.fall(i)

    # -- falls ---------------------------------------------------------------

    def fall(self, i: int) -> None:
        """Fall by ``delta``, or less onto the first thing in the way, which becomes
        the sole support; over the opening, the base is not there and the disk
        leaves the box."""
        px, py = self.positions[i]
        r = self.radii[i]
        # Under exit_rule="fall_through" there is no base over the opening: the disk
        # falls on through it, and leaves once wholly below the base.
        through = self.exit_rule == "fall_through" and self.over_opening(px)
        hit = fall_to_contact(
            (px, py),
            self.delta,
            self.others(i),
            base=not through,
            parts=self.parts,
            radius=r,
            radii=self.radii,
        )
        if hit is None and through and py - self.delta <= -r:
            self.stats["falls"] += 1
            self.exit(i)
            return
        if hit is None:
            self.stats["falls"] += 1
            self.displace(i, (px, py - self.delta))
            return
        if hit.obstacle == BASE and self.over_opening(px):
            self.stats["falls"] += 1
            self.exit(i)
            return
        if hit.travel > ZERO_MOVE:
            self.stats["falls"] += 1
            if hit.obstacle >= 0:
                # Put the disk exactly at contact height, not at py - travel.
                qx, qy = self.positions[hit.obstacle]
                d = r + self.radii[hit.obstacle]
                dx = px - qx
                y = qy + math.sqrt(d * d - dx * dx)
            elif hit.part != NO_PART:
                # A fixed body's primitive places it on its contact exactly.
                y = self.parts[hit.part][1].landing_after_fall((px, py), r, hit.travel)
            else:
                y = r
            self.displace(i, (px, y))
        else:
            self.stats["zero_moves"] += 1
        # A disk passing through the opening supports nothing: the disk that met it
        # stays in contact and falls on behind it.
        if not self.is_passing_through(hit.obstacle):
            self.set_supports(i, hit.obstacle, NONE)

    # -- rolls ---------------------------------------------------------------

    def roll_direction(self, dx: float, rng: Rng) -> float:
        """Roll away from the pivot: ``-1.0`` (clockwise) when right of it, ``+1.0``
        when left. Only a disk exactly on top (``dx == 0.0``) tosses a coin, and only
        then is the random stream consumed."""
        if dx > 0.0:
            return -1.0
        if dx < 0.0:
            return 1.0
        if self.trace is not None:
            self.trace.coin_tossed(self.stats["sweeps"])
        return -1.0 if rng.coin() else 1.0

    def support_point(self, s: int, p: Point) -> Point:
        """Where support ``s`` touches a disk at ``p``: a disk's centre, or its fixed
        body's primitive's support point (an obstacle's centre, a wall's point nearest to
        ``p``; ``Packing::support_point``)."""
        if s >= 0:
            return self.positions[s]
        return self.part(s).support_point(p)

    # -- walls ---------------------------------------------------------------

    def on_wall(self, i: int, k: int, rng: Rng) -> None:
        """One move of disk ``i`` whose one support is wall ``k``: a slide down its
        face, or a roll over one of its ends (``Deposition::on_wall``)."""
        w = self.wall(k)
        p = self.positions[i]
        if w.nearest(p)[1] >= p[1] - LEVEL_TOL:
            # Not held from below (to round-off: LEVEL_TOL). An end below the centre that
            # the disk touches holds it (a disk beside a vertical face at its lower end):
            # it rolls over it, away from the face.
            r = self.radii[i]

            def touching(e: Point) -> bool:
                return e[1] < p[1] - LEVEL_TOL and norm(p[0] - e[0], p[1] - e[1]) <= r + CONTACT_TOL

            if touching(w.a) or touching(w.b):
                self.roll(i, FIRST_WALL - k, rng, end=(w, touching(w.a), False))
                return
            self.set_supports(i, NONE, NONE)
            self.fall(i)
            return
        u = w.along_of(p)
        if w.a[1] == w.b[1]:
            # A horizontal face (a polygon's): on it the disk rests; beyond an end it
            # rolls over the end, away from the face.
            if holds_alone(w, p):
                self.set_supports(i, FIRST_WALL - k, NONE)
            else:
                self.roll(i, FIRST_WALL - k, rng, end=(w, u < 0.0, False))
            return
        forward = w.along[1] < 0.0
        at_end = 1e-9
        if forward:
            on_face = u >= -at_end and u < w.length - at_end
        else:
            on_face = u > at_end and u <= w.length + at_end
        if on_face:
            self.slide(i, k, w, u, forward)
        else:
            at_a = u < -at_end if forward else u <= at_end
            self.roll(i, FIRST_WALL - k, rng, end=(w, at_a, at_a == forward))

    def wall(self, k: int) -> Wall:
        """The segment of wall ``k``: its face's geometry."""
        face = self.part(FIRST_WALL - k)
        assert isinstance(face, Face)
        return face.wall

    def slide(self, i: int, k: int, w: Wall, u: float, forward: bool) -> None:
        """One slide step of disk ``i`` down the face of wall ``k`` (``Deposition::slide``):
        its centre on the face's parallel at its radius ``r_i``."""
        px, py = p = self.positions[i]
        ri = self.radii[i]
        dx, dy = d = w.downhill()
        to_end = w.length - u if forward else u
        max_t = min(self.delta, to_end)
        best: Optional[Hit] = None

        def take(travel: Optional[float], obstacle: int, part: int = NO_PART) -> None:
            nonlocal best
            if travel is not None and travel <= max_t:
                best = earliest(best, Hit(travel, obstacle, part))

        width = self.width
        if dx > 0.0:
            take(max((width - ri - px) / dx, 0.0), RIGHT_WALL)
        elif dx < 0.0:
            take(max((ri - px) / dx, 0.0), LEFT_WALL)
        take(max((py - ri) / -dy, 0.0), BASE)
        for j, q in self.others(i):
            take(straight_to_circle(p, d, q, ri + self.radii[j]), j)
        # The primitives ahead, but wall k's own: its face is slid on, its ends are where
        # the slide ends.
        # Not wall k's own parts, nor another end at one of its ends (a shared vertex,
        # which the slide leaves along its tangent: Deposition::slide).
        for m, part in self.parts:
            if part.owner != FIRST_WALL - k and not part.is_point_at(w.a) and not part.is_point_at(w.b):
                take(part.ray(p, d, ri), part.owner, m)
        direction = -1.0 if dx > 0.0 else 1.0

        def along(t: float) -> float:
            return u + t if forward else u - t

        if best is None:
            self.stats["rolls"] += 1
            to = w.on_face(w.length if forward else 0.0, ri) if max_t == to_end else w.on_face(along(max_t), ri)
            self.displace(i, self.clamp_to_box(to, ri))
            return
        hit = best
        nx, ny = w.normal
        if hit.obstacle == BASE:
            to = (w.a[0] + (ri - ny * (ri - w.a[1])) / nx, ri)
        elif hit.obstacle in (LEFT_WALL, RIGHT_WALL):
            x = ri if hit.obstacle == LEFT_WALL else width - ri
            to = (x, w.a[1] + (ri - nx * (x - w.a[0])) / ny)
        else:
            to = w.on_face(along(hit.travel), ri)
        to = self.clamp_to_box(to, ri)
        if hit.obstacle == BASE and self.over_opening(to[0]):
            self.stats["rolls"] += 1
            self.exit(i)
            return
        if hit.travel > ZERO_MOVE:
            self.stats["rolls"] += 1
            self.displace(i, to)
        else:
            self.stats["zero_moves"] += 1
        if hit.obstacle == BASE:
            # In the corner of the wall and the base: the base holds it.
            self.set_supports(i, BASE, NONE)
        else:
            self.second_contact(i, FIRST_WALL - k, direction, hit.obstacle)

    # -- rolls on round supports and wall ends -------------------------------

    def roll(self, i: int, on: int, rng: Rng, end: Optional[Tuple[Wall, bool, bool]] = None) -> None:
        """One roll step over the one support ``on``, a disk or a fixed obstacle, or
        (with ``end = (wall, at_a, uphill)``) over an end of the wall ``on``."""
        p = self.positions[i]
        r = self.radii[i]
        # The primitives the roll can meet: all but the pivot's own, the circle rolled on;
        # about a wall's end, that end and the wall's face (whose parallel is the stop).
        parts = self.parts
        if on >= 0:
            rj = self.radii[on]
            angle = self.roll_angle if self.monodisperse else roll_angle_about(self.delta, r, rj, self.roll_arc)
            pivot, radius = self.positions[on], r + rj
            others = self.others(i, on)
        elif is_wall(on):
            assert end is not None
            wall, at_a, _ = end
            # An end is a point: the circle of the disk's radius about it, δ of its path.
            pivot, radius, angle = (wall.a if at_a else wall.b), r, self.delta / r
            others = self.others(i)
            face = self.part_of[on]
            parts = self.parts_but(face, face + 1 if at_a else face + 2)
        else:
            circle = self.part(on)
            assert isinstance(circle, Circle)
            pivot, radius = circle.center, circle.contact_distance(r)
            if self.monodisperse:
                angle = roll_angle_on(self.delta, circle.radius, self.roll_arc)
            else:
                angle = roll_angle_about(self.delta, r, circle.radius, self.roll_arc)
            others = self.others(i)
            parts = self.parts_but(self.part_of[on])
        if pivot[1] >= p[1]:
            # At or below the height of its support's centre: it cannot rest on it.
            self.set_supports(i, NONE, NONE)
            self.fall(i)
            return
        dx = p[0] - pivot[0]
        direction = self.roll_direction(dx, rng)
        roll = Roll.start(pivot, p, direction, angle, radius, r)
        # Over the uphill end of a wall the roll goes onto its face: it stops where the
        # centre comes onto the face's parallel (and slides from there).
        onto_face: Optional[Point] = None
        if end is not None and end[2]:
            wall, at_a, _ = end
            to_face = wrap(direction * (math.atan2(wall.normal[1], wall.normal[0]) - roll.theta0))
            if to_face > 0.0 and to_face <= roll.max_angle:
                roll = dataclasses.replace(roll, max_angle=to_face)
                onto_face = wall.on_face(0.0 if at_a else wall.length, r)
        hit = roll_to_contact(roll, self.width, others, parts, radii=self.radii)
        if hit is None and onto_face is not None:
            self.stats["rolls"] += 1
            self.displace(i, self.clamp_to_box(onto_face, r))
            return
        if hit is None:
            self.stats["rolls"] += 1
            if roll.reaches_horizontal():
                # Off the pivot: it loses its support and falls next move.
                self.displace(i, roll.horizontal_position())
                self.set_supports(i, NONE, NONE)
            else:
                self.displace(i, self.clamp_to_box(roll.position(roll.max_angle), r))
            return
        if hit.obstacle == BASE:
            # A disk larger than its pivot rolls down onto the base.
            self.roll_onto_base(i, roll, hit.travel)
            return
        if hit.travel > ZERO_MOVE:
            self.stats["rolls"] += 1
            if hit.obstacle in (LEFT_WALL, RIGHT_WALL):
                # Exactly against the wall, at the circle's radius from the pivot.
                x = r if hit.obstacle == LEFT_WALL else self.width - r
                c = x - pivot[0]
                to = (x, pivot[1] + math.sqrt(max(radius * radius - c * c, 0.0)))
            else:
                to = self.clamp_to_box(roll.position(hit.travel), r)
            self.displace(i, to)
        else:
            self.stats["zero_moves"] += 1
        # A disk passing through the opening only blocks the roll, which goes on once
        # it has moved away.
        if not self.is_passing_through(hit.obstacle):
            self.second_contact(i, on, direction, hit.obstacle)

    def second_contact(self, i: int, j: int, direction: float, contact: int) -> None:
        """The rolling disk ``i`` on pivot ``j`` (a disk or an obstacle), rolling in
        ``direction``, has touched ``contact``.

        The contact becomes the second support (the disk is stable) if it lies on the
        other side of the centre from the pivot and at least one of the two is below
        the centre; otherwise the lower of the two carries the disk, which rolls on.
        A disk exactly above its pivot (``pivot.x == x``, bit for bit) is set off by
        the coin towards ``-direction`` in x (``direction = -1`` rolls right), so the
        pivot counts as behind it, on the side ``direction``: a contact that stops the
        roll lies ahead, on the other side, and holds the disk. Without this rule a
        disk balanced on a pivot between two touching neighbours rolled into one of
        them forever (docs/reference/model.md, "Supports at a second contact").
        """
        x, y = p = self.positions[i]
        pivot = self.support_point(j, p)
        side_pivot = direction if pivot[0] == x else pivot[0] - x
        side_contact = self.side_of(contact, p)
        round_contact = contact >= 0 or contact <= FIRST_OBSTACLE
        # A contact reached just as the disk comes level with its pivot leaves the
        # pivot beside it, not below: the pair then holds the disk only if the new
        # contact is below its centre (no disk rests on supports all above or level).
        held_from_below = pivot[1] < y or (round_contact and self.support_point(contact, p)[1] < y)
        opposite = side_pivot * side_contact < 0.0
        if opposite and held_from_below:
            self.set_supports(i, j, contact)
            return
        # Both contacts on one side: between equal disks the lower one carries the disk,
        # which rolls on; with an obstacle the contact (ahead of the roll) does.
        # Among disks of several sizes the contact (ahead) carries it, a disk as an
        # obstacle does: a contact ahead may lie above the pivot there.
        if contact >= 0 and j >= 0 and self.monodisperse:
            if self.positions[contact][1] <= pivot[1]:
                self.set_supports(i, contact, NONE)
            else:
                self.set_supports(i, j, NONE)
        elif round_contact:
            self.set_supports(i, contact, NONE)
        else:
            self.set_supports(i, j, NONE)

    def side_of(self, s: int, p: Point) -> float:
        """Signed horizontal offset of a contact from a centre at ``p`` (the box's
        walls: ±1)."""
        if s == LEFT_WALL:
            return -1.0
        if s == RIGHT_WALL:
            return 1.0
        if s >= 0 or s <= FIRST_OBSTACLE:
            return self.support_point(s, p)[0] - p[0]
        return 0.0

    def roll_onto_base(self, i: int, roll: Roll, travel: float) -> None:
        """Disk ``i``, rolling by ``roll``, meets the base after ``travel``
        (``Deposition::roll_onto_base``): put on it exactly at height ``r_i`` on the
        rolling circle, the base its sole support; over an opening it leaves instead."""
        r = self.radii[i]
        c = r - roll.pivot[1]
        x = roll.pivot[0] - roll.dir * math.sqrt(max(roll.radius * roll.radius - c * c, 0.0))
        to = self.clamp_to_box((x, r), r)
        if self.over_opening(to[0]):
            self.stats["rolls"] += 1
            self.exit(i)
            return
        if travel > ZERO_MOVE:
            self.stats["rolls"] += 1
            self.displace(i, to)
        else:
            self.stats["zero_moves"] += 1
        self.set_supports(i, BASE, NONE)

    def clamp_to_box(self, p: Point, r: float = 0.5) -> Point:
        """Keep a centre inside the box by the radius ``r`` (against round-off at the
        walls and base)."""
        x, y = p
        lo, hi = r, self.width - r
        x = lo if x < lo else hi if x > hi else x
        return (x, max(y, r))

    # -- the opening ---------------------------------------------------------

    def over_opening(self, x: float) -> bool:
        """True when a centre at ``x`` is over a gap in the base (ends included)."""
        return any(x >= lo and x <= hi for lo, hi in self.openings)

    def is_passing_through(self, s: int) -> bool:
        """True when support code ``s`` is a disk falling through the opening
        (``exit_rule="fall_through"``): its centre over the opening, below the base
        level."""
        if s < 0 or self.exit_rule != "fall_through":
            return False
        qx, qy = self.positions[s]
        return qy < self.radii[s] and self.over_opening(qx)

    def exit(self, i: int) -> None:
        """Disk ``i`` leaves the box through the opening (or is taken out): it is no
        longer an obstacle, the disks it supported lose it, and it is marked as
        resting on the base so that it is never moved again. Under continuous
        recirculation (:class:`Reinsertion`, until the openings close) it loses its
        dependents and comes back above the free surface at once instead."""
        self.exit_positions.append(self.positions[i])
        if self.reinsertion is not None and not self.reinsertion.closed:
            dependents, self.dependents[i] = self.dependents[i], []
            for m in dependents:
                self.lose_support(m, i)
            self.exited.append(i)
            self.reinsert(i)
            return
        self.in_box[i] = False
        dependents, self.dependents[i] = self.dependents[i], []
        for m in dependents:
            self.lose_support(m, i)
        self.set_supports(i, BASE, NONE)
        self.exited.append(i)

    def reinsert(self, i: int) -> None:
        """Disk ``i`` has just left and lost its dependents (it is in ``exited``): it
        comes back above the free surface with no support and joins the next sweep;
        after the last disk out allowed, the openings close (``Deposition::reinsert``).

        Its centre enters at ``x = r_i + (W - 2 r_i) u``, ``u`` the next uniform of the
        recirculation's own stream, and ``y = entry + r_i``. Every other disk ``k`` it
        would overlap there (``|x_k - x| < r_i + r_k`` and ``y_k + r_i + r_k > y``: one
        still falling from an earlier return) raises it to its contact height over
        ``k``; if any does, the centre goes half a diameter above the highest such
        contact (``y = max(y, raised + 0.5)``)."""
        r = self.reinsertion
        assert r is not None
        ri = self.radii[i]
        x = ri + (self.width - 2.0 * ri) * r.rng.uniform()
        y = r.entry + ri
        raised = -math.inf
        for k, (qx, qy) in enumerate(self.positions):
            if k == i:
                continue
            d = ri + self.radii[k]
            dx = abs(qx - x)
            if dx < d and qy + d > y:
                raised = max(raised, qy + math.sqrt(d * d - dx * dx))
        if raised > -math.inf:
            # Strictly above the contact: half a diameter of air.
            y = max(y, raised + 0.5)
        self.positions[i] = (x, y)
        self.set_supports(i, NONE, NONE)
        # A new journey: the cap on moves counts from here.
        self.moves_of[i] = 0
        self.woken.append(i)
        if r.stop_after is not None and len(self.exited) >= r.stop_after:
            r.closed = True
            self.openings.clear()

    # -- supports ------------------------------------------------------------

    def displace(self, i: int, to: Point) -> None:
        """Move disk ``i`` to ``to``; the disks it supported lose it."""
        self.positions[i] = to
        dependents, self.dependents[i] = self.dependents[i], []
        for m in dependents:
            self.lose_support(m, i)
        # lose_support only removes supports: nothing was added to dependents[i].
        assert not self.dependents[i]

    def lose_support(self, m: int, gone: int) -> None:
        """Disk ``m`` loses disk ``gone`` as a support and is woken."""
        s1, s2 = self.supports[m]
        first = s2 if s1 == gone else s1
        second = NONE if (s1 == gone or s2 == gone) else s2
        if self.support_loss == "fall" and first != BASE:
            first = NONE
        # A sole support must be a disk strictly below the centre, or the base;
        # anything else leaves the disk falling.
        if second == NONE:
            round_first = first >= 0 or first <= FIRST_OBSTACLE
            below = round_first and self.support_point(first, self.positions[m])[1] < self.positions[m][1]
            if not (below or first == BASE):
                first = NONE
        # Any other disk support kept its dependents entry only if it stays a support.
        keep = (first, second)
        for s in (s1, s2):
            if s >= 0 and s != gone and s not in keep:
                _remove_item(self.dependents[s], m)
        self.supports[m] = [first, second]
        self.woken.append(m)

    def set_supports(self, i: int, first: int, second: int) -> None:
        """Set both supports of ``i``, keeping the dependents lists in step."""
        if self.trace is not None:
            self.trace.supports_set(self.stats["sweeps"], i, first, second, self.positions[i])
        old = self.supports[i]
        new = (first, second)
        for s in old:
            if s >= 0 and s not in new:
                _remove_item(self.dependents[s], i)
        for s in new:
            if s >= 0 and s not in old:
                self.dependents[s].append(i)
        self.supports[i] = [first, second]


def _remove_item(items: List[int], item: int) -> None:
    """Remove one occurrence of ``item`` by swap-remove, as Rust does (the order of a
    dependents list decides the order disks are woken in, which matters to the
    "random" move order)."""
    if item in items:
        at = items.index(item)
        items[at] = items[-1]
        items.pop()


def run_deposition(
    positions: List[Point],
    supports: List[List[int]],
    width: float,
    delta: float,
    rng: Rng,
    model: Model,
    *,
    max_moves_per_disk: Optional[int] = None,
    obstacles: Sequence[Tuple[float, float, float]] = (),
    walls: Sequence[Wall] = (),
    radii: Optional[Sequence[float]] = None,
    trace: Optional[DepositionTrace] = None,
) -> Dict[str, int]:
    """Deposit in place (``deposit`` in Rust): move the unstable disks of
    ``positions``/``supports`` (of radii ``radii``, ``None``: all 0.5) until all are
    stable, among the fixed ``obstacles`` (``(x, y, R)`` triples, :func:`obstacles_of`),
    drawing from ``rng``; existing supports are kept; ``trace`` is told each move's
    supports and coins (:class:`DepositionTrace`). Returns the counts. Arguments are
    taken as checked."""
    state = _Deposition(positions, supports, width, delta, model, max_moves_per_disk, obstacles, walls, radii, trace)
    state.run(rng)
    return state.stats


@dataclasses.dataclass
class TimedFlow:
    """What :func:`flow_through_opening_timed` returns (``TimedFlow`` in Rust): the
    counts, the disks that left in order, where and at which sweep each left, the sweeps
    until rest, and whether the openings closed after ``stop_after`` disks out."""

    stats: Dict[str, int]
    exited: List[int]
    exit_positions: List[Point]
    exit_sweeps: List[int]
    elapsed_sweeps: int
    stopped: bool


def highest_point(
    positions: Sequence[Point],
    radii: Optional[Sequence[float]],
    obstacles: Sequence[Tuple[float, float, float]],
    walls: Sequence[Wall],
) -> float:
    """The highest point of a silo's contents (the ``highest`` of ``flow_with``): a
    disk's top, an obstacle's top, a wall's (or a polygon face's) higher end;
    ``-inf`` for an empty box."""
    bodies = [y + radius for _, y, radius in obstacles] + [max(w.a[1], w.b[1]) for w in walls]
    highest = max(bodies, default=-math.inf)
    for k, (_, y) in enumerate(positions):
        highest = max(highest, y + (0.5 if radii is None else radii[k]))
    return highest


def flow_through_opening_timed(
    positions: List[Point],
    supports: List[List[int]],
    width: float,
    delta: float,
    openings: Sequence[Tuple[float, float]],
    remove_first: Sequence[int],
    rng: Rng,
    model: Model,
    obstacles: Sequence[Tuple[float, float, float]] = (),
    walls: Sequence[Wall] = (),
    radii: Optional[Sequence[float]] = None,
    *,
    recirculate: Optional[int] = None,
    stop_after: Optional[int] = None,
) -> TimedFlow:
    """:func:`deposit_through_opening` through the gaps ``openings`` (``(lo, hi)`` pairs,
    apart), also telling where and when each disk left (``flow_through_opening_timed``
    in Rust), and with continuous recirculation when ``recirculate`` (a seed) is given.

    Under recirculation every disk out, and every disk of ``remove_first``, comes back
    at once above the free surface (:meth:`_Deposition.reinsert`), drawn from
    ``Rng(recirculate)``; the entry level is fixed at the start, from the contents'
    highest point (:func:`highest_point`). Once ``stop_after`` disks are out (the disks
    removed first not counted), the openings close: no disk leaves any more and a disk
    reaching the base over one rests on it. The disks out stay in the lists under their
    indices, where they came back to. Arguments are taken as checked.
    """
    if walls and model.exit_rule == "fall_through":
        raise ValueError(
            "exit_rule='fall_through' is not supported in a scene with walls "
            "(docs/reference/model.md, \"Inclined walls\"); use 'at_base'"
        )
    if recirculate is not None and model.exit_rule == "fall_through":
        # Closing the openings would leave the disks passing through them in the base.
        raise ValueError(
            "continuous recirculation needs exit_rule='at_base' "
            "(a disk under 'fall_through' is below the base as it leaves)"
        )
    if recirculate is not None and stop_after == 0:
        raise ValueError("a recirculation's stop_after must be >= 1 disk out")
    highest = highest_point(positions, radii, obstacles, walls)
    state = _Deposition(positions, supports, width, delta, model, obstacles=obstacles, walls=walls, radii=radii)
    state.openings = list(openings)
    if recirculate is not None:
        state.reinsertion = Reinsertion(Rng(recirculate), highest + 0.5)
    for i in remove_first:
        state.exit(i)
    # As in Rust, only the record of exits is cleared: the disks the removals woke
    # (and, under recirculation, the removed disks put back) stay in `woken` and join
    # the first sweep's follow-up (or the first pick's).
    state.exited.clear()
    state.exit_positions.clear()
    if state.reinsertion is not None:
        # From now on the disks out count towards the stop.
        state.reinsertion.stop_after = stop_after
    state.run(rng)
    exit_sweeps = state.exit_sweeps + [state.elapsed_sweeps] * (len(state.exited) - len(state.exit_sweeps))
    return TimedFlow(
        stats=state.stats,
        exited=state.exited,
        exit_positions=state.exit_positions,
        exit_sweeps=exit_sweeps,
        elapsed_sweeps=state.elapsed_sweeps,
        stopped=state.reinsertion is not None and state.reinsertion.closed,
    )


def deposit_through_opening(
    positions: List[Point],
    supports: List[List[int]],
    width: float,
    delta: float,
    opening: Union[Tuple[float, float], Sequence[Tuple[float, float]]],
    remove_first: Sequence[int],
    rng: Rng,
    model: Model,
    obstacles: Sequence[Tuple[float, float, float]] = (),
    walls: Sequence[Wall] = (),
    radii: Optional[Sequence[float]] = None,
) -> Tuple[Dict[str, int], List[int]]:
    """Deposit in place with a gap ``opening = (lo, hi)`` in the base, or several
    (a list of such pairs, apart, open at once) (``flow_through_opening`` in Rust).

    A disk that falls onto the base with its centre in a gap ``[lo, hi]`` leaves the box.
    Returns the counts and the disks that left, in order; they stay in the lists with
    supports ``[BASE, NONE]`` and their last position (the caller removes them). The
    disks ``remove_first`` are taken out before the dynamics starts, in the given
    order (the disks they held lose them); they are not among the returned exits.
    """
    openings = [opening] if isinstance(opening, tuple) else list(opening)  # type: ignore[list-item]
    flow = flow_through_opening_timed(
        positions, supports, width, delta, openings, remove_first, rng, model, obstacles, walls, radii
    )
    return flow.stats, flow.exited


def deposit(
    positions: object,
    scene: Union[Scene, float, None] = None,
    model: Optional[Model] = None,
    seed: int = 0,
    *,
    width: Optional[float] = None,
    max_moves_per_disk: Optional[int] = None,
    stats: bool = False,
    trace: Optional[DepositionTrace] = None,
) -> Union[Packing, Tuple[Packing, Dict[str, int]]]:
    """Deposit disks from ``positions`` with the pure-Python reference kernel.

    Same signature, checks and result as :func:`granjam.deposit` with a plain-kernel
    model.

    Parameters
    ----------
    positions : array_like, shape (N, 2), or Packing
        Starting centres; they must lie inside the box and not overlap. All disks
        start without supports. A :class:`Packing` gives its centres and radii (and
        its scene, by default).
    scene : Scene or float
        The scene (its box), or the width of the box in diameters (at least 1).
    model : Model, optional
        The rules and step δ; its kernel must be ``"plain"`` (default:
        :data:`DEFAULT_MODEL`).
    seed : int
        Seed of the random stream (``Rng(seed)``), in ``[0, 2**64)``.
    max_moves_per_disk : int, optional
        Moves one disk may make before the deposition is declared stuck; by default a
        cap far above what the dynamics needs (:func:`move_cap`).
    stats : bool
        Also return the counts of what the deposition did, with the keys of the Rust
        ``DepositStats``: ``moves`` (moves attempted), ``falls`` and ``rolls`` (steps
        that displaced a disk), ``zero_moves`` (moves that found a contact at once),
        ``sweeps`` (0 with ``move_order="random"``) and ``max_moves_of_a_disk``. They
        equal the Rust kernel's too, which makes them a sharp check that both kernels
        walk the same path.
    trace : DepositionTrace, optional
        Told, as the deposition goes, every pair of supports a move gives a disk and
        every coin a roll tosses (:class:`DepositionTrace`); it changes nothing of the
        result. Not an argument of :func:`granjam.deposit`: the reference's own.

    Returns
    -------
    Packing or (Packing, dict)
        The deposited packing: the same as ``granjam.deposit`` with the same
        arguments (positions to round-off, supports exactly).

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If a value is out of range or the positions are not a valid configuration.
    DepositionStuckError
        If a disk exceeds the move cap.
    """
    trace = _as_trace(trace)
    radii = None
    if isinstance(positions, Packing):
        if scene is None and width is None:
            scene = positions.scene
        positions, radii = positions.positions, positions._core_radii
    scene = scene_or_width(scene, width)
    width = scene.width
    array = as_positions(positions)
    model = plain_model(model)
    seed = as_seed(seed)
    if max_moves_per_disk is not None:
        max_moves_per_disk = as_count(max_moves_per_disk, "max_moves_per_disk", minimum=1)
    n = len(array)
    # The geometry checks of Packing::new: inside the box, no overlap.
    Packing(array, np.full((n, 2), NONE, dtype=np.int64), scene, radii)

    pos: List[Point] = [(x, y) for x, y in array.tolist()]
    sup: List[List[int]] = [[NONE, NONE] for _ in range(n)]
    counts = run_deposition(
        pos,
        sup,
        width,
        model.delta,
        Rng(seed),
        model,
        max_moves_per_disk=max_moves_per_disk,
        obstacles=obstacles_of(scene),
        walls=walls_of(scene),
        radii=None if radii is None else radii.tolist(),
        trace=trace,
    )
    packing = to_packing(pos, sup, scene, radii)
    return (packing, dict(counts)) if stats else packing


def to_packing(
    positions: List[Point], supports: List[List[int]], scene: Union[Scene, float], radii: object = None
) -> Packing:
    """A :class:`Packing` of the kernel's lists in ``scene`` (checked like any user
    packing), its disks of ``radii`` (``None``: all 0.5)."""
    n = len(positions)
    return Packing(
        np.array(positions, dtype=np.float64).reshape(n, 2),
        np.array(supports, dtype=np.int64).reshape(n, 2),
        scene,
        radii,
    )
