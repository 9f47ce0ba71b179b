"""Sequences of avalanches, the experiments' protocol (issue 32): open the outlet, let the
silo flow until it jams, put the disks out back in (or not), break the jam and flow on.

:func:`flow` runs one sequence and returns a :class:`Flow`; :func:`granjam.discharge_repeated`
is the same engine with no refill. The rules (what ends an avalanche, how a jam is broken,
how disks are put back, which random stream each step draws) are written down in
``docs/reference/model.md``, "Avalanche sequences".
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_count, as_real, as_seed
from .model import Model, as_model
from .packing import BASE, NONE, Packing
from .records import Discharge, arch_reach, openings_for
from .reference.rng import Rng, stream_key
from .scene import Opening, Scene

if TYPE_CHECKING:
    from .stats import TailTest

__all__ = ["BLAST_RADIUS", "REFILL_RULES", "REMOVE_CHOICES", "UNJAM_RULES", "Flow", "flow", "mser_truncation"]

UNJAM_RULES = ("remove", "blast", "tap")
"""How a flow breaks a jam (``docs/reference/model.md``, "Avalanche sequences")."""

REFILL_RULES = ("none", "recirculate", "continuous")
"""What a flow does with the disks that left: nothing (a silo that empties), put them
back above the free surface between avalanches, or put each back the moment it leaves,
while the silo flows (``docs/reference/model.md``, "Avalanche sequences")."""

RECIRCULATING = ("recirculate", "continuous")
"""The refills that keep the silo's N disks: its sequences have a steady state."""

REMOVE_CHOICES = ("over_opening", "lowest", "arch")
"""Which disks ``unjam="remove"`` takes out: the lowest disk over the opening (the disk
the blocking arch is named by, default), the arch's lowest disk, or the whole arch (the
last two are :func:`granjam.discharge_repeated`'s ``break_with="lowest"`` and ``"arch"``)."""

ENDED = ("jammed", "ran_out", "stopped")
"""How an avalanche ends: in a blocking arch over every opening, with nothing left
over an opening that can reach it (the silo ran out; the avalanche is censored), or,
under ``refill="continuous"``, with the openings closed at the flow's ``disks`` (the
avalanche is censored)."""

# The first words of the keys of a flow's streams besides its discharges
# (``granjam.reference.rng.stream_key``): each names what its stream is for, so that no
# two purposes share a stream.
_REFILL = int.from_bytes(b"refill\0\0", "little")
_BLAST = int.from_bytes(b"blast\0\0\0", "little")
_TAP = int.from_bytes(b"flowtap\0", "little")
_RECIRCULATE = int.from_bytes(b"recirc\0\0", "little")

BLAST_RADIUS = 1.5
"""The default region of ``unjam="blast"``: the disks within 1.5 diameters of the
keystone (the lowest disk over the opening), i.e. the keystone, the disks touching it and
the nearest beyond. Measured (N = 600, W = 10, D = 3, 120 avalanches,
``docs/notebook/sequences.md``): ⟨s⟩ = 24 ± 2 at 1.0, 48 ± 10 at 1.5, and at 2.0 the
silo drains to its side piles in half the avalanches; a region of radius D (3) drains it
in 9 of 10."""

MSER_BATCH = 5
"""Avalanches per batch of the transient rule (MSER-5, :func:`mser_truncation`)."""


def flow_stream(seed: int, purpose: int, avalanche: int) -> Rng:
    """The stream of a flow's step other than a discharge: stream
    ``stream_key([purpose, avalanche])`` of ``seed`` (the SplitMix64 stream of
    ``rust/rng.rs``, drawn here in Python)."""
    return Rng.stream(seed, stream_key([purpose, avalanche]))


def mser_truncation(values: object, batch: int = MSER_BATCH) -> int:
    """The transient of a sequence by the marginal standard error rule (White, 1997;
    MSER-5 with ``batch=5``): the values are averaged in batches of ``batch``, and the
    number ``d`` of leading batches dropped is the one that minimises
    ``sum_{j >= d} (z_j - mean(z_{d:}))**2 / (m - d)**2`` (m batches), ``d`` searched in
    the first half only (a minimum beyond it says the sequence is too short to tell).
    Returns the number of values to drop, ``batch * d`` (0 with fewer than two batches).

    Parameters
    ----------
    values : array_like
        The sequence, in order (a flow's avalanche sizes).
    batch : int
        Values per batch (>= 1).

    Returns
    -------
    int
    """
    batch = as_count(batch, "batch", minimum=1)
    x = np.asarray(values, dtype=np.float64)
    m = len(x) // batch
    if m < 2:
        return 0
    z = x[: m * batch].reshape(m, batch).mean(axis=1)
    # Each tail's sum of squared deviations from its own sums (O(m), not O(m²): a
    # sequence of a million avalanches is 200 000 batches), about the overall mean so
    # that the subtraction loses no precision.
    z = z - z.mean()
    count = np.arange(m, 0, -1, dtype=np.float64)
    total = np.cumsum(z[::-1])[::-1]
    squares = np.cumsum((z * z)[::-1])[::-1]
    score = (squares - total * total / count) / count**2
    return batch * int(np.argmin(score[: m // 2 + 1]))


@dataclass(frozen=True, eq=False)
class Flow:
    """One sequence of avalanches (:func:`flow`).

    Attributes
    ----------
    avalanches : pandas.DataFrame
        One row per avalanche, in order: ``avalanche`` (its index), ``s`` (disks out),
        ``sweeps`` (sweeps until every disk was at rest, the fast kernel's skipped
        sweeps counted; -1 under ``move_order="random"``, which has no sweeps), ``time``
        (``sweeps`` × the discharge step δ, the model's time: a disk falls δ a sweep),
        ``last_exit`` (the sweep its last disk left at; 0 when none left), ``inside``
        (disks in the silo as it started, after the unjam's removals), ``removed`` (disks
        the unjam took out just before it), ``ended`` (``"jammed"``, ``"ran_out"`` or,
        under ``refill="continuous"``, ``"stopped"``), ``k``, ``span``, ``reach`` and ``members`` of the blocking arch (members as disk
        labels, left to right; 0, NaN, NaN and empty when it ran out), ``opening`` (the
        index of the opening its last disk left by, -1 when none left), ``moves``; with
        several openings also ``s_i`` (disks out by opening ``i``).
    exits : pandas.DataFrame
        Every disk out, in order: ``avalanche``, ``disk`` (its label), ``sweep`` (the
        sweep of its avalanche it left at), ``opening``, ``x`` (where its centre was).
    packing : Packing
        The silo after the last avalanche: jammed (or run out), refilled under
        ``refill="recirculate"``, not yet unjammed: the packing the next avalanche
        would start from.
    labels : numpy.ndarray
        The label of each disk of ``packing``: its index in the packing the flow started
        from. A disk put back keeps its label.
    model : Model
    scene : Scene
        The scene with the flow's openings.
    settings : dict
        Every argument of the call that made it, as plain values.
    stopped : str
        Why the flow stopped: ``"avalanches"``, ``"disks"`` (the limits) or
        ``"ran_out"`` (the silo ran out with no refill).
    transient : int
        Avalanches at the start read as the transient (:func:`mser_truncation` of ``s``
        under recirculation; 0 without, where the silo empties and nothing is steady).
    """

    avalanches: pd.DataFrame
    exits: pd.DataFrame
    packing: Packing
    labels: np.ndarray
    model: Model
    scene: Scene
    settings: dict[str, Any] = field(default_factory=dict)
    stopped: str = "avalanches"
    transient: int = 0

    @property
    def steady(self) -> pd.DataFrame:
        """The avalanches after the transient."""
        return self.avalanches.iloc[self.transient :]

    def mean_avalanche(self, block: int = 10) -> tuple[float, float]:
        """⟨s⟩ over the avalanches after the transient and its block standard error
        (blocks of ``block`` successive avalanches; NaN with fewer than two blocks).
        Run-outs are included as they are (censored: see :func:`granjam.stats.hazard`)."""
        block = as_count(block, "block", minimum=1)
        s = self.steady["s"].to_numpy(dtype=np.float64)
        m = len(s) // block
        sem = float(s[: m * block].reshape(m, block).mean(axis=1).std(ddof=1) / np.sqrt(m)) if m > 1 else np.nan
        return (float(s.mean()) if len(s) else np.nan), sem

    def hazard(self, edges: Sequence[int], block: int = 10) -> pd.DataFrame:
        """The jam probability per disk out against the disks out since the restart,
        over the avalanches after the transient (:func:`granjam.stats.hazard`; a run-out
        censored). Successive avalanches may be correlated: the error is the
        cluster-robust one over blocks of ``block`` successive avalanches (or the
        binomial one, whichever is larger)."""
        from .stats import hazard

        block = as_count(block, "block", minimum=1)
        t = self.steady
        groups = np.arange(len(t)) // block
        return hazard(t["s"].to_numpy(), (t["ended"] == "jammed").to_numpy(), edges, groups=groups)

    def survival(self) -> pd.DataFrame:
        """The Kaplan–Meier survival function P(S > k) of the avalanches after the
        transient, run-outs censored (:func:`granjam.stats.kaplan_meier`)."""
        from .stats import kaplan_meier

        t = self.steady
        return kaplan_meier(t["s"].to_numpy(), (t["ended"] == "jammed").to_numpy())

    def pdf(self, bins_per_decade: int = 5) -> pd.DataFrame:
        """p(s) of the avalanches after the transient in logarithmic bins, s = 0 in a bin
        of its own and the run-outs counted apart (:func:`granjam.stats.log_binned_pdf`)."""
        from .stats import log_binned_pdf

        t = self.steady
        return log_binned_pdf(t["s"].to_numpy(), (t["ended"] == "jammed").to_numpy(), bins_per_decade)

    def correlation(self, lags: Sequence[int] = (1, 2, 5), block: int = 10) -> pd.DataFrame:
        """The autocorrelation of the sizes of successive avalanches after the transient
        at each lag (:func:`granjam.stats.lag_correlation`, errors over blocks of
        ``block`` successive avalanches, as :meth:`hazard`'s). A run-out enters with its
        censored s."""
        from .stats import lag_correlation

        return lag_correlation(self.steady["s"].to_numpy(), lags, block=block)

    def rate(self, interval: str = "exits", block: int = 10) -> tuple[pd.DataFrame, float, float]:
        """The flow rate, disks out per unit of the model's time (a disk falls δ, the
        discharge step, a sweep), of the avalanches after the transient
        (:func:`granjam.stats.flow_rate`; the overall rate's error is the cluster-robust
        one over blocks of ``block`` successive avalanches).

        Parameters
        ----------
        interval : str
            What each avalanche's rate is over: ``"exits"`` (default), its s − 1 disks
            after the first over the time from its first exit to its last, the rate of
            the flow itself, the restart (the arch's fall after an unjam) and the arrest
            left out (an avalanche of fewer than two disks has none); ``"opening"``, its
            s disks over the time from the opening to its last exit (``last_exit``);
            ``"whole"``, its s over its whole ``time``, until every disk was at rest.
        block : int
            Successive avalanches per block of the error.

        Returns
        -------
        (pandas.DataFrame, float, float)
            As :func:`granjam.stats.flow_rate`, with the ``avalanche`` of each row.
        """
        from .stats import flow_rate

        _choice(interval, "interval", ("exits", "opening", "whole"))
        block = as_count(block, "block", minimum=1)
        if self.model.move_order == "random":
            raise ValueError('rate needs sweeps: a flow under move_order="random" has no time')
        t = self.steady
        delta = self.model.discharge_step
        s = t["s"].to_numpy(dtype=np.float64)
        if interval == "exits":
            e = self.exits[self.exits["avalanche"].isin(t["avalanche"])]
            span = e.groupby("avalanche")["sweep"].agg(["min", "max"]).reindex(t["avalanche"])
            disks = np.where(s >= 2, s - 1, 0.0)
            duration = np.where(s >= 2, (span["max"] - span["min"]).to_numpy(dtype=np.float64) * delta, 0.0)
        elif interval == "opening":
            disks, duration = s, t["last_exit"].to_numpy(dtype=np.float64) * delta
        else:
            disks, duration = s, t["time"].to_numpy(dtype=np.float64)
        table, overall, err = flow_rate(disks, duration, groups=np.arange(len(t)) // block)
        table.insert(0, "avalanche", t["avalanche"].to_numpy())
        return table, overall, err

    def tail_test(self, xmin: float | None = None) -> TailTest:
        """Exponential or power-law tail of p(s) after the transient, the jammed
        avalanches of at least one disk (:func:`granjam.stats.tail_test`; needs the
        ``powerlaw`` package, ``pip install granjam[flows]``)."""
        from .stats import tail_test

        t = self.steady
        return tail_test(t["s"].to_numpy(), xmin, jammed=(t["ended"] == "jammed").to_numpy())

    def resume(
        self,
        avalanches: int | None = None,
        disks: int | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> Flow:
        """This flow carried on, with the same settings, to ``avalanches`` avalanches or
        ``disks`` disks out in all (new totals; at least one, and not below what it
        holds): the flow :func:`flow` would have made with those stops, bit for bit (its
        avalanches, exits, packing and labels), from this flow's last packing, the jam
        its last avalanche ended in broken first. A sequence can so be run in parts
        (a checkpoint is this value). Under ``refill="continuous"`` only a flow that
        stopped on its avalanches resumes: one stopped at its disks closed its openings
        there, which the longer flow would not have done."""
        limit, disks = _limit(avalanches, "avalanches"), _limit(disks, "disks")
        if limit is None and disks is None:
            raise ValueError("resume needs a stop: give avalanches= or disks= (or both)")
        done = len(self.avalanches)
        if limit is not None and limit < done:
            raise ValueError(f"avalanches must be >= the {done} this flow holds, got {limit}")
        if self.settings.get("refill") == "continuous":
            if disks is None:
                raise ValueError("resume of a refill='continuous' flow needs disks= (as flow does)")
            if done and self.avalanches["ended"].iloc[-1] == "stopped":
                # Its openings closed at the old stop: the one call with the new stop
                # would have flowed on through it, so no resume can give that flow.
                raise ValueError(
                    "this refill='continuous' flow stopped by closing its openings at its disks; "
                    "a flow to more disks is a new call (flow(..., disks=...)), not a resume"
                )
        if progress is not None and not callable(progress):
            raise TypeError(f"progress must be callable, got {type(progress).__name__}")
        radius_of = np.full(self.settings["n"], np.nan)
        radius_of[self.labels] = self.packing.radii
        out_total = int(self.avalanches["s"].sum()) if done else 0
        jammed = bool(done) and self.avalanches["ended"].iloc[-1] == "jammed"
        start = _Start(done, self.packing, self.labels, radius_of, out_total, jammed)
        settings = self.settings | {"avalanches": limit, "disks": disks}
        return _run(start, self.scene, self.model, settings, progress, self)

    def __repr__(self) -> str:
        t = self.avalanches
        return (
            f"Flow({len(t)} avalanches, {int(t['s'].sum()) if len(t) else 0} disks out, "
            f"unjam={self.settings.get('unjam')!r}, refill={self.settings.get('refill')!r}, "
            f"stopped={self.stopped!r}, transient={self.transient})"
        )


def _choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, one of {choices}, got {type(value).__name__}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def _limit(value: object, name: str) -> int | None:
    return None if value is None else as_count(value, name, minimum=1)


def _openings_of(scene: Scene, opening: object) -> tuple[Opening, ...]:
    """The openings a flow opens at once: the scene's, one (an :class:`Opening` or a
    width, centred), or a list of openings."""
    if opening is None:
        return openings_for(scene)
    if isinstance(opening, Opening):
        return openings_for(scene, opening=opening)
    if isinstance(opening, numbers.Real) and not isinstance(opening, bool):
        return openings_for(scene, aperture=opening)
    if isinstance(opening, (list, tuple)):
        return openings_for(scene, openings=opening)
    raise TypeError(
        f"opening must be a granjam.Opening, a width, a list of openings or None, got {type(opening).__name__}"
    )


@dataclass
class _Step:
    """One avalanche as the engine yields it: the discharge, the packing it started from
    (after the unjam) and its labels, the disks the unjam took out as it started (indices
    in that packing), when each disk left and the sweeps until rest."""

    index: int
    discharge: Discharge
    start_labels: np.ndarray
    removed_labels: np.ndarray
    exit_sweeps: np.ndarray
    sweeps: int
    start: Packing
    removed: np.ndarray
    stopped: bool = False
    """The openings closed at the flow's last disk out (``refill="continuous"``)."""
    recirculation: tuple[int | None, int | None] = (None, None)
    """The ``recirculate`` stream state and ``stop_after`` the discharge ran with (a
    replay runs it so)."""


def _discharge(
    packing: Packing,
    placed: tuple[Opening, ...],
    model: Model,
    stream: int,
    remove: np.ndarray,
    recirculate: int | None = None,
    stop_after: int | None = None,
) -> tuple[Discharge, np.ndarray, int, bool]:
    """One discharge through ``placed`` from the stream state ``stream`` (as
    :func:`granjam.discharge` runs it), with when each disk left, the sweeps until rest
    and whether its openings closed after ``stop_after`` disks out. With ``recirculate``
    (the state of a stream), each disk out comes back above the free surface at once
    (``refill="continuous"``)."""
    from .discharging import discharge_record

    arrays = _core.discharge(
        packing.positions,
        packing.supports,
        packing.scene.with_openings(placed).to_dict(),
        model.to_dict(),
        stream,
        [int(i) for i in np.unique(remove)],
        packing._core_radii,
        recirculate,
        stop_after,
    )
    info = arrays[7]
    record = discharge_record(packing, placed, arrays)
    return record, np.asarray(info["exit_sweeps"]), int(info["elapsed_sweeps"]), bool(info["stopped"])


def _settled(packing: Packing, positions: np.ndarray, supports: np.ndarray, radii, model: Model, rng: Rng) -> Packing:
    """The packing of ``positions`` and ``supports`` deposited in the closed box, every
    given support kept (``_core.settle``), from the stream ``rng`` where it stands."""
    scene = packing.scene
    pos, sup, _ = _core.settle(positions, supports, scene.closed().to_dict(), model.to_dict(), rng.state, radii)
    return Packing._trusted(pos, sup, scene, None if radii is None else np.array(radii, dtype=np.float64))


def _top(packing: Packing) -> float:
    """The highest point of the silo's contents: of a disk, an obstacle or a wall."""
    scene = packing.scene
    heights = [0.0]
    if len(packing):
        heights.append(float((packing.positions[:, 1] + packing.radii).max()))
    heights += [o.y + o.radius for o in scene.obstacles]
    heights += [max(w.a[1], w.b[1]) for w in scene.walls]
    return max(heights)


def _refilled(packing: Packing, radii_back: np.ndarray, model: Model, rng: Rng) -> Packing:
    """``packing`` with disks of radii ``radii_back`` put back: disk k at a height
    ``top + 0.5 + r_k + 2 r_max k`` (one above the other, so none overlaps; ``top`` the
    highest point of the contents) and at ``x = r_k + (W - 2 r_k) u_k``, ``u_k`` the
    k-th uniform of ``rng``; then the closed box deposited, the disks already in it
    keeping their supports (only the new ones, with none, move)."""
    m = len(radii_back)
    if m == 0:
        return packing
    width = packing.width
    top = _top(packing)
    r_max = float(radii_back.max())
    new = np.empty((m, 2))
    for k, r in enumerate(radii_back):
        new[k] = (r + (width - 2 * r) * rng.uniform(), top + 0.5 + r + 2 * r_max * k)
    positions = np.vstack([packing.positions, new])
    supports = np.vstack([packing.supports, np.full((m, 2), NONE, dtype=np.int64)])
    radii = (
        None
        if packing._core_radii is None and np.all(radii_back == 0.5)
        else np.concatenate([packing.radii, radii_back])
    )
    return _settled(packing, positions, supports, radii, model, rng)


def _blasted(
    packing: Packing, placed: tuple[Opening, ...], model: Model, rng: Rng, radius: float, strength: float
) -> tuple[Packing, int]:
    """The air jet, from below through each blocked opening: each disk whose centre is
    within ``radius`` of the opening's keystone (the lowest disk over it, which names its
    blocking arch; the keystone included) is lifted with probability ``strength`` (one
    uniform of ``rng`` per disk of the region, in increasing index, lifted when it is
    below ``strength``); the lifted disks, in an order shuffled by ``rng``, fall back into
    the jet's column: disk k is put at ``x = c + radius (2 u - 1)`` (``c`` the centre of
    the opening whose keystone it was nearest, clipped into the box) and at the refill's
    heights above the free surface (:func:`_refilled`). Every disk that rested on a
    lifted one loses its supports, and the closed box is deposited again (the disks set
    moving wake those they held). Returns the packing, its disks in the input's order,
    and how many were lifted."""
    pos, radii, width = packing.positions, packing.radii, packing.width
    keystones = _keystones(packing, placed)
    centres = [o.center for o in placed if _keystones(packing, (o,))]
    if not keystones:
        return packing, 0
    distance = np.linalg.norm(pos[:, None, :] - pos[keystones][None, :, :], axis=2)
    region = np.flatnonzero(distance.min(axis=1) <= radius)
    lifted = np.array([i for i in region if rng.uniform() < strength], dtype=np.int64)
    if not len(lifted):
        return packing, 0
    order = list(lifted)
    rng.shuffle(order)
    supports = packing.supports.copy()
    supports[np.isin(supports, lifted).any(axis=1)] = NONE
    supports[lifted] = NONE
    new = pos.copy()
    # The lifted disks are above every other disk, as the refill puts them: the highest
    # point of the rest, then one above the other.
    rest = np.setdiff1d(np.arange(len(pos)), lifted)
    top = _top(
        Packing._trusted(
            pos[rest],
            packing.supports[rest],
            packing.scene,
            packing._core_radii[rest] if packing._core_radii is not None else None,
        )
    )
    r_max = float(radii[lifted].max())
    for k, i in enumerate(order):
        r = radii[i]
        c = centres[int(np.argmin(distance[i]))]
        x = min(max(c + radius * (2.0 * rng.uniform() - 1.0), r), width - r)
        new[i] = (x, top + 0.5 + r + 2 * r_max * k)
    return _settled(packing, new, supports, packing._core_radii, model, rng), len(lifted)


def _keystones(packing: Packing, placed: tuple[Opening, ...]) -> list[int]:
    """Per opening with a disk over it, the lowest disk over it (ties to the lower index:
    the core's rule, ``lowest_over`` in ``rust/discharge.rs``), the disk its blocking arch
    is named by."""
    x, y = packing.positions[:, 0], packing.positions[:, 1]
    out = []
    for o in placed:
        lo, hi = o.interval
        over = np.flatnonzero((x >= lo) & (x <= hi))
        if len(over):
            out.append(int(over[np.lexsort((over, y[over]))[0]]))
    return out


def _unjam_disks(packing: Packing, placed: tuple[Opening, ...], remove: str) -> np.ndarray:
    """The disks (indices in ``packing``, a jammed silo, refilled or not) ``unjam="remove"``
    takes out: per blocked opening, the lowest disk over it (the disk its blocking arch is
    named by), or the lowest disk of the blocking arches, or the whole arches (each disk
    once, in the openings' order, as the core lists them). Found from the packing alone,
    so that a flow resumed from its last packing breaks the jam as it would have: the
    disks put back stand above the arch, which holds the gap under it empty."""
    keystones = _keystones(packing, placed)
    if remove == "over_opening":
        return np.unique(np.array(keystones, dtype=np.int64))
    from .arch_analysis import arches

    groups = [np.asarray(m, dtype=np.int64) for m in arches(packing)["members"]]
    union: list[int] = []
    for k in keystones:
        arch = next((g for g in groups if k in g), np.array([k], dtype=np.int64))
        union += [int(m) for m in arch if m not in union]
    arch = np.array(union, dtype=np.int64)
    if remove == "arch":
        return arch
    return arch[[int(np.argmin(packing.positions[arch, 1]))]]


def _verify(d: Discharge, placed: tuple[Opening, ...], stopped: bool = False) -> None:
    """Raise unless the discharge ended at rest in a valid packing with no disk resting
    on the base over an opening, and, where it jammed, with a blocking arch over every
    opening that holds the lowest disk over it; or, ``stopped`` (its openings closed),
    at rest in the closed box, neither jammed nor naming an arch."""
    d.packing.check_deposited()
    if stopped:
        if d.jammed or any(len(a) for a in d.blocking_arches):
            raise RuntimeError("a flow stopped by closing its openings is not jammed")
        return
    pos, sup = d.packing.positions, d.packing.supports
    for o, arch in zip(placed, d.blocking_arches):
        lo, hi = o.interval
        over = (pos[:, 0] >= lo) & (pos[:, 0] <= hi)
        if np.any(over & (sup[:, 0] == BASE)):
            raise RuntimeError(f"a disk rests on the base over the opening {o}: the flow did not run to its end")
        if over.any() != bool(len(arch)):
            raise RuntimeError(f"the blocking arch over {o} does not match the disks over it")
        if len(arch):
            lowest = np.flatnonzero(over)[np.argmin(pos[over, 1])]
            if pos[lowest, 1] != pos[arch, 1][np.isin(arch, np.flatnonzero(over))].min():
                raise RuntimeError(f"the blocking arch over {o} does not hold the lowest disk over it")
    if d.jammed != all(len(a) for a in d.blocking_arches):
        raise RuntimeError("jammed does not say that every opening is blocked")


@dataclass
class _Start:
    """Where the engine starts: avalanche ``index``, the silo ``packing`` with its disks'
    ``labels``, the radius of every label, the disks out so far, and whether the last
    avalanche jammed (so that the jam is broken first)."""

    index: int
    packing: Packing
    labels: np.ndarray
    radius_of: np.ndarray
    out_total: int = 0
    jammed: bool = False

    @classmethod
    def fresh(cls, packing: Packing) -> _Start:
        return cls(0, packing, np.arange(len(packing), dtype=np.int64), packing.radii.copy())


def _avalanches(
    start: _Start,
    placed: tuple[Opening, ...],
    model: Model,
    seed: int,
    *,
    unjam: str,
    refill: str,
    remove: str,
    stream_of: Callable[[int], int],
    blast: tuple[float, float],
    gamma: float,
    limit: int | None,
    disks: int | None,
    state: dict[str, Any],
    unjam_only: int | None = None,
) -> Iterator[_Step]:
    """The engine: yields each avalanche in turn; ``state`` holds, when it returns, the
    packing the next avalanche would start from (``"packing"``, ``"labels"``), why it
    stopped (``"stopped"``) and whether the last avalanche jammed (``"jammed"``)."""
    from .tapping import tap

    i, current, labels, radius_of = start.index, start.packing, start.labels, start.radius_of
    out_total, jammed = start.out_total, start.jammed
    state.update(packing=current, labels=labels, stopped="avalanches", jammed=jammed)
    if disks is not None and out_total >= disks:
        state["stopped"] = "disks"
        return
    if i and not jammed and refill == "none":
        state["stopped"] = "ran_out"
        return
    while limit is None or i < limit:
        to_remove = np.zeros(0, dtype=np.int64)
        if jammed:
            # Break the last avalanche's jam (its streams are avalanche i - 1's), at
            # every blocked opening or at the one ``unjam_only`` names.
            broken = placed if unjam_only is None else (placed[unjam_only],)
            if unjam == "remove":
                to_remove = _unjam_disks(current, broken, remove)
            elif unjam == "blast":
                current, _ = _blasted(current, broken, model, flow_stream(seed, _BLAST, i - 1), *blast)
                # The lifted disks keep their places in the packing: the labels hold.
            else:
                current = tap(current, gamma, model=model, seed=flow_stream(seed, _TAP, i - 1).state)
                # The tap clears every support and deposits the silo again: its disks
                # keep their order, so the labels hold.
            if unjam != "remove":
                current.check_deposited()
        continuous = refill == "continuous"
        # Each disk out comes back while the silo flows, from a stream of its own; the
        # openings close at the flow's last disk out.
        recirculation = (
            flow_stream(seed, _RECIRCULATE, i).state if continuous else None,
            disks - out_total if continuous and disks is not None else None,
        )
        d, exit_sweeps, sweeps, stopped = _discharge(current, placed, model, stream_of(i), to_remove, *recirculation)
        _verify(d, placed, stopped)
        removed_labels = labels[to_remove]
        # The disks taken out in the order the discharge took them (a replay takes them so).
        yield _Step(i, d, labels, removed_labels, exit_sweeps, sweeps, current, to_remove, stopped, recirculation)
        out_total += d.avalanche_size
        back = np.concatenate([removed_labels, labels[d.exited]])
        # Under "continuous" every disk is still in (d.kept is all of them, in order).
        labels, current = labels[d.kept], d.packing
        if refill == "recirculate":
            current = _refilled(current, radius_of[back], model, flow_stream(seed, _REFILL, i))
            labels = np.concatenate([labels, back])
        jammed = d.jammed
        state.update(packing=current, labels=labels, jammed=jammed)
        i += 1
        if disks is not None and out_total >= disks:
            state["stopped"] = "disks"
            return
        if not jammed and refill == "none":
            state["stopped"] = "ran_out"
            return
        # Refilled after a run-out, the outlet is open and nothing is to be broken.


def checked_flow_arguments(
    scene: Scene,
    opening: object = None,
    *,
    unjam: object = "remove",
    refill: object = "recirculate",
    avalanches: object = None,
    disks: object = None,
    model: object = None,
    seed: object = 0,
    remove: object = "over_opening",
    blast_radius: object = None,
    blast_strength: object = 1.0,
    gamma: object = 1.0,
    unjam_only: object = None,
) -> dict[str, Any]:
    """The arguments of :func:`flow` for a silo in ``scene``, checked (a TypeError or
    ValueError naming the argument) and in their final form: ``openings`` placed, the
    blast's radius defaulted, the model made. The command line checks its options with it
    before it makes the silo."""
    limit, disks = _limit(avalanches, "avalanches"), _limit(disks, "disks")
    checked: dict[str, Any] = {
        "unjam": _choice(unjam, "unjam", UNJAM_RULES),
        "refill": _choice(refill, "refill", REFILL_RULES),
        "remove": _choice(remove, "remove", REMOVE_CHOICES),
        "avalanches": limit,
        "disks": disks,
    }
    if limit is None and disks is None:
        raise ValueError("flow needs a stop: give avalanches= or disks= (or both)")
    if checked["refill"] == "continuous" and disks is None:
        raise ValueError(
            "refill='continuous' needs disks=: a silo refilled while it flows may never jam at a wide opening, "
            "and its flow stops (the openings close) once that many disks are out"
        )
    checked["model"] = as_model(model)
    checked["seed"] = as_seed(seed)
    placed = _openings_of(scene, opening)
    radius = BLAST_RADIUS if blast_radius is None else as_real(blast_radius, "blast_radius")
    if radius <= 0:
        raise ValueError(f"blast_radius must be > 0, got {radius}")
    strength = as_real(blast_strength, "blast_strength")
    if not 0 < strength <= 1:
        raise ValueError(f"blast_strength must be in (0, 1], got {strength}")
    gamma = as_real(gamma, "gamma")
    if gamma <= 0:
        raise ValueError(f"gamma must be > 0, got {gamma}")
    if unjam_only is not None:
        if isinstance(unjam_only, bool) or not isinstance(unjam_only, numbers.Integral):
            raise TypeError(f"unjam_only must be an int (an opening's index) or None, got {type(unjam_only).__name__}")
        if not 0 <= int(unjam_only) < len(placed):
            raise ValueError(
                f"unjam_only must be the index of one of the flow's {len(placed)} opening(s), got {unjam_only}"
            )
        if checked["unjam"] == "tap":
            raise ValueError("unjam_only needs unjam='remove' or 'blast': a tap shakes the whole silo")
        unjam_only = int(unjam_only)
    checked["unjam_only"] = unjam_only
    return checked | {"openings": placed, "blast_radius": radius, "blast_strength": strength, "gamma": gamma}


def flow(
    packing: Packing,
    opening: Opening | float | Sequence[Opening] | None = None,
    *,
    unjam: str = "remove",
    refill: str = "recirculate",
    avalanches: int | None = None,
    disks: int | None = None,
    model: Model | None = None,
    seed: int = 0,
    remove: str = "over_opening",
    blast_radius: float | None = None,
    blast_strength: float = 1.0,
    gamma: float = 1.0,
    unjam_only: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Flow:
    """A sequence of avalanches through an opening: let the silo flow until it jams, put
    the disks out back in (``refill``), break the jam (``unjam``) and flow on, until
    ``avalanches`` avalanches or ``disks`` disks out (the avalanche that reaches it
    ends first), or until a silo that is not refilled runs out.

    Avalanche ``i`` is the discharge of the silo as it stands, drawing the stream of
    packing index ``i`` through the openings (:func:`granjam.discharge_stream`), so the
    first avalanche is ``granjam.discharge(packing, opening=..., model=model,
    seed=seed)`` exactly. The refill and the unjam after avalanche ``i`` draw streams of
    their own (``docs/reference/model.md``, "Avalanche sequences"). Nothing runs in
    parallel: the same call gives the same flow bit for bit on any number of threads.

    Parameters
    ----------
    packing : Packing
        The deposited silo to start from (a fresh or tapped deposit).
    opening : Opening, float, list of Opening, or None
        The opening (a width: centred), several at once, or ``None``: the scene's.
    unjam : {"remove", "blast", "tap"}
        How a jam is broken: ``"remove"`` takes out disks of the blocking arch (which:
        ``remove``) as the flow resumes; ``"blast"``, the air jet, lifts the disks within
        ``blast_radius`` of the lowest disk over the opening (the blocking arch's
        keystone) out of the pile and lets them fall back at random into the jet's
        column, the disks they held falling into the hole they leave; ``"tap"`` taps the whole silo at ``gamma``
        (:func:`granjam.tap`). The last two deposit the closed box, then the outlet
        reopens.
    refill : {"recirculate", "continuous", "none"}
        ``"recirculate"``: after each avalanche, its disks out (and those the unjam
        took out before it) are dropped back above the free surface at random
        horizontal positions and deposited in the closed box, before the jam is broken:
        the silo holds N disks at every jam. ``"continuous"``: each disk out is put back
        above the free surface the moment it leaves, while the silo flows (N at every
        moment: steady flow at any opening); needs ``disks``, at which the openings
        close and the last avalanche ends ``"stopped"``. ``"none"``: a silo that
        empties.
    avalanches, disks : int, optional
        Stop after this many avalanches, or once this many disks are out (at least one
        of the two).
    model : Model, optional
        The rules (default ``Model()``); the flow runs at its discharge step.
    seed : int
        The seed of every stream of the flow.
    remove : {"over_opening", "lowest", "arch"}
        With ``unjam="remove"``: the lowest disk over the opening (default; per blocked
        opening), the blocking arch's lowest disk, or the whole arch.
    blast_radius : float, optional
        With ``unjam="blast"``: the region, disks whose centre is within this distance
        of the lowest disk over a blocked opening, in diameters (default
        :data:`BLAST_RADIUS`: the keystone, the disks touching it and the nearest
        beyond; the flow's ⟨s⟩ grows steeply with it, ``docs/notebook/sequences.md``).
    blast_strength : float
        With ``unjam="blast"``: the probability that the jet lifts each disk of the
        region, in (0, 1] (default 1: every one).
    gamma : float
        With ``unjam="tap"``: the tap's Γ (> 0).
    unjam_only : int, optional
        With several openings and ``unjam="remove"`` or ``"blast"``: break the jam at
        the opening of this index only (the others stay as the jam left them, and flow
        again only if the flow beside them frees them: the two-outlet experiments'
        question). Default: every blocked opening.
    progress : callable, optional
        Called as ``progress(avalanches_done, disks_out)`` after each avalanche (the
        CLI's bar).

    Returns
    -------
    Flow

    Raises
    ------
    TypeError, ValueError
        For a bad argument, named.
    KeyboardInterrupt
        On Ctrl-C, within a second (the core polls; so does the loop between avalanches).
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    a = checked_flow_arguments(
        packing.scene,
        opening,
        unjam=unjam,
        refill=refill,
        avalanches=avalanches,
        disks=disks,
        model=model,
        seed=seed,
        remove=remove,
        blast_radius=blast_radius,
        blast_strength=blast_strength,
        gamma=gamma,
        unjam_only=unjam_only,
    )
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable, got {type(progress).__name__}")
    packing.check_deposited()
    settings = _settings(a, len(packing))
    return _run(_Start.fresh(packing), packing.scene.with_openings(a["openings"]), a["model"], settings, progress, None)


def _settings(checked: dict[str, Any], n: int) -> dict[str, Any]:
    """A flow's ``settings`` from :func:`checked_flow_arguments`' answer, for a silo of
    ``n`` disks."""
    names = ("unjam", "refill", "avalanches", "disks", "seed", "remove", "blast_radius", "blast_strength", "gamma")
    extra = {} if checked.get("unjam_only") is None else {"unjam_only": checked["unjam_only"]}
    return {"openings": [o.to_dict() for o in checked["openings"]], **{k: checked[k] for k in names}, **extra, "n": n}


def flow_from(
    packing: Packing,
    labels: np.ndarray,
    avalanche: int,
    out_total: int,
    jammed: bool,
    opening: Opening | Sequence[Opening],
    *,
    n: int,
    avalanches: int,
    model: Model,
    seed: int,
    **rules: Any,
) -> Flow:
    """Avalanches ``avalanche..avalanches-1`` of the flow ``flow(start, opening,
    avalanches=avalanches, model=model, seed=seed, **rules)`` of a silo of ``n`` disks,
    from where it stood after avalanche ``avalanche - 1``: the silo ``packing`` (jammed,
    refilled, not yet unjammed) with its disks' ``labels``, ``out_total`` disks out so
    far, and whether that avalanche jammed. The engine needs nothing else (each step's
    streams are named by the seed and the avalanche's index), so the avalanches are
    those of the whole flow, bit for bit (:meth:`Flow.resume` from a checkpoint on
    disk). The :class:`Flow` holds only the new avalanches and exits (its ``transient``
    is of those alone)."""
    a = checked_flow_arguments(packing.scene, opening, avalanches=avalanches, model=model, seed=seed, **rules)
    avalanche = as_count(avalanche, "avalanche")
    labels = np.asarray(labels, dtype=np.int64)
    if labels.shape != (len(packing),) or (len(labels) and (labels.min() < 0 or labels.max() >= n)):
        raise ValueError(f"labels must be one label in [0, {n}) per disk of the packing")
    radius_of = np.full(n, np.nan)
    radius_of[labels] = packing.radii
    start = _Start(avalanche, packing, labels, radius_of, as_count(out_total, "out_total"), bool(jammed))
    scene = packing.scene.with_openings(a["openings"])
    return _run(start, scene, a["model"], _settings(a, n), None, None)


def _steps(
    start: _Start,
    scene: Scene,
    model: Model,
    settings: dict[str, Any],
    limit: int | None,
    disks: int | None,
    state: dict[str, Any],
) -> Iterator[_Step]:
    """The engine (:func:`_avalanches`) of a flow of the checked ``settings`` through the
    openings of ``scene``, from ``start``, to the stops ``limit`` and ``disks``: what
    :func:`flow` runs, and what a replay of one avalanche runs again
    (:func:`granjam.animation.replay_avalanche`)."""
    from .discharging import discharge_stream

    placed = scene.openings
    seed = settings["seed"]
    group: Opening | tuple[Opening, ...] = placed[0] if len(placed) == 1 else placed
    return _avalanches(
        start,
        placed,
        model,
        seed,
        unjam=settings["unjam"],
        refill=settings["refill"],
        remove=settings["remove"],
        stream_of=lambda i: discharge_stream(seed, i, group),
        blast=(settings["blast_radius"], settings["blast_strength"]),
        gamma=settings["gamma"],
        # Absent from the settings of flows made before it existed: every opening.
        unjam_only=settings.get("unjam_only"),
        limit=limit,
        disks=disks,
        state=state,
    )


def _run(
    start: _Start,
    scene: Scene,
    model: Model,
    settings: dict[str, Any],
    progress: Callable[[int, int], None] | None,
    previous: Flow | None,
) -> Flow:
    """Run the engine from ``start`` with the checked ``settings`` and make the
    :class:`Flow`, ``previous``'s avalanches first when it is resumed."""
    placed = scene.openings
    state: dict[str, Any] = {}
    rows: list[dict[str, Any]] = [] if previous is None else previous.avalanches.to_dict("records")
    exits: list[pd.DataFrame] = [] if previous is None else [previous.exits]
    delta = model.discharge_step
    continuous = settings["refill"] == "continuous"
    random_order = model.move_order == "random"
    done = start.out_total
    for step in _steps(start, scene, model, settings, settings["avalanches"], settings["disks"], state):
        d = step.discharge
        final_labels = step.start_labels[d.kept]
        members = final_labels[d.blocking_arch]
        reach = np.nan
        if len(d.blocking_arch):
            ends = d.blocking_arch[[0]], d.blocking_arch[[-1]]
            reach = float(arch_reach(np.array([d.blocking_span]), *ends, d.packing._core_radii)[0])
        sweeps = -1 if random_order else step.sweeps
        row: dict[str, Any] = {
            "avalanche": step.index,
            "s": d.avalanche_size,
            "sweeps": sweeps,
            "time": np.nan if random_order else sweeps * delta,
            "last_exit": int(step.exit_sweeps[-1]) if d.avalanche_size and not random_order else 0,
            # Under "continuous" the disks removed are back above the pile at once.
            "inside": len(step.start_labels) - (0 if continuous else len(step.removed_labels)),
            "removed": len(step.removed_labels),
            "ended": "stopped" if step.stopped else "jammed" if d.jammed else "ran_out",
            "k": len(d.blocking_arch),
            "span": d.blocking_span if len(d.blocking_arch) else np.nan,
            "reach": reach,
            "members": members,
            "opening": int(d.exit_openings[-1]) if d.avalanche_size else -1,
            "moves": d.moves,
        }
        if len(placed) > 1:
            for j, n in enumerate(d.avalanche_by_opening):
                row[f"s_{j}"] = int(n)
        rows.append(row)
        exits.append(
            pd.DataFrame(
                {
                    "avalanche": np.full(d.avalanche_size, step.index, dtype=np.int64),
                    "disk": step.start_labels[d.exited],
                    "sweep": np.full(d.avalanche_size, -1, dtype=np.int64)
                    if random_order
                    else step.exit_sweeps.astype(np.int64),
                    "opening": d.exit_openings.astype(np.int64),
                    "x": d.exit_positions[:, 0],
                }
            )
        )
        done += d.avalanche_size
        if progress is not None:
            progress(len(rows), done)
    table = pd.DataFrame(rows)
    transient = mser_truncation(table["s"]) if settings["refill"] in RECIRCULATING and len(table) else 0
    exits = [e for e in exits if len(e)]
    return Flow(
        avalanches=table,
        exits=pd.concat(exits, ignore_index=True) if exits else _no_exits(),
        packing=state["packing"],
        labels=state["labels"],
        model=model,
        scene=scene,
        settings=settings,
        stopped=state["stopped"],
        transient=transient,
    )


def _no_exits() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "avalanche": np.zeros(0, dtype=np.int64),
            "disk": np.zeros(0, dtype=np.int64),
            "sweep": np.zeros(0, dtype=np.int64),
            "opening": np.zeros(0, dtype=np.int64),
            "x": np.zeros(0),
        }
    )


def repeated(
    packing: Packing, placed: Opening, model: Model, seed: int, avalanches: int, break_with: str
) -> list[Discharge]:
    """:func:`granjam.discharge_repeated` as a flow: ``unjam="remove"`` (the whole arch
    or its lowest disk), no refill, avalanche ``i`` from the stream of seed ``seed + i``
    and packing index 0 (the streams it has always drawn)."""
    from .discharging import discharge_stream

    state: dict[str, Any] = {}
    steps = _avalanches(
        _Start.fresh(packing),
        (placed,),
        model,
        seed,
        unjam="remove",
        refill="none",
        remove=break_with,
        stream_of=lambda i: discharge_stream(seed + i, 0, placed),
        blast=(1.0, 1.0),
        gamma=1.0,
        limit=avalanches,
        disks=None,
        state=state,
    )
    return [step.discharge for step in steps]
