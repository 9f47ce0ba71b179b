"""Pictures of the first few jams of a study's packings at one Γ and D.

Usage: python scripts/jam_examples.py STUDY_DIR/gamma_1 2.0 docs/figures/jams_gamma1_D2.png
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import granjam
from granjam.reproduce import load_packings


def main() -> None:
    folder, aperture, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    packings = load_packings(folder)
    fig, axes = plt.subplots(1, 4, figsize=(16, 5))
    for i, ax in enumerate(axes):
        d = granjam.discharge(packings[i], aperture, seed=i)
        granjam.plots.plot_packing(d.packing, ax=ax, highlight=d.blocking_arch)
        c = d.center
        ax.set_xlim(c - 5, c + 5)
        ax.set_ylim(-0.5, 8)
        for x in (c - aperture / 2, c + aperture / 2):
            ax.axvline(x, color="b", lw=0.5)
        ax.set_title(f"s={d.avalanche_size} k={d.blocking_k} span={d.blocking_span:.2f}")
    fig.suptitle(f"{folder}: first jams at D = {aperture} (blocking arch in orange, opening between blue lines)")
    fig.savefig(out, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
