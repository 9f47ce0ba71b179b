"""Sequences of avalanches in a small silo (issue 32, first figures): ⟨s⟩ ± block error
after the transient and the CPU time per avalanche under each unjamming rule, with
recirculation, at one opening.

    python lab/flow_sequences.py run docs/data/flow_sequences --avalanches 400
    python lab/flow_sequences.py report docs/data/flow_sequences

``run`` deposits one silo (N disks, a box W wide, the default model), taps it once at
Γ = 1 and runs one flow per rule from it, writing each flow's avalanche table
(``<rule>.csv``) and a summary (``summary.csv``); ``report`` prints the summary as a
Markdown table. Nothing here is part of the library.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))


def run(out: Path, n: int, width: float, aperture: float, avalanches: int, rules: list[str], seed: int) -> None:
    import granjam

    out.mkdir(parents=True, exist_ok=True)
    model = granjam.Model()
    packing = granjam.deposit(granjam.random_initial(n, width, seed=seed), width, model, seed=seed)
    packing = granjam.tap(packing, gamma=1.0, model=model, seed=seed + 1)
    rows = []
    for rule in rules:
        start = time.process_time()
        f = granjam.flow(packing, aperture, unjam=rule, avalanches=avalanches, model=model, seed=seed + 2)
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        t.to_csv(out / f"{rule}.csv", index=False)
        mean, sem = f.mean_avalanche(block=20)
        rows.append(
            {
                "unjam": rule,
                "n": n,
                "width": width,
                "D": aperture,
                "avalanches": len(t),
                "transient": f.transient,
                "mean_s": mean,
                "sem_s": sem,
                "median_s": float(f.steady["s"].median()),
                "zero_s": int((f.steady["s"] == 0).sum()),
                "ran_out": int((f.steady["ended"] == "ran_out").sum()),
                "mean_time": float(f.steady["time"].mean()),
                "cpu_s": cpu,
                "cpu_ms_per_avalanche": 1000 * cpu / len(t),
                "cpu_ms_per_disk": 1000 * cpu / max(int(t["s"].sum()), 1),
                "lag1_corr": float(np.corrcoef(f.steady["s"].iloc[:-1], f.steady["s"].iloc[1:])[0, 1]),
            }
        )
        print(f"{rule}: {f}, <s> = {mean:.2f} ± {sem:.2f}, {cpu:.1f} s CPU", flush=True)
    pd.DataFrame(rows).to_csv(out / "summary.csv", index=False)


def report(out: Path) -> None:
    from mdtable import markdown

    t = pd.read_csv(out / "summary.csv")
    rows = [
        [
            r.unjam,
            f"{r.avalanches}",
            f"{r.transient}",
            f"{r.mean_s:.1f} ± {r.sem_s:.1f}",
            f"{r.median_s:.0f}",
            f"{r.zero_s}",
            f"{r.lag1_corr:.2f}",
            f"{r.mean_time:.1f}",
            f"{r.cpu_ms_per_avalanche:.0f}",
            f"{r.cpu_ms_per_disk:.1f}",
        ]
        for r in t.itertuples()
    ]
    header = ["unjam", "avalanches", "transient", "⟨s⟩ ± block sem", "median s", "s = 0", "lag-1 corr.",
              "⟨time⟩ (δ·sweeps)", "CPU ms / avalanche", "CPU ms / disk out"]  # fmt: skip
    print(markdown(pd.DataFrame(rows, columns=header), index=False))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one flow per rule and write the tables")
    r.add_argument("out", type=Path)
    r.add_argument("--n", type=int, default=300)
    r.add_argument("--width", type=float, default=10.0)
    r.add_argument("--aperture", type=float, default=3.0)
    r.add_argument("--avalanches", type=int, default=400)
    r.add_argument("--rules", nargs="+", default=["remove", "blast", "tap"])
    r.add_argument("--seed", type=int, default=1)
    p = sub.add_parser("report", help="print the summary as a Markdown table")
    p.add_argument("out", type=Path)
    args = parser.parse_args(argv)
    if args.command == "run":
        run(args.out, args.n, args.width, args.aperture, args.avalanches, args.rules, args.seed)
    else:
        report(args.out)


if __name__ == "__main__":
    main()
