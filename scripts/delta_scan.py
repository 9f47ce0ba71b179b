"""A first look at the speed/accuracy trade in δ: φ, arches and ⟨s⟩ at D = 2.5 against
the step length, with the time per tap.

Usage: python scripts/delta_scan.py --gamma 1.0 --equilibration 30 --production 30 --out docs/data/delta_scan_gamma1.csv
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

import granjam


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gamma", type=float, default=1.0)
    ap.add_argument("--deltas", type=float, nargs="*", default=[0.2, 0.1, 0.05, 0.02, 0.01, 0.0062, 0.003])
    ap.add_argument("--equilibration", type=int, default=30)
    ap.add_argument("--production", type=int, default=30)
    ap.add_argument("--save-every", type=int, default=1)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = []
    for delta in args.deltas:
        t0 = time.perf_counter()
        ens = granjam.steady_state(
            args.gamma, delta=delta, equilibration_taps=args.equilibration, production_taps=args.production,
            save_every=args.save_every, seed=args.seed, threads=1,
        )
        per_tap = (time.perf_counter() - t0) / (args.equilibration + args.production + 1)
        s = ens.summary()
        jam = granjam.mean_avalanche(granjam.jamming(ensemble=ens, apertures=[2.5], threads=1))
        rows.append(dict(
            gamma=args.gamma, delta=delta, packings=len(ens.packings), phi=s["phi"], phi_sem=s["phi_sem"],
            arches_per_particle=s["arches_per_particle"], arches_per_particle_sem=s["arches_per_particle_sem"],
            mean_arch_size=s["mean_arch_size"], mean_arch_size_sem=s["mean_arch_size_sem"],
            s_D2_5=jam["s_mean"].iloc[0], s_D2_5_sem=jam["s_sem"].iloc[0], seconds_per_tap=per_tap,
        ))
        print(pd.Series(rows[-1]).to_string(), flush=True)
        if args.out:
            pd.DataFrame(rows).to_csv(args.out, index=False)
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
