"""p(s) in the paper's box under each unjamming rule (issue 32, item 6, "the paper's open
question"): sequences of avalanches with recirculation at D = 2, 2.5 and 3, in many silos.

    python lab/ps_study.py run OUT [--workers 2 --worker K]   # resumable, unit by unit
    python lab/ps_study.py report OUT                          # the tables of the page
    (docs/notebook/sequences.md, "The paper's open question")

A unit is one silo's sequence in one cell (D, unjam rule). Silo ``j`` is
``granjam.random_initial(1500, 24.78, seed=1000 + j)`` deposited with the default model and
tapped ``TAPS`` times at Γ = 1 (the same silo in every cell, so the cells compare on the
same fillings); its sequence is ``granjam.flow(silo, D, unjam=rule, refill="recirculate",
avalanches=A[D], seed=…)`` with the seed named by (silo, D, rule). Each unit writes its
avalanche table (``units/D<D>_<rule>_s<j>.csv``, written whole or not at all) and a line of
``costs.csv`` (CPU seconds). Units run silo by silo across the cells, so a part of the run
covers every cell. Nothing here is part of the library.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

WIDTH = 24.78
N = 1500
TAPS = 100
APERTURES = (2.0, 2.5, 3.0)
RULES = ("remove", "blast", "tap")
AVALANCHES = {2.0: 1000, 2.5: 300, 3.0: 100}
"""Avalanches per silo in each cell: sized so that every cell costs about the same
(a D = 3 avalanche costs about 15 times a D = 2 one, measured 2026-12-24)."""
SILOS = 10


def units(silos: int):
    for j in range(silos):
        for d in APERTURES:
            for rule in RULES:
                yield j, d, rule


def unit_name(j: int, d: float, rule: str) -> str:
    return f"D{d:g}_{rule}_s{j}"


def silo(j: int):
    import granjam

    model = granjam.Model()
    p = granjam.deposit(granjam.random_initial(N, WIDTH, seed=1000 + j), WIDTH, model, seed=1000 + j)
    for k in range(TAPS):
        p = granjam.tap(p, gamma=1.0, model=model, seed=(1000 + j) * 1000 + k)
    return p, model


def run(
    out: Path, silos: int, workers: int, worker: int, apertures: tuple[float, ...] = APERTURES, reverse: bool = False
) -> None:
    import granjam

    (out / "units").mkdir(parents=True, exist_ok=True)
    cache: dict[int, object] = {}
    todo = list(enumerate(units(silos)))
    # A worker of the cheap cells alone can run the silos from the last one back, so
    # that it meets the round-robin workers only at the end (a unit both ran is written
    # whole by each, the same bits: the flow is deterministic).
    for n, (j, d, rule) in reversed(todo) if reverse else todo:
        if n % workers != worker or d not in apertures:
            continue
        path = out / "units" / f"{unit_name(j, d, rule)}.csv"
        if path.exists():
            continue
        if j not in cache:
            cache.clear()
            cache[j] = silo(j)
        p, model = cache[j]
        seed = int(j * 100 + APERTURES.index(d) * 10 + RULES.index(rule))
        start = time.process_time()
        f = granjam.flow(p, d, unjam=rule, refill="recirculate", avalanches=AVALANCHES[d], model=model, seed=seed)
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        t.insert(0, "silo", j)
        t.insert(1, "D", d)
        t.insert(2, "unjam", rule)
        t.insert(3, "flow_seed", seed)
        tmp = path.with_suffix(".tmp")
        t.to_csv(tmp, index=False)
        os.replace(tmp, path)
        with open(out / "costs.csv", "a") as c:
            c.write(f"{unit_name(j, d, rule)},{j},{d},{rule},{len(t)},{int(t['s'].sum())},{cpu:.3f}\n")
        # The opening the first layer leaves beside the outlet (the disks at rest on the
        # base never move under the flow, so it sets the flow: docs/notebook/sequences.md),
        # in the silo the flow started from and in the one it ended with.
        gaps = (granjam.first_layer_opening(p, d).gap, granjam.first_layer_opening(f.packing, d).gap)
        with open(out / "gaps.csv", "a") as c:
            c.write(f"{unit_name(j, d, rule)},{gaps[0]:.6f},{gaps[1]:.6f}\n")
        print(f"{unit_name(j, d, rule)}: {len(t)} avalanches, <s> {t['s'].mean():.1f}, {cpu:.0f} s", flush=True)


def load(out: Path) -> pd.DataFrame:
    files = sorted((out / "units").glob("*.csv*"))
    return pd.concat([pd.read_csv(f) for f in files], ignore_index=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--silos", type=int, default=SILOS)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--worker", type=int, default=0)
    r.add_argument("--apertures", type=float, nargs="*", default=list(APERTURES))
    r.add_argument("--reverse", action="store_true", help="the silos from the last one back")
    rep = sub.add_parser("report")
    rep.add_argument("out", type=Path)
    a = ap.parse_args()
    if a.cmd == "run":
        run(a.out, a.silos, a.workers, a.worker, tuple(a.apertures), a.reverse)
    else:
        report(a.out)


HAZARD_EDGES = (0, 3, 10, 30, 100, 10**9)


def steady(t: pd.DataFrame) -> pd.DataFrame:
    """Each silo's avalanches after its own MSER-5 transient, the silos stacked."""
    from granjam.flowing import mser_truncation

    parts = [g.iloc[mser_truncation(g["s"]) :] for _, g in t.groupby("silo", sort=True)]
    return pd.concat(parts, ignore_index=True)


def cell_rows(t: pd.DataFrame) -> dict:
    """One cell's answers from its silos' steady avalanches."""
    from granjam.stats import hazard, lag_correlation, tail_test

    st = steady(t)
    jammed = (st["ended"] == "jammed").to_numpy()
    means = st.groupby("silo")["s"].mean()
    row = {
        "avalanches": len(t),
        "steady": len(st),
        "silos": int(st["silo"].nunique()),
        "ran out": int((~jammed).sum()),
        "<s>": float(st["s"].mean()),
        # Between silos: each silo's mean one value (the fillings differ, the
        # avalanches of one silo are not independent of its filling).
        "<s> err (silos)": float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) > 1 else np.nan,
        "silo means min-max": f"{means.min():.1f}–{means.max():.1f}",
        "s = 0": int((st["s"] == 0).sum()),
    }
    corr = lag_correlation(st["s"].to_numpy(), lags=(1,), groups=st["silo"].to_numpy())
    row["r(1)"] = float(corr["correlation"].iloc[0])
    row["r(1) err"] = float(corr["correlation_err"].iloc[0])
    h = hazard(st["s"].to_numpy(), jammed, HAZARD_EDGES, groups=(st["silo"] * 10**6 + st.index // 10).to_numpy())
    # Jams per 1000 disks at risk in each bin of the disks out since the restart.
    for _, b in h.iterrows():
        key = f"h[{int(b['k_from'])},"
        row[key] = f"{1000 * b['hazard']:.0f} ± {1000 * b['hazard_err']:.0f}" if b["trials"] else "–"
    # The tail test, pooled over the silos and silo by silo: a mixture of exponentials of
    # different means (silos of different first layers) has a heavier tail than any one.
    try:
        pooled = tail_test(st["s"].to_numpy(), jammed=jammed)
        row["pooled R"], row["pooled p"], row["pooled xmin"] = pooled.R, pooled.p, pooled.xmin
        row["pooled verdict"] = pooled.preferred()
    except ValueError as e:
        row["pooled verdict"] = f"no test ({e})"
    verdicts = []
    for _, g in st.groupby("silo"):
        try:
            verdicts.append(tail_test(g["s"].to_numpy(), jammed=(g["ended"] == "jammed").to_numpy()).preferred())
        except ValueError:
            verdicts.append("no test")
    row["per silo (exp/pl/neither/no test)"] = "/".join(
        str(verdicts.count(v)) for v in ("exponential", "power_law", "neither", "no test")
    )
    return row


def start_gaps(out: Path, silos: list[int]) -> pd.DataFrame:
    """The opening the first layer of each silo leaves at each D (``tools/first_layer.py``)."""
    from first_layer import start_gaps as gaps

    return gaps(out, silos, silo, APERTURES, recipe=f"N={N}, W={WIDTH}, taps={TAPS}")


def by_silo(out: Path, t: pd.DataFrame) -> pd.DataFrame:
    """Each silo's steady ⟨s⟩ in each cell beside the gap its first layer leaves: at the
    start (every unit) and at the end (the units run since the gaps were recorded)."""
    gaps = start_gaps(out, sorted(t["silo"].unique()))
    end = out / "gaps.csv"
    ends = (
        # A unit two workers both ran is there twice, with the same gaps: the last kept.
        pd.read_csv(end, names=["unit", "gap_start", "gap_end"])
        .drop_duplicates("unit", keep="last")
        .set_index("unit")["gap_end"]
        if end.exists()
        else pd.Series(dtype=float)
    )
    rows = []
    for (d, rule, j), g in t.groupby(["D", "unjam", "silo"]):
        st = steady(g)
        rows.append(
            {
                "D": d,
                "unjam": rule,
                "silo": j,
                "<s>": float(st["s"].mean()),
                "gap at start": float(gaps[(gaps["silo"] == j) & (gaps["D"] == d)]["gap"].iloc[0]),
                "gap at end": float(ends.get(unit_name(j, d, rule), np.nan)),
            }
        )
    return pd.DataFrame(rows)


def report(out: Path) -> None:
    from mdtable import markdown

    t = load(out)
    rows = []
    for d in APERTURES:
        for rule in RULES:
            cell = t[(t["D"] == d) & (t["unjam"] == rule)]
            if len(cell):
                rows.append({"D": d, "unjam": rule, **cell_rows(cell)})
    frame = pd.DataFrame(rows)
    frame.to_csv(out / "summary.csv", index=False)
    print(markdown(frame, index=False, floatfmt=".3g"))
    silos = by_silo(out, t)
    silos.to_csv(out / "by_silo.csv", index=False)
    print()

    # How much of the spread between silos the first layer's gap explains: the rank
    # correlation of each silo's ⟨s⟩ with its gap at the start, per cell.
    def spearman(g: pd.DataFrame, column: str) -> float:
        g = g.dropna(subset=[column])
        return g["<s>"].rank().corr(g[column].rank()) if len(g) > 2 else np.nan

    corr = silos.groupby(["D", "unjam"]).apply(
        lambda g: pd.Series(
            {
                "Spearman(<s>, gap at start)": spearman(g, "gap at start"),
                "Spearman(<s>, gap at end)": spearman(g, "gap at end"),
                "silos with a gap at end": int(g["gap at end"].notna().sum()),
            }
        ),
        include_groups=False,
    )
    print(markdown(corr.reset_index(), index=False, floatfmt=".2f"))
    costs = pd.read_csv(out / "costs.csv", names=["unit", "silo", "D", "unjam", "avalanches", "disks", "cpu_s"])
    # A unit two workers both ran (the same flow, bit for bit) is counted once.
    costs = costs.drop_duplicates("unit", keep="last")
    c = costs.groupby(["D", "unjam"])[["avalanches", "disks", "cpu_s"]].sum()
    c["ms per avalanche"] = 1000 * c["cpu_s"] / c["avalanches"]
    c["ms per disk out"] = 1000 * c["cpu_s"] / c["disks"].clip(lower=1)
    c["CPU-h per 10^4 avalanches"] = c["ms per avalanche"] * 10**4 / 3.6e6
    print()
    print(markdown(c.round(2)))


if __name__ == "__main__":
    main()
