"""The opening that the first layer leaves: why ⟨s⟩ is flat in D on ordered packings.

The paper (section "Results", the paragraph on the aperture's position) expects that on
ordered packings "particles just at the edges of the orifice do not flow in the
pseudo-dynamics and these will produce a reduced effective aperture", so that ⟨s⟩ would
oscillate with D, and says that this "does not happen in our simulations": the first
layer deviates enough from a crystal to mask it.

This script measures it on a run's saved packings. A discharge releases the disks on the
base whose centres lie in ``[c - D/2, c + D/2]`` (c the box's centre); the disks on the
base just outside stay where they are, so a disk can reach the bottom only between the
nearest two of them. For every packing and D it records:

- ``released``: how many disks on the base the opening takes away;
- ``d_eff``: the gap between the surfaces of the two disks on the base nearest the
  opening that stay, ``x_right - x_left - 1`` (in diameters);
- ``every_landing_exits``: whether every disk that can reach the base between those two
  (its centre in ``[x_left + 1, x_right - 1]``) has its centre in the interval;
- ``same_as_2``: whether the opening releases the same disks as D = 2.0. When it does and
  every landing exits at both, the two discharges are the same scene: with the same
  random numbers they are the same flow, bit for bit (``FirstLayerOpening.same_scene``).

It joins them with the run's discharges (``s``) and prints, per Γ and D, the mean
``d_eff``, the fraction of packings whose opening is D = 2.0's, and ⟨s⟩; then ⟨s⟩ by
``d_eff`` pooled over D, which shows whether the avalanche follows D or the gap.

    python lab/effective_aperture.py /work/runs/chains_natural \\
        docs/data/paper_unac2012/discharges.csv.gz --out docs/data/paper_unac2012
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

import granjam

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown
from paper_chains import chains_width, packing_of, read_chains

APERTURES = granjam.PAPER_APERTURES


def first_layer(packing: granjam.Packing) -> np.ndarray:
    """The sorted x of the disks resting on the base."""
    return np.sort(packing.positions[packing.supports[:, 0] == granjam.BASE, 0])


def openings(packing: granjam.Packing) -> list[dict]:
    """What each aperture leaves of the first layer (``granjam.first_layer_opening``)."""
    found = [granjam.first_layer_opening(packing, d) for d in APERTURES]
    return [
        dict(
            D=o.aperture,
            released=len(o.freed),
            d_eff=o.gap if o.left >= 0 and o.right >= 0 else np.nan,
            every_landing_exits=o.every_landing_exits,
            same_as_2=bool(np.array_equal(o.freed, found[0].freed)),
        )
        for o in found
    ]


def measure(chains: Path, gammas: list[float] | None) -> pd.DataFrame:
    table = read_chains(chains, "packings")
    width = chains_width(chains)
    if gammas:
        table = table[np.isin(np.round(table.gamma, 6), np.round(gammas, 6))]
    rows = []
    for r in table.itertuples():
        packing = packing_of(r, width)
        xs = first_layer(packing)
        spacing = np.diff(xs)
        for o in openings(packing):
            rows.append(
                dict(
                    gamma=r.gamma,
                    packing=r.index,
                    on_base=len(xs),
                    spacing_sd=float(spacing.std()) if len(spacing) > 1 else np.nan,
                    **o,
                )
            )
    return pd.DataFrame(rows)


def report(geometry: pd.DataFrame, discharges: pd.DataFrame) -> str:
    both = geometry.merge(discharges[["gamma", "packing", "D", "s"]], on=["gamma", "packing", "D"], how="inner")
    out = []
    layer = geometry.drop_duplicates(["gamma", "packing"]).groupby("gamma")
    out.append("## The first layer\n")
    out.append(
        markdown(
            pd.DataFrame(
                {
                    "Γ": layer.on_base.mean().index,
                    "disks on the base (mean)": layer.on_base.mean().round(2).to_numpy(),
                    "sd of their spacing (mean)": layer.spacing_sd.mean().round(3).to_numpy(),
                    "packings": layer.size().to_numpy(),
                }
            ),
            index=False,
        )
    )
    out.append("\n## Per Γ and D\n")
    rows = []
    for (gamma, d), g in both.groupby(["gamma", "D"]):
        rows.append(
            {
                "Γ": gamma,
                "D": d,
                "released (mean)": round(g.released.mean(), 2),
                "d_eff (mean ± sd)": f"{g.d_eff.mean():.3f} ± {g.d_eff.std():.3f}",
                "same disks as D = 2": f"{g.same_as_2.mean():.2f}",
                "every landing exits": f"{g.every_landing_exits.mean():.3f}",
                "⟨s⟩": round(g.s.mean(), 1),
                "packings": len(g),
            }
        )
    out.append(markdown(pd.DataFrame(rows), index=False))
    out.append("\n## ⟨s⟩ by whether the opening frees only D = 2.0's disks\n")
    rows = []
    for (gamma, d), g in both[both.D > 2.0].groupby(["gamma", "D"]):
        same, more = g[g.same_as_2], g[~g.same_as_2]
        rows.append(
            {
                "Γ": gamma,
                "D": d,
                "⟨s⟩, the same disks as D = 2.0 (packings)": f"{same.s.mean():.1f} ({len(same)})"
                if len(same)
                else "none",
                "⟨s⟩, more disks (packings)": f"{more.s.mean():.1f} ({len(more)})" if len(more) else "no packing",
            }
        )
    out.append(markdown(pd.DataFrame(rows), index=False))
    out.append("\n## ⟨s⟩ by the gap, pooled over D\n")
    bins = np.array([0.0, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 9.0])
    both["gap"] = pd.cut(both.d_eff, bins)
    rows = []
    for (gamma, gap), g in both.groupby(["gamma", "gap"], observed=True):
        per_d = g.groupby("D").s.agg(["mean", "size"])
        rows.append(
            {
                "Γ": gamma,
                "d_eff": str(gap),
                "discharges": len(g),
                "⟨s⟩": round(g.s.mean(), 1),
                "⟨s⟩ per D (discharges)": ", ".join(
                    f"{d:g}: {m:.1f} ({int(n)})" for d, (m, n) in per_d.iterrows() if n >= 20
                ),
            }
        )
    out.append(markdown(pd.DataFrame(rows), index=False))
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("chains", type=Path, help="a chains folder (lab/paper_chains.py)")
    ap.add_argument("discharges", type=Path, help="its discharges, one row per discharge (gamma, packing, D, s)")
    ap.add_argument("--gammas", type=float, nargs="+", default=None)
    ap.add_argument("--out", type=Path, default=None, help="write effective_aperture.csv.gz and .txt here")
    args = ap.parse_args()
    geometry = measure(args.chains, args.gammas)
    text = report(geometry, pd.read_csv(args.discharges))
    print(text)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        geometry.to_csv(args.out / "effective_aperture.csv.gz", index=False)
        (args.out / "effective_aperture.txt").write_text(text)


if __name__ == "__main__":
    main()
