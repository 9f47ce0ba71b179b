"""Issue 32's flow-rate question, a first measurement: disks out per unit of the model's
time against the opening D in steady flow; does the pseudo-dynamics follow Beverloo's 2D
law Q ∝ (D − k)^{3/2}?

A silo W = 16 wide holding N = 800 disks (the default model: fast kernel, the paper's δ),
one flow sequence per D, unjammed by a tap at Γ = 1.0 (which rebuilds the first layer at
every jam, so one sequence samples the silo, `docs/notebook/sequences.md`) and refilled
between avalanches. The rate of one avalanche is counted in its middle: the disks that
left between its first and last quarter of exits, over the sweeps between them times δ
(the model's time: a disk falls δ a sweep), so that neither the opening's start nor the
dome's last disks weigh in; avalanches of fewer than 8 disks are left out. The error is
the standard error over avalanches. The fit: ln Q against ln(D − k) over a grid of k,
the exponent and k of least squares, against the exponent fixed at 3/2.

    python lab/flow_rate.py run docs/data/flow_rate [--openings 2.5 3 3.5 4 5 6] [--avalanches 40]
    python lab/flow_rate.py report docs/data/flow_rate
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Model, Scene

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

WIDTH = 16.0
N = 800
OPENINGS = (2.5, 3.0, 3.5, 4.0, 5.0, 6.0)
AVALANCHES = 40
MODEL = Model()
MIN_S = 8


def avalanche_rates(flow: granjam.Flow) -> pd.DataFrame:
    """The rate of each steady avalanche of ``flow`` with at least MIN_S disks out."""
    delta = flow.model.discharge_step
    rows = []
    exits = flow.exits
    for i, row in flow.avalanches.iterrows():
        if i < flow.transient or row["s"] < MIN_S:
            continue
        sweeps = np.sort(exits.loc[exits["avalanche"] == i, "sweep"].to_numpy())
        a, b = len(sweeps) // 4, len(sweeps) - 1 - len(sweeps) // 4
        if sweeps[b] <= sweeps[a]:
            continue
        rows.append({"avalanche": i, "s": row["s"], "rate": (b - a) / ((sweeps[b] - sweeps[a]) * delta)})
    return pd.DataFrame(rows)


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for d in args.openings:
        path = out / f"D{d:g}.csv"
        if path.exists():
            continue
        start = time.process_time()
        scene = Scene(WIDTH, openings=[d])
        pos = granjam.random_initial(N, scene.closed(), seed=1)
        silo = granjam.tap(granjam.deposit(pos, scene.closed(), MODEL, seed=1), 1.0, model=MODEL, seed=1)
        f = granjam.flow(silo, scene.openings[0], unjam="tap", gamma=1.0, avalanches=args.avalanches, seed=2)
        rates = avalanche_rates(f)
        rates.assign(D=d, transient=f.transient).to_csv(path, index=False)
        print(f"D = {d:g}: {len(rates)} avalanches rated, {time.process_time() - start:.0f} s of CPU", flush=True)


def fit(d: np.ndarray, q: np.ndarray, err: np.ndarray, exponent: float | None) -> tuple[float, float, float]:
    """(k, exponent, chi²) of the weighted least squares of ln q against ln(D − k)."""
    best = (np.nan, np.nan, np.inf)
    w = (q / err) ** 2  # the weight of ln q: 1 / (err / q)²
    for k in np.linspace(-1.0, min(d) - 0.05, 400):
        x, y = np.log(d - k), np.log(q)
        if exponent is None:
            slope, icpt = np.polyfit(x, y, 1, w=np.sqrt(w))
        else:
            slope = exponent
            icpt = np.sum(w * (y - slope * x)) / np.sum(w)
        chi2 = float(np.sum(w * (y - icpt - slope * x) ** 2))
        if chi2 < best[2]:
            best = (float(k), float(slope), chi2)
    return best


def cmd_report(args: argparse.Namespace) -> None:
    out = Path(args.out)
    frames = [pd.read_csv(p) for p in sorted(out.glob("D*.csv"))]
    table = pd.concat(frames, ignore_index=True)
    summary = (
        table.groupby("D")["rate"]
        .agg(["count", "mean", "std"])
        .assign(err=lambda t: t["std"] / np.sqrt(t["count"]))
        .reset_index()
    )
    summary.to_csv(out / "summary.csv", index=False, float_format="%.6g")
    d, q, e = summary["D"].to_numpy(), summary["mean"].to_numpy(), summary["err"].to_numpy()
    k_free, a_free, chi_free = fit(d, q, e, None)
    k_bev, _, chi_bev = fit(d, q, e, 1.5)
    lines = [
        f"# Flow rate against the opening (granjam {granjam.__version__}; lab/flow_rate.py)",
        "",
        f"W = {WIDTH:g}, N = {N}, the default model, unjam = tap at Γ = 1, refilled between avalanches;"
        f" avalanches of at least {MIN_S} disks, their middle half of exits.",
        "",
        markdown(
            pd.DataFrame(
                {
                    "D": summary["D"],
                    "avalanches rated": summary["count"],
                    "s ≥ 0.8 N (drained)": [
                        int((~table.loc[table["D"] == d, "s"].lt(0.8 * N)).sum()) for d in summary["D"]
                    ],
                    "median s": [float(table.loc[table["D"] == d, "s"].median()) for d in summary["D"]],
                    "Q (disks per unit time)": [f"{m:.3f} ± {e:.3f}" for m, e in zip(summary["mean"], summary["err"])],
                }
            ),
            index=False,
        ),
        "",
        f"Free fit ln Q = c + a ln(D − k): a = {a_free:.3f}, k = {k_free:.3f}, chi² = {chi_free:.2f}"
        f" ({len(d) - 3} degrees of freedom)",
        f"Beverloo's a = 3/2: k = {k_bev:.3f}, chi² = {chi_bev:.2f} ({len(d) - 2} degrees of freedom)",
    ]
    (out / "report.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], epilog="Run as python lab/flow_rate.py run OUT, then report OUT."
    )
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="one flow per opening (resumes: an opening done is skipped)")
    run.add_argument("out")
    run.add_argument("--openings", nargs="+", type=float, default=list(OPENINGS))
    run.add_argument("--avalanches", type=int, default=AVALANCHES)
    report = sub.add_parser("report", help="the rates, their fits")
    report.add_argument("out")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report}[args.command](args)


if __name__ == "__main__":
    main()
