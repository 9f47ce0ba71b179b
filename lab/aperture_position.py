"""Where the opening sits on the first layer: the paper's expected oscillation, as an
experiment on ordered packings.

The paper expects that on packings "so ordered that grains at the first layer always sit
on the same horizontal positions, the mean avalanche size would depend on the horizontal
position of the aperture" and would oscillate with D. On granjam's ordered packings of
the paper's box the first layer is full (24 disks held apart by the walls,
``docs/notebook/rules-study.md``, "The opening the first layer leaves"), and the box's centre
falls between two of its disks. This script discharges the same packings through each D
with the opening at the centre and moved by ``--shift`` (default 0.517, half the
first layer's spacing, which puts it over a disk), and prints, per centre and D, how many
disks on the base the opening frees (``granjam.first_layer_opening``) and ⟨s⟩ with its
block error. The discharges use the same seeds at both centres.

    python lab/aperture_position.py /work/runs/chains_natural --gamma 0.274 \\
        --packings 100 --out docs/data/paper_unac2012/aperture_position_0.274.csv
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

import granjam

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown
from paper_chains import chains_width, packing_of, read_chains

APERTURES = granjam.PAPER_APERTURES


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("chains", type=Path, help="a chains folder (lab/paper_chains.py)")
    ap.add_argument("--gamma", type=float, default=0.274)
    ap.add_argument("--packings", type=int, default=100, help="the last this many saved packings")
    ap.add_argument("--shift", type=float, default=0.517, help="how far to move the opening from the centre")
    ap.add_argument("--model", default="unac2012", help="a preset name")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--out", type=Path, default=None, help="write the per-discharge table here (CSV)")
    args = ap.parse_args()
    table = read_chains(args.chains, "packings", args.gamma).sort_values("index").tail(args.packings)
    width = chains_width(args.chains)
    packings = [packing_of(r, width) for r in table.itertuples()]
    model = granjam.Model.preset(args.model)
    frames = []
    for shift in (0.0, args.shift):
        center = 0.5 * width + shift
        jam = granjam.discharges(packings, APERTURES, center=center, model=model, seed=args.seed, threads=args.threads)
        jam["gamma"] = args.gamma
        jam["shift"] = shift
        jam["freed"] = [
            len(granjam.first_layer_opening(packings[p], d, center).freed) for p, d in zip(jam["packing"], jam["D"])
        ]
        frames.append(jam)
    jam = pd.concat(frames, ignore_index=True)
    rows = []
    for (shift, d), g in jam.groupby(["shift", "D"]):
        # One chain: blocks of 10 successive packings.
        sem = granjam.block_sem(g.assign(replica=0, tap=g["packing"]), "s", 10)
        counts = g["freed"].value_counts().sort_index()
        rows.append(
            {
                "shift": shift,
                "D": d,
                "disks freed (packings)": ", ".join(f"{k}: {v}" for k, v in counts.items()),
                "⟨s⟩": f"{g['s'].mean():.1f} ± {sem:.1f}",
                "discharges": len(g),
            }
        )
    print(f"Γ = {args.gamma}: the last {len(packings)} packings, model {args.model}, seed {args.seed}\n")
    print(markdown(pd.DataFrame(rows), index=False))
    if args.out:
        jam.to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
