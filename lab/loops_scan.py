"""Issue 10, refinement: Monte Carlo loops within the text's "about 20" (15, 20, 30), crossed
with both readings of the roll arc, at the transition (Γ = 0.387 and 0.447), with
independent replicas so that the between-chain scatter is measured, not assumed.

    python lab/loops_scan.py run OUT
    python lab/loops_scan.py report OUT

Each cell (loops, roll_arc, Γ) runs REPLICAS chains of 300 + 800 taps, a packing every
4 (200 per chain); a chain's φ is its mean over its saved packings. The cell's error is
the standard error over its chains (between-chain scatter, which at the transition
exceeds the block errors of one chain: docs/notebook/rules-study.md).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Model

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

LOOPS = (15, 20, 30)
ROLL_ARCS = ("centre", "contact")
GAMMAS = (0.387, 0.447)
REPLICAS = 3
PROTOCOL = dict(equilibration_taps=300, production_taps=800, save_every=4)
SEED = 4242


def run(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for loops, arc, gamma in itertools.product(LOOPS, ROLL_ARCS, GAMMAS):
        path = out / f"loops{loops}_{arc}_g{gamma:g}.csv"
        if path.exists():
            continue
        model = Model(mc_loops=loops, roll_arc=arc)
        c0 = time.process_time()
        ens = granjam.steady_state(gamma, replicas=REPLICAS, seed=SEED, model=model, threads=1, **PROTOCOL)
        rows = ens.series.merge(ens.saved, on=["replica", "tap"])
        rows = rows.assign(mc_loops=loops, roll_arc=arc, gamma=gamma, cpu_s=time.process_time() - c0)
        rows[
            ["mc_loops", "roll_arc", "gamma", "replica", "tap", "phi", "arches_per_particle", "mean_arch_size", "cpu_s"]
        ].to_csv(path, index=False)
        print(f"{path.name}: φ = {rows.phi.mean():.4f}, {time.process_time() - c0:.0f} s CPU", flush=True)


def report(out: Path) -> pd.DataFrame:
    data = pd.concat([pd.read_csv(p) for p in sorted(out.glob("loops*.csv"))], ignore_index=True)
    chains = data.groupby(["mc_loops", "roll_arc", "gamma", "replica"])["phi"].mean().reset_index()
    cells = chains.groupby(["mc_loops", "roll_arc", "gamma"])["phi"].agg(["mean", "std", "count"]).reset_index()
    cells["sem"] = cells["std"] / np.sqrt(cells["count"])
    cells.to_csv(out / "cells.csv", index=False)
    cells["txt"] = [f"{m:.4f} ± {e:.4f}" for m, e in zip(cells["mean"], cells["sem"])]
    print("φ (bulk), mean over replicas ± its standard error (between-chain scatter)\n")
    print(markdown(cells.pivot_table(index=["roll_arc", "mc_loops"], columns="gamma", values="txt", aggfunc="first")))
    wide = cells.pivot_table(index=["roll_arc", "mc_loops"], columns="gamma", values="mean")
    err = cells.pivot_table(index=["roll_arc", "mc_loops"], columns="gamma", values="sem")
    drop = wide[GAMMAS[0]] - wide[GAMMAS[1]]
    drop_err = np.hypot(err[GAMMAS[0]], err[GAMMAS[1]])
    print("\ndrop φ(0.387) − φ(0.447):\n")
    print(markdown(pd.DataFrame({"drop": drop.round(4), "err": drop_err.round(4)})))
    print(f"\nCPU: {data.groupby(['mc_loops', 'roll_arc', 'gamma'])['cpu_s'].first().sum() / 60:.1f} min")
    return cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    run(args.out) if args.what == "run" else report(args.out)


if __name__ == "__main__":
    main()
