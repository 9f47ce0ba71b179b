"""Issue 33, item 4's premise: how much of the stepped kernels' work could an event-driven
kernel skip at all?

An event kernel is cheap where a disk moves among bodies at rest: a free fall, or a roll on
a resting pivot, follows one exact path to one computable event, however many steps δ the
stepped kernels spend on it. A disk falling with the disk under it is a rigid body falling
(the derived rule, ``docs/notebook/delta-limit.md``): one event too. What no event kernel
can skip is the motion *coupled* to a moving contact (a roll on a moving pivot, a rider on a
roller, a disk pressed by a roller): that motion is continuous, its rule is what the screen
of item 1 found has no event-driven limit, and it must be stepped. If a fraction f of the
stepped moves are coupled, an event kernel that steps the coupled motion at the stepped
kernels' δ and skips everything else for free is at most 1/f times cheaper.

This script counts that fraction. It runs the pure-Python reference kernel (bit for bit the
plain kernel: every case is checked against ``granjam`` to the last bit, positions and
supports) with two instruments patched onto its deposition (in this process only):
- a cell grid for the candidates of a contact (``_Deposition.others``, brute force in the
  reference), rebuilt every sweep: a superset of the disks within reach, handed over in
  increasing index, so the path is unchanged (the check says so);
- a classifier of every move. A disk is *moving* in sweep t if it was displaced earlier in
  sweep t, or in sweep t - 1 and is still unstable. A move of disk i is classified by the
  moving disks within a gap of 2δ of i at the start of the move:
  - ``zero``: the move displaced nothing (it found a contact at once);
  - ``free-fall``, ``free-roll``: no moving disk within reach (an exact path among bodies
    at rest: an event kernel does it in one event);
  - ``co-fall``: a fall, and every moving disk within reach fell in its last move (a rigid
    chain falling: one event);
  - ``coupled-fall``: a fall with a rolling disk within reach;
  - ``coupled-roll``: a roll on a pivot at rest with a moving disk within reach;
  - ``pivot-roll``: a roll on a moving pivot (the rider on a roller: the case with no limit
    of its own).
  The last three are the coupled moves; the ceiling is all moves over them.

    python lab/event_share.py run OUT --study 1.0=FOLDER 0.316=FOLDER [--delta 0.0062] [--packings 2] [--gammas 1.0]
    python lab/event_share.py report OUT --data docs/data/event_share

The cases: a tap (the reference's expansion, disordering and deposition) and the discharges
at D = 2 and 3 of saved steady-state packings of the paper's box, taken from study folders
(``--study G=FOLDER``, the packings saved at Γ = G; the data in ``docs/data/event_share``
took chain folders of ``lab/delta_gate.py run``: ``1.0=GATE/g1_d0.0062_c7`` and
``0.316=GATE316/g0.316_d0.0062_c0``). Each case writes ``OUT/<case>.json`` (its counts, the
check, its study folder, its CPU seconds) and is skipped when present (resumable; a case made
from another study folder is refused by name); the costs case prices both
kernels' discharges of the first ``--cost-packings`` packings per Γ.

The classifier's grid takes equal disks (cells of one diameter): a deposition of disks of
other sizes is refused.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))

from mdtable import markdown

import granjam
from granjam import Model
from granjam.reference import deposition as ref_deposition
from granjam.reference import discharging as ref_discharging
from granjam.reference import tapping as ref_tapping

CLASSES = ("zero", "free-fall", "free-roll", "co-fall", "coupled-fall", "coupled-roll", "pivot-roll")
COUPLED = ("coupled-fall", "coupled-roll", "pivot-roll")
OPENINGS = (2.0, 3.0)
REACH = 2.0  # a neighbour within a gap of REACH * δ is in contact for the classifier
CELL = 1.0  # the grid's cell: one diameter (equal disks)


class Classifier:
    """Patches the reference deposition while active (``with Classifier(delta) as c:``) and
    counts its moves by class (``c.counts``)."""

    def __init__(self, delta: float) -> None:
        self.delta = delta
        self.counts = dict.fromkeys(CLASSES, 0)

    def __enter__(self) -> Classifier:
        cls = ref_deposition._Deposition
        self._saved = (cls.move_disk, cls.others)
        classifier = self
        move_disk, _ = self._saved

        def others(state, *excluded):
            # Every call of the reference names the moving disk first (others(i), others(i, on)).
            for k in sorted(classifier.near(state, excluded[0])):
                if k not in excluded:
                    yield k, state.positions[k]

        def classified_move(state, i, rng):
            classifier.move(state, i, rng, move_disk)

        cls.move_disk, cls.others = classified_move, others
        return self

    def __exit__(self, *exc) -> None:
        cls = ref_deposition._Deposition
        cls.move_disk, cls.others = self._saved

    def grid(self, state) -> dict:
        """The cell grid of ``state``, rebuilt at each new sweep: a disk moves at most δ a
        sweep, so two cells either side cover every disk within reach of a contact."""
        if not state.monodisperse:
            raise ValueError("the classifier's grid takes equal disks (radius 0.5) only")
        sweep = state.stats["sweeps"]
        if getattr(state, "_share_grid_sweep", None) != sweep:
            grid: dict = {}
            for k, (x, y) in enumerate(state.positions):
                if state.in_box[k]:
                    grid.setdefault((int(math.floor(x / CELL)), int(math.floor(y / CELL))), []).append(k)
            state._share_grid, state._share_grid_sweep = grid, sweep
        return state._share_grid

    def move(self, state, i: int, rng, move_disk) -> None:
        n = len(state.positions)
        if not hasattr(state, "_share_last"):
            state._share_last = [-10] * n  # the sweep each disk was last displaced in
            state._share_kind = [""] * n  # and how: "fall" or "roll"
        last, kind = state._share_last, state._share_kind
        t = state.stats["sweeps"]
        px, py = state.positions[i]
        ri = state.radii[i]
        pivot = state.supports[i][0]
        moving = []
        for k in self.near(state, i):
            if k != i and (last[k] == t or (last[k] == t - 1 and not state.is_stable(k))):
                qx, qy = state.positions[k]
                if math.hypot(qx - px, qy - py) < ri + state.radii[k] + REACH * self.delta:
                    moving.append(k)
        was_in = state.in_box[i]
        move_disk(state, i, rng)
        qx, qy = state.positions[i]
        if (qx, qy) == (px, py) and state.in_box[i] == was_in:
            self.counts["zero"] += 1
            return
        this = "fall" if qx == px and qy < py or not state.in_box[i] else "roll"
        last[i], kind[i] = t, this
        if not moving:
            self.counts["free-" + this] += 1
        elif this == "fall":
            self.counts["co-fall" if all(kind[k] == "fall" for k in moving) else "coupled-fall"] += 1
        else:
            self.counts["pivot-roll" if pivot in moving else "coupled-roll"] += 1

    def near(self, state, i: int):
        """The disks in the box in the 5 × 5 cells about disk ``i`` (``i`` among them): a
        superset of those within reach of it."""
        grid = self.grid(state)
        x, y = state.positions[i]
        cx, cy = int(math.floor(x / CELL)), int(math.floor(y / CELL))
        for gx in range(cx - 2, cx + 3):
            for gy in range(cy - 2, cy + 3):
                for k in grid.get((gx, gy), ()):
                    if state.in_box[k]:
                        yield k


class ShakenPositions:
    """While active, keeps the centres a reference tap deposits from (after its expansion
    and disordering), so the fast kernel can deposit the same start."""

    def __enter__(self) -> ShakenPositions:
        self._saved = ref_tapping.run_deposition
        self.positions = None

        def keep(positions, *args, **kwargs):
            self.positions = [list(p) for p in positions]
            return self._saved(positions, *args, **kwargs)

        ref_tapping.run_deposition = keep
        return self

    def __exit__(self, *exc) -> None:
        ref_tapping.run_deposition = self._saved


def same_packing(a: granjam.Packing, b: granjam.Packing) -> bool:
    """Bit for bit: centres and supports."""
    return bool((a.positions == b.positions).all() and (a.supports == b.supports).all())


def run_case(out: Path, name: str, job, study: str) -> None:
    """Run ``job`` into ``OUT/<name>.json`` unless done; a case done from another study
    folder (the same name, other packings) is refused, not reused."""
    path = out / f"{name}.json"
    if path.exists():
        made_from = json.loads(path.read_text()).get("study")
        if made_from != study:
            raise SystemExit(f"{path} was made from the study {made_from!r}, not {study!r}: another OUT, or remove it")
        return
    start = time.process_time()
    record = job()
    record["study"] = study
    record["cpu_s"] = round(time.process_time() - start, 1)
    path.write_text(json.dumps(record, indent=1) + "\n")
    if record["case"] == "costs":
        print(f"{name}: {record['cpu_s']} CPU-s", flush=True)
        return
    ceiling = record["moves"] / max(1, sum(record[c] for c in COUPLED))
    print(
        f"{name}: {record['moves']} moves, ceiling {ceiling:.2f}, same as granjam: {record['same']}, "
        f"{record['cpu_s']} CPU-s",
        flush=True,
    )


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = Model(kernel="plain", delta=args.delta)
    fast_model = Model(kernel="fast", delta=args.delta)
    studies = {}
    for item in args.study:
        g, sep, folder = item.partition("=")
        if not sep:
            raise SystemExit(f"--study takes G=FOLDER, got {item!r}")
        studies[float(g)] = folder
    for gamma, folder in studies.items():
        if args.gammas and gamma not in args.gammas:
            continue
        study = granjam.study.load(folder)
        packings = study.packings_of(gamma)
        for p in range(args.packings):
            packing = packings[p]
            seed = 1000 + p
            tag = f"g{gamma:g}_d{args.delta:g}_p{p}"

            def tap_job(packing=packing, seed=seed, gamma=gamma, p=p):
                with Classifier(args.delta) as c, ShakenPositions() as shaken:
                    mine = ref_tapping.tap(packing, gamma, model=model, seed=seed)
                theirs = granjam.tap(packing, gamma, model=model, seed=seed)
                # The fast kernel's cost of the same deposition (its own path: the same
                # statistics, not the same bits).
                _, fast = granjam.deposit(shaken.positions, packing.scene, model=fast_model, seed=seed, stats=True)
                return dict(
                    c.counts,
                    moves=sum(c.counts.values()),
                    fast_moves=int(fast["moves"]),
                    same=same_packing(mine, theirs),
                    case="tap",
                    gamma=gamma,
                    delta=args.delta,
                    packing=p,
                    disks_out=0,
                    fast_disks_out=0,
                )

            run_case(out, f"tap_{tag}", tap_job, folder)
            for d in OPENINGS:

                def discharge_job(packing=packing, seed=seed, d=d, gamma=gamma, p=p):
                    with Classifier(args.delta) as c:
                        mine = ref_discharging.discharge(packing, d, model=model, seed=seed)
                    theirs = granjam.discharge(packing, d, model=model, seed=seed)
                    same = mine.avalanche_size == theirs.avalanche_size and same_packing(mine.packing, theirs.packing)
                    fast = granjam.discharge(packing, d, model=fast_model, seed=seed)
                    return dict(
                        c.counts,
                        moves=sum(c.counts.values()),
                        fast_moves=int(fast.moves),
                        fast_disks_out=int(fast.avalanche_size),
                        same=bool(same),
                        case=f"discharge D={d:g}",
                        gamma=gamma,
                        delta=args.delta,
                        packing=p,
                        disks_out=int(mine.avalanche_size),
                    )

                run_case(out, f"discharge_D{d:g}_{tag}", discharge_job, folder)

        def costs_job(packings=packings, gamma=gamma):
            # Both kernels' cost per disk out on many discharges (Rust alone, no classifier):
            # a discharge by the fast kernel is another avalanche than the plain one, so
            # its cost is compared over many, per disk out.
            sums = {}
            for d in OPENINGS:
                for kernel, m in (("plain", model), ("fast", fast_model)):
                    moves = out_ = 0
                    for p in range(min(args.cost_packings, len(packings))):
                        r = granjam.discharge(packings[p], d, model=m, seed=1000 + p)
                        moves, out_ = moves + int(r.moves), out_ + int(r.avalanche_size)
                    sums[f"{kernel}_moves_D{d:g}"], sums[f"{kernel}_out_D{d:g}"] = moves, out_
            return dict(
                sums, case="costs", gamma=gamma, delta=args.delta, packings=min(args.cost_packings, len(packings))
            )

        run_case(out, f"costs_g{gamma:g}_d{args.delta:g}", costs_job, folder)


def cmd_report(args: argparse.Namespace) -> None:
    out = Path(args.out)
    rows = [json.loads(p.read_text()) for p in sorted(out.glob("*.json"))]
    if not rows:
        raise SystemExit(f"no cases in {out}")
    frame = pd.DataFrame(rows)
    costs = frame[frame["case"] == "costs"]
    frame = frame[frame["case"] != "costs"]
    if not frame["same"].astype(bool).all():
        bad = frame.loc[~frame["same"].astype(bool), ["case", "gamma", "delta", "packing"]]
        raise SystemExit(f"cases whose path differs from granjam's (the instruments changed it):\n{bad}")
    grouped = frame.groupby(["case", "gamma", "delta"], sort=True)
    table = grouped[list(CLASSES) + ["moves", "fast_moves", "disks_out", "cpu_s"]].sum()
    table["runs"] = grouped.size()
    table = table.reset_index()
    shares = table[list(CLASSES)].div(table["moves"], axis=0)
    coupled = table[list(COUPLED)].sum(axis=1)
    lines = []
    for k, row in table.iterrows():
        # A discharge that jams at once may have no coupled move: no ceiling to state.
        ceiling = row["moves"] / coupled[k] if coupled[k] else float("nan")
        if row["case"] == "tap":
            # The fast kernel deposited the same start: its moves against the plain kernel's.
            ratio = row["fast_moves"] / row["moves"]
        else:
            # A discharge by the fast kernel is another avalanche: both kernels' moves per
            # disk out over the many discharges of the costs case.
            d = row["case"].split("D=")[1]
            match = costs[(costs["gamma"] == row["gamma"]) & (costs["delta"] == row["delta"])]
            if match.empty:
                ratio = float("nan")
            else:
                c = match.iloc[0]
                ratio = (c[f"fast_moves_D{d}"] / c[f"fast_out_D{d}"]) / (c[f"plain_moves_D{d}"] / c[f"plain_out_D{d}"])
        line = {
            "case": row["case"],
            "Γ": f"{row['gamma']:g}",
            "δ": f"{row['delta']:g}",
            "runs": int(row["runs"]),
            "moves": int(row["moves"]),
            "disks out": int(row["disks_out"]) if row["disks_out"] else "–",
        }
        for c in CLASSES:
            line[c] = f"{shares.loc[k, c]:.3f}"
        line["coupled"] = f"{coupled[k] / row['moves']:.3f}"
        line["ceiling (plain)"] = "–" if ceiling != ceiling else f"{ceiling:.2f}"
        line["fast / plain"] = "–" if ratio != ratio else f"{ratio:.3f}"
        line["ceiling (fast)"] = "–" if ratio != ratio or ceiling != ceiling else f"{ceiling * ratio:.2f}"
        lines.append(line)
    data = Path(args.data)
    data.mkdir(parents=True, exist_ok=True)
    frame.to_csv(data / "cases.csv", index=False)
    if not costs.empty:
        costs.dropna(axis=1, how="all").to_csv(data / "costs.csv", index=False)
    text = (
        "Moves of the stepped (plain) kernel by class, as shares of all moves; 'coupled' is the\n"
        "share of coupled-fall + coupled-roll + pivot-roll; 'ceiling (plain)' all moves over the\n"
        "coupled ones: the most an event kernel that steps the coupled motion at δ, and does\n"
        "everything else for free, could save against the plain kernel. 'fast / plain' is the\n"
        "fast kernel's cost against the plain kernel's (a tap: its moves on the same start, lazy\n"
        "falls not counted; a discharge: moves per disk out over the costs case's discharges),\n"
        "and 'ceiling (fast)' the same bound against the fast kernel.\n\n" + markdown(pd.DataFrame(lines), index=False)
    )
    (data / "report.txt").write_text(text)
    print(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="classify the moves of taps and discharges (resumable)")
    run.add_argument("out")
    run.add_argument("--delta", type=float, default=0.0062)
    run.add_argument("--packings", type=int, default=2, help="saved packings per Γ, each tapped and discharged")
    run.add_argument(
        "--cost-packings", type=int, default=20, help="saved packings per Γ whose discharges both kernels price"
    )
    run.add_argument("--gammas", type=float, nargs="*", help="only these Γ (default: every study's)")
    run.add_argument(
        "--study", nargs="+", required=True, metavar="G=FOLDER", help="the study holding the saved packings at Γ = G"
    )
    report = sub.add_parser("report", help="the shares and the ceiling, from OUT's cases")
    report.add_argument("out")
    report.add_argument("--data", required=True)
    args = parser.parse_args()
    {"run": cmd_run, "report": cmd_report}[args.command](args)


if __name__ == "__main__":
    main()
