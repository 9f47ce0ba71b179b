"""The report's tables, computed from a study: φ and the arches per Γ, ⟨s⟩ per Γ and D,
the hazard (jam probability per disk against the disks already out), P_arch(D), the
drift of φ in production, for a study in the paper's setting only, Table 1 side by
side with the paper, and for a study with flows the flow tables
(:mod:`granjam.report.flows`)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import paper
from ..arch_analysis import p_arch
from ..jamming import mean_avalanche
from ..stats import block_sem
from .flows import FLOW_BLOCK, FLOW_COLUMNS, flow_table, flow_tables
from .setting import not_paper_setting
from .verdict import compare_table1

__all__ = [
    "FLOW_BLOCK",
    "FLOW_COLUMNS",
    "equilibration_drift",
    "flow_table",
    "flow_tables",
    "hazard_table",
    "phi_table",
    "report_block",
    "side_by_side",
    "study_tables",
    "tables_of",
]

HAZARD_EDGES = (0, 10, 30, 100, 300)
"""The bins of disks already out in which the report gives the hazard: ``[0, 10)``,
``[10, 30)``, ``[30, 100)``, ``[100, 300)`` and ``[300, ∞)``."""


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


def hazard_table(discharges: pd.DataFrame, edges=HAZARD_EDGES) -> pd.DataFrame:
    """The jam probability per disk against the disks already out (the hazard), per Γ
    and D, in bins of disks out.

    The hazard at ``m`` disks out is the probability that a discharge that has let ``m``
    disks out jams before the next: ``P(S = m | S ≥ m)`` over the jammed discharges. A
    discharge that jammed with ``s`` disks out was at risk at each of ``m = 0 .. s`` and
    jammed at ``s``; one that did not jam (the silo ran out of disks) was at risk at
    ``m = 0 .. s - 1`` and is censored there, not counted as a jam. The hazard of a bin
    ``[lo, hi)`` is its jams over its ``exposure`` (the discharges at risk, summed over
    the bin's ``m``); ``hazard_err`` is the counting error ``√jams / exposure`` (the
    discharges of successive packings are correlated: take it as a lower bound). Over
    the whole range the hazard is ``jams / Σ (s + 1)``, which is ``1 / (⟨s⟩ + 1)`` when
    every discharge jams: then it is ⟨s⟩ again, not a second measure; how it changes
    from bin to bin is what ⟨s⟩ does not say.

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``lo``, ``hi`` (the bin's ``[lo, hi)``, ``hi`` infinite for the
        last), ``at_risk`` (discharges that reached ``lo``), ``jams``, ``exposure``,
        ``hazard``, ``hazard_err``.
    """
    rows = []
    columns = ["gamma", "D", "lo", "hi", "at_risk", "jams", "exposure", "hazard", "hazard_err"]
    if not len(discharges):
        return pd.DataFrame(columns=columns)
    for (g, d), group in discharges.groupby(["gamma", "D"]):
        s = group["s"].to_numpy(dtype=np.int64)
        jammed = group["jammed"].to_numpy(dtype=bool)
        # The last disk count at risk: s for a jam, s - 1 for a censored discharge.
        last = np.where(jammed, s, s - 1)
        for lo, hi in zip(edges, [*edges[1:], np.inf]):
            top = np.minimum(last, hi - 1) if np.isfinite(hi) else last
            exposure = int(np.clip(top - lo + 1, 0, None).sum())
            jams = int((jammed & (s >= lo) & (s < hi)).sum())
            if exposure == 0:
                continue
            rows.append(dict(gamma=g, D=d, lo=int(lo), hi=hi, at_risk=int((last >= lo).sum()), jams=jams,
                             exposure=exposure, hazard=jams / exposure, hazard_err=np.sqrt(jams) / exposure))  # fmt: skip
    return pd.DataFrame(rows, columns=columns)


def study_tables(study) -> dict[str, pd.DataFrame]:
    """Every table of the report of ``study`` (a :class:`granjam.Study`): ``phi``,
    ``avalanches``, ``hazard``, ``p_arch``, ``equilibration``
    (:func:`equilibration_drift`), for a study in the paper's setting, ``cells``
    and ``table1`` (:func:`tables_of`), and for a study with flows, ``flows``,
    ``flow_hazard``, ``flow_survival``, ``flow_pdf`` and ``flow_tails``
    (:func:`granjam.report.flows.flow_tables`)."""
    spec = study.spec
    block = report_block(spec.saves_per_replica)
    phi = phi_table(study.series, study.packings, block)
    gammas = sorted(study.packings["gamma"].unique())
    widths = sorted({o.width for o in spec.openings if not isinstance(o, tuple)})
    parch = pd.DataFrame(
        [{"gamma": g, "D": d, "p_arch": p_arch(study.packings_of(g), d)} for g in gammas for d in widths],
        columns=["gamma", "D", "p_arch"],
    )
    out = tables_of(spec, phi, study.discharges, p_arch=parch, equilibration=equilibration_drift(study.series))
    if spec.flows is not None:
        # A flow under move_order="random" has no sweeps, so no time and no rate.
        delta = None if spec.model.move_order == "random" else spec.model.discharge_step
        out |= flow_tables(study.avalanches, spec.flows.refill, delta)
    return out


def tables_of(spec, phi: pd.DataFrame, discharges: pd.DataFrame, p_arch=None, equilibration=None) -> dict:
    """The report's tables from a study's ``spec``, its ``phi`` table (:func:`phi_table`)
    and its ``discharges`` (one row per discharge: ``gamma``, ``D``, ``s``, ``jammed``,
    ``replica``, ``tap``): ``phi``, ``avalanches`` (⟨s⟩ per Γ and D with block errors,
    the median, 90th percentile and largest s, the fraction jammed and the hazard over
    the whole discharge; for a study in the paper's setting
    also granjam's φ, the paper's φ and ⟨s⟩ and z), ``hazard`` (:func:`hazard_table`),
    ``p_arch`` and ``equilibration`` (empty when not given), and for a study in the
    paper's setting only, ``cells`` (every cell of Table 1 judged,
    :func:`granjam.report.compare_table1`) and ``table1`` (:func:`side_by_side`)."""
    block = report_block(spec.saves_per_replica)
    if "openings" in discharges.columns:
        # Items that open several openings at once are no cell of the paper's table: the
        # report is of the single openings (a group's rows stay in study.discharges).
        discharges = discharges[~discharges["openings"].str.contains("+", regex=False)]
    s = (
        mean_avalanche(discharges, block=block)
        if len(discharges)
        else pd.DataFrame(columns=["gamma", "D", "s_mean", "s_sem", "discharges", "jam_fraction"])
    )
    hazard = hazard_table(discharges)
    avalanches = s.copy()
    if len(avalanches):
        # The distribution's shape beside its mean: a mean of a two-population
        # distribution can move while its median does not.
        shape = discharges.groupby(["gamma", "D"])["s"].agg(
            s_median="median", s_q90=lambda v: float(np.quantile(v, 0.9)), s_max="max"
        )
        avalanches = avalanches.merge(shape.reset_index(), on=["gamma", "D"], how="left")
        whole = hazard.groupby(["gamma", "D"])[["jams", "exposure"]].sum().reset_index()
        whole["hazard"] = whole["jams"] / whole["exposure"]
        avalanches = avalanches.merge(whole[["gamma", "D", "hazard"]], on=["gamma", "D"], how="left")
    in_setting = not not_paper_setting(spec)
    out = dict(
        phi=phi, avalanches=avalanches, hazard=hazard,
        p_arch=p_arch if p_arch is not None else pd.DataFrame(columns=["gamma", "D", "p_arch"]),
        equilibration=equilibration if equilibration is not None else pd.DataFrame(columns=["gamma", "drift", "drift_sem", "z"]),
    )  # fmt: skip
    if not in_setting:
        return out
    if len(avalanches):
        reference = paper.table1()
        avalanches = avalanches.merge(phi[["gamma", "phi", "phi_sem"]], on="gamma", how="left")
        avalanches = avalanches.merge(
            reference.rename(columns={"s": "s_paper", "phi": "phi_paper"}), on=["gamma", "D"], how="left"
        )
        avalanches["z"] = (avalanches["s_mean"] - avalanches["s_paper"]) / avalanches["s_sem"]
        out["avalanches"] = avalanches
    cells = compare_table1(phi, s, paper.table1_cells(), spec.protocol.equilibration_taps)
    out.update(cells=cells, table1=side_by_side(cells))
    return out
