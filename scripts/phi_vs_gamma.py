"""Steady-state packing fraction and arches against Γ, compared with the paper's Table 1.

Usage: python scripts/phi_vs_gamma.py --equilibration 200 --production 200 --out docs/data/phi_gamma.csv [--gammas 0.173 0.447]
The paper's protocol is --equilibration 1000 --production 5000 --save-every 10.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

import granjam

PAPER = Path(__file__).resolve().parents[1].parent / "shared" / "reference-data" / "unac2012_table1.csv"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gammas", type=float, nargs="*", default=[0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414])
    ap.add_argument("--equilibration", type=int, default=1000)
    ap.add_argument("--production", type=int, default=5000)
    ap.add_argument("--save-every", type=int, default=10)
    ap.add_argument("--replicas", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--delta", type=float, default=0.0062)
    ap.add_argument("--scale-from", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=2012)
    ap.add_argument("--out", default="docs/data/phi_gamma.csv")
    args = ap.parse_args()
    rows = []
    for g in args.gammas:
        t0 = time.perf_counter()
        ens = granjam.steady_state(
            g, equilibration_taps=args.equilibration, production_taps=args.production, save_every=args.save_every,
            replicas=args.replicas, seed=args.seed, delta=args.delta, threads=args.threads, scale_from=args.scale_from,
        )
        elapsed = time.perf_counter() - t0
        prod = ens.production()
        s = ens.summary()
        stats = granjam.arch_statistics(ens.packings)
        row = dict(
            gamma=g, taps=args.equilibration + args.production, replicas=args.replicas, saved=len(ens.packings),
            phi=prod["phi"].mean(), phi_sem_saved=s["phi_sem"],
            arches_per_particle=s["arches_per_particle"], arches_per_particle_sem=s["arches_per_particle_sem"],
            mean_arch_size=stats.summary["mean_arch_size_over_arches"], mean_arch_size_sem=s["mean_arch_size_sem"],
            seconds_per_tap=elapsed / (args.replicas * (args.equilibration + args.production + 1)),
        )
        rows.append(row)
        print(pd.Series(row).to_string(), flush=True)
        pd.DataFrame(rows).to_csv(args.out, index=False)
    df = pd.DataFrame(rows)
    if PAPER.exists():
        paper = pd.read_csv(PAPER, comment="#")[["gamma", "phi"]].rename(columns={"phi": "phi_paper"})
        df = df.merge(paper, on="gamma", how="left")
    df.to_csv(args.out, index=False)
    print(df.to_string(index=False))


if __name__ == "__main__":
    main()
