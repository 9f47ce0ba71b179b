"""Arches (chains of mutually stable disks) and their statistics as DataFrames."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_real
from .packing import Packing
from .records import arch_frame, arch_reach

__all__ = [
    "ArchStatistics",
    "arch_frame",
    "arch_statistics",
    "arches",
    "p_arch",
    "structure_reaches",
    "structure_spans",
]


def _check(packing: object) -> Packing:
    if not isinstance(packing, Packing):
        raise TypeError(f"expected a Packing, got {type(packing).__name__}")
    return packing


def _raw(packing: Packing):
    return _core.find_arches(packing.positions, packing.supports, packing.scene.to_dict(), packing._core_radii)


def arches(packing: Packing) -> pd.DataFrame:
    """The arches of a packing, one row each.

    Disks A and B are mutually stable when A is the left supporting particle of B and B
    the right supporting particle of A (or the other way round); arches are the chains
    of mutually stable disks (two or more).

    Returns
    -------
    pandas.DataFrame
        Columns ``k`` (number of disks), ``span`` (horizontal distance between the
        centres of the end disks), ``members`` (disk indices, left to right, as a
        numpy array), ``left`` and ``right`` (the end disks), and ``reach``, the widest
        opening the arch can bridge: its span plus the radii of its end disks (span + 1
        among equal disks; ``docs/reference/model.md``, "Arches").
    """
    packing = _check(packing)
    return arch_frame(*_raw(packing), packing._core_radii)


def structure_spans(packing: Packing) -> np.ndarray:
    """Spans of all structures of a packing: its arches and, with span 0, every disk
    that belongs to no arch."""
    members, offsets, spans = _raw(_check(packing))
    singles = len(packing) - len(members)
    return np.concatenate([spans, np.zeros(singles)])


def structure_reaches(packing: Packing) -> np.ndarray:
    """The reach of every structure of a packing (the widest opening it can bridge): each
    arch's span plus its end disks' radii, and the diameter of every disk that belongs to
    no arch."""
    packing = _check(packing)
    members, offsets, spans = _raw(packing)
    radii = packing.radii
    left, right = members[offsets[:-1]], members[offsets[1:] - 1]
    alone = np.ones(len(packing), dtype=bool)
    alone[members] = False
    return np.concatenate([arch_reach(spans, left, right, radii), 2.0 * radii[alone]])


def p_arch(packings: Packing | Iterable[Packing], aperture: float) -> float:
    """Probability that a structure can block an opening of width ``aperture``.

    Among the structures of a packing (arches, and single disks with span 0) it is the
    fraction with span ``>= aperture - 1`` (an arch of span x can block an opening
    x + 1 wide; single disks only openings ``<= 1``), averaged over the packings. Among
    disks of several sizes it is the fraction whose reach (:func:`structure_reaches`:
    span plus the end disks' radii, a lone disk's diameter) is ``>= aperture``.
    """
    d = as_real(aperture, "aperture")
    if d <= 0:
        raise ValueError(f"aperture must be > 0, got {d}")
    if isinstance(packings, Packing):
        packings = [packings]
    # Equal disks keep the paper's comparison, span >= D - 1, bit for bit.
    fractions = [
        np.mean(structure_spans(p) >= d - 1.0 if p._core_radii is None else structure_reaches(p) >= d)
        for p in packings
        if len(p)
    ]
    if not fractions:
        raise ValueError("p_arch needs at least one non-empty packing")
    return float(np.mean(fractions))


@dataclass(eq=False)
class ArchStatistics:
    """Arch statistics of a set of packings.

    Attributes
    ----------
    arches : pandas.DataFrame
        Every arch: ``packing`` (index in the input), ``k``, ``span``.
    per_packing : pandas.DataFrame
        ``packing``, ``n`` (disks), ``arches``, ``arches_per_particle``, ``mean_arch_size``.
    summary : pandas.Series
        Means and standard errors over packings of arches per particle and mean arch
        size (``*_sem``), and the number of packings.
    size_distribution : pandas.DataFrame
        n(k): ``k``, ``count``, ``n_k`` (fraction of all arches with k disks).
    span_distribution : pandas.DataFrame
        n_k(x): ``k``, ``x_lo``, ``x_hi``, ``x``, ``density`` (a probability density in
        x for each k, integrating to 1 over the bins of that k), ``count``.
    """

    arches: pd.DataFrame
    per_packing: pd.DataFrame
    summary: pd.Series
    size_distribution: pd.DataFrame
    span_distribution: pd.DataFrame


def span_density(arch_table: pd.DataFrame, bin_width: float = 0.1, max_k: int | None = None) -> pd.DataFrame:
    """n_k(x) of a table with columns ``k`` and ``span``: a normalised histogram per k."""
    rows = []
    for k, group in arch_table.groupby("k"):
        if max_k is not None and k > max_k:
            continue
        top = max(float(group["span"].max()), bin_width)
        edges = np.arange(0.0, top + 2 * bin_width, bin_width)
        counts, edges = np.histogram(group["span"], bins=edges)
        density = counts / (counts.sum() * bin_width)
        rows.append(
            pd.DataFrame(
                {
                    "k": k,
                    "x_lo": edges[:-1],
                    "x_hi": edges[1:],
                    "x": 0.5 * (edges[:-1] + edges[1:]),
                    "density": density,
                    "count": counts,
                }
            )
        )
    if not rows:
        return pd.DataFrame(columns=["k", "x_lo", "x_hi", "x", "density", "count"])
    return pd.concat(rows, ignore_index=True)


def size_distribution(ks: pd.Series) -> pd.DataFrame:
    """n(k) of a series of arch sizes: the fraction of arches with k disks."""
    counts = ks.value_counts().sort_index()
    return pd.DataFrame(
        {"k": counts.index.astype(np.int64), "count": counts.values, "n_k": counts.values / max(counts.sum(), 1)}
    )


def arch_statistics(packings: Packing | Iterable[Packing], span_bin: float = 0.1) -> ArchStatistics:
    """Arches per particle, mean arch size, n(k) and n_k(x) of a set of packings."""
    if isinstance(packings, Packing):
        packings = [packings]
    tables, per = [], []
    for i, p in enumerate(packings):
        t = arches(p)[["k", "span"]]
        t.insert(0, "packing", i)
        tables.append(t)
        per.append(
            {
                "packing": i,
                "n": len(p),
                "arches": len(t),
                "arches_per_particle": len(t) / len(p) if len(p) else np.nan,
                "mean_arch_size": t["k"].mean() if len(t) else np.nan,
            }
        )
    if not per:
        raise ValueError("arch_statistics needs at least one packing")
    table = pd.concat(tables, ignore_index=True)
    per_packing = pd.DataFrame(per)
    summary = {"packings": len(per_packing)}
    for col in ["arches_per_particle", "mean_arch_size"]:
        v = per_packing[col].dropna()
        summary[col] = v.mean()
        summary[col + "_sem"] = v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else np.nan
    summary["mean_arch_size_over_arches"] = table["k"].mean() if len(table) else np.nan
    return ArchStatistics(
        arches=table,
        per_packing=per_packing,
        summary=pd.Series(summary),
        size_distribution=size_distribution(table["k"]),
        span_distribution=span_density(table, span_bin),
    )
