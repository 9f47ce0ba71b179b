"""Whole-run benchmarks, measured side by side in one run (these machines are noisy, so
the ratios are the figures to quote, not the absolute times).

Usage: python benchmarks/run.py [--quick]

Prints, each measured in this run:
1. the Rust (plain) kernel against the pure-Python reference on a small system;
2. the fast kernel against the plain kernel, alternating the two: a deposit of 1500
   disks, one tap at Γ = 0.447, 1.0 and 1.414 (from packings tapped 40 times at that
   Γ), and discharges at D = 2.5;
3. replicas on 1 against 2 threads;
4. the cost of the paper's protocol (Table 1: 8 Γ, 6001 taps each, 500 discharges at
   each of 4 openings) extrapolated from the fast kernel's measured times;
5. the peak memory of the process after holding a paper-sized ensemble (500 packings).
"""

from __future__ import annotations

import argparse
import platform
import resource
import statistics
import time

import granjam
import granjam.reference
from granjam.reproduce import PAPER_GAMMAS

WIDTH = 24.78


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def side_by_side(label, run, repeat):
    """Median times of ``run("plain")`` and ``run("fast")``, alternated, and their ratio."""
    times = {"plain": [], "fast": []}
    for _ in range(repeat):
        for kernel in ("plain", "fast"):
            t = time.perf_counter()
            run(kernel)
            times[kernel].append(time.perf_counter() - t)
    plain, fast = statistics.median(times["plain"]), statistics.median(times["fast"])
    print(f"{label}: plain {plain:.3f} s, fast {fast:.3f} s, ratio {plain / fast:.1f}x", flush=True)
    return plain, fast


def tapped(gamma, taps=40, seed=2):
    p = granjam.deposit(granjam.random_initial(1500, WIDTH, seed=seed), WIDTH, seed=seed)
    for s in range(taps):
        p = granjam.tap(p, gamma, seed=1000 + s)
    return p


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    rep = 1 if args.quick else 3
    print(f"granjam benchmarks on {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}, {time.strftime('%Y-%m-%d')}")

    # 1. Rust against the reference kernel, same input, same result.
    pos = granjam.random_initial(60, 8.0, seed=1)
    t_ref, ref = timed(lambda: granjam.reference.deposit(pos, 8.0, delta=0.0062, seed=1), 1)
    t_rust, rust = timed(lambda: granjam.deposit(pos, 8.0, delta=0.0062, seed=1, kernel="plain"), rep * 5)
    assert ref == rust, "kernels disagree"
    print(f"deposit 60 disks (W=8, delta=0.0062): reference {t_ref:.3f} s, Rust plain {t_rust * 1e3:.2f} ms, ratio {t_ref / t_rust:.0f}x")

    # 2. Fast against plain on the paper's box.
    start = granjam.random_initial(1500, WIDTH, seed=3)
    side_by_side("deposit 1500 disks from a random placement (packing 0.35)",
                 lambda k: granjam.deposit(start, WIDTH, seed=3, kernel=k), rep)
    for g in (0.447, 1.0, 1.414):
        p = tapped(g)
        side_by_side(f"one tap, 1500 disks, gamma={g}", lambda k: granjam.tap(p, g, seed=9, kernel=k), rep)
    packings = [tapped(1.0, taps=40 + i) for i in range(5)]
    plain, fast = side_by_side(
        "10 discharges at D=2.5 (5 packings at gamma=1.0, 2 seeds)",
        lambda k: granjam.discharges(packings * 2, [2.5], seed=4, threads=1, kernel=k), max(1, rep - 1),
    )

    # 3. Replicas on 1 and 2 threads: same results, throughput ratio.
    kw = dict(n=1500, width=WIDTH, equilibration_taps=2, production_taps=8, save_every=2, replicas=4, seed=5)
    t1, a = timed(lambda: granjam.steady_state(1.0, threads=1, **kw), 1)
    t2, b = timed(lambda: granjam.steady_state(1.0, threads=2, **kw), 1)
    assert a.packings == b.packings, "thread count changed the results"
    print(f"4 replicas x 11 deposits (fast, gamma=1.0): 1 thread {t1:.2f} s, 2 threads {t2:.2f} s, throughput ratio {t1 / t2:.2f}")

    # 4. The paper's protocol at the fast kernel's measured speed.
    total_tap = 0.0
    for g in PAPER_GAMMAS:
        p = tapped(g, taps=20)
        t, _ = timed(lambda: [granjam.tap(p, g, seed=s) for s in range(5)], 1)
        total_tap += t / 5
        print(f"  fast tap at gamma={g}: {t / 5:.3f} s", flush=True)
    t_dis = fast / 10
    core_hours = (6001 * total_tap + len(PAPER_GAMMAS) * 4 * 500 * t_dis) / 3600
    print(f"paper protocol (8 gammas x 6001 taps + 8 x 4 x 500 discharges at {t_dis:.3f} s): {core_hours:.2f} core-hours "
          f"({6001 * total_tap / 3600:.2f} in taps)")

    # 5. Memory of a paper-sized ensemble: 500 saved packings of 1500 disks.
    if not args.quick:
        ens = granjam.steady_state(0.173, equilibration_taps=0, production_taps=500, save_every=1, seed=6)
        print(f"500 saved packings held: {len(ens.packings)}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory of this process: {peak:.0f} MB")


if __name__ == "__main__":
    main()
