"""Tapping and steady-state ensembles of tapped packings."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import _core
from .blocking import block_sem
from ._checks import as_choice, as_kernel, as_count, as_delta, as_real, as_seed, as_width
from .deposition import DEFAULT_DELTA
from .packing import Packing

__all__ = ["Ensemble", "amplitude_of", "get_num_threads", "set_num_threads", "steady_state", "tap"]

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


def as_scale_from(scale_from: object) -> float:
    """A checked expansion origin, in [0, 0.5]."""
    s = as_real(scale_from, "scale_from")
    if not 0.0 <= s <= 0.5:
        raise ValueError(f"scale_from must be in [0, 0.5], got {s}")
    return s


def tap(
    packing: Packing,
    gamma: float | None = None,
    *,
    amplitude: float | None = None,
    mc_loops: int = 20,
    delta: float | str = DEFAULT_DELTA,
    seed: int = 0,
    scale_from: float = 0.0,
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
) -> Packing:
    """Tap a packing once and deposit it again.

    Every height is scaled by ``A = 1 + gamma**2`` (from ``y = scale_from``), then
    ``mc_loops`` Monte Carlo loops displace each disk in turn by a length uniform in
    ``(0, A - 1)`` in a uniform random direction, rejecting moves that overlap a disk, a
    wall or the base; then all supports are cleared and the disks deposited. See
    ``docs/model.md``.

    Parameters
    ----------
    packing : Packing
        The packing to tap (its supports are ignored).
    gamma : float
        Tap intensity ``sqrt(A - 1)``; or give ``amplitude`` instead.
    amplitude : float, optional
        The expansion factor ``A > 1``.
    mc_loops : int
        Monte Carlo loops (the paper: about 20).
    delta : float
        Deposition step.
    seed : int
        Seed of the random stream.
    scale_from : float
        Height the expansion is measured from, in [0, 0.5]: 0 is the paper's
        multiplication of ``y`` by ``A``; 0.5 keeps the bottom layer on the base.
    move_order, support_loss, kernel : str
        Deposition rule options and kernel (see :func:`granjam.deposit`).

    Returns
    -------
    Packing
        The deposited packing.
    """
    if not isinstance(packing, Packing):
        raise TypeError(f"packing must be a Packing, got {type(packing).__name__}")
    a = amplitude_of(gamma, amplitude)
    mc_loops = as_count(mc_loops, "mc_loops")
    pos, sup, _ = _core.tap(
        packing.positions, packing.width, a, mc_loops, as_delta(delta), as_scale_from(scale_from), as_seed(seed),
        as_choice(move_order, "move_order"), as_choice(support_loss, "support_loss"), as_kernel(kernel, move_order),
    )
    return Packing._trusted(pos, sup, packing.width)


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
        fraction), ``arches``, ``arches_per_particle``, ``mean_arch_size``, ``moves``.
    params : dict
        The parameters of the run.
    """

    packings: list[Packing]
    saved: pd.DataFrame
    series: pd.DataFrame
    params: dict = field(default_factory=dict)

    @property
    def gamma(self) -> float:
        """Tap intensity: as given, or ``sqrt(A - 1)`` when the amplitude was given."""
        return float(self.params.get("gamma", np.sqrt(self.params["amplitude"] - 1.0)))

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


def steady_state(
    gamma: float | None = None,
    n: int = 1500,
    width: float = 24.78,
    delta: float | str = DEFAULT_DELTA,
    equilibration_taps: int = 1000,
    production_taps: int = 5000,
    save_every: int = 10,
    replicas: int = 1,
    seed: int = 0,
    *,
    amplitude: float | None = None,
    mc_loops: int = 20,
    scale_from: float = 0.0,
    initial_packing: float = 0.35,
    margin: float = 2.0,
    threads: int | None = None,
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
) -> Ensemble:
    """Run independent tapping chains to their steady state and save packings.

    Each replica starts from its own random placement, is deposited, tapped
    ``equilibration_taps`` times, then ``production_taps`` times with every
    ``save_every``-th packing saved. Replicas run in parallel (``threads``, default
    :func:`get_num_threads`); replica ``r`` uses random stream ``r`` of ``seed``, so the
    results are identical whatever the number of threads. ``mc_loops`` and
    ``scale_from`` are as in :func:`tap`; ``move_order``, ``support_loss`` and ``kernel`` as in
    :func:`granjam.deposit`; ``initial_packing`` is the area fraction of the starting
    placement; ``margin`` that of the bulk window of φ.

    Returns
    -------
    Ensemble
    """
    a = amplitude_of(gamma, amplitude)
    n = as_count(n, "n")
    width = as_width(width)
    delta = as_delta(delta)
    equilibration_taps = as_count(equilibration_taps, "equilibration_taps")
    production_taps = as_count(production_taps, "production_taps", minimum=1)
    save_every = as_count(save_every, "save_every", minimum=1)
    if save_every > production_taps:
        raise ValueError(f"save_every ({save_every}) is larger than production_taps ({production_taps})")
    replicas = as_count(replicas, "replicas", minimum=1)
    mc_loops = as_count(mc_loops, "mc_loops")
    threads = _num_threads if threads is None else as_count(threads, "threads")
    margin = as_real(margin, "margin")
    params = dict(
        gamma=float(gamma) if gamma is not None else float(np.sqrt(a - 1.0)), amplitude=a, n=n, width=width, delta=delta, equilibration_taps=equilibration_taps,
        production_taps=production_taps, save_every=save_every, replicas=replicas, seed=as_seed(seed),
        mc_loops=mc_loops, scale_from=as_scale_from(scale_from),
        initial_packing=as_real(initial_packing, "initial_packing"), margin=margin,
        move_order=as_choice(move_order, "move_order"), support_loss=as_choice(support_loss, "support_loss"),
        kernel=as_kernel(kernel, move_order),
    )
    pos, sup, ids, series = _core.steady_state(
        n, width, a, mc_loops, delta, params["scale_from"], equilibration_taps, production_taps, save_every,
        params["initial_packing"], margin, replicas, params["seed"], threads, params["move_order"], params["support_loss"],
        params["kernel"],
    )
    packings = [Packing._trusted(pos[i], sup[i], width) for i in range(len(pos))]
    saved = pd.DataFrame({"replica": ids[:, 0], "tap": ids[:, 1]})
    s = pd.DataFrame(series, columns=["replica", "tap", "phi", "arches", "arch_disks", "moves"])
    for c in ["replica", "tap", "arches", "arch_disks", "moves"]:
        s[c] = s[c].astype(np.int64)
    s.insert(2, "phase", np.where(s["tap"] == 0, "initial", np.where(s["tap"] <= equilibration_taps, "equilibration", "production")))
    s["arches_per_particle"] = s["arches"] / n if n else np.nan
    s["mean_arch_size"] = s["arch_disks"] / s["arches"].where(s["arches"] > 0)
    s = s.drop(columns="arch_disks")
    return Ensemble(packings=packings, saved=saved, series=s, params=params)
