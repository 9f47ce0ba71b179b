"""How the packing fraction depends on the measuring window, on saved packings of a study.

Usage: python lab/phi_window.py STUDY_DIR
For each Γ: φ with margins 0.5, 1, 2 (default), 4 diameters, and φ of the whole column
below the free surface counted as N π/4 over W × (mean height of the column tops).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import granjam
from granjam.reproduce import _done, load_packings


def main() -> None:
    out = Path(sys.argv[1])
    margins = [0.5, 1.0, 2.0, 4.0]
    print("| Γ | " + " | ".join(f"margin {m:g}" for m in margins) + " | whole column |")
    print("|---|" + "---|" * (len(margins) + 1))
    for folder in sorted(_done(out), key=lambda f: float(f.name[6:])):
        packings = load_packings(folder)
        cells = []
        for m in margins:
            try:
                v = [granjam.packing_fraction(p, margin=m) for p in packings]
            except ValueError:  # the box is too small for a window with this margin
                cells.append("–")
                continue
            cells.append(f"{np.mean(v):.4f}")
        whole = []
        for p in packings:
            y = p.positions[:, 1]
            top = np.mean(np.sort(y)[-int(p.width) :]) + 0.5
            whole.append(len(p) * np.pi / 4 / (p.width * top))
        print(f"| {float(folder.name[6:]):g} | " + " | ".join(cells) + f" | {np.mean(whole):.4f} |")


if __name__ == "__main__":
    main()
