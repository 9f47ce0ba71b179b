"""Steady flow with continuous recirculation (issue 32, item 6): the flow rate against
the opening (does the pseudo-dynamics follow Beverloo's 2D law Q ∝ (D − k)^{3/2}?) and
⟨s⟩ against D from 1.5 to 6 (exponential in D², or a divergence?), in the paper's box.

    python lab/steady_flow.py run OUT [--workers 2 --worker K]   # resumable, unit by unit
    python lab/steady_flow.py report OUT

Silo j is ``granjam.random_initial(1500, 24.78, seed=2000 + j)`` deposited with the
default model (fast kernel, δ = 0.0062) and tapped TAPS times at Γ = 1. A unit is one
silo's flow at one opening: ``granjam.flow(silo, D, unjam="blast", refill="continuous",
disks=DISKS, avalanches=AVALANCHES, seed=…)``: every disk out is put back above the free
surface the moment it leaves (model.md, "Avalanche sequences"), a jam is broken by the
air jet (the experiments' unjamming, which resamples the outlet's neighbourhood) and the
flow goes on until DISKS disks are out (the last avalanche then ends "stopped",
censored) or AVALANCHES avalanches. Each unit writes its avalanches
(``units/D<D>_s<j>_avalanches.csv``) and its exits (``units/D<D>_s<j>_exits.csv``),
each whole or not at all, and a line of ``costs.csv``.

The rate: within an avalanche, the time between successive exits (sweeps × δ, the
model's time, a disk falling δ a sweep); Q is the exits over the summed gaps, in blocks
of BLOCK successive exits after the first TRANSIENT disks out (the tapped start drains
faster, measured: 3.8 then 2.3 disks per unit time at D = 5 in a box 8 wide), with the
standard error over blocks. The gap from an avalanche's opening to its first exit, and
the time between avalanches, are not flow. Nothing here is part of the library.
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
TAPS = 100
OPENINGS = (1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0)
SILOS = 2
DISKS = 5000
AVALANCHES = 1500
TRANSIENT = 500
BLOCK = 250


def units(silos: int):
    for j in range(silos):
        for d in OPENINGS:
            yield j, d


def silo(j: int):
    import granjam

    model = granjam.Model()
    p = granjam.deposit(granjam.random_initial(N, WIDTH, seed=2000 + j), WIDTH, model, seed=2000 + j)
    for k in range(TAPS):
        p = granjam.tap(p, gamma=1.0, model=model, seed=(2000 + j) * 1000 + k)
    return p, model


def _write(frame: pd.DataFrame, path: Path) -> None:
    tmp = path.with_suffix(".tmp")
    frame.to_csv(tmp, index=False)
    os.replace(tmp, path)


def run(
    out: Path,
    silos: int,
    workers: int,
    worker: int,
    openings: tuple[float, ...],
    regap: bool = False,
    first_silo: int = 0,
    disks: int = DISKS,
    avalanches: int = AVALANCHES,
) -> None:
    """Run every unit not yet written; with ``regap``, also run again (the same flow,
    bit for bit: the seeds name it) every unit written before the gaps were recorded,
    to record them, checking that its avalanches are the ones on disk."""
    import granjam

    (out / "units").mkdir(parents=True, exist_ok=True)
    cache: dict[int, object] = {}
    for n, (j, d) in enumerate(units(silos)):
        if n % workers != worker or d not in openings or j < first_silo:
            continue
        stem = out / "units" / f"D{d:g}_s{j}"
        name = f"D{d:g}_s{j}"
        recorded = out / "gaps.csv"
        has_gap = recorded.exists() and any(line.startswith(name + ",") for line in recorded.read_text().splitlines())
        if Path(f"{stem}_exits.csv").exists() and (has_gap or not regap):
            continue
        if j not in cache:
            cache.clear()
            cache[j] = silo(j)
        p, model = cache[j]
        seed = 1000 * j + OPENINGS.index(d)
        start = time.process_time()
        f = granjam.flow(
            p, d, unjam="blast", refill="continuous", disks=disks, avalanches=avalanches, model=model, seed=seed
        )
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        for frame in (t, f.exits):
            frame.insert(0, "silo", j)
            frame.insert(1, "D", d)
        if Path(f"{stem}_exits.csv").exists():
            # Run again for its gaps: it must be the flow on disk.
            before = pd.read_csv(f"{stem}_avalanches.csv")
            if not np.array_equal(before["s"].to_numpy(), t["s"].to_numpy()):
                raise RuntimeError(f"{name}: run again, the flow differs from the one on disk")
        _write(t, Path(f"{stem}_avalanches.csv"))
        _write(f.exits, Path(f"{stem}_exits.csv"))
        with open(out / "costs.csv", "a") as c:
            c.write(f"D{d:g}_s{j},{j},{d},{len(t)},{int(t['s'].sum())},{cpu:.3f}\n")
        # The opening the first layer leaves beside the outlet (the disks at rest on the
        # base never move under the flow, so it sets the flow: docs/notebook/sequences.md),
        # in the silo the flow started from and in the one it ended with.
        gaps = (granjam.first_layer_opening(p, d).gap, granjam.first_layer_opening(f.packing, d).gap)
        with open(out / "gaps.csv", "a") as c:
            c.write(f"D{d:g}_s{j},{gaps[0]:.6f},{gaps[1]:.6f}\n")
        print(f"D{d:g}_s{j}: {f}, {cpu:.0f} s", flush=True)


def start_gaps(out: Path, silos: list[int]) -> pd.DataFrame:
    """The opening the first layer of each silo leaves at each D (``tools/first_layer.py``)."""
    from first_layer import start_gaps as gaps

    return gaps(out, silos, silo, OPENINGS, recipe=f"N={N}, W={WIDTH}, taps={TAPS}")


def rates(exits: pd.DataFrame, delta: float) -> np.ndarray:
    """The flow rate of each block of BLOCK successive exits after the first TRANSIENT:
    the exits over the summed gaps between successive exits of the same avalanche."""
    e = exits.iloc[TRANSIENT:]
    same = e["avalanche"].to_numpy()[1:] == e["avalanche"].to_numpy()[:-1]
    gaps = np.diff(e["sweep"].to_numpy()) * delta
    gaps = np.where(same, gaps, np.nan)
    out = []
    for k in range(0, len(gaps) - BLOCK + 1, BLOCK):
        g = gaps[k : k + BLOCK]
        g = g[~np.isnan(g)]
        if len(g) >= BLOCK // 2 and g.sum() > 0:
            out.append(len(g) / g.sum())
    return np.array(out)


def report(out: Path) -> None:
    from mdtable import markdown

    import granjam

    delta = granjam.Model().discharge_step
    units = sorted((out / "units").glob("D*_s*_avalanches.csv*"))
    gaps = start_gaps(out, sorted({int(u.name.split("_s")[1].split("_")[0]) for u in units}))
    end = out / "gaps.csv"
    ends = pd.read_csv(end, names=["unit", "gap_start", "gap_end"]) if end.exists() else None
    rows = []
    for d in OPENINGS:
        av = [pd.read_csv(f) for f in sorted((out / "units").glob(f"D{d:g}_s*_avalanches.csv*"))]
        ex = [pd.read_csv(f) for f in sorted((out / "units").glob(f"D{d:g}_s*_exits.csv*"))]
        if not av:
            continue
        per_silo = [rates(e, delta) for e in ex]
        q = np.concatenate(per_silo)
        # Between silos: the rate differs from silo to silo by more than its blocks
        # within one flow do, so the error of Q is the larger of the two.
        silo_means = [r.mean() for r in per_silo if len(r)]
        between = np.std(silo_means, ddof=1) / np.sqrt(len(silo_means)) if len(silo_means) > 1 else 0.0
        t = pd.concat(av, ignore_index=True)
        jammed = t["ended"] == "jammed"
        steady = pd.concat([a.iloc[granjam.flowing.mser_truncation(a["s"]) :] for a in av], ignore_index=True)
        sj = steady["ended"] == "jammed"
        # ⟨s⟩ with the stopped last avalanche censored: the mean of a memoryless size is
        # the disks out over the jams (the exponential's censored estimate).
        s_cens = steady["s"].sum() / max(int(sj.sum()), 1)
        # Silo by silo (each its own transient cut), and the error of the pooled value:
        # the larger of an exponential mean's (⟨s⟩ / √jams) and the silos' spread.
        by_silo = []
        for a in av:
            st = a.iloc[granjam.flowing.mser_truncation(a["s"]) :]
            by_silo.append(st["s"].sum() / max(int((st["ended"] == "jammed").sum()), 1))
        s_err = s_cens / np.sqrt(max(int(sj.sum()), 1))
        if len(by_silo) > 1:
            s_err = max(s_err, np.std(by_silo, ddof=1) / np.sqrt(len(by_silo)))
        rows.append(
            {
                "D": d,
                "silos": len(av),
                "avalanches": len(t),
                "jams": int(jammed.sum()),
                "disks out": int(t["s"].sum()),
                "Q": f"{q.mean():.3f} ± {max(q.std(ddof=1) / np.sqrt(len(q)), between):.3f}" if len(q) > 1 else "–",
                "Q by silo": ", ".join(f"{m:.2f}" for m in silo_means),
                "q": q.mean() if len(q) else np.nan,
                "q_err": max(q.std(ddof=1) / np.sqrt(len(q)), between) if len(q) > 1 else np.nan,
                "blocks": len(q),
                "gap at start": ", ".join(f"{g:.2f}" for g in gaps[gaps["D"] == d]["gap"]),
                "gap at end": ", ".join(
                    f"{g:.2f}"
                    for g in ([] if ends is None else ends[ends["unit"].str.startswith(f"D{d:g}_s")]["gap_end"])
                ),
                "<s> (jammed, steady)": f"{steady.loc[sj, 's'].mean():.1f}" if sj.any() else "–",
                "disks out / jams (steady)": f"{s_cens:.1f} ± {s_err:.1f}"
                if sj.any()
                else f"> {s_cens / 3:.0f} (95 %)",
                "by silo": ", ".join(f"{v:.1f}" for v in by_silo),
                "s_mean": s_cens if sj.any() else np.nan,
                "s_err": s_err if sj.any() else np.nan,
            }
        )
    frame = pd.DataFrame(rows)
    print(markdown(frame.drop(columns=["q", "q_err", "s_mean", "s_err"]), index=False))
    # ⟨s⟩ against D: ln⟨s⟩ = a + C D² (exponential in D², Janda et al.'s and To's form),
    # weighted least squares over the openings with jams.
    j = frame.dropna(subset=["s_mean"])
    j = j[j["s_mean"] > 0]
    x, y, w = j["D"].to_numpy(float) ** 2, np.log(j["s_mean"].to_numpy(float)), (j["s_mean"] / j["s_err"]) ** 2
    if len(j) >= 3:
        c, a = np.polyfit(x, y, 1, w=np.sqrt(w.to_numpy(float)))
        chi2 = float(np.sum(w * (y - a - c * x) ** 2))
        print()
        print(
            f"ln<s> = {a:.3f} + {c:.3f} D^2 (D = {j['D'].min():g} to {j['D'].max():g}): chi2 = {chi2:.1f} "
            f"({len(j) - 2} dof); at D = 5 it gives <s> = {np.exp(a + 25 * c):.0f}"
        )
    # Beverloo's 2D law Q = C (D − k)^{3/2} against a free exponent and the exponent 1 of
    # disks that move at unit speed (a flux of density × speed × width), weighted least
    # squares of ln Q against ln(D − k) over a grid of k (lab/flow_rate.py's fit), on the
    # openings with at least two blocks.
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from flow_rate import fit

    f = frame[frame["blocks"] >= 2]
    d, q, e = f["D"].to_numpy(float), f["q"].to_numpy(float), f["q_err"].to_numpy(float)
    print()
    for name, exponent in (("free", None), ("Beverloo 3/2", 1.5), ("unit speed 1", 1.0)):
        k, a, chi2 = fit(d, q, e, exponent)
        dof = len(d) - (3 if exponent is None else 2)
        print(f"{name}: exponent {a:.3f}, k = {k:.3f}, chi2 = {chi2:.1f} ({dof} degrees of freedom)")
    frame.to_csv(out / "summary.csv", index=False)
    # Unit by unit against the opening the flow's first layer left at its end: in the
    # pseudo-dynamics the disks at rest on the base beside the outlet never move, so the
    # width the flow has is the smaller of D and that gap.
    per_unit = []
    if ends is not None:
        for _, e in ends.iterrows():
            d, j = float(e["unit"].split("_s")[0][1:]), int(e["unit"].split("_s")[1])
            exits = pd.read_csv(sorted((out / "units").glob(f"{e['unit']}_exits.csv*"))[0])
            q = rates(exits, delta)
            if len(q) >= 2:
                per_unit.append(
                    {
                        "D": d,
                        "silo": j,
                        "gap at end": e["gap_end"],
                        "width": min(d, e["gap_end"]),
                        "q": q.mean(),
                        "q_err": q.std(ddof=1) / np.sqrt(len(q)),
                    }
                )
    if per_unit:
        u = pd.DataFrame(per_unit).sort_values(["D", "silo"])
        u.to_csv(out / "per_unit.csv", index=False)
        print()
        print(markdown(u.round(3), index=False))
        w, q, e = u["width"].to_numpy(), u["q"].to_numpy(), u["q_err"].to_numpy()
        print()
        for name, exponent in (("free", None), ("Beverloo 3/2", 1.5), ("unit speed 1", 1.0)):
            k, a, chi2 = fit(w, q, e, exponent)
            dof = len(w) - (3 if exponent is None else 2)
            print(f"against the width: {name}: exponent {a:.3f}, k = {k:.3f}, chi2 = {chi2:.1f} ({dof} dof)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--silos", type=int, default=SILOS)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--worker", type=int, default=0)
    r.add_argument("--openings", type=float, nargs="*", default=list(OPENINGS))
    r.add_argument("--regap", action="store_true", help="run again the units without gaps, to record them")
    r.add_argument("--first-silo", type=int, default=0)
    r.add_argument("--disks", type=int, default=DISKS, help="each flow's stop (the units record it)")
    r.add_argument("--avalanches", type=int, default=AVALANCHES)
    rep = sub.add_parser("report")
    rep.add_argument("out", type=Path)
    a = ap.parse_args()
    if a.cmd == "run":
        run(a.out, a.silos, a.workers, a.worker, tuple(a.openings), a.regap, a.first_silo, a.disks, a.avalanches)
    else:
        report(a.out)


if __name__ == "__main__":
    main()
