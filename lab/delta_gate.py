"""Issue 33, item 3's yardstick: the stepped (fast) kernel's statistics at δ = 0.0062, 0.003
and 0.0015 and their extrapolation δ → 0, against which a limit kernel is to be judged.

In the paper's box (W = 24.78, N = 1500, the flat silo) the fast kernel, with the model's
``delta`` and ``discharge_delta`` both set to δ, taps chains at each Γ and discharges every
saved packing through D = 2, 2.5 and 3 (``granjam.study.run_study``). Per (Γ, δ) the
report gives φ, arches per particle, the mean arch size, ⟨s⟩ at each D and the hazard in
the first 30 disks out (``granjam.stats.hazard``: jams per disk out while k < 30), each with
the larger of its block error (blocks of 10 successive packings of a chain) and its
between-chain error; then, per measure, a weighted linear fit in δ over the δ measured: the
intercept (the δ → 0 value) with its error, the χ² of the fit (one degree of freedom with
three δ: curvature beyond the errors shows as χ² ≫ 1), and the drift, the fitted value at
δ = 0.0062 minus the intercept, with its significance (slope / its error).

A cell is one chain at one (Γ, δ): its own study folder ``g<Γ>_d<δ>_c<chain>`` under OUT,
with its own seed (the same for every Γ and δ of a chain). ``run`` goes round by round
(chain 0 of every (Γ, δ), then chain 1, ...), so a run stopped at any time leaves a
balanced set of whole chains; a cell already done (``cell.json`` written after the study
completed, with its CPU seconds) is skipped, and a cell cut off mid-way resumes
(``run_study`` is resumable).

    python lab/delta_gate.py run OUT [--chains 8] [--gammas 1.0 0.447] [--deltas 0.0062 0.003 0.0015]
    python lab/delta_gate.py report OUT --data docs/data/delta_gate
    python lab/delta_gate.py tables --data docs/data/delta_gate     # from the committed data alone

OUT is not committed (the packings). ``report`` writes ``packings.csv.gz``,
``discharges.csv.gz``, ``series.csv.gz`` (φ after every tap) and ``cells.csv`` (one row
per chain: its CPU seconds) under ``--data``, then, like ``tables``, ``measures.csv`` (per
Γ and δ), ``gate.csv`` (the extrapolation per Γ and measure), ``equilibration.csv`` (φ
over windows of taps) and ``report.txt``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Model, Protocol, Scene
from granjam.stats import hazard

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

WIDTH = 24.78
N = 1500
DELTAS = (0.0062, 0.003, 0.0015)
GAMMAS = (1.0, 0.447)
OPENINGS = (2.0, 2.5, 3.0)
# Taps before the first saved packing, per Γ. At Γ = 1.0 the steady state is reached in a
# few taps (docs/notebook/scenes.md). The ordered regime needs long equilibration: after
# the 200 taps of the step-length scan (docs/notebook/performance.md, lab/trade_study.py
# delta) a first chain per δ at Γ = 0.447 was still ordering (φ 0.798, 0.794 and 0.820 at
# δ = 0.0062, 0.003, 0.0015 over its next 80 taps, 2026-12-24), so the ordered Γ take the
# paper's 1000.
EQUILIBRATION = {1.0: 30, 0.447: 1000, 0.316: 1000}
# Saved packings per chain and the taps between them: at Γ = 1.0 successive packings are
# nearly independent; in the ordered regime every second one is kept (a tap there is cheap
# beside the three discharges of a saved packing).
PACKINGS = 40
SAVE_EVERY = {1.0: 1, 0.447: 2, 0.316: 2}
SEED = 33_000
BLOCK = 10  # packings per block of the block errors
HAZARD_SPLIT = 30  # the hazard is measured over the first HAZARD_SPLIT disks out
FIT_AT = 0.0062  # the drift is the fitted value here minus the intercept
EQUILIBRATION_WINDOWS = (0, 30, 100, 300, 600, 1000, 1100)  # taps: φ per window, whether chains settled


def cell_name(gamma: float, delta: float, chain: int) -> str:
    return f"g{gamma:g}_d{delta:g}_c{chain}"


def spec_of(gamma: float, delta: float, chain: int) -> granjam.StudySpec:
    every = SAVE_EVERY.get(gamma, 2)
    return granjam.StudySpec(
        model=Model(delta=delta, discharge_delta=delta, kernel="fast"),
        scene=Scene(WIDTH),
        protocol=Protocol(
            n=N,
            equilibration_taps=EQUILIBRATION.get(gamma, 1000),
            production_taps=PACKINGS * every,
            save_every=every,
            replicas=1,
            seed=SEED + chain,
        ),
        gammas=(gamma,),
        openings=OPENINGS,
        segment_taps=50,
        discharge_batch=20,
    )


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for chain in range(args.chains):
        for gamma in args.gammas:
            for delta in args.deltas:
                folder = out / cell_name(gamma, delta, chain)
                if (folder / "cell.json").exists():
                    continue
                cpu, wall = time.process_time(), time.time()
                study = granjam.study.run_study(folder, spec_of(gamma, delta, chain), threads=1, progress=False)
                if not study.complete:
                    raise RuntimeError(f"{folder.name}: run_study returned an incomplete study")
                cpu, wall = time.process_time() - cpu, time.time() - wall
                info = {"gamma": gamma, "delta": delta, "chain": chain, "cpu_s": cpu, "wall_s": wall}
                info["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
                (folder / "cell.json").write_text(json.dumps(info) + "\n")
                print(f"{folder.name}: {cpu:.0f} CPU-s, {wall:.0f} s", flush=True)


def cmd_report(args: argparse.Namespace) -> None:
    out, data = Path(args.out), Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    packings, discharges, series, cells = [], [], [], []
    for marker in sorted(out.glob("*/cell.json")):
        info = json.loads(marker.read_text())
        study = granjam.load(marker.parent)
        tag = {"gamma": info["gamma"], "delta": info["delta"], "chain": info["chain"]}
        p = study.packings[["tap", "phi", "arches_per_particle", "mean_arch_size"]].assign(**tag)
        d = study.discharges[["D", "tap", "s", "jammed", "k", "moves"]].assign(**tag)
        packings.append(p)
        series.append(study.series[["tap", "phi"]].assign(**tag))
        discharges.append(d)
        cells.append({**info, "packings": len(p), "discharges": len(d), "disks_out": int(d["s"].sum())})
    if not cells:
        raise SystemExit(f"{out}: no cell done yet")
    pd.concat(packings, ignore_index=True).to_csv(data / "packings.csv.gz", index=False, float_format="%.7g")
    pd.concat(discharges, ignore_index=True).to_csv(data / "discharges.csv.gz", index=False, float_format="%.7g")
    pd.concat(series, ignore_index=True).to_csv(data / "series.csv.gz", index=False, float_format="%.7g")
    pd.DataFrame(cells).to_csv(data / "cells.csv", index=False, float_format="%.6g")
    cmd_tables(args)


def blocks_of(table: pd.DataFrame) -> np.ndarray:
    """A label per row: its block of BLOCK successive packings of its chain."""
    table = table.reset_index(drop=True)
    rank = table.groupby("chain").cumcount().to_numpy()
    return table["chain"].to_numpy() * 100_000 + rank // BLOCK


def mean_and_error(table: pd.DataFrame, column: str) -> tuple[float, float]:
    """The mean of ``column`` and the larger of its block error (whole blocks of BLOCK
    successive rows per chain) and its between-chain error (NaN where neither exists)."""
    table = table.sort_values(["chain", "tap"]).reset_index(drop=True)
    full = table.groupby("chain")["tap"].transform("size") // BLOCK * BLOCK
    kept = table[table.groupby("chain").cumcount() < full]
    blocks = kept.groupby(blocks_of(kept))[column].mean()
    block_err = blocks.std(ddof=1) / np.sqrt(len(blocks)) if len(blocks) > 1 else np.nan
    chains = table.groupby("chain")[column].mean()
    between = chains.std(ddof=1) / np.sqrt(len(chains)) if len(chains) > 1 else np.nan
    return float(table[column].mean()), float(np.nanmax([block_err, between]))


def early_hazard(dis: pd.DataFrame) -> tuple[float, float]:
    """Jams per disk out over the first HAZARD_SPLIT disks, errors over blocks and chains."""
    dis = dis.sort_values(["chain", "tap"]).reset_index(drop=True)
    s, jammed = dis["s"].to_numpy(), dis["jammed"].to_numpy(dtype=bool)
    edges = [0, HAZARD_SPLIT, max(HAZARD_SPLIT, int(s.max())) + 1]
    by_block = hazard(s, jammed, edges, groups=blocks_of(dis))
    by_chain = hazard(s, jammed, edges, groups=dis["chain"].to_numpy())
    return float(by_block["hazard"].iloc[0]), float(max(by_block["hazard_err"].iloc[0], by_chain["hazard_err"].iloc[0]))


def measures_of(packings: pd.DataFrame, discharges: pd.DataFrame) -> pd.DataFrame:
    """One row per (Γ, δ, measure): value, error, chains, samples."""
    rows = []
    for (gamma, delta), p in packings.groupby(["gamma", "delta"]):
        tag = {"gamma": gamma, "delta": delta, "chains": p["chain"].nunique()}
        for column in ("phi", "arches_per_particle", "mean_arch_size"):
            value, err = mean_and_error(p, column)
            rows.append({**tag, "measure": column, "value": value, "err": err, "samples": len(p)})
        dis = discharges[(discharges["gamma"] == gamma) & (discharges["delta"] == delta)]
        for d, one in dis.groupby("D"):
            value, err = mean_and_error(one, "s")
            rows.append({**tag, "measure": f"s_D{d:g}", "value": value, "err": err, "samples": len(one)})
            value, err = early_hazard(one)
            rows.append(
                {**tag, "measure": f"hazard{HAZARD_SPLIT}_D{d:g}", "value": value, "err": err, "samples": len(one)}
            )
    return pd.DataFrame(rows)


def weighted_line(x: np.ndarray, y: np.ndarray, err: np.ndarray) -> dict:
    """The weighted least-squares line y = a + b x: a, b, their errors, covariance and χ²."""
    w = 1.0 / err**2
    design = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    a, b = cov @ (design.T @ (w * y))
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    return {"a": a, "a_err": np.sqrt(cov[0, 0]), "b": b, "b_err": np.sqrt(cov[1, 1]), "chi2": chi2, "dof": len(x) - 2}


def gate_of(measures: pd.DataFrame) -> pd.DataFrame:
    """Per (Γ, measure), the δ → 0 intercept of a weighted linear fit over the δ measured,
    and the drift (the fitted value at FIT_AT minus the intercept, b·FIT_AT)."""
    rows = []
    for (gamma, measure), m in measures.groupby(["gamma", "measure"], sort=False):
        m = m.sort_values("delta", ascending=False)
        ok = np.isfinite(m["err"].to_numpy()) & (m["err"].to_numpy() > 0)
        m = m[ok]
        if len(m) < 2:
            continue
        fit = weighted_line(m["delta"].to_numpy(), m["value"].to_numpy(), m["err"].to_numpy())
        at = dict(zip(m["delta"], zip(m["value"], m["err"])))
        rows.append(
            {
                "gamma": gamma, "measure": measure, "deltas": len(m), "chains": int(m["chains"].min()),
                "at_0.0062": at.get(0.0062, (np.nan,))[0], "at_0.0062_err": at.get(0.0062, (np.nan, np.nan))[1],
                "at_0.003": at.get(0.003, (np.nan,))[0], "at_0.003_err": at.get(0.003, (np.nan, np.nan))[1],
                "at_0.0015": at.get(0.0015, (np.nan,))[0], "at_0.0015_err": at.get(0.0015, (np.nan, np.nan))[1],
                "intercept": fit["a"], "intercept_err": fit["a_err"], "slope": fit["b"], "slope_err": fit["b_err"],
                "drift": fit["b"] * FIT_AT, "drift_err": fit["b_err"] * FIT_AT, "drift_z": fit["b"] / fit["b_err"],
                "chi2": fit["chi2"], "dof": fit["dof"],
            }
        )  # fmt: skip
    return pd.DataFrame(rows)


LABELS = {
    "phi": ("φ", 4), "arches_per_particle": ("arches per particle", 4), "mean_arch_size": ("mean arch size", 3),
    "s_D2": ("⟨s⟩ at D = 2", 2), "s_D2.5": ("⟨s⟩ at D = 2.5", 1), "s_D3": ("⟨s⟩ at D = 3", 1),
    f"hazard{HAZARD_SPLIT}_D2": (f"hazard, k < {HAZARD_SPLIT}, D = 2", 4),
    f"hazard{HAZARD_SPLIT}_D2.5": (f"hazard, k < {HAZARD_SPLIT}, D = 2.5", 4),
    f"hazard{HAZARD_SPLIT}_D3": (f"hazard, k < {HAZARD_SPLIT}, D = 3", 4),
}  # fmt: skip


def pm(value: float, err: float, digits: int) -> str:
    if not np.isfinite(value):
        return "–"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def gate_text(gate: pd.DataFrame, cells: pd.DataFrame | None) -> str:
    rows = []
    for _, r in gate.iterrows():
        name, digits = LABELS.get(r["measure"], (r["measure"], 4))
        rows.append(
            [
                f"{r['gamma']:g}", name, int(r["chains"]), pm(r["at_0.0062"], r["at_0.0062_err"], digits),
                pm(r["at_0.003"], r["at_0.003_err"], digits), pm(r["at_0.0015"], r["at_0.0015_err"], digits),
                pm(r["intercept"], r["intercept_err"], digits), pm(r["drift"], r["drift_err"], digits),
                f"{r['drift_z']:+.1f}", f"{r['chi2']:.1f}" if r["dof"] > 0 else "–",
            ]
        )  # fmt: skip
    head = ["Γ", "measure", "chains", "δ = 0.0062", "δ = 0.003", "δ = 0.0015", "δ → 0 (intercept)",
            "drift at 0.0062", "drift / error", "χ² (1 dof)"]  # fmt: skip
    text = markdown(pd.DataFrame(rows, columns=head), index=False)
    if cells is not None and len(cells):
        cost = cells.groupby(["gamma", "delta"]).agg(
            chains=("chain", "size"), packings=("packings", "sum"), discharges=("discharges", "sum"),
            disks_out=("disks_out", "sum"), cpu_s=("cpu_s", "sum"),
        ).reset_index()  # fmt: skip
        cost["cpu_s"] = cost["cpu_s"].round().astype(int)
        text += "\n\n" + markdown(cost, index=False) + f"\n\ntotal CPU: {cells['cpu_s'].sum():.0f} s\n"
    return text


def equilibration_of(series: pd.DataFrame) -> pd.DataFrame:
    """φ of every tap (equilibration and production) averaged over windows of taps
    (EQUILIBRATION_WINDOWS) and over the chains, with the standard error of the chains'
    window means: whether a chain had settled before its first saved packing."""
    labels = [f"taps {a}–{b - 1}" for a, b in zip(EQUILIBRATION_WINDOWS[:-1], EQUILIBRATION_WINDOWS[1:])]
    window = pd.cut(series["tap"], EQUILIBRATION_WINDOWS, right=False, labels=labels)
    per_chain = series.groupby(["gamma", "delta", "chain", window], observed=True)["phi"].mean().reset_index()
    table = per_chain.groupby(["gamma", "delta", "tap"], observed=True)["phi"].agg(["mean", "sem", "size"])
    table = table.reset_index().rename(columns={"tap": "taps", "mean": "phi", "sem": "phi_sem", "size": "chains"})
    table["taps"] = table["taps"].astype(str)
    return table


def cmd_tables(args: argparse.Namespace) -> None:
    data = Path(args.data)
    packings = pd.read_csv(data / "packings.csv.gz")
    discharges = pd.read_csv(data / "discharges.csv.gz")
    cells = pd.read_csv(data / "cells.csv") if (data / "cells.csv").exists() else None
    measures = measures_of(packings, discharges)
    measures.to_csv(data / "measures.csv", index=False, float_format="%.7g")
    gate = gate_of(measures)
    gate.to_csv(data / "gate.csv", index=False, float_format="%.7g")
    text = gate_text(gate, cells)
    if (data / "series.csv.gz").exists():
        settle = equilibration_of(pd.read_csv(data / "series.csv.gz"))
        settle.to_csv(data / "equilibration.csv", index=False, float_format="%.7g")
        wide = settle.assign(phi=[pm(v, e, 4) for v, e in zip(settle["phi"], settle["phi_sem"])])
        wide = wide.pivot(index=["gamma", "delta"], columns="taps", values="phi")
        order = [f"taps {a}–{b - 1}" for a, b in zip(EQUILIBRATION_WINDOWS[:-1], EQUILIBRATION_WINDOWS[1:])]
        wide = wide[[c for c in order if c in wide.columns]].fillna("").reset_index()
        text += "\nφ over windows of taps (mean of the chains ± their standard error):\n\n" + markdown(
            wide, index=False
        )
        text += "\n"
    (data / "report.txt").write_text(text)
    print(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the cells (resumable)")
    run.add_argument("out")
    run.add_argument("--chains", type=int, default=8, help="rounds: chains per (Γ, δ)")
    run.add_argument("--gammas", type=float, nargs="+", default=list(GAMMAS))
    run.add_argument("--deltas", type=float, nargs="+", default=list(DELTAS))
    report = sub.add_parser("report", help="collect the cells done into --data, then the tables")
    report.add_argument("out")
    report.add_argument("--data", default="docs/data/delta_gate")
    tables = sub.add_parser("tables", help="the tables from the committed data alone")
    tables.add_argument("--data", default="docs/data/delta_gate")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report, "tables": cmd_tables}[args.command](args)


if __name__ == "__main__":
    main()
