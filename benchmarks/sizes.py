"""The cost of a tap and a discharge of disks of several sizes under both kernels, beside
equal disks, measured side by side in one run (the machines are noisy: the ratios are the
figures to quote).

Usage: python benchmarks/sizes.py [--n N] [--reps R] [--ratios 1.2 1.4] [--gammas ...]

In the paper's box (width 24.78, one opening of D = 2.5 in the middle), for equal disks
and for each bidisperse mixture (``granjam.Bidisperse(ratio)``: small disks of diameter 1,
half of them ``ratio``), a packing of N disks is deposited and tapped ``--prepare`` times at
each Γ by the fast kernel. Then, alternating the mixtures, the Γ and the kernels repetition
by repetition, it times one tap at Γ of that packing and one discharge at D = 2.5 of the
tapped packing (``--discharges`` seeds) under each kernel (CPU time of the process, less
disturbed by other work on a shared machine than the wall clock), and prints the medians,
the plain kernel's time over the fast one's, the fast kernel's time beside equal disks' at
the same Γ, and a discharge's CPU time per disk out (its time follows its avalanche).
"""

from __future__ import annotations

import argparse
import statistics
import time

import granjam
from granjam import Model, Scene

KERNELS = ("plain", "fast")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1500)
    parser.add_argument("--width", type=float, default=granjam.paper.WIDTH)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--prepare", type=int, default=30, help="fast-kernel taps at Γ before the timings")
    parser.add_argument("--ratios", type=float, nargs="+", default=[1.2, 1.4])
    parser.add_argument("--gammas", type=float, nargs="+", default=[0.173, 0.447, 1.0])
    parser.add_argument("--discharges", type=int, default=4, help="discharges per repetition (seeds)")
    args = parser.parse_args()
    scene = Scene(args.width, openings=[2.5])
    mixtures: dict[str, granjam.Bidisperse | None] = {"equal": None}
    mixtures.update({f"ratio {r}": granjam.Bidisperse(r) for r in args.ratios})
    models = {k: Model(kernel=k) for k in KERNELS}
    packings = {}
    for name, sizes in mixtures.items():
        start = granjam.random_initial(args.n, scene=scene, seed=1, sizes=sizes)
        deposited = granjam.deposit(start, scene, model=models["fast"], seed=1)
        for gamma in args.gammas:
            p = deposited
            for k in range(args.prepare):
                p = granjam.tap(p, gamma, model=models["fast"], seed=k)
            packings[name, gamma] = p
    keys = [(name, gamma, kernel) for name in mixtures for gamma in args.gammas for kernel in KERNELS]
    times: dict[tuple[str, float, str], dict[str, list[float]]] = {
        k: {"tap": [], "discharge": [], "s": []} for k in keys
    }
    for rep in range(args.reps):
        for name, gamma, kernel in keys:
            model = models[kernel]
            t = time.process_time()
            tapped = granjam.tap(packings[name, gamma], gamma, model=model, seed=100 + rep)
            times[name, gamma, kernel]["tap"].append(time.process_time() - t)
            for d in range(args.discharges):
                t = time.process_time()
                out = granjam.discharge(tapped, model=model, seed=rep * args.discharges + d)
                times[name, gamma, kernel]["discharge"].append(time.process_time() - t)
                times[name, gamma, kernel]["s"].append(out.avalanche_size)
    med = {k: {m: statistics.median(v[m]) for m in ("tap", "discharge")} for k, v in times.items()}
    # A discharge's time follows its avalanche: its cost per disk out is the comparable figure.
    for k, v in times.items():
        med[k]["per_out"] = sum(v["discharge"]) / max(sum(v["s"]), 1)
    print(
        f"N = {args.n}, width {args.width}, {args.reps} repetitions after {args.prepare} fast taps at Γ, "
        f"{args.discharges} discharges each; medians of CPU seconds (p/f: plain over fast; f/eq: fast over "
        f"equal disks' fast); ms per disk out"
    )
    print(
        f"{'mixture':10s} {'Γ':>6s} | {'tap plain':>9s} {'tap fast':>9s} {'p/f':>5s} {'f/eq':>5s} | "
        f"{'dis plain':>9s} {'dis fast':>9s} | {'ms/out p':>8s} {'ms/out f':>8s} {'f/eq':>5s} | mean s"
    )
    for name in mixtures:
        for gamma in args.gammas:
            p, f, eq = med[name, gamma, "plain"], med[name, gamma, "fast"], med["equal", gamma, "fast"]
            s = statistics.mean(times[name, gamma, "fast"]["s"] + times[name, gamma, "plain"]["s"])
            print(
                f"{name:10s} {gamma:6.3f} | {p['tap']:9.3f} {f['tap']:9.3f} {p['tap'] / f['tap']:5.1f} "
                f"{f['tap'] / eq['tap']:5.2f} | {p['discharge']:9.3f} {f['discharge']:9.3f} | "
                f"{p['per_out'] * 1e3:8.2f} {f['per_out'] * 1e3:8.2f} {f['per_out'] / eq['per_out']:5.2f} | {s:.1f}"
            )


if __name__ == "__main__":
    main()
