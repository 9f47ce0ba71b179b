"""The ``granjam`` command line."""

from __future__ import annotations

import argparse
import sys
import time


def _demo(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import granjam

    positions = granjam.random_initial(args.n, args.width, seed=args.seed)
    start = time.perf_counter()
    packing, info = granjam.deposit(positions, args.width, delta=args.delta, seed=args.seed, stats=True)
    elapsed = time.perf_counter() - start
    packing.check_deposited()
    window = granjam.bulk_window(packing)
    phi = granjam.packing_fraction(packing)
    print(f"deposited {len(packing)} disks in a box {args.width} wide, delta={args.delta}: {elapsed:.3f} s")
    print(f"moves: {info['moves']:,} ({info['falls']:,} falls, {info['rolls']:,} rolls, {info['sweeps']:,} sweeps)")
    print(f"packing fraction in the bulk window x=[{window[0]:.2f}, {window[1]:.2f}] y=[{window[2]:.2f}, {window[3]:.2f}]: {phi:.4f}")
    ax = granjam.plots.plot_packing(packing, window=window)
    ax.set_title(f"N={len(packing)}, delta={args.delta}, phi={phi:.4f}")
    ax.figure.savefig(args.out, dpi=150, bbox_inches="tight")
    plt.close(ax.figure)
    print(f"picture saved to {args.out}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from . import reproduce

    for g in args.gammas:
        t = time.perf_counter()
        folder = reproduce.run_gamma(
            g, args.out, apertures=args.apertures, n=args.n, width=args.width, delta=args.delta,
            equilibration_taps=args.equilibration, production_taps=args.production, save_every=args.save_every,
            replicas=args.replicas, seed=args.seed, threads=args.threads, discharge_delta=args.discharge_delta,
        )
        print(f"gamma={g:g}: {time.perf_counter() - t:.0f} s -> {folder}", flush=True)
    return _report(args)


def _report(args: argparse.Namespace) -> int:
    import pandas as pd

    from . import reproduce

    tables = reproduce.report(args.out)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        for name, table in tables.items():
            print(f"\n== {name} ==")
            print(table.to_string(index=False))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="granjam", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="deposit disks from a random placement, print time and packing fraction, save a picture")
    demo.add_argument("--n", type=int, default=1500)
    demo.add_argument("--width", type=float, default=24.78)
    demo.add_argument("--delta", type=float, default=0.0062)
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--out", default="packing.png")
    demo.set_defaults(run=_demo)
    from .jamming import PAPER_APERTURES
    from .reproduce import PAPER_GAMMAS

    rep = sub.add_parser("reproduce", help="the paper's study: steady states, discharges, Table 1 and figures (paper protocol by default)")
    rep.add_argument("--out", default="granjam-study")
    rep.add_argument("--gammas", type=float, nargs="+", default=list(PAPER_GAMMAS))
    rep.add_argument("--apertures", type=float, nargs="+", default=list(PAPER_APERTURES))
    rep.add_argument("--n", type=int, default=1500)
    rep.add_argument("--width", type=float, default=24.78)
    rep.add_argument("--delta", type=float, default=0.0062)
    rep.add_argument("--discharge-delta", type=float, default=None, help="step of the discharges (default: --delta)")
    rep.add_argument("--equilibration", type=int, default=1000)
    rep.add_argument("--production", type=int, default=5000)
    rep.add_argument("--save-every", type=int, default=10)
    rep.add_argument("--replicas", type=int, default=1)
    rep.add_argument("--seed", type=int, default=0)
    rep.add_argument("--threads", type=int, default=None)
    rep.set_defaults(run=_reproduce)
    r = sub.add_parser("report", help="tables and figures of a study folder written by 'reproduce'")
    r.add_argument("out")
    r.set_defaults(run=_report)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
