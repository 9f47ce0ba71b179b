"""Issue 10, part 2: a paired screening of the discharge-phase rules.

The tap rules are held at the natural reading; a fixed set of steady-state packings per
Γ is discharged under every cell of a two-level design over the rules that act during
the flow. Every cell discharges the same packings with the same seeds, so differences
between cells are paired (the packing-to-packing variance cancels in the contrasts).

    python lab/discharge_rules.py packings OUT    # the steady-state packings (.npz)
    python lab/discharge_rules.py run OUT [--threads 2]
    python lab/discharge_rules.py report OUT

Factors (discharge phase only; the packings are the natural model's):
- ``exit_rule``: at_base | fall_through
- ``move_order``: sweeps (fast kernel) | random (plain kernel: one random unstable
  disk at a time, the paper's "choosing a disk in the system")
- ``support_loss``: keep | fall
- ``roll_arc``: centre | contact

A 2^(4-1) half fraction, defining relation I = ABCD (resolution IV: main effects are
free of two-factor interactions), plus the rest of the full factorial if asked
(``--full``). Each cell writes one CSV; a rerun skips the cells done.
"""

from __future__ import annotations

import argparse
import itertools
import json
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

GAMMAS = (0.447, 1.0)
APERTURES = (2.0, 2.75)
PACKINGS = dict(equilibration_taps=300, production_taps=400, save_every=4)  # 100 per Γ
FACTORS = {
    "exit_rule": ("at_base", "fall_through"),
    "move_order": ("sweeps", "random"),
    "support_loss": ("keep", "fall"),
    "roll_arc": ("centre", "contact"),
}
DELTA = 0.0062
SEED = 2026


def cells(full: bool) -> list[tuple[int, ...]]:
    out = []
    for signs in itertools.product((-1, 1), repeat=len(FACTORS)):
        if full or np.prod(signs) == 1:
            out.append(signs)
    return out


def model_of(signs) -> Model:
    levels = {f: FACTORS[f][(s + 1) // 2] for f, s in zip(FACTORS, signs)}
    kernel = "plain" if levels["move_order"] == "random" else "fast"
    return Model(delta=DELTA, kernel=kernel, **levels)


def name_of(signs) -> str:
    return "cell_" + "".join("+" if s > 0 else "-" for s in signs).replace("+", "p").replace("-", "m")


def make_packings(out: Path, threads: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for gamma in GAMMAS:
        path = out / f"packings_gamma{gamma:g}.npz"
        if path.exists():
            continue
        t0 = time.process_time()
        ens = granjam.steady_state(gamma, seed=SEED, threads=threads, model=Model(), **PACKINGS)
        np.savez_compressed(
            path,
            positions=np.stack([p.positions for p in ens.packings]),
            supports=np.stack([p.supports for p in ens.packings]),
            width=ens.packings[0].width,
            phi=ens.series.merge(ens.saved, on=["replica", "tap"])["phi"].to_numpy(),
        )
        print(f"gamma {gamma:g}: {len(ens.packings)} packings, {time.process_time() - t0:.0f} s CPU", flush=True)


def load_packings(out: Path, gamma: float) -> list[granjam.Packing]:
    z = np.load(out / f"packings_gamma{gamma:g}.npz")
    width = float(z["width"])
    return [granjam.Packing(p, s, width) for p, s in zip(z["positions"], z["supports"])]


def run(out: Path, threads: int, full: bool) -> None:
    for signs in cells(full):
        path = out / f"{name_of(signs)}.csv"
        if path.exists():
            continue
        model = model_of(signs)
        frames = []
        t0 = time.perf_counter()
        c0 = time.process_time()
        for gamma in GAMMAS:
            table = granjam.discharges(load_packings(out, gamma), APERTURES, None, model, SEED, threads=threads)
            table.insert(0, "gamma", gamma)
            frames.append(table)
        table = pd.concat(frames, ignore_index=True)
        for f, s in zip(FACTORS, signs):
            table[f] = FACTORS[f][(s + 1) // 2]
        table["cpu_s"] = time.process_time() - c0
        tmp = path.with_suffix(".tmp")
        table.to_csv(tmp, index=False)
        tmp.rename(path)
        print(f"{name_of(signs)} {model!r}: {len(table)} discharges in {time.perf_counter() - t0:.0f} s", flush=True)


def report(out: Path) -> None:
    tables = [pd.read_csv(p) for p in sorted(out.glob("cell_*.csv"))]
    if not tables:
        raise SystemExit(f"{out}: no cells done")
    data = pd.concat(tables, ignore_index=True)
    data["ln_s"] = np.log(data["s"] + 1.0)
    keys = list(FACTORS)
    means = data.groupby(keys + ["gamma", "D"])["s"].agg(["mean", "sem", "count"]).reset_index()
    jam = data.groupby(keys + ["gamma", "D"])["jammed"].mean().rename("jam_fraction").reset_index()
    means = means.merge(jam, on=keys + ["gamma", "D"])
    means.to_csv(out / "cell_means.csv", index=False)
    print("## Cell means of s (± naive sem over the 100 packings; cells share packings)\n")
    wide = means.assign(col=lambda t: [f"Γ={g:g}, D={d:g}" for g, d in zip(t.gamma, t.D)])
    wide["txt"] = [f"{m:.1f} ± {e:.1f}" for m, e in zip(wide["mean"], wide["sem"])]
    print(markdown(wide.pivot_table(index=keys, columns="col", values="txt", aggfunc="first")))
    # Paired main effects: per packing, the mean over high cells minus the mean over low.
    rows = []
    for (gamma, d), g in data.groupby(["gamma", "D"]):
        for obs in ("s", "ln_s"):
            per = g.pivot_table(index="packing", columns=keys, values=obs)
            for f in keys:
                hi = per.loc[:, per.columns.get_level_values(f) == FACTORS[f][1]].mean(axis=1)
                lo = per.loc[:, per.columns.get_level_values(f) == FACTORS[f][0]].mean(axis=1)
                diff = hi - lo
                rows.append(
                    dict(gamma=gamma, D=d, observable=obs, factor=f, effect=diff.mean(),
                         sem=diff.std(ddof=1) / np.sqrt(len(diff)), low=lo.mean(), high=hi.mean())
                )  # fmt: skip
    eff = pd.DataFrame(rows)
    eff.to_csv(out / "effects.csv", index=False)
    print("\n## Paired main effects (high − low, ± sem over packings)\n")
    eff["txt"] = [f"{e:+.2f} ± {s:.2f}" for e, s in zip(eff["effect"], eff["sem"])]
    eff["col"] = [f"{o} Γ={g:g}, D={d:g}" for o, g, d in zip(eff.observable, eff.gamma, eff.D)]
    print(markdown(eff.pivot_table(index="factor", columns="col", values="txt", aggfunc="first")))
    cpu = data.groupby(keys)["cpu_s"].first()
    print(f"\nCPU: {cpu.sum() / 60:.1f} min over {len(cpu)} cells; per cell:\n{cpu.round(0).to_string()}")
    (out / "design.json").write_text(json.dumps(dict(factors=FACTORS, gammas=GAMMAS, apertures=APERTURES,
                                                    packings=PACKINGS, delta=DELTA, seed=SEED), indent=1))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["packings", "run", "report"])
    ap.add_argument("out", type=Path)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--full", action="store_true", help="all 16 cells, not the half fraction")
    args = ap.parse_args()
    if args.what == "packings":
        make_packings(args.out, args.threads)
    elif args.what == "run":
        run(args.out, args.threads, args.full)
    else:
        report(args.out)


if __name__ == "__main__":
    main()
