"""The report's tables, computed from a study: φ and the arches per Γ, ⟨s⟩ per Γ and D,
P_arch(D), the drift of φ in production, and Table 1 side by side with the paper."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import paper
from ..arch_analysis import p_arch
from ..jamming import mean_avalanche
from ..stats import block_sem
from .verdict import compare_table1

__all__ = ["equilibration_drift", "phi_table", "report_block", "side_by_side", "study_tables"]


def report_block(packings_per_replica: int) -> int:
    """The block of the standard errors the report quotes: ten blocks of successive
    saved packings per replica (one packing per block below ten packings)."""
    return max(1, packings_per_replica // 10)


def phi_table(series: pd.DataFrame, packings: pd.DataFrame, block: int) -> pd.DataFrame:
    """φ, arches per particle and mean arch size per Γ: means over every production tap,
    block errors over the saved packings (:func:`granjam.block_sem`)."""
    rows = []
    for g, prod in series[series["phase"] == "production"].groupby("gamma"):
        kept = packings[packings["gamma"] == g]
        if not len(kept):
            continue
        row = dict(gamma=g, packings=len(kept), block=block)
        for name in ("phi", "arches_per_particle", "mean_arch_size"):
            row[name] = prod[name].mean()
            row[f"{name}_sem"] = block_sem(kept, name, block)
        rows.append(row)
    columns = ["gamma", "packings", "block", "phi", "phi_sem", "arches_per_particle", "arches_per_particle_sem",
               "mean_arch_size", "mean_arch_size_sem"]  # fmt: skip
    return pd.DataFrame(rows, columns=columns)


def equilibration_drift(series: pd.DataFrame, blocks: int = 10) -> pd.DataFrame:
    """Whether φ still drifts in production, per Γ: the production taps of each chain
    are cut into ``blocks`` runs; ``drift`` is the mean φ of the later half of the runs
    minus that of the earlier half (pooled over the chains), ``drift_sem`` its error from
    the spread of the runs' means, ``z`` their ratio.

    Returns
    -------
    DataFrame
        ``gamma``, ``drift``, ``drift_sem``, ``z``.
    """
    rows = []
    prod = series[series["phase"] == "production"]
    for gamma, g in prod.groupby("gamma"):
        early, late = [], []
        for _, chain in g.sort_values("tap").groupby("replica"):
            phi = chain["phi"].to_numpy(dtype=float)
            size = len(phi) // blocks
            if size < 1:
                continue
            means = phi[: size * blocks].reshape(blocks, size).mean(axis=1)
            early += list(means[: blocks // 2])
            late += list(means[blocks // 2 :])
        if len(early) < 2 or len(late) < 2:
            rows.append(dict(gamma=gamma, drift=np.nan, drift_sem=np.nan, z=np.nan))
            continue
        drift = float(np.mean(late) - np.mean(early))
        sem = float(np.sqrt(np.var(early, ddof=1) / len(early) + np.var(late, ddof=1) / len(late)))
        rows.append(dict(gamma=gamma, drift=drift, drift_sem=sem, z=drift / sem if sem > 0 else np.nan))
    return pd.DataFrame(rows, columns=["gamma", "drift", "drift_sem", "z"])


def side_by_side(cells: pd.DataFrame) -> pd.DataFrame:
    """Table 1 as the paper prints it (its rows, its order), granjam beside the paper:
    one row per Γ with ``phi``, ``phi_sem``, ``phi_paper``, ``phi_z`` and, for each D,
    ``s_D<D>``, ``s_D<D>_sem``, ``s_D<D>_paper``, ``s_D<D>_z``; ``status`` and ``gaps``
    columns per cell as :func:`granjam.report.compare_table1` gives them."""
    rows = []
    for g, group in cells.groupby("gamma", sort=False):
        row: dict = {"gamma": g}
        for c in group.itertuples():
            name = "phi" if c.quantity == "phi" else f"s_D{c.D:g}"
            row.update({name: c.value, f"{name}_sem": c.sem, f"{name}_paper": c.paper, f"{name}_z": c.z,
                        f"{name}_status": c.status, f"{name}_gaps": c.gaps})  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


def study_tables(study) -> dict[str, pd.DataFrame]:
    """Every table of the report of ``study`` (a :class:`granjam.Study`): ``phi``,
    ``avalanches`` (⟨s⟩ per Γ and D with granjam's φ and the paper's φ and ⟨s⟩ beside
    it, and z), ``p_arch``, ``equilibration`` (:func:`equilibration_drift`), ``cells``
    (every cell of Table 1 judged, :func:`granjam.report.compare_table1`) and
    ``table1`` (:func:`side_by_side`)."""
    spec = study.spec
    block = report_block(spec.saves_per_replica)
    phi = phi_table(study.series, study.packings, block)
    discharges = study.discharges
    if "openings" in discharges.columns:
        # Items that open several openings at once are no cell of the paper's table: the
        # report is of the single openings (a group's rows stay in study.discharges).
        discharges = discharges[~discharges["openings"].str.contains("+", regex=False)]
    s = (
        mean_avalanche(discharges, block=block)
        if len(discharges)
        else pd.DataFrame(columns=["gamma", "D", "s_mean", "s_sem", "discharges", "jam_fraction"])
    )
    reference = paper.table1()
    avalanches = s.copy()
    if len(avalanches):
        avalanches = avalanches.merge(phi[["gamma", "phi", "phi_sem"]], on="gamma", how="left")
        avalanches = avalanches.merge(
            reference.rename(columns={"s": "s_paper", "phi": "phi_paper"}), on=["gamma", "D"], how="left"
        )
        avalanches["z"] = (avalanches["s_mean"] - avalanches["s_paper"]) / avalanches["s_sem"]
    gammas = sorted(study.packings["gamma"].unique())
    widths = sorted({o.width for o in spec.openings if not isinstance(o, tuple)})
    parch = pd.DataFrame(
        [{"gamma": g, "D": d, "p_arch": p_arch(study.packings_of(g), d)} for g in gammas for d in widths],
        columns=["gamma", "D", "p_arch"],
    )
    cells = compare_table1(phi, s, paper.table1_cells(), spec.protocol.equilibration_taps)
    return dict(
        phi=phi, avalanches=avalanches, p_arch=parch, equilibration=equilibration_drift(study.series),
        cells=cells, table1=side_by_side(cells),
    )  # fmt: skip
