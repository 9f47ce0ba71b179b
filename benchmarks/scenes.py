"""The cost of a tap and a discharge in scenes beside the paper's box, measured side by
side in one run (the machines are noisy: the ratios are the figures to quote).

Usage: python benchmarks/scenes.py [--n N] [--reps R] [--kernel fast|plain]

For each scene (the paper's box, a 60° hopper with the same width and its opening at
D = 2.5, an obstacle low and high over the opening, two openings of 2.5 open at once:
SCENES) a packing of N disks is deposited and tapped
a few times at Γ = 1.0; then, alternating the scenes repetition by repetition, it times
one tap at Γ = 1.0 and one discharge at D = 2.5 of the tapped packing (CPU time of the
process, less disturbed by other work on a shared machine than the wall clock), and
prints the median times, their ratio to the box's, and a discharge's time per disk out
(a hopper's avalanches are longer).
"""

from __future__ import annotations

import argparse
import statistics
import time

import granjam
from granjam import Model, Scene

_W = granjam.paper.WIDTH
SCENES = {
    "paper's box": Scene(_W, openings=[2.5]),
    "hopper 60°": Scene.hopper(60, opening=2.5, width=_W),
    # docs/notebook/scenes.md's obstacle, low (gap 1.5) and high (gap 6) over the opening
    "obstacle g1.5": Scene(_W, openings=[2.5], obstacles=[(_W / 2, 2.5, 1.0)]),
    "obstacle g6": Scene(_W, openings=[2.5], obstacles=[(_W / 2, 7.0, 1.0)]),
    # two openings of 2.5 open at once (a bare discharge opens every opening of the scene)
    "two openings": Scene(_W, openings=[granjam.Opening(2.5, _W / 3), granjam.Opening(2.5, 2 * _W / 3)]),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1500)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--kernel", default="fast")
    args = parser.parse_args()
    model = Model(kernel=args.kernel)
    packings = {}
    for name, scene in SCENES.items():
        p = granjam.deposit(granjam.random_initial(args.n, scene=scene, seed=1), scene, model=model)
        for k in range(3):
            p = granjam.tap(p, 1.0, model=model, seed=k)
        packings[name] = p
    times: dict[str, dict[str, list[float]]] = {name: {"tap": [], "discharge": [], "s": []} for name in SCENES}
    for rep in range(args.reps):
        for name in SCENES:
            t = time.process_time()
            tapped = granjam.tap(packings[name], 1.0, model=model, seed=100 + rep)
            times[name]["tap"].append(time.process_time() - t)
            t = time.process_time()
            out = granjam.discharge(tapped, model=model, seed=rep)
            times[name]["discharge"].append(time.process_time() - t)
            times[name]["s"].append(out.avalanche_size)
    box = next(iter(SCENES))
    print(f"N = {args.n}, kernel {args.kernel}, {args.reps} repetitions, medians (ratio to the {box}):")
    for name in SCENES:
        tap = statistics.median(times[name]["tap"])
        dis = statistics.median(times[name]["discharge"])
        rt = tap / statistics.median(times[box]["tap"])
        rd = dis / statistics.median(times[box]["discharge"])
        s = statistics.mean(times[name]["s"])
        per = sum(times[name]["discharge"]) / max(sum(times[name]["s"]), 1)
        print(
            f"  {name:13s} tap Γ=1.0 {tap * 1e3:8.1f} ms ({rt:4.2f})   discharge D=2.5 {dis * 1e3:8.1f} ms ({rd:4.2f}),"
            f" mean s {s:.1f}, {per * 1e3:.1f} ms per disk out"
        )


if __name__ == "__main__":
    main()
