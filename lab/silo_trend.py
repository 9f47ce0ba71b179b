"""Issue 10, part 5: ⟨s⟩(D) for D = 1.5 … 4 against 2D silo experiments and DEM.

Fresh protocol (one discharge per packing, the paper's) and repeated protocol (the
experiments': after each jam the blocking arch is removed and the flow goes on), for
each model given, at Γ = 0.173 and 1.0, on packings of the paper-scale chains
(``lab/paper_chains.py``). Fits ln(⟨s⟩ + 1) = a + b D² (weighted least squares,
σ of ln(⟨s⟩+1) = sem / (⟨s⟩ + 1)) and compares b with the digitised 2D silo data
(``docs/data/silo_trend/silo2d_mean_avalanche_digitized.csv``, its sources in its
header; ``--silo`` reads another file).

    python lab/silo_trend.py run CHAINS OUT --models natural,unac2012
    python lab/silo_trend.py report OUT [--silo FILE]
"""

from __future__ import annotations

import argparse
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
from paper_chains import chains_width, packing_of, read_chains

GAMMAS = (0.173, 1.0)
APERTURES = (1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
FRESH_PACKINGS = 60  # every 5th of the first 300 saved
REPEATED = dict(packings=12, avalanches=6, apertures=(1.5, 2.0, 2.5, 3.0))
DISCHARGE_DELTA = 0.02
SEED = 77
FIT_MAX_S = 150.0  # N / 10
SILO = Path(__file__).resolve().parents[1] / "docs" / "data" / "silo_trend" / "silo2d_mean_avalanche_digitized.csv"


def packings_of(chains: Path, gamma: float, count: int, stride: int) -> list[granjam.Packing]:
    table = read_chains(chains, "packings", gamma).sort_values("index").iloc[::stride][:count]
    width = chains_width(chains)
    return [packing_of(r, width) for r in table.itertuples()]


def run(chains: Path, out: Path, models: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name in models:
        model = Model.preset(name).replace(discharge_delta=DISCHARGE_DELTA)
        for gamma in GAMMAS:
            path = out / f"fresh_{name}_g{gamma:g}.csv"
            if not path.exists():
                c0 = time.process_time()
                pk = packings_of(chains, gamma, FRESH_PACKINGS, 5)
                d = granjam.discharges(pk, APERTURES, None, model, SEED, threads=1)
                d.insert(0, "gamma", gamma)
                d.insert(0, "model", name)
                d.to_csv(path, index=False)
                print(f"fresh {name} {gamma:g}: {time.process_time() - c0:.0f} s CPU", flush=True)
            path = out / f"repeated_{name}_g{gamma:g}.csv"
            if not path.exists():
                c0 = time.process_time()
                rows = []
                for p_index, packing in enumerate(packings_of(chains, gamma, REPEATED["packings"], 25)):
                    for aperture in REPEATED["apertures"]:
                        seed = SEED + 1000 * p_index + int(100 * aperture)
                        chain = granjam.discharge_repeated(
                            packing, aperture, REPEATED["avalanches"], model=model, seed=seed
                        )
                        left = len(packing)
                        for k, r in enumerate(chain):
                            left -= r.avalanche_size
                            rows.append(dict(model=name, gamma=gamma, packing=p_index, D=aperture, avalanche=k,
                                             s=r.avalanche_size, jammed=r.jammed, left=left))  # fmt: skip
                            left -= len(r.blocking_arch) if r.jammed else 0
                pd.DataFrame(rows).to_csv(path, index=False)
                print(f"repeated {name} {gamma:g}: {time.process_time() - c0:.0f} s CPU", flush=True)


def fit_b(d: np.ndarray, s_mean: np.ndarray, s_sem: np.ndarray | None = None) -> tuple[float, float, float]:
    """a, b and the standard error of b of ln(s + 1) = a + b D² (weighted when errors are given)."""
    x, y = np.asarray(d, float) ** 2, np.log(np.asarray(s_mean, float) + 1.0)
    w = np.ones_like(x) if s_sem is None else 1.0 / (np.asarray(s_sem, float) / (np.asarray(s_mean, float) + 1.0)) ** 2
    design = np.stack([np.ones_like(x), x], axis=1)
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    a, b = cov @ design.T @ (w * y)
    if s_sem is None:  # scale by the residual variance
        resid = y - (a + b * x)
        cov = cov * (resid @ resid) / max(len(x) - 2, 1)
    return float(a), float(b), float(np.sqrt(cov[1, 1]))


def report(out: Path, silo: Path) -> None:
    rows = []
    if not list(out.glob("fresh_*.csv")):
        raise SystemExit(f"{out}: no fresh_*.csv (run `silo_trend.py run CHAINS {out}` first)")
    fresh = pd.concat([pd.read_csv(p) for p in sorted(out.glob("fresh_*.csv"))], ignore_index=True)
    rep_files = sorted(out.glob("repeated_*.csv"))
    repeated = pd.concat([pd.read_csv(p) for p in rep_files], ignore_index=True) if rep_files else None
    print("## ⟨s⟩(D), fresh protocol (± sem over packings: every 5th of the chain's first 300)\n")
    g = fresh.groupby(["model", "gamma", "D"])["s"].agg(["mean", "sem", "count"]).reset_index()
    g["jam"] = fresh.groupby(["model", "gamma", "D"])["jammed"].mean().to_numpy()
    g["txt"] = [f"{m:.1f} ± {e:.1f} (jams {j:.2f})" for m, e, j in zip(g["mean"], g["sem"], g["jam"])]
    print(markdown(g.pivot_table(index=["model", "gamma"], columns="D", values="txt", aggfunc="first")))
    # Fitted only where the box is far from draining: <s> below N / 10 and at least 95 %
    # of the discharges jammed (an avalanche of most of the box is the box's size, not
    # the opening's).
    fit_ok = (g["mean"] < FIT_MAX_S) & (g["jam"] >= 0.95)
    for (model, gamma), t in g[fit_ok].groupby(["model", "gamma"]):
        for lo in (1.5, 2.0):
            sel = t[t.D >= lo]
            if len(sel) < 3:
                continue
            a, b, e = fit_b(sel.D, sel["mean"], sel["sem"])
            rows.append(
                dict(
                    source=f"granjam {model}, fresh", gamma=gamma, D_range=f"{lo:g}–{sel.D.max():g}", a=a, b=b, b_err=e
                )
            )
    if repeated is not None:
        # The later avalanches of each chain, while at least 1000 disks are left.
        later = repeated[(repeated.avalanche >= 1) & (repeated.left + repeated.s >= 1000)]
        print("\n## ⟨s⟩(D), repeated protocol (avalanches 2–6 of each chain while ≥ 1000 disks are left)\n")
        r = later.groupby(["model", "gamma", "D"])["s"].agg(["mean", "sem", "count"]).reset_index()
        r["txt"] = [f"{m:.1f} ± {e:.1f} ({c})" for m, e, c in zip(r["mean"], r["sem"], r["count"])]
        print(markdown(r.pivot_table(index=["model", "gamma"], columns="D", values="txt", aggfunc="first")))
        for (model, gamma), t in r.groupby(["model", "gamma"]):
            a, b, e = fit_b(t.D, t["mean"], t["sem"])
            rows.append(
                dict(
                    source=f"granjam {model}, repeated",
                    gamma=gamma,
                    D_range=f"{t.D.min():g}–{t.D.max():g}",
                    a=a,
                    b=b,
                    b_err=e,
                )
            )
    data = pd.read_csv(silo, comment="#")
    for source, t in data.groupby("source"):
        t = t[t.D < 6.5]  # To 2005's two points at D = 7 are off the trend
        s = np.exp(t.ln_s_plus_1.to_numpy()) - 1.0
        a, b, e = fit_b(t.D, s)
        rows.append(dict(source=source, gamma=np.nan, D_range=f"{t.D.min():g}–{t.D.max():g}", a=a, b=b, b_err=e))
        low = t[t.D <= 4.2]
        if 2 < len(low) < len(t):
            a, b, e = fit_b(low.D, np.exp(low.ln_s_plus_1.to_numpy()) - 1.0)
            rows.append(
                dict(source=source, gamma=np.nan, D_range=f"{low.D.min():g}–{low.D.max():g}", a=a, b=b, b_err=e)
            )
    fits = pd.DataFrame(rows)
    fits.to_csv(out / "fits.csv", index=False)
    g.to_csv(out / "fresh_means.csv", index=False)
    print("\n## Fits of ln(⟨s⟩ + 1) = a + b D²\n")
    print(markdown(fits, index=False, floatfmt=".3f"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("paths", nargs="+", type=Path)
    ap.add_argument("--models", default="natural")
    ap.add_argument("--silo", type=Path, default=SILO)
    args = ap.parse_args()
    if args.what == "run":
        run(args.paths[0], args.paths[1], args.models.split(","))
    else:
        report(args.paths[0], args.silo)


if __name__ == "__main__":
    main()
