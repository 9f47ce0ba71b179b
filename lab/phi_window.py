"""How the packing fraction depends on the measuring window, on the saved packings of a
study.

    python lab/phi_window.py STUDY_DIR [--margins 0.5 1 2 4]

STUDY_DIR is a study written by ``granjam reproduce`` (read with :func:`granjam.load`).
For each Γ it prints a Markdown row: the mean φ over the saved packings with the bulk
window's margin at 0.5, 1, 2 (granjam's default) and 4 diameters
(``granjam.packing_fraction``; "–" where the box is too small for the window), and φ of
the whole column below the free surface, N π/4 over W × (h + 0.5) with h the mean height
of the int(W) highest centres (``phi_column`` of ``lab/rules_screen.py``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rules_screen import phi_column

import granjam


def window_row(packings: list[granjam.Packing], margins: list[float]) -> list[str]:
    """The cells of one Γ: mean φ at each margin, then the whole column's."""
    cells = []
    for m in margins:
        try:
            v = [granjam.packing_fraction(p, margin=m) for p in packings]
        except ValueError:  # the box is too small for a window with this margin
            cells.append("–")
            continue
        cells.append(f"{np.mean(v):.4f}")
    cells.append(f"{np.mean([phi_column(p) for p in packings]):.4f}")
    return cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", type=Path, help="a study folder (granjam reproduce)")
    ap.add_argument("--margins", type=float, nargs="+", default=[0.5, 1.0, 2.0, 4.0], help="window margins, diameters")
    args = ap.parse_args()
    study = granjam.load(args.study)
    print("| Γ | " + " | ".join(f"margin {m:g}" for m in args.margins) + " | whole column |")
    print("|---|" + "---|" * (len(args.margins) + 1))
    for gamma in study.spec.gammas:
        packings = study.packings_of(gamma)
        if packings:
            print(f"| {gamma:g} | " + " | ".join(window_row(packings, args.margins)) + " |")


if __name__ == "__main__":
    main()
