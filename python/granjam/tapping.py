"""Tapping and steady-state ensembles of tapped packings."""

from __future__ import annotations

import dataclasses
import os
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_count, as_real, as_seed, as_width
from .model import Model, as_model
from .packing import Packing
from .stats import block_sem

__all__ = [
    "Ensemble",
    "SteadyStateProtocol",
    "amplitude_of",
    "get_num_threads",
    "set_num_threads",
    "steady_state",
    "tap",
]

_num_threads: int = 0  # 0: rayon's default (one per core)


def set_num_threads(n: int | None) -> None:
    """Set how many threads ensemble runs use by default (``None`` or 0: one per core).

    Results do not depend on it: every replica has its own random stream.
    """
    global _num_threads
    _num_threads = 0 if n is None else as_count(n, "n", minimum=0)


def get_num_threads() -> int:
    """The number of threads ensemble runs use by default."""
    return _num_threads or (os.cpu_count() or 1)


def amplitude_of(gamma: float | None, amplitude: float | None) -> float:
    """The expansion factor ``A`` from ``gamma = sqrt(A - 1)`` or ``A`` itself (one of them)."""
    if (gamma is None) == (amplitude is None):
        raise ValueError("give exactly one of gamma and amplitude")
    if amplitude is not None:
        a = as_real(amplitude, "amplitude")
        if a <= 1.0:
            raise ValueError(f"amplitude A must be > 1, got {a}")
        return a
    g = as_real(gamma, "gamma")
    if g <= 0.0:
        raise ValueError(f"gamma must be > 0, got {g}")
    return 1.0 + g * g


def tap(
    packing: Packing,
    gamma: float | None = None,
    *,
    amplitude: float | None = None,
    model: Model | None = None,
    seed: int = 0,
) -> Packing:
    """Tap a packing once and deposit it again.

    Every height is scaled by ``A = 1 + gamma**2`` (from ``y = model.scale_from``), then
    ``model.mc_loops`` Monte Carlo loops displace each disk in turn (``model.mc_order``)
    by a random step (``model.mc_step``; the paper's is a length uniform in
    ``(0, A - 1)`` in a uniform direction), rejecting moves that overlap a disk, a wall
    or the base; then all supports are cleared and the disks deposited. See
    ``docs/model.md``.

    Parameters
    ----------
    packing : Packing
        The packing to tap (its supports are ignored).
    gamma : float
        Tap intensity ``sqrt(A - 1)``; or give ``amplitude`` instead.
    amplitude : float, optional
        The expansion factor ``A > 1``.
    model : Model, optional
        The rules of the tap and the deposition (default: ``Model()``).
    seed : int
        Seed of the random stream.

    Returns
    -------
    Packing
        The deposited packing.
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    a = amplitude_of(gamma, amplitude)
    pos, sup, _ = _core.tap(packing.positions, packing.width, a, as_model(model).to_dict(), as_seed(seed))
    return Packing._trusted(pos, sup, packing.width)


@dataclass(frozen=True)
class SteadyStateProtocol:
    """What a steady-state run did, besides its model: the scene and the tapping protocol.

    Attributes
    ----------
    gamma, amplitude : float
        Tap intensity and expansion factor ``A = 1 + gamma**2``.
    n : int
        Disks.
    width : float
        Box width.
    equilibration_taps, production_taps, save_every : int
        Taps before saving, taps of production, saving period.
    replicas : int
        Independent chains.
    seed : int
        Seed; replica ``r`` draws from stream ``r`` of it.
    initial_packing : float
        Area fraction of each chain's starting placement.
    margin : float
        Margin of the bulk window of φ.
    """

    gamma: float
    amplitude: float
    n: int
    width: float
    equilibration_taps: int
    production_taps: int
    save_every: int
    replicas: int
    seed: int
    initial_packing: float
    margin: float

    def to_dict(self) -> dict:
        """The fields as plain values."""
        return dataclasses.asdict(self)


@dataclass(eq=False)
class Ensemble:
    """Saved packings and per-tap series of steady-state tapping chains.

    Attributes
    ----------
    packings : list of Packing
        The saved packings, replica by replica, in tap order.
    saved : pandas.DataFrame
        ``replica`` and ``tap`` of each saved packing (same order as ``packings``).
    series : pandas.DataFrame
        One row per tap of every replica (tap 0 is the initial deposit): ``replica``,
        ``tap``, ``phase`` (initial, equilibration, production), ``phi`` (bulk packing
        fraction; NaN where the bulk window is empty, with a warning), ``arches``,
        ``arches_per_particle``, ``mean_arch_size``, ``moves``.
    model : Model
        The model the chains ran with.
    protocol : SteadyStateProtocol
        The scene and protocol of the run.
    """

    packings: list[Packing]
    saved: pd.DataFrame
    series: pd.DataFrame
    model: Model
    protocol: SteadyStateProtocol

    @property
    def gamma(self) -> float:
        """Tap intensity."""
        return self.protocol.gamma

    def __repr__(self) -> str:
        p = self.protocol
        return (
            f"Ensemble(gamma={p.gamma:g}, n={p.n}, width={p.width:g}, replicas={p.replicas}, "
            f"taps={p.equilibration_taps}+{p.production_taps}, packings={len(self.packings)}, model={self.model!r})"
        )

    def production(self) -> pd.DataFrame:
        """The series rows of the production taps."""
        return self.series[self.series["phase"] == "production"]

    def summary(self, block: int = 1) -> pd.Series:
        """Means and standard errors over the saved packings of the packing fraction,
        arches per particle and mean arch size.

        ``block=1`` treats the saved packings as independent; successive packings of a
        chain are correlated, so pass ``block=10`` (say) to take the errors from means
        of that many successive packings of each replica (:func:`granjam.block_sem`).
        """
        rows = self.series.merge(self.saved, on=["replica", "tap"])
        out = {"gamma": self.gamma, "packings": len(rows)}
        for col in ["phi", "arches_per_particle", "mean_arch_size"]:
            out[col] = rows[col].mean()
            out[col + "_sem"] = block_sem(rows, col, block)
        return pd.Series(out)


@dataclass
class Segments:
    """What :func:`run_segments` returns: the saved packings (as arrays), their
    ``(replica, tap)``, the per-tap series rows and each chain's final state
    ``(tap, positions, supports, rng_state)``."""

    saved_positions: np.ndarray
    saved_supports: np.ndarray
    saved_ids: np.ndarray
    series: np.ndarray
    states: list


def chain_params(protocol: SteadyStateProtocol) -> dict:
    """The protocol as the core's chain parameters."""
    return {k: v for k, v in protocol.to_dict().items() if k not in ("gamma", "seed", "replicas")}


def run_segments(
    model: Model,
    protocol: SteadyStateProtocol,
    starts: list,
    threads: int,
    progress: bool | None = None,
    until: int | None = None,
) -> Segments:
    """Advance the chains ``starts`` (``(replica, state or None)``) to tap ``until``
    (default: the protocol's last), in chunks of about a second when a progress bar is
    shown. Chunks continue each chain's random stream, so the result is the same bit
    for bit however the work is cut."""
    from .progress import Chunks, progress_bar, show_progress

    total = protocol.equilibration_taps + protocol.production_taps
    until = total if until is None else until
    chain = chain_params(protocol)
    taps = {0 if s is None else int(s[0]) for _, s in starts}
    if len(taps) > 1:
        raise ValueError(f"the chains of one call must stand at the same tap, got taps {sorted(taps)}")
    first = taps.pop() if taps else until
    show = show_progress(progress)
    parts = []
    states = list(starts)
    done_taps = first
    with progress_bar(until - done_taps, "tap", f"steady state Γ={protocol.gamma:g}", show) as bar:
        chunks = Chunks(until - done_taps) if show else None
        while True:
            step = until - done_taps if chunks is None else chunks.next()
            target = done_taps + step
            out = _core.chain_segments(model.to_dict(), chain, protocol.seed, states, target, threads)
            parts.append(out[:4])
            states = [(r, s) for (r, _), s in zip(states, out[4])]
            if chunks is not None:
                chunks.done(step)
            bar.update(target - done_taps)
            done_taps = target
            if done_taps >= until:
                break
    n = protocol.n
    pos = np.concatenate([p[0] for p in parts]) if parts else np.empty((0, n, 2))
    sup = np.concatenate([p[1] for p in parts]) if parts else np.empty((0, n, 2), dtype=np.int64)
    ids = np.concatenate([p[2] for p in parts]) if parts else np.empty((0, 2), dtype=np.int64)
    series = np.concatenate([p[3] for p in parts]) if parts else np.empty((0, 6))
    # Chunks come replica-interleaved; order everything replica by replica, in tap order.
    order = np.lexsort((ids[:, 1], ids[:, 0])) if len(ids) else np.arange(0)
    series = series[np.lexsort((series[:, 1], series[:, 0]))] if len(series) else series
    return Segments(pos[order], sup[order], ids[order], series, [s for _, s in states])


def steady_state(
    gamma: float | None = None,
    n: int = 1500,
    width: float = 24.78,
    equilibration_taps: int = 1000,
    production_taps: int = 5000,
    save_every: int = 10,
    replicas: int = 1,
    seed: int = 0,
    *,
    amplitude: float | None = None,
    model: Model | None = None,
    initial_packing: float = 0.35,
    margin: float = 2.0,
    threads: int | None = None,
    progress: bool | None = None,
) -> Ensemble:
    """Run independent tapping chains to their steady state and save packings.

    Each replica starts from its own random placement, is deposited, tapped
    ``equilibration_taps`` times, then ``production_taps`` times with every
    ``save_every``-th packing saved. Replicas run in parallel; replica ``r`` uses random
    stream ``r`` of ``seed``, so the results are identical whatever the number of
    threads.

    Parameters
    ----------
    gamma : float
        Tap intensity ``sqrt(A - 1)`` (> 0); or give ``amplitude``.
    n : int
        Disks (the paper: 1500).
    width : float
        Box width in diameters (the paper: 24.78).
    equilibration_taps : int
        Taps before saving starts (the paper: 1000).
    production_taps : int
        Taps of production (>= 1; the paper: 5000).
    save_every : int
        Save every this many production taps (the paper: 10).
    replicas : int
        Independent chains, run in parallel.
    seed : int
        Seed of the random streams.
    amplitude : float, optional
        The expansion factor ``A > 1`` instead of ``gamma``.
    model : Model, optional
        The rules of the taps and depositions (default: ``Model()``).
    initial_packing : float
        Area fraction of each chain's starting placement, in (0, 0.5].
    margin : float
        Margin of the bulk window of φ (:func:`granjam.bulk_window`), in diameters.
    threads : int, optional
        Threads (default :func:`get_num_threads`; 0: one per core).
    progress : bool, optional
        Show a progress bar (taps done, rate, time left); default: when stderr is a
        terminal. The chains then run in chunks of about a second each, which changes
        nothing in the results.

    Returns
    -------
    Ensemble
    """
    a = amplitude_of(gamma, amplitude)
    model = as_model(model)
    production_taps = as_count(production_taps, "production_taps", minimum=1)
    save_every = as_count(save_every, "save_every", minimum=1)
    if save_every > production_taps:
        raise ValueError(f"save_every ({save_every}) is larger than production_taps ({production_taps})")
    protocol = SteadyStateProtocol(
        gamma=float(gamma) if gamma is not None else float(np.sqrt(a - 1.0)),
        amplitude=a,
        n=as_count(n, "n"),
        width=as_width(width),
        equilibration_taps=as_count(equilibration_taps, "equilibration_taps"),
        production_taps=production_taps,
        save_every=save_every,
        replicas=as_count(replicas, "replicas", minimum=1),
        seed=as_seed(seed),
        initial_packing=as_real(initial_packing, "initial_packing"),
        margin=as_real(margin, "margin"),
    )
    threads = _num_threads if threads is None else as_count(threads, "threads")
    segments = run_segments(model, protocol, [(r, None) for r in range(protocol.replicas)], threads, progress)
    pos, sup, ids, series = segments.saved_positions, segments.saved_supports, segments.saved_ids, segments.series
    packings = [Packing._trusted(pos[i], sup[i], protocol.width) for i in range(len(pos))]
    saved = pd.DataFrame({"replica": ids[:, 0], "tap": ids[:, 1]})
    s = pd.DataFrame(series, columns=["replica", "tap", "phi", "arches", "arch_disks", "moves"])
    for c in ["replica", "tap", "arches", "arch_disks", "moves"]:
        s[c] = s[c].astype(np.int64)
    eq = protocol.equilibration_taps
    s.insert(2, "phase", np.where(s["tap"] == 0, "initial", np.where(s["tap"] <= eq, "equilibration", "production")))
    s["arches_per_particle"] = s["arches"] / protocol.n if protocol.n else np.nan
    s["mean_arch_size"] = s["arch_disks"] / s["arches"].where(s["arches"] > 0)
    s = s.drop(columns="arch_disks")
    missing = int(s["phi"].isna().sum())
    if missing:
        warnings.warn(
            f"phi could not be measured in {missing} of {len(s)} packings: the bulk window (margin {protocol.margin} "
            f"from the walls, the base and the free surface) is empty in a box {protocol.width} wide holding "
            f"{protocol.n} disks; phi is NaN there (pass a smaller margin or a larger scene)",
            RuntimeWarning,
            stacklevel=2,
        )
    return Ensemble(packings=packings, saved=saved, series=s, model=model, protocol=protocol)
