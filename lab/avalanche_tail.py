"""Issue 10: where in the distribution of s the gap to Table 1 lies.

The paper reports p(s) only up to s = 100 and says that "larger avalanches of up to 1000
disks are observed" and that "⟨s⟩ is affected to a large extent by the rare large
avalanches". This script reads a run's discharges (one row per discharge, columns
gamma, D, s) and, for every (Γ, D), prints granjam's median, 90 % quantile, maximum and
the fraction of avalanches above 100, beside the paper's mean. It then asks what the
paper's mean would need if its avalanches up to 100 were distributed as granjam's:

    f_min = (⟨s⟩_paper − ⟨s | s ≤ 100⟩) / (N − ⟨s | s ≤ 100⟩)

is the smallest fraction of avalanches larger than 100 that brings the mean to the
paper's, even if every one of them emptied the whole box (N disks). Beside it is the
95 % upper limit of granjam's own fraction (the rule of three, 3/n, when none was seen).

    python lab/avalanche_tail.py docs/data/paper_unac2012/discharges.csv.gz
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

import granjam

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

TABLE1 = Path(granjam.__file__).parent / "data" / "unac2012_table1.csv"
N_DISKS = 1500
LARGE = 100  # the paper's p(s) stops here


def tail_table(discharges: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (gamma, aperture), g in discharges.groupby(["gamma", "D"]):
        s = g["s"].to_numpy()
        ref = paper[np.isclose(paper.gamma, gamma)]
        paper_s = ref[f"s_D{aperture:.2f}"].iloc[0] if len(ref) else np.nan
        large = s > LARGE
        small_mean = s[~large].mean()
        seen = large.mean()
        upper = 3 / len(s) if not large.any() else seen + 2 * np.sqrt(seen * (1 - seen) / len(s))
        f_min = max(0.0, (paper_s - small_mean) / (N_DISKS - small_mean))
        rows.append(
            {
                "Γ": f"{gamma:g}",
                "D": f"{aperture:g}",
                "n": len(s),
                "median": f"{np.median(s):g}",
                "q90": f"{np.quantile(s, 0.9):.0f}",
                "max": int(s.max()),
                "mean": f"{s.mean():.1f}",
                "paper": f"{paper_s:g}",
                f"P(s>{LARGE}) seen": f"{seen:.3f}",
                "95 % upper": f"{upper:.3f}",
                "paper needs ≥": f"{f_min:.3f}",
            }
        )
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("discharges", type=Path, help="CSV (or .csv.gz) with columns gamma, D, s")
    args = ap.parse_args()
    d = pd.read_csv(args.discharges)
    paper = pd.read_csv(TABLE1, comment="#")
    table = tail_table(d, paper)
    print(f"{args.discharges}: {len(d)} discharges; 'paper needs ≥' assumes granjam's p(s) for s ≤ {LARGE}\n")
    print(markdown(table, index=False))


if __name__ == "__main__":
    main()
