"""Jamming ensembles: one discharge per steady-state packing per opening, in parallel."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_choice, as_kernel, as_count, as_delta, as_real, as_seed
from .deposition import DEFAULT_DELTA
from .packing import Packing
from .tapping import Ensemble, steady_state
from . import tapping

__all__ = ["PAPER_APERTURES", "discharges", "jamming", "mean_avalanche"]

PAPER_APERTURES = (2.0, 2.25, 2.5, 2.75)
"""The openings of the paper's Table 1."""


def discharges(
    packings: Sequence[Packing],
    apertures: Iterable[float] = PAPER_APERTURES,
    center: float | None = None,
    delta: float | str = DEFAULT_DELTA,
    seed: int = 0,
    *,
    threads: int | None = None,
    move_order: str = "sweeps",
    support_loss: str = "keep",
    kernel: str | None = None,
) -> pd.DataFrame:
    """One discharge of every packing through every opening (the paper's fresh-deposit
    protocol), run in parallel. Discharge ``k = packing * len(apertures) + aperture``
    uses random stream ``k`` of ``seed``, so results do not depend on the threads.
    ``move_order``, ``support_loss`` and ``kernel`` are as in :func:`granjam.deposit`.

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``packing`` (index in ``packings``), ``D``, ``s``
        (avalanche size), ``jammed``, ``k`` and ``span`` of the blocking arch (0 and NaN
        when not jammed), ``moves``.
    """
    packings = list(packings)
    if not packings:
        raise ValueError("discharges needs at least one packing")
    for p in packings:
        if not isinstance(p, Packing):
            raise TypeError(f"packings must be Packing objects, got {type(p).__name__}")
    width, n = packings[0].width, len(packings[0])
    if any(p.width != width or len(p) != n for p in packings):
        raise ValueError("all packings must have the same width and number of disks")
    apertures = [as_real(d, "aperture") for d in apertures]
    if not apertures or min(apertures) <= 0:
        raise ValueError(f"apertures must be > 0, got {apertures}")
    c = width / 2 if center is None else as_real(center, "center")
    if not 0 <= c <= width:
        raise ValueError(f"the opening's center must lie on the base [0, {width}], got {c}")
    threads = tapping._num_threads if threads is None else as_count(threads, "threads")
    pos = np.stack([p.positions for p in packings])
    sup = np.stack([p.supports for p in packings])
    s, jammed, k, span, moves = _core.discharge_batch(
        pos, sup, width, apertures, c, as_delta(delta), as_seed(seed), threads,
        as_choice(move_order, "move_order"), as_choice(support_loss, "support_loss"), as_kernel(kernel, move_order),
    )
    P, A = s.shape
    return pd.DataFrame(
        {
            "packing": np.repeat(np.arange(P), A),
            "D": np.tile(apertures, P),
            "s": s.ravel(),
            "jammed": jammed.ravel().astype(bool),
            "k": k.ravel(),
            "span": np.where(jammed.ravel() > 0, span.ravel(), np.nan),
            "moves": moves.ravel(),
        }
    )


def jamming(
    gamma: float | None = None,
    apertures: Iterable[float] = PAPER_APERTURES,
    n: int = 1500,
    width: float = 24.78,
    delta: float | str = DEFAULT_DELTA,
    equilibration_taps: int = 1000,
    production_taps: int = 5000,
    save_every: int = 10,
    replicas: int = 1,
    seed: int = 0,
    *,
    ensemble: Ensemble | None = None,
    center: float | None = None,
    threads: int | None = None,
    discharge_delta: float | str | None = None,
    **tap_options,
) -> pd.DataFrame:
    """Steady-state packings at tap intensity ``gamma`` and one discharge per packing per
    opening (the paper's protocol). ``tap_options`` go to :func:`granjam.steady_state`
    (``mc_loops``, ``scale_from``, ``move_order``, ``support_loss``, ``kernel``, ...). Pass an
    existing ``ensemble`` to discharge its packings instead of running a new one.
    ``discharge_delta`` is the step of the discharges (default: the ensemble's δ); a
    coarser one makes a study much cheaper, since a discharge costs about 1/δ and a fast
    tap much less (``docs/performance.md``, "The speed/accuracy trade").

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``gamma``, ``D``, ``packing``, ``replica``, ``tap``,
        ``seed``, ``s``, ``jammed``, ``k``, ``span``, ``moves``, ``discharge_delta``.
    """
    if ensemble is None:
        ensemble = steady_state(
            gamma, n, width, delta, equilibration_taps, production_taps, save_every, replicas, seed,
            threads=threads, **tap_options,
        )
    rules = {k: v for k, v in ensemble.params.items() if k in ("move_order", "support_loss", "kernel")}
    step = ensemble.params["delta"] if discharge_delta is None else as_delta(discharge_delta)
    table = discharges(ensemble.packings, apertures, center, step, seed, threads=threads, **rules)
    table = table.join(ensemble.saved, on="packing")
    table.insert(0, "gamma", ensemble.gamma)
    table.insert(len(table.columns) - 1, "seed", seed)
    table["discharge_delta"] = step
    return table


def mean_avalanche(table: pd.DataFrame, by: Sequence[str] = ("gamma", "D")) -> pd.DataFrame:
    """⟨s⟩ with its standard error, the number of discharges and the fraction that
    jammed, grouped by ``by``."""
    g = table.groupby(list(by))
    out = g["s"].agg(["mean", "sem", "count"]).rename(columns={"mean": "s_mean", "sem": "s_sem", "count": "discharges"})
    out["jam_fraction"] = g["jammed"].mean()
    return out.reset_index()
