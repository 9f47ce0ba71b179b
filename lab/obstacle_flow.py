"""The obstacle in steady flow (issue 32, item 6): the jam probability per disk out with
continuous recirculation, against the obstacle's height, for three sizes, at D = 2.5 and
3, in the paper's box: is there an optimal height, how large is the reduction at it, and
does it follow the geometric rule of Sinha et al. (arXiv 2411.11264: the obstacle where
the most probable clogging arch would lose its downstream support)?

    python lab/obstacle_flow.py run OUT [--workers 2 --worker K]   # resumable, unit by unit
    python lab/obstacle_flow.py report OUT [--data docs/data/obstacle_flow]

The scene: the paper's box (W = 24.78, N = 1500: a column about 64 diameters tall) with a
circular obstacle of radius R centred over the opening, its lowest point a gap g above
the base (centre at g + R), or none. The silo is filled around it: random_initial,
deposited, tapped TAPS times at Γ = 1 (default model: fast kernel, δ = 0.0062). A unit
is one cell's flow: ``granjam.flow(silo, D, unjam="tap", refill="continuous",
disks=DISKS, avalanches=AVALANCHES, seed=…)``: the silo keeps its N and its column's
height at every moment, each jam is broken by a tap of the whole silo at Γ = 1 (the
vibrated silo of Mankoc et al.), the flow goes on. Not the air jet: under a low obstacle
(R = 1, g = 1, D = 2.5) 276 of 300 blasts of radius 3 (and every one of 1500 of the
default radius 1.5) re-jammed before a disk left, the disks falling into the blown hole
re-forming the arch (measured 2026-12-24); a tap rebuilds the whole silo. Each unit
writes its avalanches (``units/<cell>.csv``, whole or not at all) and a line of
``costs.csv``.

The observable: the jam probability per disk out, jams over disks out after the MSER-5
transient (the avalanche that the stop cut is censored: its disks count, it is no jam),
with the error of a Poisson count of jams (and, beside it, the hazard in bins of the
disks out since the restart, ``granjam.stats.hazard``, errors clustered over blocks of
10 avalanches). Nothing here is part of the library.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

WIDTH = 24.78
N = 1500
TAPS = 30
APERTURES = (2.5, 3.0)
GAPS = {1.0: (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0), 0.5: (2.0, 4.0, 8.0, 16.0), 2.0: (2.0, 4.0, 8.0, 16.0)}
DISKS = 6000
AVALANCHES = 1500
EDGES = (0, 10, 30, 100, 300, 10**9)


EXTRAS = [(1.0, 10.0, 0), (1.0, 14.0, 0), (0.0, 0.0, 1), (1.0, 8.0, 1), (1.0, 12.0, 1), (1.0, 6.0, 1)]
"""Cells added after the first results (R, g, silo): the heights about the lowest hazard,
and a second silo (filled from another seed) of the box and of three heights, after the
lowest hazard came from one cell of 7 avalanches (R = 1, g = 12, D = 3)."""


def cells(extras: bool = True):
    """(R, g, silo) per cell, R = 0 for the box without an obstacle; the box and R = 1
    first, the extras last (so that every earlier unit keeps its index, its seed)."""
    out = [(0.0, 0.0, 0)] + [(1.0, g, 0) for g in GAPS[1.0]]
    out += [(r, g, 0) for r in (0.5, 2.0) for g in GAPS[r]]
    return out + (EXTRAS if extras else [])


def cell_name(r: float, g: float, d: float, j: int = 0) -> str:
    base = f"D{d:g}_none" if r == 0 else f"D{d:g}_R{r:g}_g{g:g}"
    return base if j == 0 else f"{base}_s{j}"


def scene(r: float, g: float):
    from granjam import Obstacle, Scene

    return Scene(WIDTH) if r == 0 else Scene(WIDTH, obstacles=[Obstacle(WIDTH / 2, g + r, r)])


def silo(r: float, g: float, j: int = 0):
    """Silo ``j`` of the cell: filled from seed 3000 + j around the obstacle, tapped."""
    import granjam

    model = granjam.Model()
    sc = scene(r, g)
    p = granjam.deposit(granjam.random_initial(N, sc, seed=3000 + j), sc, model, seed=3000 + j)
    for k in range(TAPS):
        p = granjam.tap(p, gamma=1.0, model=model, seed=(3000 + j) * 1000 + k)
    return p, model


def run(out: Path, workers: int, worker: int, only_extras: bool = False) -> None:
    import granjam

    (out / "units").mkdir(parents=True, exist_ok=True)
    units = [(r, g, j, d) for (r, g, j) in cells() for d in APERTURES]
    first_extra = len(cells(extras=False)) * len(APERTURES)
    for n, (r, g, j, d) in enumerate(units):
        if n % workers != worker or (only_extras and n < first_extra):
            continue
        name = cell_name(r, g, d, j)
        path = out / "units" / f"{name}.csv"
        if path.exists():
            continue
        p, model = silo(r, g, j)
        start = time.process_time()
        f = granjam.flow(
            p, d, unjam="tap", refill="continuous", disks=DISKS, avalanches=AVALANCHES, model=model, seed=n
        )
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        t.insert(0, "R", r)
        t.insert(1, "g", g)
        t.insert(2, "D", d)
        t.insert(3, "transient", f.transient)
        t.insert(4, "silo", j)
        # The opening the first layer leaves (docs/notebook/sequences.md), in the silo
        # the flow started from and the one it ended with.
        t.insert(5, "gap_start", granjam.first_layer_opening(p, d).gap)
        t.insert(6, "gap_end", granjam.first_layer_opening(f.packing, d).gap)
        tmp = path.with_suffix(".tmp")
        t.to_csv(tmp, index=False)
        os.replace(tmp, path)
        with open(out / "costs.csv", "a") as c:
            c.write(f"{name},{r},{g},{d},{len(t)},{int(t['s'].sum())},{cpu:.3f}\n")
        print(f"{name}: {f}, {cpu:.0f} s", flush=True)


def summary(out: Path) -> pd.DataFrame:
    from granjam.stats import hazard

    rows = []
    for r, g, j in cells():
        for d in APERTURES:
            found = sorted((out / "units").glob(f"{cell_name(r, g, d, j)}.csv*"))
            if not found:
                continue
            t = pd.read_csv(found[0])
            steady = t.iloc[int(t["transient"].iloc[0]) :]
            jammed = (steady["ended"] == "jammed").to_numpy()
            jams, disks = int(jammed.sum()), int(steady["s"].sum())
            h = hazard(steady["s"].to_numpy(), jammed, EDGES, groups=np.arange(len(steady)) // 10)
            row = {
                "R": r,
                "g": g,
                "D": d,
                "silo": j,
                "gap start": float(t["gap_start"].iloc[0]) if "gap_start" in t else np.nan,
                "gap end": float(t["gap_end"].iloc[0]) if "gap_end" in t else np.nan,
                "avalanches": len(t),
                "steady": len(steady),
                "disks out": disks,
                "jams": jams,
                "per 1000": 1000 * jams / max(disks, 1),
                "err": 1000 * np.sqrt(max(jams, 1)) / max(disks, 1),
                "median s": float(steady["s"].median()),
                "<k>": float(steady.loc[jammed, "k"].mean()) if jams else np.nan,
            }
            # The hazard per 1000 disks in bins of the disks out since the restart.
            for _, b in h.iterrows():
                row[f"h{int(b['k_from'])}"] = 1000 * float(b["hazard"])
                row[f"h{int(b['k_from'])}_err"] = 1000 * float(b["hazard_err"])
            rows.append(row)
    return pd.DataFrame(rows)


def report(out: Path, data: Path | None) -> None:
    from mdtable import markdown

    s = summary(out)
    # The box's own rate, from its first silo.
    box = {
        d: s[(s.R == 0) & (s.D == d) & (s.silo == 0)]["per 1000"].iloc[0]
        for d in APERTURES
        if ((s.R == 0) & (s.D == d) & (s.silo == 0)).any()
    }
    s["ratio to box"] = [row["per 1000"] / box.get(row["D"], np.nan) for _, row in s.iterrows()]
    print(markdown(s, index=False, floatfmt=".3g"))
    if data is not None:
        data.mkdir(parents=True, exist_ok=True)
        s.to_csv(data / "summary.csv", index=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--worker", type=int, default=0)
    r.add_argument("--extras", action="store_true", help="only the cells added after the first results")
    rep = sub.add_parser("report")
    rep.add_argument("out", type=Path)
    rep.add_argument("--data", type=Path)
    a = ap.parse_args()
    if a.cmd == "run":
        run(a.out, a.workers, a.worker, a.extras)
    else:
        report(a.out, a.data)


if __name__ == "__main__":
    main()
