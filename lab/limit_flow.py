"""Issue 33, item 1: the projected unit-speed flow per cluster (the sweeping process of
Maury–Venel), the candidate that ``lab/limit_rules.py``'s pairwise rules left untested.

``lab/limit_rules.py`` found that no pairwise event rule reproduces the stepped packings from
60 disks on, and that from 100 disks on they do not even close; the inference was that the
clusters of touching moving disks must be solved whole. This script tests that inference.
Every unstable disk wants its Manna–Khakhar move at unit speed; the velocities actually taken
are the nearest (least squares, all disks weighted alike) that keep every pair from
interpenetrating, solved per cluster of moving disks within reach of each other. The flow is
integrated by Maury's catch-up scheme: a step ``h`` of the model's time (sweeps × δ of the
stepped kernels) with the constraints linearised at its start,

    (v_i - v_j) · n_ij  >=  -gap_ij / h      for every pair within reach,

so a step never ends deeper than O(h²) in a contact, and the scheme converges to the flow as
h → 0 where the flow is well posed. Each step's least-distance problem is solved exactly
(Lawson–Hanson's reduction to non-negative least squares, ``scipy.optimize.nnls``). It is a
time-stepped prototype of the flow, not an event kernel: what it measures is whether the flow
has a limit in h and whether that limit is the stepped kernels' packing.

The wanted move of a disk, from its contacts (gap below ``touch(h)``) at the start of a step:

- on the base: at rest;
- two contacts at rest on opposite sides of its centre, at least one a disk strictly below it
  (a wall counts as a contact, never as a support), or a disk at rest exactly below it and a
  second contact at rest: at rest (the stepped rules, ``docs/reference/model.md``, "Supports
  at a second contact");
- otherwise, a disk at rest strictly below it: it rolls about the lowest such at unit speed,
  downhill by the sign of Δx (an exact tie by a coin), an exact arc on the circle about it,
  never past the horizontal;
- otherwise (no contact below, or only moving ones): it falls at unit speed. On a moving disk
  the projection turns that into the projected fall, which ``lab/limit_rules.py`` measured as
  the only pairwise rule that reproduces the leaning stack and column.

A disk at rest never moves again (no disk pushes one at rest: the disks at rest are fixed
bodies in every constraint). A cluster whose disks all take a zero velocity is jammed: its
disks are at rest from then on (counted as ``jammed``: they may rest on moving disks' final
places rather than on two supports at rest, the stepped kernels' mutual supports).

    python lab/limit_flow.py run OUT [--steps 0.02 0.01 0.005 0.0025] [--budget S]
    python lab/limit_flow.py report OUT --data docs/data/limit_flow

``run`` also makes the stepped packings it compares with, as ``lab/limit_rules.py`` does
(the plain kernel at δ = 0.0062, 0.003, 0.0015, 0.000625, seeds 0 and 1; the files of a
``lab/limit_rules.py run`` folder are the same and may be copied in).
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import nnls
from scipy.spatial import cKDTree

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown  # noqa: E402

REACH = 3.0  # pairs within REACH·h (surface to surface) enter a step's constraints
JAM = 1e-9  # a cluster whose every speed is below this is jammed
BELOW = 1e-12  # a disk strictly below another: its centre lower by more than this
EXACT = 1e-9  # a pivot this close to exactly below counts as behind (the stepped rule)
WALL_LEFT, WALL_RIGHT = -2, -3
COUPLINGS = ("symmetric", "lower-first", "frozen")
HOLDS = ("at-rest", "any")


def touch(h: float) -> float:
    """The gap below which two bodies touch: a step's linearisation leaves gaps of O(h²)."""
    return 2.0 * h * h + 1e-9


class FlowPour:
    """A deposition of equal disks in a box of width ``width`` by the projected flow.

    Parameters
    ----------
    start : (N, 2) array
        The starting centres (no overlaps, every centre at least 0.5 above the base).
    width : float
        The box's width.
    h : float
        The catch-up step, in the model's time.
    coupling : {"symmetric", "lower-first"}
        How two moving disks in contact share a constraint: ``"symmetric"``, the least-squares
        projection of the whole cluster (every disk weighted alike, so a disk may push
        another); ``"lower-first"``, the disks in order of height (ties by index), each
        projected on its contacts at rest and on the velocities already taken by the moving
        disks below it, never on those above it (a disk never pushes its supports: the
        stepped rule that a disk moving into another is the one stopped); ``"frozen"``,
        each disk projected on every body near it as if they stood still (the stepped
        kernels' own reading: a move sees the others where they are, so two disks moving
        into each other both stop, and none pushes another).
    hold : {"at-rest", "any"}
        Which two contacts on opposite sides hold a disk still: only contacts at rest (it
        is then at rest for good), or any (the stepped kernels' rule: a disk is stable on
        moving supports; it wants no move, and the projection moves it only as its moving
        contacts force it, until they are at rest and so is it).
    seed : int
        The coin for exact ties.
    max_steps : int, optional
        The steps after which the run is stopped as not closed.
    cpu_budget : float, optional
        CPU seconds after which the run is stopped as not closed.
    """

    def __init__(self, start, width, h, coupling="symmetric", hold="at-rest", seed=0, max_steps=None, cpu_budget=None):
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling must be one of {COUPLINGS}, not {coupling!r}")
        self.coupling = coupling
        if hold not in HOLDS:
            raise ValueError(f"hold must be one of {HOLDS}, not {hold!r}")
        self.hold = hold
        self.x = np.array(start, dtype=float)
        if self.x.ndim != 2 or self.x.shape[1] != 2:
            raise ValueError(f"start must be an (N, 2) array of centres, not shape {self.x.shape}")
        if not h > 0.0:
            raise ValueError(f"h must be positive, not {h!r}")
        self.width = float(width)
        self.h = float(h)
        self.rng = np.random.default_rng(seed)
        n = len(self.x)
        self.rest = np.zeros(n, dtype=bool)
        self.jammed = np.zeros(n, dtype=bool)
        self.t = 0.0
        self.steps = 0
        top = float(self.x[:, 1].max()) if n else 0.0
        self.max_steps = max_steps or int(20 * (top + 10.0) / self.h) + 1000
        self.cpu_budget = cpu_budget
        self.counts = {
            "coins": 0,
            "solves": 0,
            "projected_disk_steps": 0,
            "rolling_disk_steps": 0,
            "falling_disk_steps": 0,
            "symmetric_fallbacks": 0,
            "held_on_moving_disk_steps": 0,
            "replanned_steps": 0,
            "stalled_disk_steps": 0,
        }
        self.max_overlap = 0.0

    # --- one step -----------------------------------------------------------------------

    def held(self, i: int, touching: list, moving: bool = False) -> bool:
        """The stepped rules' stability on contacts at rest (the module's docstring), or with
        ``moving`` on any contacts."""
        p = self.x[i]
        fixed = [j for j in touching if j < 0 or moving or self.rest[j]]
        below = [j for j in fixed if j >= 0 and self.x[j, 1] < p[1] - BELOW]
        if not below:
            return False
        for a in below:
            dxa = self.x[a, 0] - p[0]
            if abs(dxa) <= EXACT and len(fixed) > 1:
                return True
            for b in fixed:
                if b == a:
                    continue
                xb = 0.0 if b == WALL_LEFT else self.width if b == WALL_RIGHT else self.x[b, 0]
                if dxa * (xb - p[0]) < 0.0:
                    return True
        return False

    def wanted(self, i: int, touching: list) -> tuple:
        """Disk ``i``'s Manna–Khakhar move at unit speed, as a velocity over one step, and the
        pivot it rolls on (None for a fall)."""
        p = self.x[i]
        if self.hold == "any" and self.held(i, touching, moving=True):
            self.counts["held_on_moving_disk_steps"] += 1
            return np.zeros(2), None
        pivots = [j for j in touching if j >= 0 and self.rest[j] and self.x[j, 1] < p[1] - BELOW]
        if not pivots:
            self.counts["falling_disk_steps"] += 1
            return np.array([0.0, -1.0]), None
        j = min(pivots, key=lambda k: (self.x[k, 1], k))
        c = self.x[j]
        dx = p[0] - c[0]
        if dx == 0.0:
            self.counts["coins"] += 1
            dx = 1.0 if self.rng.random() < 0.5 else -1.0
        angle = math.atan2(p[1] - c[1], p[0] - c[0])
        # Downhill: clockwise right of the pivot, anticlockwise left; never past the horizontal.
        angle = max(angle - self.h, 0.0) if dx > 0 else min(angle + self.h, math.pi)
        self.counts["rolling_disk_steps"] += 1
        return (c + (math.cos(angle), math.sin(angle)) - p) / self.h, j

    def step(self) -> bool:
        """One catch-up step; False when every disk is at rest.

        The constraints cover the pairs within ``speed`` h of each other, ``REACH`` at first.
        Two disks farther apart can meet within the step only if one moves faster than half
        of that, which a projection can ask of a disk in a wedge: the step is then planned
        again with the reach its fastest disk needs, so no pair is ever left out."""
        if self.rest.all():
            return False
        speed = REACH
        while True:
            counts, coin = dict(self.counts), self.rng.bit_generator.state
            plan = self.plan(speed * self.h + touch(self.h))
            if plan is None:
                return False
            movers, lone_disks, v, clusters = plan
            fastest = max((math.hypot(*v[i]) for i in movers), default=1.0)
            if 2.0 * max(fastest, 1.0) <= speed:
                break
            self.counts, self.rng.bit_generator.state = counts, coin  # planned again: counted, tossed once
            self.counts["replanned_steps"] += 1
            speed = max(speed + 1.0, 2.0 * fastest + 1.0)  # growing: the replanning ends
        for members in clusters.values():
            if all(math.hypot(*v[i]) < JAM for i in members):
                self.rest[members] = True
                self.jammed[members] = True
        x, h = self.x, self.h
        x[lone_disks, 1] -= h
        for i in movers:
            if not self.rest[i]:
                x[i] += h * v[i]
        self.t += h
        self.steps += 1
        return True

    def plan(self, reach: float):
        """The step's velocities, from the pairs within ``reach``: the moving disks near
        something, the lone fallers, the velocities of the former and the clusters; None if
        every disk is at rest. Only the disks found at rest are marked (which planning again
        finds again); nothing moves."""
        h, x = self.h, self.x
        # Every pair of disks within reach (at least one moving), each disk's list sorted by
        # index: the contacts and the constraints are read from it.
        pairs = cKDTree(x).query_pairs(1.0 + reach, output_type="ndarray")
        pairs = pairs[~(self.rest[pairs[:, 0]] & self.rest[pairs[:, 1]])] if len(pairs) else pairs
        near: dict = {}
        for a, b in pairs.tolist():
            d = math.hypot(x[a, 0] - x[b, 0], x[a, 1] - x[b, 1])
            near.setdefault(a, []).append((b, d))
            near.setdefault(b, []).append((a, d))
        for row in near.values():
            row.sort()
        # A moving disk with nothing within reach falls freely (no contact, no constraint).
        lone = ~self.rest & (
            (x[:, 1] - 0.5 >= reach) & (x[:, 0] - 0.5 >= reach) & (self.width - 0.5 - x[:, 0] >= reach)
        )
        if near:
            lone[list(near)] = False
        lone_disks = np.flatnonzero(lone)
        movers = np.flatnonzero(~self.rest & ~lone)
        dist_of = {int(i): near.get(int(i), []) for i in movers}
        # Who is at rest: the base, then the stepped rules on contacts at rest, until no change.
        touching = {int(i): self.contacts_row(int(i), dist_of[int(i)]) for i in movers}
        for i in movers:
            if x[i, 1] - 0.5 < touch(h):
                self.rest[i] = True
        changed = True
        while changed:
            changed = False
            for i in movers:
                if not self.rest[i] and self.held(int(i), touching[int(i)]):
                    self.rest[i] = changed = True
        movers = [int(i) for i in movers if not self.rest[i]]
        if not movers and not len(lone_disks):
            return None
        self.counts["falling_disk_steps"] += len(lone_disks)
        u, pivot = {}, {}
        for i in movers:
            u[i], pivot[i] = self.wanted(i, touching[i])
        # The constraints within reach, and the clusters of movers they link.
        index = {i: k for k, i in enumerate(movers)}
        parent = list(range(len(movers)))

        def find(a: int) -> int:
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        constraints = []  # (i, j or None for a body at rest, normal from j to i, gap)
        self.keep_on_pivot: set = set()
        for i in movers:
            for j, d in dist_of[i]:
                if j in index and j < i:
                    continue  # each pair of movers once
                n = (x[i] - x[j]) / d
                constraints.append((i, j if j in index else None, n, d - 1.0))
                if j == pivot[i]:
                    # A roller rolls on its pivot: it keeps touching it (the opposite inequality
                    # too), so a roll stopped by a second contact ends touching both.
                    keep = -n
                    self.keep_on_pivot.add(id(keep))  # the constraints of this step, by their normal
                    constraints.append((i, None, keep, 1.0 - d))
                if j in index:
                    parent[find(index[i])] = find(index[j])
            if x[i, 0] - 0.5 < reach:
                constraints.append((i, None, np.array([1.0, 0.0]), x[i, 0] - 0.5))
            if self.width - 0.5 - x[i, 0] < reach:
                constraints.append((i, None, np.array([-1.0, 0.0]), self.width - 0.5 - x[i, 0]))
            if x[i, 1] - 0.5 < reach:
                constraints.append((i, None, np.array([0.0, 1.0]), x[i, 1] - 0.5))
        clusters: dict = {}
        for i in movers:
            clusters.setdefault(find(index[i]), []).append(i)
        by_cluster: dict = {}
        for con in constraints:
            by_cluster.setdefault(find(index[con[0]]), []).append(con)
        v = dict(u)
        for root, members in clusters.items():
            cons = by_cluster.get(root, [])
            if cons and self.coupling == "symmetric":
                self.project(members, cons, u, v)
            elif cons and self.coupling == "frozen":
                self.project_frozen(members, cons, u, v)
            elif cons:
                self.project_lower_first(members, cons, u, v)
        return movers, lone_disks, v, clusters

    def contacts_row(self, i: int, row: list) -> list:
        """Disk ``i``'s touching bodies (``row``: its (disk, distance) pairs within reach): disks
        by index, the walls as WALL_LEFT and WALL_RIGHT."""
        tol = touch(self.h)
        out = [j for j, d in row if d - 1.0 < tol]
        if self.x[i, 0] - 0.5 < tol:
            out.append(WALL_LEFT)
        if self.width - 0.5 - self.x[i, 0] < tol:
            out.append(WALL_RIGHT)
        return out

    def project(self, members: list, cons: list, u: dict, v: dict, strict: bool = True) -> bool:
        """The nearest velocities to ``u`` that satisfy the cluster's linearised constraints:
        min |v - u|² subject to A v >= b, as the least-distance problem min |z|², A z >= b - A u,
        reduced to NNLS (Lawson & Hanson, Solving Least Squares Problems, ch. 23)."""
        k = {i: n for n, i in enumerate(members)}
        m = len(cons)
        a = np.zeros((m, 2 * len(members)))
        b = np.empty(m)
        for r, (i, j, n, gap) in enumerate(cons):
            a[r, 2 * k[i] : 2 * k[i] + 2] = n
            if j is not None:
                a[r, 2 * k[j] : 2 * k[j] + 2] = -n
            b[r] = -gap / self.h
        u_vec = np.concatenate([u[i] for i in members])
        c = b - a @ u_vec
        if (c <= 0.0).all():
            return True  # the wanted moves keep every pair apart
        self.counts["solves"] += 1
        self.counts["projected_disk_steps"] += len(members)
        e = np.vstack([a.T, c[None, :]])
        f = np.zeros(e.shape[0])
        f[-1] = 1.0
        w, _ = nnls(e, f, maxiter=50 * e.shape[1] + 100)
        r = e @ w - f
        if abs(r[-1]) < 1e-14:
            if strict:
                raise RuntimeError(
                    f"the constraints of a cluster of {len(members)} disks have no solution at t = {self.t}"
                )
            return False
        z = -r[:-1] / r[-1]
        for i in members:
            v[i] = u[i] + z[2 * k[i] : 2 * k[i] + 2]
        return True

    def project_frozen(self, members: list, cons: list, u: dict, v: dict) -> None:
        """``coupling="frozen"``: each disk takes the nearest velocity to its wanted one that
        keeps it out of every body near it, the others held where they are."""
        own: dict = {i: [] for i in members}
        for a, j, n, gap in cons:
            # Two moving disks each take half of the gap between them (both move at once).
            share = gap if j is None or gap <= 0.0 else 0.5 * gap
            own[a].append((a, None, n, share))
            if j is not None:
                own[j].append((j, None, -n, share))
        for i in members:
            if not own[i] or self.project([i], own[i], u, v, strict=False):
                continue
            # No move keeps it out of everything near it while on its pivot (two bodies closing
            # on it from both sides): it may leave the pivot; if even that fails it waits.
            loose = [c for c in own[i] if id(c[2]) not in self.keep_on_pivot]
            if not self.project([i], loose, u, v, strict=False):
                v[i] = np.zeros(2)
                self.counts["stalled_disk_steps"] += 1

    def project_lower_first(self, members: list, cons: list, u: dict, v: dict) -> None:
        """``coupling="lower-first"``: each disk, lowest first, takes the nearest velocity to its
        wanted one that keeps it out of the bodies at rest and of the moving disks below it,
        at the velocities they took."""
        done: set = set()
        for i in sorted(members, key=lambda k: (self.x[k, 1], k)):
            own = []
            for a, j, n, gap in cons:
                if a == i and (j is None or j in done):
                    own.append((i, None, n, gap - self.h * float(np.dot(n, v[j])) if j is not None else gap))
                elif j == i and a in done:
                    own.append((i, None, -n, gap + self.h * float(np.dot(n, v[a]))))
            if own and not self.project([i], own, u, v, strict=False):
                # Squeezed between a disk below that moves into it and bodies at rest: no
                # order of the cluster's disks has a move for it, and the cluster is
                # projected whole for this step (counted).
                self.counts["symmetric_fallbacks"] += 1
                for k in members:
                    v[k] = u[k]
                self.project(members, cons, u, v)
                return
            done.add(i)

    def run(self) -> "FlowPour":
        """Deposits the disks; returns the pour (``closed`` says whether all came to rest)."""
        c0 = time.process_time()
        self.closed = False
        while self.steps < self.max_steps:
            if not self.step():
                self.closed = True
                break
            if self.cpu_budget is not None and time.process_time() - c0 > self.cpu_budget:
                break
        return self

    # --- the result ------------------------------------------------------------------------

    def check(self) -> list:
        """No overlap deeper than O(h²), every disk inside the box and at rest."""
        problems = []
        p = self.x
        n = len(p)
        if n > 1:
            diff = p[:, None, :] - p[None, :, :]
            dist = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(n) * 9
            self.max_overlap = max(0.0, 1.0 - float(dist.min()))
            if self.max_overlap > 10 * touch(self.h):
                problems.append(f"overlap {self.max_overlap:.2e}")
        if (p[:, 1] < 0.5 - touch(self.h)).any() or (p[:, 0] < 0.5 - touch(self.h)).any():
            problems.append("a disk outside the box")
        if (p[:, 0] > self.width - 0.5 + touch(self.h)).any():
            problems.append("a disk outside the box")
        if not self.rest.all():
            problems.append(f"{int((~self.rest).sum())} disks not at rest")
        return problems


# --- the screening ---------------------------------------------------------------------------


def engine_fingerprint() -> str:
    """A hash of the prototype's source above the screening: the report refuses a run made by
    another version (``run`` skips the files it finds)."""
    text = Path(__file__).read_text(encoding="utf-8")
    return hashlib.sha256(text.split("# --- the screening")[0].encode()).hexdigest()[:16]


def lab_module(name: str):
    """A sibling lab script, imported by name (the lab runs as scripts, not a package)."""
    import importlib

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    return importlib.import_module(name)


def scenes() -> dict:
    """``lab/limit_rules.py``'s scenes (``lab/limit_probe.py``'s up to 300 disks) and the
    probe's pour of 1500 disks in the paper's box (the first deposition of a study), where the
    stepped packing is one outcome of many and only the statistics (φ, the mean height)
    compare."""
    probe = lab_module("limit_probe").scenes()
    return {**lab_module("limit_rules").scenes(), "pour1500": probe["pour1500"]}


STEPS = (0.02, 0.01, 0.005, 0.0025, 0.00125)
VARIANTS = {
    "symmetric": dict(coupling="symmetric", hold="at-rest"),
    "lower-first": dict(coupling="lower-first", hold="at-rest"),
    "symmetric-hold-any": dict(coupling="symmetric", hold="any"),
    "lower-first-hold-any": dict(coupling="lower-first", hold="any"),
    "frozen": dict(coupling="frozen", hold="at-rest"),
    "frozen-hold-any": dict(coupling="frozen", hold="any"),
}
STEPPED = (0.0062, 0.003, 0.0015, 0.000625)  # lab/limit_rules.py's, whose run_stepped makes them


def cmd_run(args) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, (start, width) in scenes().items():
        if args.scenes and name not in args.scenes:
            continue
        lab_module("limit_rules").run_stepped(out, name, start, width, seeds=2)
        for variant, h in itertools.product(args.variants, args.steps):
            path = out / f"{name}_{variant}_h{h:g}.csv"
            if path.exists():
                continue
            c0 = time.process_time()
            pour = FlowPour(start, width, h, **VARIANTS[variant], cpu_budget=args.budget).run()
            info = {"engine": engine_fingerprint(), "variant": variant, "h": h, "closed": pour.closed}
            info["problems"] = pour.check()
            info.update(
                cpu_s=time.process_time() - c0,
                steps=pour.steps,
                time=pour.t,
                jammed=int(pour.jammed.sum()),
                max_overlap=pour.max_overlap,
                **pour.counts,
            )
            pd.DataFrame(pour.x, columns=["x", "y"]).to_csv(path, index=False)
            path.with_suffix(".json").write_text(json.dumps(info))
            print(f"{path.name}: {info}", flush=True)


def far_fraction(a: np.ndarray, b: np.ndarray, far: float = 0.1) -> float:
    """The fraction of disks more than ``far`` apart in two packings (``lab/limit_rules.py``'s)."""
    return lab_module("limit_rules").far_fraction(a, b, far)


CONTACT_GAP = 1e-3  # two disks this close count as in contact in the report's z (both models)


def measures(p: np.ndarray, width: float) -> dict:
    """The statistics a packing is judged by when its disks' places are one outcome of many:
    the mean height of the centres, φ in the bulk window (``granjam.packing_fraction``) and z,
    the disk–disk contacts per disk (gaps below ``CONTACT_GAP``)."""
    import granjam
    from granjam import _core

    # granjam.Packing refuses the O(h²) overlaps the catch-up scheme leaves (2.6e-4 at h =
    # 0.01), so φ is taken from the core's functions that granjam.packing_fraction calls, in
    # the same bulk window (2 diameters in); on the stepped packings the two agree (tests).
    scene = granjam.Scene(width).to_dict()
    window = _core.bulk_window(np.ascontiguousarray(p), scene, 2.0)
    phi = math.nan if window is None else _core.packing_fraction(np.ascontiguousarray(p), scene, *window, None)
    pairs = cKDTree(p).query_pairs(1.0 + CONTACT_GAP, output_type="ndarray")
    return {"mean_y": float(p[:, 1].mean()), "phi": phi, "z": 2.0 * len(pairs) / len(p)}


def cmd_report(args) -> None:
    """Per scene, variant and step: whether the run closed, the far fraction against the stepped
    packing at δ = 0.000625 (seed 0) and against the next finer step, the mean height of the
    centres and φ against the stepped packing's (with the stepped kernel's own spread over δ
    and seeds), the jammed disks, the deepest overlap and the CPU."""
    out = Path(args.out)
    engine = engine_fingerprint()
    rows = []
    for name, (_, width) in scenes().items():
        ref_path = out / f"{name}_stepped_d0.000625_s0.csv"
        if not ref_path.exists():
            continue
        ref = pd.read_csv(ref_path).to_numpy()
        stepped = []
        for delta in STEPPED:
            for seed in (0, 1):
                path = out / f"{name}_stepped_d{delta:g}_s{seed}.csv"
                if path.exists():
                    stepped.append(measures(pd.read_csv(path).to_numpy(), width))
        frame = pd.DataFrame(stepped)
        reference = {"ref": ref, **measures(ref, width), "spread": frame.max() - frame.min()}
        for variant in VARIANTS:
            rows += variant_rows(out, name, width, variant, reference, engine)
    frame = pd.DataFrame(rows)
    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    frame.to_csv(data / "summary.csv", index=False, float_format="%.6g")
    compact = compact_table(frame)
    text = markdown(frame.round(4).astype(object).where(frame.notna(), ""), index=False)
    (data / "report.txt").write_text(compact + "\n\n" + text + "\n")
    print(compact + "\n\n" + text)


def variant_rows(out: Path, name: str, width: float, variant: str, reference: dict, engine: str) -> list:
    """The report's rows of one scene and variant, one per step, coarsest first."""
    rows = []
    flows = {}
    for h in STEPS:
        path = out / f"{name}_{variant}_h{h:g}.csv"
        if path.exists():
            info = json.loads(path.with_suffix(".json").read_text())
            if info.get("engine") != engine:
                raise SystemExit(
                    f"{path.name} was run by another version of the prototype (engine {info.get('engine')}, "
                    f"now {engine}): delete it and run again"
                )
            flows[h] = (pd.read_csv(path).to_numpy(), info)
    steps = sorted(flows, reverse=True)
    for k, h in enumerate(steps):
        p, info = flows[h]
        finer = flows[steps[k + 1]][0] if k + 1 < len(steps) else None
        own = measures(p, width)
        moving_steps = info["projected_disk_steps"] + info["rolling_disk_steps"] + info["falling_disk_steps"]
        rows.append(
            dict(
                scene=name,
                disks=len(p),
                variant=variant,
                h=h,
                closed=bool(info["closed"] and not info["problems"]),
                far_stepped=far_fraction(reference["ref"], p),
                far_finer=far_fraction(finer, p) if finer is not None else math.nan,
                mean_y_minus_stepped=own["mean_y"] - reference["mean_y"],
                stepped_mean_y_spread=reference["spread"]["mean_y"],
                phi=own["phi"],
                phi_minus_stepped=own["phi"] - reference["phi"],
                stepped_phi_spread=reference["spread"]["phi"],
                z=own["z"],
                z_minus_stepped=own["z"] - reference["z"],
                stepped_z_spread=reference["spread"]["z"],
                jammed=info["jammed"],
                max_overlap=info["max_overlap"],
                steps=info["steps"],
                cpu_s=info["cpu_s"],
                projected_share=info["projected_disk_steps"] / max(1, moving_steps),
                problem=(info["problems"] or [""])[0][:60],
            )
        )
    return rows


def signed(value: float, form: str = "{:+.3f}") -> str:
    """A table cell: a dash where a measure has no value (φ in a pile too small for a window)."""
    return "–" if math.isnan(value) else form.format(value)


def compact_table(frame: pd.DataFrame) -> str:
    """Per scene and variant, at its finest step: the far fraction against the stepped packing
    (starred where the run did not close), against the next coarser step, and the mean height
    of the centres against the stepped kernel's (with the stepped kernel's own spread over δ
    and seeds)."""
    rows = []
    for (scene, variant), group in frame.groupby(["scene", "variant"], sort=False):
        finest = group.sort_values("h").iloc[0]
        coarser = group.sort_values("h").iloc[1] if len(group) > 1 else None
        rows.append(
            {
                "scene": scene,
                "disks": int(finest["disks"]),
                "variant": variant,
                "finest h": f"{finest['h']:g}",
                "far vs stepped": f"{finest['far_stepped']:.2f}" + ("" if finest["closed"] else "*"),
                "far vs 2h": f"{coarser['far_finer']:.2f}" if coarser is not None else "–",
                "mean y − stepped": f"{finest['mean_y_minus_stepped']:+.3f}",
                "stepped spread": f"{finest['stepped_mean_y_spread']:.3f}",
                "φ − stepped": signed(finest["phi_minus_stepped"]),
                "stepped φ spread": signed(finest["stepped_phi_spread"], "{:.3f}"),
                "z − stepped": signed(finest["z_minus_stepped"], "{:+.2f}"),
                "stepped z spread": signed(finest["stepped_z_spread"], "{:.2f}"),
                "jammed": int(finest["jammed"]),
            }
        )
    return markdown(pd.DataFrame(rows), index=False)


def shake(x: np.ndarray, width: float, gamma: float, rng: np.random.Generator, loops: int = 20) -> np.ndarray:
    """A tap's expansion and disordering, as ``granjam.tap`` does them with the default
    ``Model`` (``docs/reference/model.md``, "Tap"): every height scaled by A = 1 + Γ², then
    ``loops`` loops in which every disk in turn, by index, draws a step of length uniform in
    (0, A − 1) in a uniform direction and takes it unless it would overlap a disk, a wall or
    the base. In Python, so that the stepped kernels and the flows are tapped alike before
    their depositions."""
    amplitude = 1.0 + gamma * gamma
    x = x.copy()
    x[:, 1] *= amplitude
    for _ in range(loops):
        for i in range(len(x)):
            u1, u2 = rng.random(2)
            step = (amplitude - 1.0) * u1
            new = x[i] + step * np.array([math.cos(2 * math.pi * u2), math.sin(2 * math.pi * u2)])
            if new[1] < 0.5 or new[0] < 0.5 or new[0] > width - 0.5:
                continue
            d2 = np.sum((x - new) ** 2, axis=1)
            d2[i] = np.inf
            if d2.min() >= 1.0:
                x[i] = new
    return x


TAP_RULES = {
    "stepped-0.0062": ("stepped", 0.0062),
    "stepped-0.0015": ("stepped", 0.0015),
    "frozen-hold-any-0.005": ("frozen-hold-any", 0.005),
    "lower-first-0.01": ("lower-first", 0.01),
}


def check_chain_engine(path: Path, frame: pd.DataFrame, kind: str) -> None:
    """Refuses a chain of taps with a deposition by another version of the prototype (a chain
    is extended where it stopped, so a changed rule would otherwise join it unseen)."""
    expected = "plain kernel" if kind == "stepped" else engine_fingerprint()
    found = set(frame["engine"].astype(str))
    if found != {expected}:
        raise SystemExit(
            f"{path.name} holds depositions by {sorted(found)}, not {expected}: delete it (and its .npy) and run again"
        )


def cmd_taps(args) -> None:
    """A chain of taps of one scene at Γ, each deposition by one rule (the plain kernel at a
    δ, or a flow at a step), φ after every tap: does a flow's bias in a pour carry over to the
    steady state? One CSV per rule; a chain found is extended to ``--taps``."""
    import granjam

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start, width = scenes()[args.scene]
    for rule in args.rules:
        kind, step = TAP_RULES[rule]
        path = out / f"taps_{args.scene}_g{args.gamma:g}_{rule}_s{args.seed}.csv"
        rows = pd.read_csv(path).to_dict("records") if path.exists() else []
        x = np.array(start, dtype=float)
        if rows:
            check_chain_engine(path, pd.DataFrame(rows), kind)
            x = np.load(path.with_suffix(".npy"))
        while len(rows) < args.taps + 1:
            tap = len(rows)
            c0 = time.process_time()
            if tap > 0:
                x = shake(x, width, args.gamma, np.random.default_rng([args.seed, tap]))
            if kind == "stepped":
                x = granjam.deposit(x, width, granjam.Model(kernel="plain", delta=step), seed=args.seed + tap).positions
                problems, engine = [], "plain kernel"
            else:
                pour = FlowPour(x, width, step, **VARIANTS[kind]).run()
                x, problems, engine = pour.x.copy(), pour.check(), engine_fingerprint()
            rows.append({"tap": tap, **measures(x, width), "cpu_s": time.process_time() - c0,
                         "problems": "; ".join(problems), "engine": engine})  # fmt: skip
            pd.DataFrame(rows).to_csv(path, index=False)
            np.save(path.with_suffix(".npy"), x)
            print(f"{path.name} tap {tap}: φ {rows[-1]['phi']:.4f} {time.process_time() - c0:.1f} s", flush=True)


EQUILIBRATION_TAPS = 10  # taps left out at the start of a chain at Γ = 1.0 (φ settles in a few)


def cmd_taps_report(args) -> None:
    """Per rule: the chains, the taps measured, φ over the taps after ``EQUILIBRATION_TAPS``
    (the mean of the chains' means), and its error, the larger of the block error (blocks of
    10 taps, combined over the chains) and the between-chain error."""
    import granjam

    rows = []
    for rule in TAP_RULES:
        chains = sorted(Path(args.out).glob(f"taps_{args.scene}_g{args.gamma:g}_{rule}_s*.csv"))
        means, sems, taps = [], [], 0
        for path in chains:
            frame = pd.read_csv(path)
            check_chain_engine(path, frame, TAP_RULES[rule][0])
            if frame["problems"].astype(str).replace("nan", "").str.len().any():
                raise SystemExit(f"{path.name}: a deposition ended invalid ({frame['problems'].dropna().iloc[0]})")
            steady = frame[frame["tap"] >= EQUILIBRATION_TAPS]
            means.append(steady["phi"].mean())
            sems.append(granjam.block_sem(steady.assign(replica=0), "phi", 10))
            taps += len(steady)
        if not means:
            continue
        block = math.sqrt(sum(e * e for e in sems)) / len(sems)
        between = float(np.std(means, ddof=1) / math.sqrt(len(means))) if len(means) > 1 else math.nan
        rows.append(
            {
                "rule": rule,
                "chains": len(means),
                "taps": taps,
                "phi": float(np.mean(means)),
                "phi_err": max(block, between if not math.isnan(between) else 0.0),
                "block_err": block,
                "between_err": between,
            }  # fmt: skip
        )
    frame = pd.DataFrame(rows)
    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    frame.to_csv(data / "taps.csv", index=False, float_format="%.6g")
    text = markdown(frame.round(5).astype(object).where(frame.notna(), "–"), index=False)
    (data / "taps.txt").write_text(text + "\n")
    print(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run")
    run.add_argument("out")
    run.add_argument("--scenes", nargs="*")
    run.add_argument("--steps", nargs="*", type=float, default=list(STEPS), choices=STEPS)
    run.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    run.add_argument("--budget", type=float, default=1800.0, help="CPU seconds per run")
    report = sub.add_parser("report")
    report.add_argument("out")
    report.add_argument("--data", default="docs/data/limit_flow")
    taps = sub.add_parser("taps")
    taps.add_argument("out")
    taps.add_argument("--scene", default="pour300")
    taps.add_argument("--gamma", type=float, default=1.0)
    taps.add_argument("--taps", type=int, default=60)
    taps.add_argument("--seed", type=int, default=0)
    taps.add_argument("--rules", nargs="*", default=list(TAP_RULES), choices=list(TAP_RULES))
    taps_report = sub.add_parser("taps-report")
    taps_report.add_argument("out")
    taps_report.add_argument("--scene", default="pour300")
    taps_report.add_argument("--gamma", type=float, default=1.0)
    taps_report.add_argument("--data", default="docs/data/limit_flow")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report, "taps": cmd_taps, "taps-report": cmd_taps_report}[args.command](args)


if __name__ == "__main__":
    main()
