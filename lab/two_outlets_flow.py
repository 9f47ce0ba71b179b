"""Two outlets in steady flow (issue 32, item 6): how often does a flowing outlet free its
jammed neighbour, against their separation (Kunte, Doshi & Orpe, Phys. Rev. E 90,
020201, 2014: intermittent flow through one orifice lets the adjacent jammed one
resume; the combined avalanche grows by about an order of magnitude with the
inter-orifice distance)?

    python lab/two_outlets_flow.py run OUT [--workers 2 --worker K]   # resumable
    python lab/two_outlets_flow.py report OUT [--data docs/data/two_outlets_flow]

The paper's box (W = 24.78, N = 1500), one silo (random_initial seed 4000, deposited,
tapped TAPS times at Γ = 1, default model), and two openings of width D = 2.5 centred at
W/2 ∓ L/2 for each centre-to-centre separation L (an edge-to-edge gap L − D), or one
opening alone. A unit is one flow: ``granjam.flow(silo, openings, unjam="tap",
refill="continuous", disks=DISKS, avalanches=AVALANCHES, seed=…)``: an avalanche runs
while either opening flows and ends when both are blocked; each jam of the pair is
broken by a tap of the silo (Γ = 1), every disk out is put back at once.

The observable. The core knows only that an avalanche ended with both openings blocked;
an opening that blocks while its neighbour flows is seen in its exits: a **pause**, a
time longer than TAU without an exit at that opening while the avalanche goes on (TAU =
10 times the single opening's mean time between exits in steady flow, measured in the
run of one opening). A pause that ends with an exit at that opening before the
avalanche ends is a jam **freed** by the flow next to it; one that lasts to the
avalanche's end is a jam that held. P(freed) = freed / pauses. A pause of one opening
alone (no neighbour to free it) is the rule's false alarm: a slow trickle. Nothing here
is part of the library.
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
TAPS = 30
APERTURE = 2.5
SEPARATIONS = (None, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 12.0)
"""Centre-to-centre separations (None: one opening alone). At L = 3 the openings' edges
are half a diameter apart: no disk can rest on the base between them."""
DISKS = 6000
BLAST_ONE_DISKS = 3000
AVALANCHES = 1500
TAU_FACTOR = 10.0


def label(sep: float | None) -> str:
    return "single" if sep is None else f"L{sep:g}"


def openings(sep: float | None):
    from granjam import Opening

    if sep is None:
        return [Opening(APERTURE, WIDTH / 2)]
    return [Opening(APERTURE, WIDTH / 2 - sep / 2), Opening(APERTURE, WIDTH / 2 + sep / 2)]


def silo():
    import granjam

    model = granjam.Model()
    p = granjam.deposit(granjam.random_initial(N, WIDTH, seed=4000), WIDTH, model, seed=4000)
    for k in range(TAPS):
        p = granjam.tap(p, gamma=1.0, model=model, seed=4_000_000 + k)
    return p, model


def run(out: Path, workers: int, worker: int, blast_one: bool = False) -> None:
    """The flows of every separation; with ``blast_one``, the variant in which each jam
    is broken by the air jet at the left opening only (``unjam_only=0``), so that the
    right one flows again only if the flow beside it frees it (units ``blast0_L<L>``;
    BLAST_ONE_DISKS disks out each)."""
    import granjam

    (out / "units").mkdir(parents=True, exist_ok=True)
    made = None
    for n, sep in enumerate(SEPARATIONS):
        if n % workers != worker or (blast_one and sep is None):
            continue
        stem = out / "units" / (f"blast0_{label(sep)}" if blast_one else label(sep))
        if Path(f"{stem}_exits.csv").exists():
            continue
        if made is None:
            made = silo()
        p, model = made
        start = time.process_time()
        rule = {"unjam": "blast", "unjam_only": 0} if blast_one else {"unjam": "tap"}
        f = granjam.flow(
            p,
            openings(sep),
            refill="continuous",
            disks=BLAST_ONE_DISKS if blast_one else DISKS,
            avalanches=AVALANCHES,
            model=model,
            seed=n,
            **rule,
        )
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        for frame, path in ((t, f"{stem}_avalanches.csv"), (f.exits, f"{stem}_exits.csv")):
            frame.insert(0, "L", np.nan if sep is None else sep)
            tmp = Path(path).with_suffix(".tmp")
            frame.to_csv(tmp, index=False)
            os.replace(tmp, path)
        with open(out / "costs.csv", "a") as c:
            c.write(f"{stem.name},{len(t)},{int(t['s'].sum())},{cpu:.3f}\n")
        print(f"{label(sep)}: {f}, {cpu:.0f} s", flush=True)


def pauses(exits: pd.DataFrame, avalanches: pd.DataFrame, delta: float, tau: float, n_openings: int) -> pd.DataFrame:
    """Every pause longer than ``tau`` (model time) at each opening within an avalanche
    that goes on: its start, and whether that opening flowed again before the
    avalanche's end (freed)."""
    rows = []
    end_of = dict(zip(avalanches["avalanche"], avalanches["last_exit"]))
    for a, e in exits.groupby("avalanche"):
        last = end_of[a]
        for j in range(n_openings):
            sw = e.loc[e["opening"] == j, "sweep"].to_numpy()
            if len(sw) == 0:
                continue
            gaps = np.diff(sw) * delta
            for k in np.flatnonzero(gaps > tau):
                rows.append({"avalanche": a, "opening": j, "at": sw[k], "length": gaps[k], "freed": True})
            # The last exit at j: if the avalanche went on for longer than tau after
            # it, the opening blocked and stayed blocked.
            if (last - sw[-1]) * delta > tau:
                rows.append(
                    {"avalanche": a, "opening": j, "at": sw[-1], "length": (last - sw[-1]) * delta, "freed": False}
                )
    return pd.DataFrame(rows, columns=["avalanche", "opening", "at", "length", "freed"])


def report(out: Path, data: Path | None) -> None:
    from mdtable import markdown

    import granjam
    from granjam.flowing import mser_truncation

    delta = granjam.Model().discharge_step
    single = sorted((out / "units").glob("single_exits.csv*"))
    if not single:
        raise SystemExit("report needs the single opening's run first")
    e1 = pd.read_csv(single[0])
    same = e1["avalanche"].to_numpy()[1:] == e1["avalanche"].to_numpy()[:-1]
    mean_gap = float((np.diff(e1["sweep"].to_numpy())[same]).mean() * delta)
    tau = TAU_FACTOR * mean_gap
    rows = []
    for sep in SEPARATIONS:
        found = sorted((out / "units").glob(f"{label(sep)}_exits.csv*"))
        if not found:
            continue
        t = pd.read_csv(sorted((out / "units").glob(f"{label(sep)}_avalanches.csv*"))[0])
        e = pd.read_csv(found[0])
        cut = mser_truncation(t["s"])
        t, e = t.iloc[cut:], e[e["avalanche"] >= cut]
        pz = pauses(e, t, delta, tau, 1 if sep is None else 2)
        jammed = t["ended"] == "jammed"
        freed = int(pz["freed"].sum()) if len(pz) else 0
        n_p = len(pz)
        p_free = freed / n_p if n_p else np.nan
        err = np.sqrt(p_free * (1 - p_free) / n_p) if n_p else np.nan
        rows.append(
            {
                "L": "one opening" if sep is None else sep,
                "edge gap": "–" if sep is None else sep - APERTURE,
                "steady avalanches": len(t),
                "jams": int(jammed.sum()),
                "disks out": int(t["s"].sum()),
                # Disks out over jams, and the error of an exponential size's mean.
                "<s> (both)": f"{t['s'].sum() / max(int(jammed.sum()), 1):.1f} ± "
                f"{t['s'].sum() / max(int(jammed.sum()), 1) / np.sqrt(max(int(jammed.sum()), 1)):.1f}",
                "pauses > tau": n_p,
                "freed": freed,
                # No freed pause: the 95 % upper bound of a binomial proportion (3 / n).
                "P(freed)": "–"
                if not n_p
                else f"{p_free:.3f} ± {err:.3f}"
                if freed
                else f"0 (< {3 / n_p:.3f} at 95 %)",
                # Two outlets that did not act on each other would each give the
                # single opening's avalanches: their sum until both are blocked.
                "pauses per 1000 disks": f"{1000 * n_p / max(int(t['s'].sum()), 1):.2f}",
            }
        )
    print(f"tau = {tau:.2f} (10 x the single opening's mean time between exits, {mean_gap:.3f})")
    every = pd.concat([pd.read_csv(f) for f in sorted((out / "units").glob("L*_avalanches.csv*"))])
    print(
        f"all separations: {int(sum(r['freed'] for r in rows if r['L'] != 'one opening'))} freed of "
        f"{int(sum(r['pauses > tau'] for r in rows if r['L'] != 'one opening'))} pauses; "
        f"{len(every)} avalanches of two openings"
    )
    frame = pd.DataFrame(rows)
    print(markdown(frame, index=False))
    # The rule's threshold: a short pause is a fluctuation of the flow as often at one
    # opening alone (which has no neighbour to free it) as at two, so the freed pauses
    # per 1000 disks at two openings are compared with the one opening's pauses.
    sens = []
    for factor in (3.0, 5.0, TAU_FACTOR, 20.0):
        counts = {"pauses": 0, "freed": 0, "disks": 0}
        for sep in SEPARATIONS[1:]:
            t = pd.read_csv(sorted((out / "units").glob(f"{label(sep)}_avalanches.csv*"))[0])
            e = pd.read_csv(sorted((out / "units").glob(f"{label(sep)}_exits.csv*"))[0])
            cut = mser_truncation(t["s"])
            t, e = t.iloc[cut:], e[e["avalanche"] >= cut]
            pz = pauses(e, t, delta, factor * mean_gap, 2)
            counts["pauses"] += len(pz)
            counts["freed"] += int(pz["freed"].sum())
            counts["disks"] += int(t["s"].sum())
        t1 = pd.read_csv(sorted((out / "units").glob("single_avalanches.csv*"))[0])
        cut = mser_truncation(t1["s"])
        p1 = pauses(e1[e1["avalanche"] >= cut], t1.iloc[cut:], delta, factor * mean_gap, 1)
        sens.append(
            {
                "tau / mean gap": factor,
                "two openings: pauses": counts["pauses"],
                "freed": counts["freed"],
                "freed per 1000 disks": round(1000 * counts["freed"] / counts["disks"], 2),
                "one opening: pauses per 1000 disks (all resumed)": round(
                    1000 * len(p1) / max(int(t1.iloc[cut:]["s"].sum()), 1), 2
                ),
            }
        )
    print()
    print(markdown(pd.DataFrame(sens), index=False))
    # The variant: the jam broken at the left opening only. After the first avalanche
    # the right opening starts every avalanche blocked; it lets disks out in an
    # avalanche only if the flow at the left frees it.
    variant = []
    for sep in SEPARATIONS[1:]:
        found = sorted((out / "units").glob(f"blast0_{label(sep)}_avalanches.csv*"))
        if not found:
            continue
        t = pd.read_csv(found[0]).iloc[1:]
        e = pd.read_csv(sorted((out / "units").glob(f"blast0_{label(sep)}_exits.csv*"))[0])
        flowed = t.loc[t["s_1"] > 0, "avalanche"]
        # When the right opening's first disk left: in the first sweep, it was a disk
        # the unjam's closed-box deposit had laid on the base over it (the jet's disks
        # settle with every opening closed), not a disk the flow beside it freed.
        first = e[(e["opening"] == 1) & e["avalanche"].isin(flowed)].groupby("avalanche")["sweep"].min()
        at_once, later = int((first <= 1).sum()), int((first > 1).sum())
        variant.append(
            {
                "L": sep,
                "avalanches after the first": len(t),
                "left opening's disks out": int(t["s_0"].sum()),
                "right one flowed": len(flowed),
                "from the first sweep": at_once,
                "freed later, by the flow": later,
                "freed by the flow, fraction": f"{later / len(t):.3f}"
                if later
                else f"0 (< {3 / max(len(t), 1):.3f} at 95 %)",
                "right opening's disks out": int(t["s_1"].sum()),
            }
        )
    if variant:
        print()
        print(markdown(pd.DataFrame(variant), index=False))
    if data is not None:
        data.mkdir(parents=True, exist_ok=True)
        frame.to_csv(data / "summary.csv", index=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--worker", type=int, default=0)
    r.add_argument("--blast-one", action="store_true", help="the air jet at the left opening only")
    rep = sub.add_parser("report")
    rep.add_argument("out", type=Path)
    rep.add_argument("--data", type=Path)
    a = ap.parse_args()
    if a.cmd == "run":
        run(a.out, a.workers, a.worker, a.blast_one)
    else:
        report(a.out, a.data)


if __name__ == "__main__":
    main()
