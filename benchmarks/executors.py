"""Throughput of a small study sweep on the local executor against a Dask LocalCluster,
measured side by side in one run (alternating, repeated), with identical results checked.

Usage: python benchmarks/executors.py [--workers 2] [--repeats 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import pandas as pd

import granjam
from granjam import Model, StudySpec


def sweep() -> StudySpec:
    # 4 Γ, 1 chain each (the paper's protocol has one chain per Γ), 120 taps, 20
    # packings, 2 openings: about a minute of work on one core.
    return StudySpec(
        model=Model(discharge_delta="standard"),
        gammas=(0.316, 0.447, 1.0, 1.414),
        apertures=(2.0, 2.75),
        n=600,
        width=15.0,
        equilibration_taps=40,
        production_taps=80,
        save_every=4,
        replicas=1,
        seed=1,
        segment_taps=40,
        discharge_batch=10,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    spec = sweep()
    times: dict[str, list[float]] = {"local": [], f"LocalCluster({args.workers})": []}
    results = {}
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            for _ in range(args.repeats):
                for name in times:
                    folder = tempfile.mkdtemp()
                    start = time.perf_counter()
                    study = granjam.run_study(
                        folder, spec, threads=args.workers, client=None if name == "local" else client, progress=False
                    )
                    times[name].append(time.perf_counter() - start)
                    results[name] = study
    a, b = results.values()
    pd.testing.assert_frame_equal(a.discharges, b.discharges)
    pd.testing.assert_frame_equal(a.series, b.series)
    units = spec.units()
    print(f"{units} units ({len(spec.gammas)} Γ x {len(spec.segments())} segments + batches), results identical")
    for name, ts in times.items():
        best = min(ts)
        print(f"{name:>18}: best {best:6.1f} s of {len(ts)} ({units / best:.2f} units/s)")
    base = min(times["local"])
    other = min(times[f"LocalCluster({args.workers})"])
    print(f"LocalCluster / local throughput: {base / other:.2f}x")


if __name__ == "__main__":
    main()
