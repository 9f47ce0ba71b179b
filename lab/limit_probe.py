"""Issue 13, item 4: is the δ → 0 limit of the stepped deposition a well-defined flow?

The stepped kernels move the unstable disks one at a time, in sweeps whose order is
random (the seed). If the lockstep dynamics has a limit as δ → 0, the final packing of a
given starting configuration must stop depending on the order: the difference between
two seeds' final packings must go to zero with δ. If it stays finite, the order within a
sweep still decides something at every δ (a disk resting on a moving disk, a tie
between contacts), and the limit is not a flow that an event-driven kernel could follow
without a rule the stepped kernel does not have.

For each scene (fixed starting centres) and each δ, the plain kernel deposits the same
start with SEEDS seeds; for every pair of seeds the script measures the root mean square
distance between the same disk's final centres, and the fraction of disks whose final
centres differ by more than 0.1 (a different contact choice, not round-off). It also
gives the distance of the seed-averaged φ from the smallest δ's.

    python lab/limit_probe.py run OUT      # resumable, one CSV per (scene, δ)
    python lab/limit_probe.py report OUT

The plain kernel is deterministic, so ``run`` rebuilds the per-(scene, δ) files bit for
bit; ``docs/data/limit_probe`` keeps only ``summary.csv``, ``perturbed.csv`` and the
report.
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

DELTAS = (0.02, 0.01, 0.005, 0.0025, 0.00125, 0.000625, 0.0003125, 0.00015625)
SEEDS = 6
FAR = 0.1  # a final centre this far from the other seed's is a different outcome


def scenes() -> dict[str, tuple[np.ndarray, float]]:
    """Starting centres and box width of each scene."""
    out = {}
    # Three disks dropped as a leaning stack: the upper two land on disks that are still
    # moving, the case the issue calls hard.
    out["stack3"] = (np.array([[2.0, 1.5], [2.35, 2.6], [2.8, 3.7]]), 5.0)
    # Ten disks in a leaning column: a chain of disks on moving supports.
    col = np.array([[3.0 + 0.3 * np.sin(1.7 * i), 1.0 + 1.05 * i] for i in range(10)])
    out["column10"] = (col, 6.0)
    # Random pours (the deposition of a tap, in small): 60 disks in W = 8, 300 in W = 15.
    out["pour60"] = (granjam.random_initial(60, 8.0, seed=11), 8.0)
    out["pour300"] = (granjam.random_initial(300, 15.0, seed=12), 15.0)
    # Pours of 100 and 150 disks, to see where convergence stops.
    out["pour100"] = (granjam.random_initial(100, 8.0, seed=21), 8.0)
    out["pour150a"] = (granjam.random_initial(150, 10.0, seed=22), 10.0)
    out["pour150b"] = (granjam.random_initial(150, 10.0, seed=23), 10.0)
    # The same 300 disks in the middle of a box of width 40: the pile never reaches a
    # wall, so no disk rests at x = 0.5 exactly (a wall column, where a disk exactly
    # above its pivot rolls by a coin from the random stream).
    out["pour300_nowalls"] = (granjam.random_initial(300, 15.0, seed=12) + [12.5, 0.0], 40.0)
    # The paper's box: the first deposition of a study.
    out["pour1500"] = (granjam.random_initial(1500, 24.78, seed=13), 24.78)
    return out


def run(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for (name, (start, width)), delta in itertools.product(scenes().items(), DELTAS):
        path = out / f"{name}_d{delta:g}.csv"
        if path.exists():
            continue
        model = Model(kernel="plain", delta=delta)
        rows = []
        c0 = time.process_time()
        for seed in range(SEEDS):
            p = granjam.deposit(start, width, model, seed=seed)
            for i, (x, y) in enumerate(p.positions):
                rows.append((name, delta, seed, i, x, y))
        frame = pd.DataFrame(rows, columns=["scene", "delta", "seed", "disk", "x", "y"])
        frame["cpu_s"] = time.process_time() - c0
        frame.to_csv(path, index=False)
        print(f"{path.name}: {time.process_time() - c0:.1f} s CPU", flush=True)
    run_perturbed(out)


PERTURBED = dict(scene="pour300", deltas=(0.005, 0.000625), eps=(1e-6, 1e-9, 1e-12), disks=(3, 10, 17))


def run_perturbed(out: Path) -> None:
    """At a fixed seed, move one starting centre by eps: how far do the final centres
    move? (Whether the order dependence is continuous chaos or discrete choices.)"""
    path = out / "perturbed.csv"
    if path.exists():
        return
    start, width = scenes()[PERTURBED["scene"]]
    rows = []
    for delta in PERTURBED["deltas"]:
        model = Model(kernel="plain", delta=delta)
        base = granjam.deposit(start, width, model, seed=0).positions
        for eps, disk in itertools.product(PERTURBED["eps"], PERTURBED["disks"]):
            moved = start.copy()
            moved[disk, 0] += eps
            dist = np.linalg.norm(granjam.deposit(moved, width, model, seed=0).positions - base, axis=1)
            rows.append((PERTURBED["scene"], delta, eps, disk, dist.max(), np.mean(dist > FAR)))
    frame = pd.DataFrame(rows, columns=["scene", "delta", "eps", "disk", "max_shift", "far"])
    frame.to_csv(path, index=False)


def summarise(frame: pd.DataFrame) -> dict:
    pos = {s: g.sort_values("disk")[["x", "y"]].to_numpy() for s, g in frame.groupby("seed")}
    rms, far = [], []
    for a, b in itertools.combinations(sorted(pos), 2):
        dist = np.linalg.norm(pos[a] - pos[b], axis=1)
        rms.append(np.sqrt(np.mean(dist**2)))
        far.append(np.mean(dist > FAR))
    height = np.mean([p[:, 1].max() for p in pos.values()])
    # Distinct outcomes: seeds grouped when no disk of one ends FAR from its place in the
    # other (a few classes mean a few order-decided choices, not a diffuse scatter).
    classes: list[np.ndarray] = []
    for p in pos.values():
        if not any(np.all(np.linalg.norm(p - c, axis=1) <= FAR) for c in classes):
            classes.append(p)
    return dict(rms=np.mean(rms), rms_max=np.max(rms), far=np.mean(far), outcomes=len(classes), top=height)


def report(out: Path) -> pd.DataFrame:
    files = sorted(out.glob("*_d*.csv"))
    if not files:
        raise SystemExit(f"{out}: no per-(scene, δ) files; `limit_probe.py run {out}` rebuilds them bit for bit")
    data = pd.concat([pd.read_csv(p) for p in files], ignore_index=True)
    rows = []
    for (scene, delta), g in data.groupby(["scene", "delta"]):
        rows.append(dict(scene=scene, delta=delta, disks=g.disk.nunique(), **summarise(g)))
    table = pd.DataFrame(rows).sort_values(["scene", "delta"], ascending=[True, False])
    table.to_csv(out / "summary.csv", index=False)
    shown = table.assign(
        delta=table.delta.map(lambda d: f"{d:g}"),
        rms=table.rms.map(lambda v: f"{v:.2e}"),
        rms_max=table.rms_max.map(lambda v: f"{v:.2e}"),
        far=table.far.map(lambda v: f"{v:.3f}"),
        top=table.top.map(lambda v: f"{v:.3f}"),
    )
    print(f"seed-to-seed differences of the final packing ({SEEDS} seeds, all pairs; far: > {FAR})\n")
    print(markdown(shown, index=False))
    print(f"\nCPU: {data.groupby(['scene', 'delta'])['cpu_s'].first().sum():.0f} s")
    if (out / "perturbed.csv").exists():
        p = pd.read_csv(out / "perturbed.csv")
        p = p.groupby(["scene", "delta", "eps"]).agg(max_shift=("max_shift", "max"), far=("far", "max"))
        print("\none starting centre moved by eps, seed fixed: the largest final shift over 3 disks\n")
        print(markdown(p.reset_index().assign(max_shift=lambda f: f.max_shift.map(lambda v: f"{v:.1e}")), index=False))
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    run(args.out) if args.what == "run" else report(args.out)


if __name__ == "__main__":
    main()
