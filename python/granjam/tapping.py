"""Tapping, and steady-state ensembles of tapped packings.

A steady-state run is three values and a tap intensity: the :class:`granjam.Scene`
(the box), the :class:`granjam.Protocol` (disks, taps, saves, replicas, seed) and the
:class:`granjam.Model` (the rules). :func:`run_segments` is the one path by which
chains run, here and in a study's units (:mod:`granjam.study.units`), and
:meth:`Segments.series_table` the one shape of the per-tap table.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from . import _core
from ._checks import amplitude_of, as_seed, gamma_of
from .model import Model, as_model
from .packing import Packing
from .protocol import Protocol, protocol_with
from .scene import Scene, as_scene
from .sizes import Bidisperse
from .stats import block_sem
from .threads import get_num_threads, set_num_threads, threads_for

__all__ = [
    "Ensemble",
    "Segments",
    "amplitude_of",
    "gamma_of",
    "get_num_threads",
    "run_segments",
    "set_num_threads",
    "steady_state",
    "tap",
]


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
    ``docs/reference/model.md``.

    Parameters
    ----------
    packing : Packing
        The packing to tap (its supports are ignored); the tap keeps its scene.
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
    scene = packing.scene
    radii = packing._core_radii
    model_d, seed = as_model(model).to_dict(), as_seed(seed)
    pos, sup, _ = _core.tap(packing.positions, scene.to_dict(), a, model_d, seed, radii)
    return Packing._trusted(pos, sup, scene, None if radii is None else radii.copy())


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
        One row per tap of every replica (tap 0 is the initial deposit), the columns of
        a study's series table (:meth:`Segments.series_table`): ``gamma``, ``replica``,
        ``tap``, ``phase`` (initial, equilibration, production), ``phi`` (bulk packing
        fraction; NaN where the bulk window is empty, with a warning), ``arches``,
        ``arches_per_particle``, ``mean_arch_size``, ``moves``.
    gamma, amplitude : float
        Tap intensity and expansion factor ``A = 1 + gamma**2``.
    model : Model
        The rules the chains ran with.
    scene : Scene
        The box.
    protocol : Protocol
        The taps, saves, replicas and seed.
    """

    packings: list[Packing]
    saved: pd.DataFrame
    series: pd.DataFrame
    gamma: float
    amplitude: float
    model: Model
    scene: Scene
    protocol: Protocol

    def __repr__(self) -> str:
        p = self.protocol
        return (
            f"Ensemble(gamma={self.gamma:g}, n={p.n}, width={self.scene.width:g}, replicas={p.replicas}, "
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
        out: dict[str, Any] = {"gamma": self.gamma, "packings": len(rows)}
        for col in ["phi", "arches_per_particle", "mean_arch_size"]:
            out[col] = rows[col].mean()
            out[col + "_sem"] = block_sem(rows, col, block)
        return pd.Series(out)


@dataclass
class Segments:
    """What :func:`run_segments` returns: the saved packings (as arrays), their
    ``(replica, tap)``, the per-tap series rows and each chain's final state
    ``(tap, positions, supports, rng_state)``, replica by replica in tap order; ``radii``
    are the chains' disks' radii (``None``: equal disks of diameter 1)."""

    saved_positions: np.ndarray
    saved_supports: np.ndarray
    saved_ids: np.ndarray
    series: np.ndarray
    states: list
    radii: np.ndarray | None = None

    def series_table(self, gamma: float, protocol: Protocol) -> pd.DataFrame:
        """The per-tap table of these chains: one row per tap, the columns of a study's
        series table (``gamma``, ``replica``, ``tap``, ``phase``, ``phi``, ``arches``,
        ``arches_per_particle``, ``mean_arch_size``, ``moves``)."""
        raw = pd.DataFrame(self.series, columns=["replica", "tap", "phi", "arches", "arch_disks", "moves"])
        ints = {c: raw[c].astype(np.int64) for c in ["replica", "tap", "arches", "arch_disks", "moves"]}
        taps = ints["tap"].to_numpy()
        eq = protocol.equilibration_taps
        arches = ints["arches"]
        return pd.DataFrame(
            {
                "gamma": np.full(len(raw), float(gamma)),
                "replica": ints["replica"],
                "tap": ints["tap"],
                "phase": np.where(taps == 0, "initial", np.where(taps <= eq, "equilibration", "production")),
                "phi": raw["phi"],
                "arches": arches,
                "arches_per_particle": arches / protocol.n if protocol.n else np.nan,
                "mean_arch_size": ints["arch_disks"] / arches.where(arches > 0),
                "moves": ints["moves"],
            }
        )

    def packings(self, scene: Scene) -> list[Packing]:
        """The saved packings, in the order of :attr:`saved_ids`."""
        pos, sup, r = self.saved_positions, self.saved_supports, self.radii
        return [Packing._trusted(pos[i], sup[i], scene, None if r is None else r.copy()) for i in range(len(pos))]


def run_segments(
    model: Model,
    scene: Scene,
    protocol: Protocol,
    gamma: float,
    starts: list,
    threads: int,
    progress: bool | None = None,
    until: int | None = None,
    radii: np.ndarray | None = None,
) -> Segments:
    """Advance the chains ``starts`` (``(replica, state or None)``; ``None`` starts the
    replica's stream of ``protocol.seed`` afresh) at tap intensity ``gamma`` to tap
    ``until`` (default: the protocol's last), in chunks of about a second when a
    progress bar is shown. Chunks continue each chain's random stream, so the result is
    the same bit for bit however the work is cut. ``radii`` (one per disk) are the
    chains' disks' radii, kept through every tap (``None``: equal disks of diameter 1)."""
    from .progress import Chunks, progress_bar, show_progress

    amplitude = amplitude_of(gamma, None)
    until = protocol.total_taps if until is None else until
    taps = {0 if s is None else int(s[0]) for _, s in starts}
    if len(taps) > 1:
        raise ValueError(f"the chains of one call must stand at the same tap, got taps {sorted(taps)}")
    first = taps.pop() if taps else until
    show = show_progress(progress)
    model_d, scene_d, protocol_d = model.to_dict(), scene.to_dict(), protocol.core_dict()
    parts = []
    states = list(starts)
    done_taps = first
    with progress_bar(until - done_taps, "tap", f"steady state Γ={gamma:g}", show) as bar:
        chunks = Chunks(until - done_taps) if show else None
        while True:
            step = until - done_taps if chunks is None else chunks.next()
            target = done_taps + step
            out = _core.chain_segments(model_d, scene_d, protocol_d, amplitude, states, target, threads, radii)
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
    return Segments(pos[order], sup[order], ids[order], series, [s for _, s in states], radii)


def steady_state(
    gamma: float | None = None,
    protocol: Protocol | None = None,
    scene: Scene | float | None = None,
    model: Model | None = None,
    *,
    amplitude: float | None = None,
    threads: int | None = None,
    progress: bool | None = None,
    width: float | None = None,
    sizes: Bidisperse | object = None,
    **protocol_fields: Any,
) -> Ensemble:
    """Run independent tapping chains to their steady state and save packings.

    Each replica starts from its own random placement, is deposited, tapped
    ``protocol.equilibration_taps`` times, then ``protocol.production_taps`` times with
    every ``protocol.save_every``-th packing saved. Replicas run in parallel; replica
    ``r`` uses random stream ``r`` of ``protocol.seed``, so the results are identical
    whatever the number of threads.

    Parameters
    ----------
    gamma : float
        Tap intensity ``sqrt(A - 1)`` (> 0); or give ``amplitude``.
    protocol : Protocol, optional
        Disks, taps, saves, replicas and seed (default: the paper's, ``Protocol()``).
    scene : Scene or float, optional
        The box (default: the paper's, ``Scene()``); a bare width is its box.
    model : Model, optional
        The rules of the taps and depositions (default: ``Model()``).
    amplitude : float, optional
        The expansion factor ``A > 1`` instead of ``gamma``.
    threads : int, optional
        Threads (default :func:`granjam.get_num_threads`; 0: one per core).
    progress : bool, optional
        Show a progress bar (taps done, rate, time left); default: when stderr is a
        terminal. The chains then run in chunks of about a second each, which changes
        nothing in the results.
    width : float, optional
        Shorthand for ``scene=Scene(width)``.
    sizes : Bidisperse or array_like, optional
        Shorthand for ``protocol.sizes`` (:class:`granjam.Protocol`): the disks'
        diameters, as :func:`granjam.random_initial` takes them, a
        :class:`granjam.Bidisperse` mixture or ``protocol.n`` diameters (default: the
        protocol's, equal disks of diameter 1 unless it sets them). Every replica starts from a placement of these disks
        (largest first) and every tap keeps each disk's radius; the saved packings carry
        their radii and φ counts the exact areas π r_i². Both kernels serve them.
    **protocol_fields
        Shorthand for fields of the protocol (``n=60, production_taps=100, seed=3``):
        they replace those of ``protocol``.

    Returns
    -------
    Ensemble
    """
    g = gamma_of(gamma, amplitude)
    a = amplitude_of(gamma, amplitude)
    if width is not None:
        if scene is not None:
            raise ValueError("give the box as scene= or as width=, not both")
        scene = width
    scene = as_scene(scene)
    protocol = protocol_with(protocol, protocol_fields)
    model = as_model(model)
    if sizes is not None:
        # The shorthand for the protocol's own field: the ensemble records what it ran.
        protocol = protocol.replace(sizes=sizes)
    radii = protocol.radii
    starts: list = [(r, None) for r in range(protocol.replicas)]
    segments = run_segments(model, scene, protocol, g, starts, threads_for(threads), progress, radii=radii)
    series = segments.series_table(g, protocol)
    missing = int(series["phi"].isna().sum())
    if missing:
        warnings.warn(
            f"phi could not be measured in {missing} of {len(series)} packings: the bulk window (margin "
            f"{protocol.margin} from the walls, the base and the free surface) is empty in a box {scene.width} wide "
            f"holding {protocol.n} disks; phi is NaN there (pass a smaller margin or a larger scene)",
            RuntimeWarning,
            stacklevel=2,
        )
    ids = segments.saved_ids
    return Ensemble(
        packings=segments.packings(scene),
        saved=pd.DataFrame({"replica": ids[:, 0], "tap": ids[:, 1]}),
        series=series,
        gamma=g,
        amplitude=a,
        model=model,
        scene=scene,
        protocol=protocol,
    )
