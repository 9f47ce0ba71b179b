"""Whole-run benchmarks, measured side by side in one run (these machines are noisy, so
the ratios are the figures to quote, not the absolute times).

Usage: python benchmarks/run.py [--quick]
Prints: the Rust kernel against the pure-Python reference on a small system; one tap of
1500 disks at Γ = 0.447 and 1.0; one discharge at D = 2.5; replicas on 1 against 2
threads; the peak memory of the process.
"""

from __future__ import annotations

import argparse
import platform
import resource
import statistics
import time

import granjam
import granjam.reference

WIDTH = 24.78


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    rep = 1 if args.quick else 3
    print(f"granjam benchmarks on {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}, {time.strftime('%Y-%m-%d')}")

    # 1. Rust against the reference kernel, same input, same result.
    pos = granjam.random_initial(60, 8.0, seed=1)
    t_ref, ref = timed(lambda: granjam.reference.deposit(pos, 8.0, delta=0.0062, seed=1), 1)
    t_rust, rust = timed(lambda: granjam.deposit(pos, 8.0, delta=0.0062, seed=1), rep * 5)
    assert ref == rust, "kernels disagree"
    print(f"deposit 60 disks (W=8, delta=0.0062): reference {t_ref:.3f} s, Rust {t_rust * 1e3:.2f} ms, ratio {t_ref / t_rust:.0f}x")

    # 2. Deposit, tap and discharge on the paper's box.
    start = granjam.deposit(granjam.random_initial(1500, WIDTH, seed=2), WIDTH, seed=2)
    t_dep, _ = timed(lambda: granjam.deposit(granjam.random_initial(1500, WIDTH, seed=3), WIDTH, seed=3), rep)
    print(f"deposit 1500 disks from a random placement (packing 0.35): {t_dep:.3f} s")
    tapped = start
    for s in range(5):
        tapped = granjam.tap(tapped, 0.447, seed=s)
    for g in (0.447, 1.0):
        t, _ = timed(lambda: granjam.tap(tapped, g, seed=9), rep)
        print(f"one tap, 1500 disks, gamma={g}: {t:.3f} s")
    t, results = timed(lambda: [granjam.discharge(tapped, 2.5, seed=s) for s in range(10)], 1)
    print(f"one discharge at D=2.5 (mean of 10): {t / 10 * 1e3:.1f} ms, mean s = {statistics.mean(r.avalanche_size for r in results):.1f}")

    # 3. Replicas on 1 and 2 threads: same results, throughput ratio.
    kw = dict(n=1500, width=WIDTH, equilibration_taps=2, production_taps=4, save_every=2, replicas=4, seed=5)
    t1, a = timed(lambda: granjam.steady_state(0.447, threads=1, **kw), 1)
    t2, b = timed(lambda: granjam.steady_state(0.447, threads=2, **kw), 1)
    assert a.packings == b.packings, "thread count changed the results"
    print(f"4 replicas x 7 deposits: 1 thread {t1:.2f} s, 2 threads {t2:.2f} s, throughput ratio {t1 / t2:.2f}")

    # 4. Memory of a paper-sized ensemble: 500 saved packings of 1500 disks.
    if not args.quick:
        ens = granjam.steady_state(0.173, equilibration_taps=0, production_taps=500, save_every=1, seed=6)
        print(f"500 saved packings held: {len(ens.packings)}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory of this process: {peak:.0f} MB")


if __name__ == "__main__":
    main()
