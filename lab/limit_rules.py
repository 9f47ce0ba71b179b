"""Issue 33, item 1: screen the rules of an event-driven δ → 0 kernel against the stepped
kernels on small pours.

A prototype, written to be read, not a kernel: an exact event-driven deposition of equal
disks in the paper's flat-bottomed box (walls at x = 0 and W, the base at y = 0), in the
model's time (sweeps × δ of the stepped kernels, so every unstable disk moves at unit
speed). Each disk's motion is analytic between events, or (``SLIDE``) integrated by RK4:

- ``FALL``: straight down at unit speed (no contact; a wall alone; a contact not below);
- ``ROLL``: about a contact at rest, its centre on the unit circle about it at unit speed
  (``roll_arc="centre"``), downhill, the side by the sign of Δx (an exact tie by a coin),
  until it is level with it (then it falls);
- on a contact that moves away from it, by the rule under test (``rider``):
  ``"rigid"``: it translates with it, its offset frozen; ``"relative"``: it rolls on it at
  unit speed relative to it, the velocities adding; ``"fall"`` (``SLIDE``): it falls, kept
  outside it (the tangential part of a fall relative to the moving contact); ``"mean"``
  (``SLIDE``): the same with the mean of a fall and a roll, the two sweep orders of a rider
  and its support. On a falling contact every rule rides rigidly (derived:
  ``docs/notebook/delta-limit.md``);
- ``TWO``: a disk whose free motion on its first contact carries it into a second that
  moves (or into a wall or disk while its first contact moves) keeps touching both, its
  centre at the point touching both, until that free motion leaves the second contact
  (the projected unit-speed flow for two contacts). Without it (``follow=False``) the
  dynamics is Zeno: the contact is lost and retaken at one instant.

Contacts decide as the stepped rules do (``docs/reference/model.md``, "Supports"): the base
makes a disk stable; two contacts on opposite sides of the centre, both at rest, hold it
(a contact exactly below counts as behind); on one side the lower is kept. A contact that
moves into a disk counts as at rest for it (a disk never pushes another; the one moving in
is stopped at the same instant by its own contact event); two disks moving into each other
stop each other. A disk blocked by a disk it carries stops if it rolls on a disk at rest,
and moves on, carrying it, on a moving support. Every change of motion makes the disks in
contact through it decide again. A pair that fires three events at one instant is held
still for 1e-4 of the model's time (the chatter rule, counted as ``holds``: a run that
needs it has not closed).

Events are located exactly: the moving disks are advanced in steps of at most ``H`` of
the model's time, and any contact, landing, roll end or end of a two-contact motion inside
a step is found by bisection to 1e-13 before anything changes. ``H`` only bounds how
grazing a contact can be missed; ``debug`` checks after every event that no disks overlap
and every contact touches, and the end is checked for it and for every disk at rest on
the base or on two contacts.

    python lab/limit_rules.py run OUT [--rules ...] [--budget S]   # the stepped packings
    python lab/limit_rules.py report OUT --data docs/data/limit_rules   # and the prototype's

The starting centres are ``lab/limit_probe.py``'s scenes up to 300 disks. The stepped
packings are the plain kernel's (``granjam.deposit``) at δ = 0.0062, 0.003, 0.0015 and
0.000625, seeds 0 and 1; the report measures, per scene and rule, the fraction of disks
more than 0.1 from the stepped packing at δ = 0.000625 (seed 0), as ``lab/limit_probe.py``
does between seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown  # noqa: E402

H = 0.02  # the longest advance before the events are looked for
TOL = 1e-13  # the bisection's tolerance on event times
TOUCH = 1e-9  # a gap below this is a contact
CHATTER = 3  # the events of one pair at one instant after which the chatter rule holds it
HOLD = 1e-4  # how long the chatter rule holds a disk still, in the model's time
REST, FALL, ROLL, RIDE, REL, TWO, SLIDE = range(7)
STATUS_NAMES = {
    REST: "rest",
    FALL: "fall",
    ROLL: "roll",
    RIDE: "ride",
    REL: "relative roll",
    TWO: "two contacts",
    SLIDE: "projected fall",
}
RIDERS = ("rigid", "relative", "fall", "mean")
RK_STEP = 0.004  # the projected fall's integration step (RK4), in the model's time
BASE, LEFT, RIGHT = -1, -2, -3  # the fixed bodies, as supports


class ZenoError(RuntimeError):
    """Events piled up at one instant, or too many events (the dynamics has no next event)."""


class Disk:
    """One disk's state: its motion since ``t0`` and its contacts (the first one its support).

    (A plain class, not a dataclass: ``tests/test_lab.py`` loads the lab's scripts without
    registering them as modules, which a dataclass's annotations need.)"""

    def __init__(self, p0: np.ndarray) -> None:
        self.p0 = p0
        self.t0 = 0.0
        self.status = FALL
        self.contacts: list = []  # the first one its support
        self.q0: np.ndarray | None = None  # RIDE: the support's centre at t0
        self.angle0 = 0.0  # ROLL, REL, SLIDE: the centre's angle about the support at t0
        self.side = 1.0  # ROLL, REL, SLIDE, TWO: +1 anticlockwise about the support, -1 clockwise
        self.branch = 1.0  # TWO: which of the two points touching both contacts
        self.kind = ROLL  # TWO: its free motion on its support (ROLL, RIDE, REL or SLIDE)
        self.track: list = []  # SLIDE: its integration steps since t0


def unit(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


class LimitPour:
    """An event-driven deposition of equal disks in a box of width ``width``.

    Parameters
    ----------
    start : (N, 2) array
        The starting centres (no overlaps, every centre at least 0.5 above the base).
    width : float
        The box's width.
    rider : {"rigid", "relative", "fall", "mean"}
        How a disk whose only contact moves away from it moves (the module's docstring).
    follow : bool
        Whether a disk whose free motion carries it into a second contact that moves keeps
        touching both (the projected flow); without it that contact is lost at once and
        taken again (the dynamics is Zeno, and only the chatter rule moves it on).
    seed : int
        The coin for exact ties.
    """

    def __init__(self, start, width, rider="rigid", follow=True, seed=0, max_events=None, cpu_budget=None):
        if rider not in RIDERS:
            raise ValueError(f"rider must be one of {RIDERS}, not {rider!r}")
        self.width = float(width)
        self.rider = rider
        self.follow = follow
        self.rng = np.random.default_rng(seed)
        self.disks = [Disk(np.array(p, dtype=float)) for p in start]
        self.t = 0.0
        self.events = 0
        self.same_instant = 0
        self.max_events = max_events or 400 * len(self.disks) + 10_000
        self.cpu_budget = cpu_budget  # CPU seconds after which the run is stopped (None: none)
        self.cpu_start = time.process_time()
        self.counts = {
            "contacts": 0,
            "landings": 0,
            "roll_ends": 0,
            "two_ends": 0,
            "twos": 0,
            "coins": 0,
            "holds": 0,
            "head_on": 0,
            "leaves": 0,
        }
        self.instant_keys: dict = {}
        self.changed: list = []  # disks whose motion changed, whose dependents decide again
        self.disk_time: dict = {"held": 0.0}  # the moving disks' time, per motion
        self.debug = False  # check the invariant after every event (slow)
        self.held: dict = {}  # disks held still by the chatter rule, and until when

    # --- motion ---------------------------------------------------------------------------

    def pos(self, i: int, t: float) -> np.ndarray:
        d = self.disks[i]
        dt = t - d.t0
        if d.status == REST:
            return d.p0
        if d.status == FALL:
            return d.p0 - (0.0, dt)
        if d.status == ROLL:
            a = d.angle0 + d.side * dt
            return self.disks[d.contacts[0]].p0 + (math.cos(a), math.sin(a))
        if d.status == RIDE:
            return d.p0 + self.pos(d.contacts[0], t) - d.q0
        if d.status == REL:
            a = d.angle0 + d.side * dt
            return self.pos(d.contacts[0], t) + (math.cos(a), math.sin(a))
        if d.status == TWO:
            return self.touching_both(d, t)
        if d.status == SLIDE:
            s = d.contacts[0]
            a = self.slide_angle(d, t)
            return self.pos(s, t) + (math.cos(a), math.sin(a))
        raise AssertionError(d.status)

    def slide_angle(self, d: Disk, t: float) -> float:
        """The projected fall of ``d`` on its moving support: the angle of its centre about it
        at ``t``, by RK4 from ``t0`` on a' = t·(u - v_s), t the unit tangent and u the wanted
        velocity: the tangential part of u relative to the support, the normal part taken by
        the contact. The steps of ``RK_STEP`` from ``t0`` are kept (``d.track``) so that a
        rider on a rider costs one partial step per level, not a new integration."""
        if t <= d.t0:
            return d.angle0
        if not d.track or d.track[0] != (d.t0, d.angle0):
            d.track = [(d.t0, d.angle0)]
        k = int((t - d.t0) / RK_STEP)
        while len(d.track) <= k:
            tau, a = d.track[-1]
            d.track.append((d.t0 + len(d.track) * RK_STEP, self.rk4_step(d, tau, a, RK_STEP)))
        tau, a = d.track[k]
        return self.rk4_step(d, tau, a, t - tau) if t > tau else a

    def rk4_step(self, d: Disk, tau: float, a: float, h: float) -> float:
        s = d.contacts[0]
        # "fall": the rider's wanted velocity is a fall; "mean": the mean of a fall and a roll
        # downhill on the support (the two sweep orders of a rider and its support, each
        # with probability 1/2).
        mean = self.rider == "mean"

        def rate(t: float, angle: float) -> float:
            v = self.vel(s, t)
            wanted = 0.5 * (d.side - math.cos(angle)) if mean else -math.cos(angle)
            return wanted + math.sin(angle) * v[0] - math.cos(angle) * v[1]

        k1 = rate(tau, a)
        k2 = rate(tau + 0.5 * h, a + 0.5 * h * k1)
        k3 = rate(tau + 0.5 * h, a + 0.5 * h * k2)
        k4 = rate(tau + h, a + h * k3)
        return a + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0

    def touching_both(self, d: Disk, t: float) -> np.ndarray:
        """The centre touching both of ``d``'s contacts (a disk's centre at distance 1, a wall's
        line x = 0.5 or W - 0.5) on ``d``'s branch; NaN if there is none."""
        a, b = d.contacts
        if LEFT in (a, b) or RIGHT in (a, b):
            wall, disk = (a, b) if a in (LEFT, RIGHT) else (b, a)
            x = 0.5 if wall == LEFT else self.width - 0.5
            c = self.pos(disk, t)
            h2 = 1.0 - (x - c[0]) ** 2
            if h2 < 0.0:
                return np.array([math.nan, math.nan])
            return np.array([x, c[1] + d.branch * math.sqrt(h2)])
        c, q = self.pos(a, t), self.pos(b, t)
        v = q - c
        dist = math.hypot(v[0], v[1])
        if dist > 2.0 or dist == 0.0:
            return np.array([math.nan, math.nan])
        h = math.sqrt(max(0.0, 1.0 - 0.25 * dist * dist))
        return c + 0.5 * v + d.branch * h * np.array([-v[1], v[0]]) / dist

    def vel(self, s: int, t: float) -> np.ndarray:
        """A body's velocity (fixed bodies and disks at rest: zero)."""
        if s < 0 or self.disks[s].status == REST:
            return np.zeros(2)
        e = 1e-7
        return (self.pos(s, t + e) - self.pos(s, t)) / e

    def normal(self, s: int, p: np.ndarray, t: float) -> np.ndarray:
        """The unit normal from body ``s`` towards a disk centred at ``p``."""
        if s == BASE:
            return np.array([0.0, 1.0])
        if s == LEFT:
            return np.array([1.0, 0.0])
        if s == RIGHT:
            return np.array([-1.0, 0.0])
        return unit(p - self.pos(s, t))

    def point_of(self, s: int, p: np.ndarray, t: float) -> np.ndarray:
        """Where body ``s`` is, seen from ``p``: a disk's centre, a wall's point level with ``p``."""
        if s == LEFT:
            return np.array([0.0, p[1]])
        if s == RIGHT:
            return np.array([self.width, p[1]])
        if s == BASE:
            return np.array([p[0], 0.0])
        return self.pos(s, t)

    def moving(self, s: int) -> bool:
        return s >= 0 and self.disks[s].status != REST

    def rest_like(self, s: int, i: int, t: float) -> bool:
        """Body ``s`` is at rest for disk ``i``: fixed, at rest, or moving into ``i`` (a disk
        never pushes another: it is the one stopped, at this instant)."""
        if not self.moving(s):
            return True
        return float(np.dot(self.vel(s, t), self.normal(s, self.pos(i, t), t))) > 1e-9

    def rebase(self, t: float) -> None:
        """Makes every moving disk's motion start at ``t`` (positions unchanged)."""
        now = {i: self.pos(i, t) for i, d in enumerate(self.disks) if d.status != REST}
        for i, p in now.items():
            d = self.disks[i]
            if d.status == ROLL:
                v = p - self.disks[d.contacts[0]].p0
                d.angle0 = math.atan2(v[1], v[0])
            elif d.status in (REL, SLIDE):
                v = p - now[d.contacts[0]]
                d.angle0 = math.atan2(v[1], v[0])
            elif d.status == RIDE:
                d.q0 = now[d.contacts[0]].copy()
        for i, p in now.items():
            if not math.isnan(p[0]):  # a TWO past its end keeps its last centre until it is handled
                self.disks[i].p0 = p.copy()
                self.disks[i].t0 = t

    # --- the rules -------------------------------------------------------------------------

    def free_velocity(self, i: int, kind: int, s: int, t: float, side: float) -> np.ndarray:
        """Disk ``i``'s velocity on support ``s`` alone: a roll about it at unit speed, a ride
        on it, or a roll relative to it."""
        p = self.pos(i, t)
        if kind == RIDE:
            return self.vel(s, t)
        n = unit(p - self.pos(s, t))
        if kind == SLIDE:
            u = np.array([0.0, -1.0])
            if self.rider == "mean":
                u = 0.5 * (u + side * np.array([-n[1], n[0]]))
            into = float(np.dot(n, u - self.vel(s, t)))
            return u - into * n if into < 0.0 else u
        tangent = side * np.array([-n[1], n[0]])
        return tangent if kind == ROLL else self.vel(s, t) + tangent

    def roll_side(self, p: np.ndarray, c: np.ndarray) -> float:
        """Downhill about a support at ``c``: clockwise right of it; an exact tie by the coin."""
        dx = p[0] - c[0]
        if dx == 0.0:
            self.counts["coins"] += 1
            dx = 1.0 if self.rng.random() < 0.5 else -1.0
        return -1.0 if dx > 0 else 1.0

    def decide(self, i: int, contacts: list, t: float) -> None:
        """Sets disk ``i``'s motion from its contacts at ``t`` (oldest first, the newest last)."""
        d = self.disks[i]
        p = d.p0 if d.status == REST else self.pos(i, t)
        if math.isnan(p[0]):
            p = d.p0
        d.p0, d.t0 = p.copy(), t
        seen = []
        for s in contacts:
            if s not in seen:
                seen.append(s)
        contacts = seen
        if len(contacts) > 2:
            contacts = [contacts[0], contacts[-1]]
        if BASE in contacts:
            self.set(i, REST, [BASE], t)
        elif len(contacts) == 2:
            self.decide_two(i, contacts, t)
        elif len(contacts) == 1 and contacts[0] >= 0 and self.pos(contacts[0], t)[1] < p[1]:
            s = contacts[0]
            if not self.moving(s):
                d.side = self.roll_side(p, self.pos(s, t))
                self.set(i, ROLL, [s], t)
            elif self.depends_on(s, i):
                # Its support moves because of it (it is blocked by it): it rests on it, and
                # decides again when that motion changes.
                self.set(i, REST, [s], t)
            elif self.rider == "relative" and self.disks[s].status != FALL:
                d.side = self.roll_side(p, self.pos(s, t))
                self.set(i, REL, [s], t)
            elif self.rider in ("fall", "mean") and self.disks[s].status != FALL:
                d.side = self.roll_side(p, self.pos(s, t))
                u = self.free_velocity(i, SLIDE, s, t, d.side) if self.rider == "mean" else np.array([0.0, -1.0])
                n = unit(p - self.pos(s, t))
                if self.rider == "mean":
                    u = 0.5 * (np.array([0.0, -1.0]) + d.side * np.array([-n[1], n[0]]))
                if float(np.dot(n, u - self.vel(s, t))) < 0.0:
                    self.set(i, SLIDE, [s], t)
                else:
                    self.set(i, FALL, [], t)  # the support moves away faster than it falls
            else:
                self.set(i, RIDE, [s], t)
        else:
            # No contact, a wall alone, or a disk not below its centre: it falls.
            self.set(i, FALL, [], t)

    def decide_two(self, i: int, contacts: list, t: float) -> None:
        d = self.disks[i]
        p = d.p0
        a, b = contacts
        pa, pb = self.point_of(a, p, t), self.point_of(b, p, t)
        # The stepped rule: on opposite sides of the centre (or the support exactly below,
        # which counts as behind) both are supports; on one side the lower one is.
        opposite = (pa[0] - p[0]) * (pb[0] - p[0]) < 0 or (a >= 0 and abs(pa[0] - p[0]) <= 1e-9)
        if opposite:
            support, other = (b, a) if a in (LEFT, RIGHT) else (a, b)
        else:
            support, other = (b, a) if pb[1] <= pa[1] else (a, b)
            if support in (LEFT, RIGHT):
                support, other = other, support
        if self.rest_like(a, i, t) and self.rest_like(b, i, t):
            if opposite:
                return self.set(i, REST, [a, b], t)
            return self.decide(i, [support], t)
        if support < 0 or self.pos(support, t)[1] >= p[1] and not opposite:
            return self.decide(i, [other] if other >= 0 else [], t)
        if self.rest_like(support, i, t):
            kind = ROLL
        elif self.rider == "rigid" or self.disks[support].status == FALL:
            kind = RIDE
        else:
            kind = REL if self.rider == "relative" else SLIDE
        side = self.roll_side(p, self.pos(support, t)) if kind != RIDE else 1.0
        u = self.free_velocity(i, kind, support, t, side)
        into = -float(np.dot(self.normal(other, p, t), u - self.vel(other, t)))
        if into <= 1e-12:
            # Its free motion leaves the other contact: it moves on its support alone.
            return self.decide(i, [support], t)
        if not self.follow:
            # The rule under test has no motion touching both: the moving one is lost.
            keep = support if self.moving(other) else other
            return self.decide(i, [keep], t) if keep != other else self.decide(i, [support], t)
        if self.depends_on(other, i) or (self.moving(other) and i in self.disks[other].contacts):
            # The other contact moves on it (it rests on it). Rolling on a disk at rest, it is
            # stopped by the disk it carries, as a stepped roll is stopped by a disk in its way;
            # on a moving support it moves on, and carries it.
            if kind == ROLL:
                return self.set(i, REST, [support, other], t)
            return self.decide(i, [support], t)
        if self.depends_on(support, i):
            return self.set(i, REST, [support, other], t)
        d.kind, d.side = kind, side
        d.contacts = [support, other]
        here = p.copy()
        d.branch = 1.0
        plus = self.touching_both(d, t)
        d.branch = -1.0
        minus = self.touching_both(d, t)
        dp = np.nan_to_num(np.hypot(*(plus - here)), nan=9.0)
        dm = np.nan_to_num(np.hypot(*(minus - here)), nan=9.0)
        d.branch = 1.0 if dp <= dm else -1.0
        self.counts["twos"] += 1
        self.set(i, TWO, [support, other], t)

    def set(self, i: int, status: int, contacts: list, t: float) -> None:
        d = self.disks[i]
        if (d.status, d.contacts) != (status, list(contacts)) or status == TWO:
            self.changed.append(i)
        d.status, d.contacts, d.t0 = status, list(contacts), t
        if status == ROLL:
            v = d.p0 - self.disks[contacts[0]].p0
            d.angle0 = math.atan2(v[1], v[0])
        elif status in (REL, SLIDE):
            v = d.p0 - self.pos(contacts[0], t)
            d.angle0 = math.atan2(v[1], v[0])
        elif status == RIDE:
            d.q0 = self.pos(contacts[0], t).copy()
        if i in self.held and status != REST:
            del self.held[i]

    def wake_dependents(self, t: float) -> None:
        """The disks whose motion changed wake every disk in contact with them through them,
        which decides again, until no motion changes."""
        rounds = 0
        while True:
            while self.changed:
                i = self.changed.pop(0)
                rounds += 1
                if rounds > 100 * len(self.disks):
                    raise ZenoError(f"motions changing without end at t = {t}")
                for k, e in enumerate(self.disks):
                    if k != i and i in e.contacts and k not in self.held:
                        self.decide(k, list(e.contacts), t)
            # A disk at rest, or rolling, on a contact that moves away from it decides again
            # (whatever the order in which the motions above were decided).
            for k, e in enumerate(self.disks):
                if k in self.held or e.status not in (REST, ROLL):
                    continue
                if any(
                    self.moving(s) and not self.rest_like(s, k, t) and not self.depends_on(s, k) for s in e.contacts
                ):
                    self.decide(k, list(e.contacts), t)
            if not self.changed:
                return

    def depends_on(self, j: int, i: int) -> bool:
        """Whether disk ``j``'s motion is computed from disk ``i``'s."""
        seen, stack = set(), [j]
        while stack:
            j = stack.pop()
            if j < 0 or j in seen:
                continue
            if j == i:
                return True
            seen.add(j)
            d = self.disks[j]
            if d.status in (RIDE, REL, TWO, SLIDE):
                stack += d.contacts
        return False

    def hold(self, i: int, contacts: list) -> None:
        """The chatter rule: disk ``i`` is held still for ``HOLD`` of the model's time with
        these contacts, then decides again."""
        self.counts["holds"] += 1
        self.set(i, REST, contacts, self.t)
        self.held[i] = self.t + HOLD

    def contact(self, i: int, b: int, t: float) -> None:
        """Disk ``i`` has touched body ``b`` (a disk, the base or a wall) at ``t``."""
        self.counts["contacts"] += 1
        self.decide(i, list(self.disks[i].contacts) + [b], t)

    # --- events ----------------------------------------------------------------------------

    def linked(self, i: int, j: int) -> bool:
        """Whether the contact of i and j is kept by the motion of one of them."""
        a, b = self.disks[i], self.disks[j]
        return (a.status != FALL and j in a.contacts and a.status != REST) or (
            b.status != FALL and i in b.contacts and b.status != REST
        )

    def indicators(self, t: float, movers: list) -> dict:
        """Each possible event's indicator at ``t``: positive before the event."""
        out = {}
        for i in movers:
            d = self.disks[i]
            p = self.pos(i, t)
            if d.status == REST:
                for s in d.contacts:
                    if self.moving(s) and not self.depends_on(s, i):
                        out[(i, "leaves", s)] = TOUCH - (math.hypot(*(p - self.pos(s, t))) - 1.0)
                continue
            if math.isnan(p[0]):
                out[(i, "two_end")] = -1.0
                continue
            if BASE not in d.contacts:
                out[(i, "base")] = p[1] - 0.5
            if LEFT not in d.contacts:
                out[(i, "left")] = p[0] - 0.5
            if RIGHT not in d.contacts:
                out[(i, "right")] = self.width - 0.5 - p[0]
            if d.status in (ROLL, REL):
                out[(i, "roll_end")] = p[1] - self.pos(d.contacts[0], t)[1]
            elif d.status == SLIDE:
                # Ends when a fall no longer presses it on its support, or level with it.
                s = d.contacts[0]
                n = unit(p - self.pos(s, t))
                u = np.array([0.0, -1.0])
                if self.rider == "mean":
                    u = 0.5 * (u + d.side * np.array([-n[1], n[0]]))
                into = -float(np.dot(n, u - self.vel(s, t)))
                out[(i, "roll_end")] = min(into, p[1] - self.pos(s, t)[1])
            elif d.status == TWO:
                out[(i, "two_end")] = self.two_slack(i, t)
        return out

    def two_slack(self, i: int, t: float) -> float:
        """Positive while a disk touching two contacts keeps both: its free motion on its
        support carries it into the other, the other does not push it back, and (rolling) it
        is above its support."""
        d = self.disks[i]
        p = self.pos(i, t)
        if math.isnan(self.pos(i, t + 1e-7)[0]):
            return -1.0
        support, other = d.contacts
        u = self.free_velocity(i, d.kind, support, t, d.side)
        into = -float(np.dot(self.normal(other, p, t), u - self.vel(other, t)))
        v = (self.pos(i, t + 1e-7) - p) / 1e-7
        slack = min(into, float(np.dot(v, u)) + 1e-9, self.two_margin(d, t))
        if d.kind in (ROLL, REL, SLIDE):
            slack = min(slack, p[1] - self.pos(support, t)[1])
        return slack

    def two_margin(self, d: Disk, t: float) -> float:
        """How far the two contacts of a ``TWO`` disk are from leaving no point touching both."""
        a, b = d.contacts
        if LEFT in (a, b) or RIGHT in (a, b):
            wall, disk = (a, b) if a in (LEFT, RIGHT) else (b, a)
            x = 0.5 if wall == LEFT else self.width - 0.5
            return 1.0 - (x - self.pos(disk, t)[0]) ** 2
        return 4.0 - float(np.sum((self.pos(a, t) - self.pos(b, t)) ** 2))

    def pair_gaps(self, t: float, movers: list) -> dict:
        pos = np.array([self.pos(k, t) for k in range(len(self.disks))])
        out = {}
        for i in movers:
            gaps = np.hypot(*(pos - pos[i]).T) - 1.0
            for j in np.nonzero(gaps < 5 * H + 0.1)[0]:
                j = int(j)
                if j != i and not self.linked(i, j):
                    out[(min(i, j), max(i, j))] = gaps[j]
        return out

    def step(self) -> bool:
        movers = [i for i, d in enumerate(self.disks) if d.status != REST]
        if not movers and not self.held:
            return False
        t0, t1 = self.t, self.t + H
        # Disks at rest on a moving contact (one moving into them, stopped at this instant
        # or about to be): watched for the contact leaving them.
        watched = [
            i
            for i, d in enumerate(self.disks)
            if d.status == REST and any(self.moving(s) and not self.depends_on(s, i) for s in d.contacts)
        ]
        ind0 = self.indicators(t0, movers + watched)
        ind1 = self.indicators(t1, movers + watched)
        gap0 = self.pair_gaps(t0, movers)
        gap1 = self.pair_gaps(t1, movers)
        candidates = []
        for k, v in ind1.items():
            v0 = ind0.get(k, 1.0)
            # An event only where the indicator falls: a disk sliding down a wall (x = 0.5
            # all along) has not touched it again.
            if v <= 0.0 and (v < v0 or v0 <= 0.0 and k[1] == "two_end"):
                candidates.append(("ind", k, v0))
        for i, until in self.held.items():
            if until <= t1:
                candidates.append(("wake", (i, "wake"), until))
        for k, v in gap1.items():
            g0 = gap0.get(k, 1.0)
            if v <= TOUCH or (k in gap0 and g0 <= TOUCH and self.approaching(k, t0)):
                candidates.append(("gap", k, g0))
        best, when = None, t1
        for kind, key, v0 in candidates:
            te = self.locate(kind, key, t0, t1, v0)
            if te is not None and te < when:
                best, when = (kind, key), te
        if best is None:
            self.account(t1)
            self.t = t1
            return True
        self.advance_to(when)
        self.handle(best)
        self.wake_dependents(self.t)
        if self.debug:
            self.assert_invariant(best)
        return True

    def assert_invariant(self, event) -> None:
        """The debug invariant after every event: no overlap, and every contact of a disk
        touching it."""
        n = len(self.disks)
        p = np.array([self.pos(k, self.t) for k in range(n)])
        for i, d in enumerate(self.disks):
            for s in d.contacts:
                if s >= 0 and abs(math.hypot(*(p[i] - p[s])) - 1.0) > 1e-7:
                    raise AssertionError(
                        f"after {event} at t = {self.t}: disk {i} ({d.status}) contact {s} at gap {math.hypot(*(p[i] - p[s])) - 1.0:.2e}"
                    )
        diff = p[:, None, :] - p[None, :, :]
        dist = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(n) * 9
        k = np.unravel_index(np.nanargmin(dist), dist.shape)
        if dist[k] < 1.0 - 1e-7:
            raise AssertionError(f"after {event} at t = {self.t}: disks {k} overlap by {1.0 - dist[k]:.2e}")

    def approaching(self, key, t) -> bool:
        i, j = key
        e = 1e-7
        return math.hypot(*(self.pos(i, t + e) - self.pos(j, t + e))) < math.hypot(*(self.pos(i, t) - self.pos(j, t)))

    def value(self, kind, key, t) -> float:
        if kind == "gap":
            i, j = key
            return math.hypot(*(self.pos(i, t) - self.pos(j, t))) - 1.0
        return self.indicators(t, [key[0]]).get(key, 1.0)

    def locate(self, kind, key, t0, t1, v0):
        """The first time in [t0, t1] at which the event happens (None if it does not)."""
        if kind == "wake":
            return max(v0, t0)
        threshold = 0.0 if kind == "ind" else TOUCH
        f0 = v0 if kind == "ind" else self.value(kind, key, t0)
        if f0 <= threshold:
            if kind == "gap" and not self.approaching(key, t0):
                return None
            return t0
        if self.value(kind, key, t1) > threshold:
            return None
        lo, hi = t0, t1
        while hi - lo > TOL:
            mid = 0.5 * (lo + hi)
            if self.value(kind, key, mid) > threshold:
                lo = mid
            else:
                hi = mid
        if kind == "ind" and math.isnan(self.pos(key[0], hi)[0]):
            return lo  # the last instant at which it still touches both
        return hi

    def account(self, t: float) -> None:
        """Adds the model's time from now to ``t`` of every moving disk to its motion's total."""
        dt = t - self.t
        if dt <= 0.0:
            return
        for i, d in enumerate(self.disks):
            if i in self.held:
                self.disk_time["held"] += dt
            elif d.status != REST:
                name = STATUS_NAMES[d.status] + (f"/{STATUS_NAMES[d.kind]}" if d.status == TWO else "")
                self.disk_time[name] = self.disk_time.get(name, 0.0) + dt

    def advance_to(self, t: float) -> None:
        self.account(t)
        if t == self.t:
            self.same_instant += 1
            if self.same_instant > 50 * len(self.disks):
                raise ZenoError(f"{self.same_instant} events at t = {t}")
        else:
            self.same_instant = 0
            self.instant_keys = {}
        self.rebase(t)
        self.t = t
        self.events += 1
        if self.events > self.max_events:
            raise ZenoError(f"more than {self.max_events} events")
        if self.cpu_budget is not None and time.process_time() - self.cpu_start > self.cpu_budget:
            raise ZenoError(f"over its budget of {self.cpu_budget} CPU seconds")

    def chatters(self, key) -> bool:
        """Whether event ``key`` has fired ``CHATTER`` times at this instant; its moving disks
        are then held still (the chatter rule)."""
        count = self.instant_keys.get(key, 0) + 1
        self.instant_keys[key] = count
        if count < CHATTER:
            return False
        for i in (k for k in key if isinstance(k, int) and self.moving(k)):
            d = self.disks[i]
            touching = [s for s in range(len(self.disks)) if s != i and self.gap(i, s) <= 1e-7]
            self.hold(i, (d.contacts + touching)[:2])
        return True

    def gap(self, i: int, k: int) -> float:
        return math.hypot(*(self.pos(i, self.t) - self.pos(k, self.t))) - 1.0

    def closing_rate(self, a: int, b: int, t: float) -> float:
        """How fast disk ``a``'s own motion closes its gap to ``b`` (``b`` held still)."""
        e = 1e-7
        pa, pb = self.pos(a, t), self.pos(b, t)
        return (math.hypot(*(pa - pb)) - math.hypot(*(self.pos(a, t + e) - pb))) / e

    def handle(self, best) -> None:
        kind, key = best
        t = self.t
        if kind == "wake":
            i = key[0]
            del self.held[i]
            d = self.disks[i]
            return self.decide(i, list(d.contacts), t)
        if self.chatters(key):
            return
        if kind == "gap":
            i, j = key
            rates = {a: self.closing_rate(a, b, t) for a, b in ((i, j), (j, i)) if self.moving(a)}
            touching = [a for a, r in rates.items() if r > 0.0] or [max(rates, key=rates.get)]
            if len(touching) == 2:
                # Head on: each moves into the other, so each is stopped by the other. Both
                # decide with the other at rest; one that moves on wakes the other again.
                self.counts["head_on"] += 1
                for a in (i, j):
                    self.disks[a].status = REST
                    self.changed.append(a)
                for a, b in ((i, j), (j, i)):
                    self.decide(a, list(self.disks[a].contacts) + [b], t)
                return
            for a in touching:
                self.contact(a, j if a == i else i, t)
            return
        i, what = key[0], key[1]
        d = self.disks[i]
        if what == "leaves":
            self.counts["leaves"] += 1
            return self.decide(i, list(d.contacts), t)
        if what == "base":
            self.counts["landings"] += 1
            self.contact(i, BASE, t)
        elif what in ("left", "right"):
            self.contact(i, LEFT if what == "left" else RIGHT, t)
        elif what == "roll_end":
            self.counts["roll_ends"] += 1
            self.decide(i, [] if d.status != SLIDE else list(d.contacts), t)
        elif what == "two_end" and d.status != TWO:
            self.decide(i, list(d.contacts), t)
        elif what == "two_end":
            self.counts["two_ends"] += 1
            support, other = d.contacts
            p = self.pos(i, t)
            u = self.free_velocity(i, d.kind, support, t, d.side)
            into = -float(np.dot(self.normal(other, p, t), u - self.vel(other, t)))
            later = self.pos(i, t + 1e-7)
            if math.isnan(later[0]) or into <= 1e-9:
                self.decide(i, [support], t)
            elif float(np.dot((later - p) / 1e-7, u)) < 0.0:
                # The other contact pushes it back: it stops, and the other is stopped by it.
                self.set(i, REST, [support, other], t)
            else:
                self.decide(i, [other], t)

    def run(self) -> "LimitPour":
        """Deposits the disks; returns the pour."""
        for d in self.disks:
            d.status, d.contacts = FALL, []
        while self.step():
            pass
        return self

    # --- the result ------------------------------------------------------------------------

    def positions(self) -> np.ndarray:
        return np.array([d.p0 for d in self.disks])

    def check(self) -> list:
        """The invariant: no overlap, every contact touching, every disk at rest on the base
        or on two contacts."""
        problems = []
        p = self.positions()
        n = len(p)
        diff = p[:, None, :] - p[None, :, :]
        dist = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(n) * 9
        if n > 1 and dist.min() < 1.0 - 1e-8:
            problems.append(f"overlap {1.0 - dist.min():.2e}")
        if (p[:, 1] < 0.5 - 1e-8).any() or (p[:, 0] < 0.5 - 1e-8).any() or (p[:, 0] > self.width - 0.5 + 1e-8).any():
            problems.append("a disk outside the box")
        for i, d in enumerate(self.disks):
            if d.status != REST:
                problems.append(f"disk {i} not at rest")
            for s in d.contacts:
                if s >= 0 and abs(dist[i, s] - 1.0) > 1e-7:
                    problems.append(f"disk {i} contact {s} at gap {dist[i, s] - 1.0:.2e}")
            if d.contacts != [BASE] and len(d.contacts) != 2:
                problems.append(f"disk {i} has contacts {d.contacts}")
        return problems


# --- the screening ---------------------------------------------------------------------------


def engine_fingerprint() -> str:
    """A hash of the prototype's source (everything above the screening): each run records
    it, and the report refuses a run made by another version, so a changed rule never leaves
    an old run in the tables unseen (``run`` skips the files it finds)."""
    import hashlib

    text = Path(__file__).read_text(encoding="utf-8")
    return hashlib.sha256(text.split("# --- the screening")[0].encode()).hexdigest()[:16]


def scenes() -> dict:
    """The starting centres and widths of ``lab/limit_probe.py``'s scenes that a prototype in
    Python can run (up to 300 disks)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from limit_probe import scenes as probe_scenes

    keep = ("stack3", "column10", "pour60", "pour100", "pour150a", "pour150b", "pour300")
    return {k: v for k, v in probe_scenes().items() if k in keep}


STEPPED = (0.0062, 0.003, 0.0015, 0.000625)
# A run that needs more events than this per disk is stopped and reported as not closed (the
# closed runs need 2-3).
EVENTS_PER_DISK = 60
RULES = {
    "rigid": dict(rider="rigid"),
    "relative": dict(rider="relative"),
    "fall": dict(rider="fall"),
    "mean": dict(rider="mean"),
    "rigid-nofollow": dict(rider="rigid", follow=False),
}


def run_stepped(out: Path, name: str, start: np.ndarray, width: float, seeds: int) -> None:
    """The plain kernel's packings of a scene at each δ of ``STEPPED`` and each seed, one CSV
    (and its moves, sweeps and CPU) per (δ, seed); the files found are kept (the plain kernel
    is deterministic). ``lab/limit_flow.py`` compares with the same files."""
    import granjam

    for delta in STEPPED:
        for seed in range(seeds):
            path = out / f"{name}_stepped_d{delta:g}_s{seed}.csv"
            if path.exists():
                continue
            c0 = time.process_time()
            p, stats = granjam.deposit(start, width, granjam.Model(kernel="plain", delta=delta), seed=seed, stats=True)
            pd.DataFrame(p.positions, columns=["x", "y"]).to_csv(path, index=False)
            info = {"cpu_s": time.process_time() - c0, "moves": int(stats["moves"]), "sweeps": int(stats["sweeps"])}
            path.with_suffix(".json").write_text(json.dumps(info))
            print(f"{path.name}: {time.process_time() - c0:.1f} s", flush=True)


def cmd_run(args) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, (start, width) in scenes().items():
        if args.scenes and name not in args.scenes:
            continue
        run_stepped(out, name, start, width, args.seeds)
        for rule, options in RULES.items():
            if args.rules and rule not in args.rules:
                continue
            path = out / f"{name}_{rule}.csv"
            if path.exists():
                continue
            c0 = time.process_time()
            pour = LimitPour(
                start, width, **options, max_events=EVENTS_PER_DISK * len(start) + 2000, cpu_budget=args.budget
            )
            info = {"rule": rule, "engine": engine_fingerprint()}
            try:
                pour.run()
                info["problems"] = pour.check()
            except ZenoError as err:
                info["problems"] = [f"Zeno: {err}"]
            info.update(cpu_s=time.process_time() - c0, events=pour.events, time=pour.t, **pour.counts)
            info["disk_time"] = pour.disk_time
            pd.DataFrame(pour.positions(), columns=["x", "y"]).to_csv(path, index=False)
            path.with_suffix(".json").write_text(json.dumps(info))
            print(f"{path.name}: {info}", flush=True)


def far_fraction(a: np.ndarray, b: np.ndarray, far: float = 0.1) -> float:
    return float(np.mean(np.hypot(*(a - b).T) > far))


def cmd_report(args) -> None:
    """One row per scene and rule (the stepped kernel's rows first): whether the run closed
    (ended at rest, valid, within its events), its events, the far fraction against the stepped
    packing at δ = 0.000625 (seed 0), the CPU, and where the moving disks spent their time."""
    out = Path(args.out)
    engine = engine_fingerprint()
    rows = []
    for name in scenes():
        ref_path = out / f"{name}_stepped_d0.000625_s0.csv"
        if not ref_path.exists():
            continue
        ref = pd.read_csv(ref_path).to_numpy()
        for delta in STEPPED:
            for path in sorted(out.glob(f"{name}_stepped_d{delta:g}_s*.csv")):
                if path == ref_path:
                    continue
                info = json.loads(path.with_suffix(".json").read_text())
                rows.append(
                    dict(
                        scene=name,
                        disks=len(ref),
                        rule=f"stepped δ={delta:g} {path.stem.rsplit('_', 1)[1]}",
                        closed=True,
                        events=info["moves"],
                        far=far_fraction(ref, pd.read_csv(path).to_numpy()),
                        cpu_s=info["cpu_s"],
                    )
                )
        for rule in RULES:
            path = out / f"{name}_{rule}.csv"
            if not path.exists():
                continue
            info = json.loads(path.with_suffix(".json").read_text())
            if info.get("engine") != engine:
                raise SystemExit(
                    f"{path.name} was run by another version of the prototype (engine {info.get('engine')}, "
                    f"now {engine}): delete it and run again"
                )
            moving = sum(info["disk_time"].values()) or math.nan
            share = {k: v / moving for k, v in info["disk_time"].items()}
            rows.append(
                dict(
                    scene=name,
                    disks=len(ref),
                    rule=rule,
                    closed=not info["problems"],
                    events=info["events"],
                    far=far_fraction(ref, pd.read_csv(path).to_numpy()),
                    cpu_s=info["cpu_s"],
                    fall=share.get("fall", 0.0),
                    roll=share.get("roll", 0.0),
                    coupled=1.0 - share.get("fall", 0.0) - share.get("roll", 0.0),
                    holds=info["holds"],
                    problem=(info["problems"] or [""])[0][:60],
                )
            )
    frame = pd.DataFrame(rows)
    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    frame.to_csv(data / "summary.csv", index=False, float_format="%.6g")
    text = markdown(frame.round(3).astype(object).where(frame.notna(), ""), index=False)
    compact = compact_table(frame)
    (data / "report.txt").write_text(compact + "\n\n" + text + "\n")
    print(compact + "\n\n" + text)


def compact_table(frame: pd.DataFrame) -> str:
    """Per scene: the stepped kernel's far fractions (δ = 0.0062 and the other seed at δ =
    0.000625) and moves per disk at δ = 0.0062, then per rule the far fraction, starred where
    the run did not close, and events per disk."""
    rows = []
    for scene, group in frame.groupby("scene", sort=False):
        by = group.set_index("rule")
        disks = int(group["disks"].iloc[0])
        row = {"scene": scene, "disks": disks}
        row["stepped δ=0.0062"] = f"{by.loc['stepped δ=0.0062 s0', 'far']:.2f}"
        row["stepped, other seed"] = f"{by.loc['stepped δ=0.000625 s1', 'far']:.2f}"
        row["stepped moves/disk"] = f"{by.loc['stepped δ=0.0062 s0', 'events'] / disks:.0f}"
        for rule in RULES:
            if rule in by.index:
                far, closed = by.loc[rule, "far"], bool(by.loc[rule, "closed"])
                row[rule] = f"{far:.2f}" + ("" if closed else "*")
                row[f"{rule} events/disk"] = f"{by.loc[rule, 'events'] / disks:.1f}" if closed else "-"
        rows.append(row)
    return markdown(pd.DataFrame(rows), index=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run")
    run.add_argument("out")
    run.add_argument("--seeds", type=int, default=2)
    run.add_argument("--scenes", nargs="*")
    run.add_argument("--rules", nargs="*", help="the rules to run (default: all)")
    run.add_argument("--budget", type=float, default=600.0, help="CPU seconds per prototype run")
    report = sub.add_parser("report")
    report.add_argument("out")
    report.add_argument("--data", default="docs/data/limit_rules")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report}[args.command](args)


if __name__ == "__main__":
    main()
