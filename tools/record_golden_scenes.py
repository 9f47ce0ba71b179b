"""Records ``tests/data/golden_scenes.json``: the bits of deposits, taps and discharges
in scenes with fixed bodies (walls, hoppers, obstacles, a wall's free end, disks of
several sizes among them), with both kernels, as ``tests/test_golden_scenes.py`` checks
them.

The paper's box is pinned by ``tests/data/golden_e6c568a.json``; these scenes were
pinned only by the reference kernel's agreement. A change that moves them by design
(issue 31: the fixed bodies as contact primitives, the fall onto a wall's end settled
as the fall onto an obstacle) re-records this file in the same commit and says so in
the CHANGELOG.

Usage: ``python tools/record_golden_scenes.py [--check]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import granjam
from granjam import Model, Scene

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "golden_scenes.json"


def digest(*arrays) -> str:
    m = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        m.update(str(a.dtype).encode())
        m.update(str(a.shape).encode())
        m.update(a.tobytes())
    return m.hexdigest()[:16]


def scenes() -> dict[str, tuple[Scene, object]]:
    """Each scene with its disks: a count (equal disks) or sizes."""
    bi = granjam.Bidisperse(ratio=1.4, fraction=0.5)
    return {
        "hopper60": (Scene.hopper(60, opening=3.0, width=12.0), 220),
        "hopper30_obstacle": (Scene.hopper(30, opening=3.0, width=12.0, obstacles=[(6.0, 4.0, 1.0)]), 220),
        "obstacles": (Scene(10.0, obstacles=[(5.0, 2.5, 1.0), (2.0, 5.0, 0.3), (8.2, 1.0, 1.0)]), 200),
        # A shelf with a free end in the box, a wedge of two walls meeting at an end.
        "shelf_wedge": (
            Scene(12.0, walls=[((0.0, 4.0), (4.0, 3.0)), ((7.0, 3.0), (8.5, 5.0)), ((8.5, 5.0), (10.0, 3.0))]),
            220,
        ),
        # Short inclined walls with free ends in the flow, as pegs: falls, rolls and
        # lifts onto the walls' ends.
        "pegs": (
            Scene(
                12.0,
                walls=[
                    ((2.0, 3.0), (3.0, 2.5)),
                    ((6.5, 2.5), (5.5, 3.0)),
                    ((9.0, 3.5), (10.0, 3.0)),
                    ((4.0, 6.0), (5.0, 5.4)),
                ],
            ),
            200,
        ),
        # Polygons: a flat plate and a triangle pointing up over the opening, a concave
        # insert given clockwise, one standing on the base against a wall.
        "polygons": (
            Scene(
                12.0,
                openings=[2.5],
                obstacles=[
                    granjam.Polygon([(4.5, 3.0), (7.5, 3.0), (7.5, 3.4), (4.5, 3.4)]),
                    granjam.Polygon([(8.5, 5.0), (10.5, 5.0), (9.5, 6.5)]),
                    granjam.Polygon([(1.0, 5.0), (3.0, 6.0), (5.0, 5.0), (5.0, 7.0), (1.0, 7.0)][::-1]),
                    granjam.Polygon([(0.0, 0.0), (2.5, 0.0), (2.5, 1.5), (0.0, 2.5)]),
                ],
            ),
            200,
        ),
        "hopper45_bidisperse": (Scene.hopper(45, opening=3.5, width=12.0), bi),
        "obstacle_bidisperse": (Scene(10.0, obstacles=[(5.0, 3.0, 1.2)]), bi),
    }


def current() -> dict[str, str]:
    out: dict[str, str] = {}
    for name, (scene, disks) in scenes().items():
        if isinstance(disks, int):
            pos = granjam.random_initial(disks, scene.closed(), seed=3)
        else:
            pos = granjam.random_initial(200, scene.closed(), seed=3, sizes=disks)
        for kernel in ("plain", "fast"):
            m = Model(delta=0.02, kernel=kernel)
            p = granjam.deposit(pos, scene.closed(), m, seed=1)
            out[f"{name}/deposit/{kernel}"] = digest(p.positions, p.supports, p.radii)
            t = granjam.tap(p, gamma=0.7, model=m, seed=5)
            out[f"{name}/tap/{kernel}"] = digest(t.positions, t.supports)
            opening = scene.openings[0] if scene.openings else granjam.Opening(2.5)
            d = granjam.discharge(t, model=m, seed=3, opening=opening)
            out[f"{name}/discharge/{kernel}"] = digest(
                d.packing.positions, d.packing.supports, d.exited, d.blocking_arch
            )
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the recorded file instead of writing it")
    args = ap.parse_args()
    now = current()
    if args.check:
        old = {k: v for k, v in json.loads(OUT.read_text()).items() if not k.startswith("_")}
        bad = sorted(k for k in set(old) | set(now) if old.get(k) != now.get(k))
        print("\n".join(f"differs: {k}" for k in bad) or f"all {len(now)} cases agree")
        return 1 if bad else 0
    record = {"_how": "python tools/record_golden_scenes.py (granjam " + granjam.__version__ + ")", **now}
    OUT.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(now)} cases to {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
