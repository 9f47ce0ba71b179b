"""Issue 31, the proof of the polygons: does the shape of an obstacle above the opening
matter, at the same width and height? A flat plate and a triangle pointing up beside the
circular obstacle of the obstacle study (``lab/obstacle_study.py``), all three two disk
diameters wide, centred over the opening with their lowest point at gap g above the base.

The protocol is the obstacle study's disordered part exactly (the paper's box, W = 24.78,
N = 1500, the paper's δ, Γ = 1.0, 100 equilibration and 150 production taps, every second
packing saved, two replicas, each saved packing discharged through D = 2.5 and 3.0), so
the circle's cells are the obstacle study's committed discharges
(``docs/data/obstacle/discharges.csv.gz``: the circle's scenes hold no wall and kept
their bits through issue 31, ``tests/data/golden_scenes.json``). The shapes:

- ``plate``: a horizontal plate 2 wide and 0.5 thick, its lower face at y = g;
- ``triangle``: a triangle pointing up, base 2 at y = g, apex 2 above it;
- ``circle``: radius 1, centre at g + 1 (the obstacle study's).

``report`` gives, per shape, gap and D, ⟨s⟩ with the larger of the block and between-chain
errors, the ratio to the box's ⟨s⟩, and the hazard (jams per disk out,
``granjam.stats.hazard``) over the first 30 disks out and beyond, the observable that does
not depend on the silo's size.

    python lab/shape_study.py run OUT [--threads 1] [--shapes plate triangle] [--gaps 1.5 3 6]
    python lab/shape_study.py report OUT --data docs/data/shapes --figure docs/figures/shapes_hazard.png
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Model, Obstacle, Polygon, Protocol, Scene
from granjam.stats import block_sem, hazard

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

WIDTH = 24.78
N = 1500
HALF = 1.0  # half the obstacles' width (the circle's radius)
GAPS = (1.5, 3.0, 6.0)
SHAPES = ("plate", "triangle")
GAMMA = 1.0
APERTURES = (2.5, 3.0)
PROTOCOL = Protocol(n=N, equilibration_taps=100, production_taps=150, save_every=2, replicas=2, seed=2022)
MODEL = Model()
BLOCK = 15  # packings per block, as the obstacle study's
# Bins of the hazard: the first 30 disks out, where the obstacle study found the jam
# probability per disk unchanged by the obstacle's height, and beyond.
HAZARD_EDGES = (0, 30)
OBSTACLE_DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "obstacle" / "discharges.csv.gz"


def scene_of(shape: str, gap: float) -> Scene:
    x = WIDTH / 2
    if shape == "plate":
        body = Polygon([(x - HALF, gap), (x + HALF, gap), (x + HALF, gap + 0.5), (x - HALF, gap + 0.5)])
    elif shape == "triangle":
        body = Polygon([(x - HALF, gap), (x + HALF, gap), (x, gap + 2 * HALF)])
    elif shape == "circle":
        body = Obstacle(x, gap + HALF, HALF)
    else:
        raise ValueError(f"unknown shape {shape!r}; the shapes are plate, triangle, circle")
    return Scene(WIDTH, obstacles=[body])


def spec_of(shape: str, gap: float) -> granjam.StudySpec:
    return granjam.StudySpec(
        model=MODEL,
        scene=scene_of(shape, gap),
        protocol=PROTOCOL,
        gammas=(GAMMA,),
        openings=APERTURES,
        segment_taps=50,
        discharge_batch=25,
    )


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for gap in args.gaps:
        for shape in args.shapes:
            start = time.time()
            name = f"{shape}_g{gap:g}"
            granjam.study.run_study(out / name, spec_of(shape, gap), threads=args.threads, progress=False)
            print(f"{name}: done in {time.time() - start:.0f} s", flush=True)


def error_of(dis: pd.DataFrame) -> float:
    """The larger of the block error of ⟨s⟩ (blocks of BLOCK successive packings within a
    chain) and the between-chain error."""
    block = block_sem(dis, "s", BLOCK)
    means = dis.groupby("replica")["s"].mean().to_numpy(float)
    between = means.std(ddof=1) / np.sqrt(len(means)) if len(means) > 1 else np.nan
    return float(np.nanmax([block, between]))


def blocks_of(dis: pd.DataFrame) -> np.ndarray:
    order = dis.groupby("replica")["tap"].rank(method="first").to_numpy() - 1
    return dis["replica"].to_numpy() * 10_000 + (order // BLOCK).astype(int)


def rows_of(dis: pd.DataFrame, shape: str, gap: float, d: float) -> dict:
    dis = dis.sort_values(["replica", "tap"])
    s, jammed = dis["s"].to_numpy(), dis["jammed"].to_numpy(dtype=bool)
    edges = [*HAZARD_EDGES, max(int(s.max()) + 1, HAZARD_EDGES[-1] + 1)]
    h = hazard(s, jammed, edges, groups=blocks_of(dis))
    chains = hazard(s, jammed, edges, groups=dis["replica"].to_numpy())
    err = np.fmax(h["hazard_err"].to_numpy(), chains["hazard_err"].to_numpy())
    return {
        "shape": shape,
        "gap": gap,
        "D": d,
        "discharges": len(dis),
        "jammed": int(jammed.sum()),
        "median_s": float(np.median(s)),
        "mean_s": float(s.mean()),
        "mean_s_err": error_of(dis),
        "hazard_first30": float(h["hazard"].iloc[0]),
        "hazard_first30_err": float(err[0]),
        "hazard_beyond30": float(h["hazard"].iloc[1]),
        "hazard_beyond30_err": float(err[1]),
        "entering_30": int(h["entering"].iloc[1]),
    }


def cmd_report(args: argparse.Namespace) -> None:
    out, data = Path(args.out), Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    frames = []
    for gap in args.gaps:
        for shape in args.shapes:
            folder = out / f"{shape}_g{gap:g}"
            study = granjam.load(folder) if (folder / "study.json").exists() else None
            if study is None or not study.complete:
                print(f"{folder.name}: not complete, left out", file=sys.stderr)
                continue
            kept = study.discharges[["D", "replica", "tap", "s", "jammed"]].copy()
            frames.append(kept.assign(shape=shape, gap=gap))
    circle = pd.read_csv(OBSTACLE_DATA)
    circle = circle[(circle["gamma"] == GAMMA) & (circle["gap"].isin(args.gaps) | circle["gap"].isna())]
    box = circle[circle["gap"].isna()].assign(shape="none", gap=np.nan)
    circle = circle[circle["gap"].notna()].assign(shape="circle")
    every = pd.concat([*frames, circle, box], ignore_index=True)[["shape", "gap", "D", "replica", "tap", "s", "jammed"]]
    every.to_csv(data / "discharges.csv.gz", index=False)
    rows = []
    for (shape, gap, d), dis in every.groupby(["shape", "gap", "D"], dropna=False):
        rows.append(rows_of(dis, shape, gap, d))
    table = pd.DataFrame(rows)
    for d in APERTURES:
        ref = table[(table["shape"] == "none") & (table["D"] == d)].iloc[0]
        at = table["D"] == d
        table.loc[at, "ratio"] = table.loc[at, "mean_s"] / ref["mean_s"]
        table.loc[at, "ratio_err"] = table.loc[at, "ratio"] * np.hypot(
            table.loc[at, "mean_s_err"] / table.loc[at, "mean_s"], ref["mean_s_err"] / ref["mean_s"]
        )
    table = table.sort_values(["D", "gap", "shape"], na_position="first")
    table.to_csv(data / "summary.csv", index=False, float_format="%.6g")
    lines = [
        f"# Obstacle shapes over the opening (granjam {granjam.__version__}; lab/shape_study.py)",
        "",
        f"W = {WIDTH}, N = {N}, Γ = {GAMMA}, the paper's δ; 150 packings per cell (2 chains), each discharged once.",
        "⟨s⟩ ± the larger of the block and between-chain errors; hazard = jams per disk out "
        "(granjam.stats.hazard), first 30 disks and beyond (entering: discharges that reached 30).",
        "",
    ]

    def per_1000(h: float, e: float) -> str:
        return "–" if not np.isfinite(h) else f"{1000 * h:.3g} ± {1000 * e:.2g}"

    show = pd.DataFrame(
        {
            "D": table["D"],
            "gap g": ["–" if not np.isfinite(g) else f"{g:g}" for g in table["gap"]],
            "shape": table["shape"].replace({"none": "no obstacle"}),
            "median s": table["median_s"],
            "⟨s⟩": [f"{m:.3g} ± {e:.2g}" for m, e in zip(table["mean_s"], table["mean_s_err"])],
            "⟨s⟩ / ⟨s⟩ without": [f"{r:.3g} ± {e:.2g}" for r, e in zip(table["ratio"], table["ratio_err"])],
            "jams per 1000 disks, k < 30": [
                per_1000(h, e) for h, e in zip(table["hazard_first30"], table["hazard_first30_err"])
            ],
            "jams per 1000 disks, k ≥ 30 (reached 30)": [
                f"{per_1000(h, e)} ({n})" if n else "– (0)"
                for h, e, n in zip(table["hazard_beyond30"], table["hazard_beyond30_err"], table["entering_30"])
            ],
        }
    )
    lines.append(markdown(show, index=False))
    (data / "report.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    if args.figure:
        figure(table, Path(args.figure))


def figure(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    style = {"circle": ("o", "C0"), "plate": ("s", "C1"), "triangle": ("^", "C2")}
    for ax, d in zip(axes, APERTURES):
        at = table[table["D"] == d]
        box = at[at["shape"] == "none"].iloc[0]
        ax.axhline(1000 * box["hazard_first30"], color="k", lw=1, label="no obstacle")
        for shape, (marker, colour) in style.items():
            c = at[at["shape"] == shape]
            ax.errorbar(c["gap"], 1000 * c["hazard_first30"], 1000 * c["hazard_first30_err"], marker=marker,
                        color=colour, capsize=3, label=shape)  # fmt: skip
        ax.set_xlabel("gap g (obstacle's lowest point above the base)")
        ax.set_ylabel("jams per 1000 disks out, first 30 disks")
        ax.set_title(f"D = {d:g}")
        ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Run as python lab/shape_study.py run OUT, then report OUT --data docs/data/shapes "
        "--figure docs/figures/shapes_hazard.png (see the module's docstring).",
    )
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) the studies")
    run.add_argument("out")
    run.add_argument("--threads", type=int, default=1)
    run.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=["plate", "triangle", "circle"])
    run.add_argument("--gaps", nargs="+", type=float, default=list(GAPS))
    report = sub.add_parser("report", help="tables and the figure from the finished studies")
    report.add_argument("out")
    report.add_argument("--data", required=True)
    report.add_argument("--figure")
    report.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=["plate", "triangle"])
    report.add_argument("--gaps", nargs="+", type=float, default=list(GAPS))
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report}[args.command](args)


if __name__ == "__main__":
    main()
