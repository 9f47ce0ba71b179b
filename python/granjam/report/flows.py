"""The report's tables of a study's flow sequences (issue 32): per Γ and opening (item),
from the steady avalanches (each sequence's transient dropped by MSER-5 under
recirculation): the summary (:func:`flow_table`: ⟨s⟩, the hazard over the whole
avalanche, the survival's median, the lag-1 correlation, the tail test, the flow rate),
the hazard in bins of the disks out since the restart (:func:`flow_hazard`), the
Kaplan–Meier survival (:func:`flow_survival`), p(s) in logarithmic bins
(:func:`flow_pdf`) and the tail test in full (:func:`flow_tails`), all from one pass over
the cells (:func:`flow_tables`), and the report's text of them (:func:`flow_displays`).

An avalanche that did not end in a jam (``ended`` ``"ran_out"``: the silo ran out;
``"stopped"``: a continuous flow stopped at its disks) is censored everywhere: at risk
up to ``s - 1`` disks out, never a jam, left out of p(s) (counted apart) and of the tail
test.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..flowing import RECIRCULATING, mser_truncation
from ..stats import (
    TAIL_MINIMUM,
    TailTest,
    flow_rate,
    hazard,
    kaplan_meier,
    kaplan_meier_median,
    lag_correlation,
    log_binned_pdf,
    tail_test,
)
from .document import fmt_pm

__all__ = [
    "FLOW_BLOCK",
    "FLOW_COLUMNS",
    "FLOW_TABLES",
    "flow_displays",
    "flow_hazard",
    "flow_hazard_edges",
    "flow_pdf",
    "flow_survival",
    "flow_table",
    "flow_tables",
    "flow_tails",
]

FLOW_BLOCK = 10
"""Successive avalanches of a sequence per block of the flow tables' errors (as
:meth:`granjam.Flow.mean_avalanche` and :meth:`granjam.Flow.hazard`)."""

FLOW_COLUMNS = [
    "gamma", "D", "item", "sequences", "avalanches", "steady", "s_mean", "s_sem", "ran_out", "jams", "trials",
    "hazard", "hazard_err", "s_median", "s_max", "lag1", "lag1_err", "lag1_white_err", "tail_R", "tail_p", "tail_xmin",
    "tail_n", "tail", "rate", "rate_err",
]  # fmt: skip

FLOW_TABLES = ("flows", "flow_hazard", "flow_survival", "flow_pdf", "flow_tails")
"""The tables of :func:`flow_tables`, by the names the report writes them under
(``<name>.csv``)."""

_CELL = ["gamma", "D", "item"]
HAZARD_COLUMNS = [*_CELL, "k_from", "k_to", "entering", "trials", "jams", "hazard", "hazard_err"]
SURVIVAL_COLUMNS = [*_CELL, "k", "at_risk", "jams", "survival", "survival_err"]
PDF_COLUMNS = [*_CELL, "s_from", "s_to", "width", "s_mid", "count", "pdf", "pdf_err", "ran_out"]
TAIL_COLUMNS = [*_CELL, "n", "censored", "R", "p", "xmin", "alpha", "lambda", "n_tail", "tail", "notes"]

NO_POWERLAW = "no powerlaw package (pip install 'granjam[flows]')"
"""What the tables say of the tail test where the optional ``powerlaw`` package is missing."""


def flow_hazard_edges(top: int) -> list[int]:
    """The bins of disks out since the restart the report gives a flow's hazard in:
    ``[0, 1)``, ``[1, 2)``, ``[2, 5)``, ``[5, 10)``, ``[10, 20)``, ... (1, 2, 5 a decade:
    even on logarithmic axes, where a power-law p(s) has a hazard falling as 1/k and an
    exponential one a flat hazard), up to the first edge above ``top``, the largest
    avalanche (so that every disk at risk is in a bin)."""
    edges, decade = [0], 1
    while edges[-1] <= top:
        edges += [m * decade for m in (1, 2, 5) if m * decade > edges[-1]]
        decade *= 10
    return edges[: next(i for i, e in enumerate(edges) if e > top) + 1]


@dataclass
class _Cell:
    """The steady avalanches of one Γ and opening of a study, its sequences in order."""

    gamma: float
    item: str
    D: float
    avalanches: int
    sequences: int
    kept: pd.DataFrame
    groups: np.ndarray
    """A label per steady avalanche: its block of FLOW_BLOCK successive avalanches of its
    sequence (no block shared by two sequences)."""
    sequence: np.ndarray
    """A label per steady avalanche: its sequence."""
    block_means: list[float]
    """The mean s of each whole block."""

    @property
    def s(self) -> np.ndarray:
        return self.kept["s"].to_numpy(dtype=np.int64)

    @property
    def jammed(self) -> np.ndarray:
        return (self.kept["ended"] == "jammed").to_numpy()


def _cells(avalanches: pd.DataFrame, refill: str) -> Iterator[_Cell]:
    """The cells (Γ, item) of a study's avalanches table, each with its steady avalanches:
    under a recirculating refill (``"recirculate"``, ``"continuous"``) each sequence's
    transient dropped by the MSER-5 rule (:func:`granjam.flowing.mser_truncation`, as
    :attr:`granjam.Flow.transient`); with no refill nothing is steady and every
    avalanche is kept."""
    for (g, item), cell in avalanches.groupby(["gamma", "item"], sort=False):
        steady, groups, labels_of_sequence, blocks, offset = [], [], [], [], 0
        for number, (_, sequence) in enumerate(cell.groupby("packing", sort=True)):
            sequence = sequence.sort_values("avalanche")
            drop = mser_truncation(sequence["s"]) if refill in RECIRCULATING else 0
            kept = sequence.iloc[drop:]
            steady.append(kept)
            labels_of_sequence.append(np.full(len(kept), number))
            # One group per block of successive avalanches, none shared by two sequences.
            groups.append(offset + np.arange(len(kept)) // FLOW_BLOCK)
            offset += len(kept) // FLOW_BLOCK + 1
            x = kept["s"].to_numpy(dtype=np.float64)
            m = len(x) // FLOW_BLOCK
            blocks += list(x[: m * FLOW_BLOCK].reshape(m, FLOW_BLOCK).mean(axis=1))
        yield _Cell(
            gamma=g, item=item, D=float(cell["D"].iloc[0]), avalanches=len(cell), sequences=cell["packing"].nunique(),
            kept=pd.concat(steady), groups=np.concatenate(groups), sequence=np.concatenate(labels_of_sequence),
            block_means=blocks,
        )  # fmt: skip


def _tail(s: np.ndarray, jammed: np.ndarray) -> TailTest | str:
    """The tail test of a cell (:func:`granjam.stats.tail_test` over its jammed steady
    avalanches of at least one disk), or why there is none: too few avalanches, all of
    one size, no ``powerlaw`` package (:data:`NO_POWERLAW`), or a fit the package could
    not make."""
    usable = s[jammed & (s >= 1)]
    if len(usable) < TAIL_MINIMUM:
        return f"too few (< {TAIL_MINIMUM} jammed with s >= 1)"
    if len(np.unique(usable)) < 2:
        return f"too few (all of one size, s = {usable[0]})"
    try:
        return tail_test(s, jammed=jammed)
    except ImportError:
        return NO_POWERLAW
    except ValueError as exc:
        # The package's own fit can fail on a degenerate tail (e.g. two sizes far apart:
        # its chosen s_min leaves no avalanche for the exponential): the cell says so and
        # the report goes on.
        return f"no test ({exc})"


def _tail_words(result: TailTest | str) -> str:
    """The ``tail`` column: the law the test prefers at p < 0.1 (``"neither"``) and what
    the package said of its fits, or why there is no test."""
    if isinstance(result, str):
        return result
    return result.preferred() + "".join(f" ({note})" for note in result.notes)


def _summary_row(cell: _Cell, tail: TailTest | str, delta: float | None) -> dict:
    """The row of :func:`flow_table` of one cell."""
    kept, s, jammed = cell.kept, cell.s, cell.jammed
    h = hazard(s, jammed, [0, int(s.max()) + 2], groups=cell.groups).iloc[0] if len(s) else None
    lag1 = (
        lag_correlation(s, lags=(1,), groups=cell.sequence, block=FLOW_BLOCK).iloc[0]
        if len(s)
        else {"correlation": np.nan, "correlation_err": np.nan, "white_err": np.nan}
    )
    tested = not isinstance(tail, str)
    rate, rate_err = np.nan, np.nan
    if delta is not None and len(s) and "last_exit" in kept.columns:
        duration = kept["last_exit"].to_numpy(dtype=np.float64) * delta
        _, rate, rate_err = flow_rate(s, duration, groups=cell.groups)
    blocks = cell.block_means
    return {
        "gamma": cell.gamma, "D": cell.D, "item": cell.item, "sequences": cell.sequences,
        "avalanches": cell.avalanches, "steady": len(kept), "s_mean": float(s.mean()) if len(s) else np.nan,
        "s_sem": float(np.std(blocks, ddof=1) / np.sqrt(len(blocks))) if len(blocks) > 1 else np.nan,
        "ran_out": int((~jammed).sum()), "jams": int(h["jams"]) if h is not None else 0,
        "trials": int(h["trials"]) if h is not None else 0,
        "hazard": float(h["hazard"]) if h is not None else np.nan,
        "hazard_err": float(h["hazard_err"]) if h is not None else np.nan,
        "s_median": kaplan_meier_median(s, jammed) if len(s) and jammed.any() else np.nan,
        "s_max": int(s.max()) if len(s) else np.nan,
        "lag1": lag1["correlation"], "lag1_err": lag1["correlation_err"], "lag1_white_err": lag1["white_err"],
        "tail_R": tail.R if tested else np.nan, "tail_p": tail.p if tested else np.nan,
        "tail_xmin": tail.xmin if tested else np.nan, "tail_n": tail.n_tail if tested else 0,
        "tail": _tail_words(tail), "rate": rate, "rate_err": rate_err,
    }  # fmt: skip


def _with_cell(cell: _Cell, table: pd.DataFrame) -> pd.DataFrame:
    return table.assign(gamma=cell.gamma, D=cell.D, item=cell.item)


def flow_tables(
    avalanches: pd.DataFrame, refill: str, delta: float | None = None, tails: bool = True
) -> dict[str, pd.DataFrame]:
    """Every flow table of the report (:data:`FLOW_TABLES`) from a study's avalanches
    table (:attr:`granjam.Study.avalanches`; at least ``gamma``, ``D``, ``item``,
    ``packing``, ``avalanche``, ``s``, ``ended``) and its flows' ``refill``: one pass
    over the cells, the tail test computed once per cell (``tails=False``: not at all,
    the tables' tail columns then saying ``"not computed"``; the powerlaw fits are the
    slow part of a large study).

    Returns
    -------
    dict of DataFrame
        ``flows`` (:func:`flow_table`), ``flow_hazard`` (:func:`flow_hazard`),
        ``flow_survival`` (:func:`flow_survival`), ``flow_pdf`` (:func:`flow_pdf`),
        ``flow_tails`` (:func:`flow_tails`).
    """
    summary, hazards, survivals, pdfs, tested_tails = [], [], [], [], []
    for cell in _cells(avalanches, refill) if len(avalanches) else ():
        s, jammed = cell.s, cell.jammed
        tail = _tail(s, jammed) if tails else "not computed"
        summary.append(_summary_row(cell, tail, delta))
        if not len(s):
            continue
        h = hazard(s, jammed, flow_hazard_edges(int(s.max())), groups=cell.groups)
        hazards.append(_with_cell(cell, h[h["trials"] > 0]))
        survivals.append(_with_cell(cell, kaplan_meier(s, jammed)))
        if jammed.any():
            pdfs.append(_with_cell(cell, log_binned_pdf(s, jammed)))
        tested = not isinstance(tail, str)
        tested_tails.append({
            "gamma": cell.gamma, "D": cell.D, "item": cell.item, "n": int(np.sum(jammed & (s >= 1))),
            "censored": int((~jammed).sum()), "R": tail.R if tested else np.nan, "p": tail.p if tested else np.nan,
            "xmin": tail.xmin if tested else np.nan, "alpha": tail.alpha if tested else np.nan,
            "lambda": tail.lambda_ if tested else np.nan, "n_tail": tail.n_tail if tested else 0,
            "tail": tail.preferred() if tested else tail, "notes": "; ".join(tail.notes) if tested else "",
        })  # fmt: skip

    def joined(parts: list[pd.DataFrame], columns: list[str]) -> pd.DataFrame:
        parts = [p for p in parts if len(p)]
        return pd.concat(parts, ignore_index=True)[columns] if parts else pd.DataFrame(columns=columns)

    return {
        "flows": pd.DataFrame(summary, columns=FLOW_COLUMNS),
        "flow_hazard": joined(hazards, HAZARD_COLUMNS),
        "flow_survival": joined(survivals, SURVIVAL_COLUMNS),
        "flow_pdf": joined(pdfs, PDF_COLUMNS),
        "flow_tails": pd.DataFrame(tested_tails, columns=TAIL_COLUMNS),
    }


def flow_table(avalanches: pd.DataFrame, refill: str, delta: float | None = None) -> pd.DataFrame:
    """The flow sequences of a study per Γ and opening (item): ⟨s⟩ and the jam
    probability per disk out (the hazard over the whole avalanche) of the steady
    avalanches.

    Under a recirculating ``refill`` (``"recirculate"``, ``"continuous"``) each
    sequence's transient is dropped by the MSER-5 rule
    (:func:`granjam.flowing.mser_truncation`, as :attr:`granjam.Flow.transient`); with no
    refill nothing is steady and every avalanche is kept. ``s_sem`` is the block error
    over blocks of :data:`FLOW_BLOCK` successive avalanches of a sequence (NaN with fewer
    than two blocks). The hazard is :func:`granjam.stats.hazard` over the whole range
    (jams over the disks at risk, an avalanche that did not jam censored), its error the
    cluster-robust one over the same blocks (or the binomial one, whichever is larger).
    The survival's median is the Kaplan–Meier one
    (:func:`granjam.stats.kaplan_meier_median`, the avalanches that did not jam censored;
    NaN when the curve stays above one half). The lag-1 correlation of successive
    avalanches is :func:`granjam.stats.lag_correlation` within each sequence (never
    across two), its error over the same blocks, beside the error of independent
    avalanches. The tail test is :func:`granjam.stats.tail_test` over the cell's jammed
    steady avalanches of at least one disk, the sequences pooled (in full:
    :func:`flow_tails`). With ``delta`` (the model's discharge step, a disk falling
    ``delta`` a sweep) the flow rate is :func:`granjam.stats.flow_rate` of the steady
    avalanches, each avalanche's s over the time from the opening to its last exit
    (``last_exit`` sweeps; the study keeps no exits, so not :meth:`granjam.Flow.rate`'s
    default from the first exit), its error over the same blocks; NaN without.

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``item``, ``sequences``, ``avalanches`` (all), ``steady`` (after
        the transients), ``s_mean``, ``s_sem``, ``ran_out`` (steady avalanches that did
        not jam: ran out or stopped), ``jams``, ``trials``, ``hazard``, ``hazard_err``,
        ``s_median`` (of the survival), ``lag1``, ``lag1_err``, ``lag1_white_err``,
        ``tail_R``, ``tail_p``, ``tail_xmin``, ``tail_n`` (avalanches in the tail),
        ``tail`` (which law the test prefers at p < 0.1, ``"neither"``, or why there is no
        test: too few avalanches, or no ``powerlaw`` package), ``rate`` and ``rate_err``
        (disks per unit of the model's time).
    """
    if not len(avalanches):
        return pd.DataFrame(columns=FLOW_COLUMNS)
    return pd.DataFrame(
        [_summary_row(cell, _tail(cell.s, cell.jammed), delta) for cell in _cells(avalanches, refill)],
        columns=FLOW_COLUMNS,
    )


def flow_hazard(avalanches: pd.DataFrame, refill: str) -> pd.DataFrame:
    """The hazard of each cell's steady avalanches in bins of the disks out since the
    restart (:func:`flow_hazard_edges` of the cell's largest avalanche):
    :func:`granjam.stats.hazard`, jams over the (avalanche, k) trials at risk in the bin,
    an avalanche that did not jam censored (at risk up to ``s - 1``), the error the larger
    of the cluster-robust one over blocks of :data:`FLOW_BLOCK` successive avalanches of
    a sequence and the binomial one: for a single sequence, what
    :meth:`granjam.Flow.hazard` gives with the same edges. Bins no avalanche reached are
    left out.

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``item``, ``k_from``, ``k_to`` (the bin ``[k_from, k_to)``),
        ``entering`` (avalanches that reached ``k_from``), ``trials``, ``jams``,
        ``hazard``, ``hazard_err``.
    """
    return flow_tables(avalanches, refill, tails=False)["flow_hazard"]


def flow_survival(avalanches: pd.DataFrame, refill: str) -> pd.DataFrame:
    """The Kaplan–Meier survival P(S > k) of each cell's steady avalanches
    (:func:`granjam.stats.kaplan_meier`, the avalanches that did not jam censored,
    Greenwood's error: of independent avalanches), one row per k at which one jammed.

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``item``, ``k``, ``at_risk``, ``jams``, ``survival``,
        ``survival_err``.
    """
    return flow_tables(avalanches, refill, tails=False)["flow_survival"]


def flow_pdf(avalanches: pd.DataFrame, refill: str) -> pd.DataFrame:
    """p(s) of each cell's steady avalanches in logarithmic bins
    (:func:`granjam.stats.log_binned_pdf`, 5 a decade, s = 0 in a bin of its own; the
    avalanches that did not jam counted in ``ran_out``, not in p(s)); a cell where none
    jammed has no rows.

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``item``, ``s_from``, ``s_to``, ``width``, ``s_mid``, ``count``,
        ``pdf``, ``pdf_err``, ``ran_out``.
    """
    return flow_tables(avalanches, refill, tails=False)["flow_pdf"]


def flow_tails(avalanches: pd.DataFrame, refill: str) -> pd.DataFrame:
    """The tail test of each cell: exponential against power law by Clauset, Shalizi &
    Newman's likelihood ratio (:func:`granjam.stats.tail_test`, the ``powerlaw``
    package) over its jammed steady avalanches of at least one disk, the sequences
    pooled. Where there is no test, its values are NaN and ``tail`` says why: too few
    avalanches, all of one size, or no ``powerlaw`` package (named, with how to install
    it).

    Returns
    -------
    DataFrame
        ``gamma``, ``D``, ``item``, ``n`` (the avalanches the test is over), ``censored``
        (steady avalanches that did not jam, left out), ``R`` (> 0 favours the power
        law), ``p``, ``xmin``, ``alpha`` (p(s) ∝ s^-alpha), ``lambda`` (p(s) ∝ exp(-lambda
        s)), ``n_tail``, ``tail`` (``"power_law"``, ``"exponential"`` or ``"neither"`` at
        p < 0.1, or why there is no test), ``notes`` (what the package said of its fits).
    """
    return flow_tables(avalanches, refill)["flow_tails"]


# -- the report's text ---------------------------------------------------------------------------


def _cell_names(table: pd.DataFrame) -> list[str]:
    return [f"{g:g}" for g in table["gamma"]]


def _bin_name(lo: int, hi: int) -> str:
    return f"{lo} out" if hi == lo + 1 else f"{lo}–{hi - 1} out"


def _hazard_text(h: pd.DataFrame, flows: pd.DataFrame) -> pd.DataFrame:
    """A row per cell: its steady avalanches and, per bin of disks out, the hazard ±
    its error [the avalanches that reached the bin]."""
    bins = h[["k_from", "k_to"]].drop_duplicates().sort_values("k_from")
    rows = []
    for (g, item), cell in h.groupby(["gamma", "item"], sort=False):
        mine = flows[(flows["gamma"] == g) & (flows["item"] == item)]
        row = {"Γ": f"{g:g}", "opening": item, "steady": int(mine["steady"].iloc[0]) if len(mine) else "–"}
        for lo, hi in bins.itertuples(index=False):
            b = cell[cell["k_from"] == lo]
            if not len(b):
                row[_bin_name(lo, hi)] = "–"
                continue
            b = b.iloc[0]
            value = fmt_pm(b["hazard"], b["hazard_err"]) if b["jams"] else f"0 (< {3 / b['trials']:.2g})"
            row[_bin_name(lo, hi)] = f"{value} [{int(b['entering'])}]"
        rows.append(row)
    return pd.DataFrame(rows)


def _survival_at(km: pd.DataFrame, k: int) -> tuple[float, float]:
    """P(S > k) and its error from a Kaplan–Meier table (1 before the first jam)."""
    before = km[km["k"] <= k]
    if not len(before):
        return 1.0, 0.0
    last = before.iloc[-1]
    return float(last["survival"]), float(last["survival_err"])


def _survival_text(km: pd.DataFrame, flows: pd.DataFrame) -> pd.DataFrame:
    """A row per cell: the median, and P(S > k) at k = 0, 1, 10, 100, ... up to the
    study's largest avalanche ("–" from the cell's own largest on: no avalanche of it
    was at risk beyond)."""
    top = int(np.nanmax(flows["s_max"])) if flows["s_max"].notna().any() else 0
    ks = [0] + [10**j for j in range(int(np.floor(np.log10(top))) + 1)] if top >= 1 else [0]
    rows = []
    for f in flows.itertuples(index=False):
        row = {"Γ": f"{f.gamma:g}", "opening": f.item, "median s": f"{f.s_median:g}" if pd.notna(f.s_median) else "–"}
        mine = km[(km["gamma"] == f.gamma) & (km["item"] == f.item)]
        for k in ks:
            row[f"P(S > {k})"] = fmt_pm(*_survival_at(mine, k)) if pd.notna(f.s_max) and k < f.s_max else "–"
        rows.append(row)
    return pd.DataFrame(rows)


def _tails_text(tails: pd.DataFrame) -> pd.DataFrame:
    def number(v, form):
        return format(v, form) if pd.notna(v) else "–"

    return pd.DataFrame({
        "Γ": _cell_names(tails), "opening": tails["item"], "avalanches (censored)":
        [f"{n} ({c})" for n, c in zip(tails["n"], tails["censored"])],
        "s_min of the tail": [number(v, "g") for v in tails["xmin"]], "in the tail": tails["n_tail"],
        "α (power law)": [number(v, ".3g") for v in tails["alpha"]],
        "λ (exponential)": [number(v, ".3g") for v in tails["lambda"]],
        "R (p)": [f"{r:+.2f} ({p:.2g})" if pd.notna(r) else "–" for r, p in zip(tails["R"], tails["p"])],
        "tail": tails["tail"], "notes": [n or "–" for n in tails["notes"]],
    })  # fmt: skip


def flow_displays(tables: dict[str, pd.DataFrame]) -> list[tuple[str, pd.DataFrame, str]]:
    """The report's text of the flow hazard, survival and tail test (title, table as
    strings, what it is), for the tables :func:`flow_tables` gives; empty without flows."""
    flows = tables.get("flows")
    if flows is None or not len(flows):
        return []
    out = []
    h = tables.get("flow_hazard")
    if h is not None and len(h):
        out.append((
            "Flow hazard against the disks out since the restart",
            _hazard_text(h, flows),
            "The jam probability per disk out of the steady avalanches of each Γ and opening, in bins of k, the "
            "disks already out since the restart (1, 2, 5 a decade): jams with k in the bin over the avalanches at "
            "risk summed over its k (granjam.stats.hazard; an avalanche that ran out or was stopped is censored, at "
            "risk up to s − 1 and no jam), ± the larger of the cluster-robust error over blocks of 10 successive "
            "avalanches of a sequence and the binomial one; in brackets the avalanches that reached the bin; 0 (< x): "
            "no jam, x the 95 % upper bound. A constant hazard is an exponential p(s); one falling as 1/k a power "
            "law. flow_hazard.csv; the figure flow_hazard_survival.",
        ))  # fmt: skip
    km = tables.get("flow_survival")
    if km is not None and len(km):
        out.append((
            "Flow survival (Kaplan–Meier)",
            _survival_text(km, flows),
            "P(S > k), the probability that a steady avalanche lets more than k disks out, by Kaplan–Meier "
            "(granjam.stats.kaplan_meier: an avalanche that ran out or was stopped censored at its s), ± Greenwood's "
            "error (of independent avalanches: successive ones may be correlated, see the lag-1 correlation above); "
            "– beyond the cell's largest avalanche. Every k in flow_survival.csv; p(s) in logarithmic bins (5 a "
            "decade, the censored avalanches counted apart) in flow_pdf.csv; both in the figure flow_hazard_survival.",
        ))  # fmt: skip
    tails = tables.get("flow_tails")
    if tails is not None and len(tails):
        out.append((
            "Flow tails: exponential or power law",
            _tails_text(tails),
            "The likelihood-ratio test of Clauset, Shalizi & Newman (SIAM Rev. 51, 661, 2009) by the powerlaw "
            "package (granjam.stats.tail_test) over each cell's jammed steady avalanches of at least one disk, the "
            "sequences pooled, the censored ones left out: both laws fitted as discrete distributions over the tail "
            "s ≥ s_min (the package's choice, the closest power law by Kolmogorov–Smirnov); R > 0 favours the power "
            "law p(s) ∝ s^−α, R < 0 the exponential p(s) ∝ exp(−λ s), believed when p < 0.1 (tail: which, or "
            "neither, or why there is no test). flow_tails.csv.",
        ))  # fmt: skip
    return out
