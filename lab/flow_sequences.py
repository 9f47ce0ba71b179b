"""Sequences of avalanches in a small silo (issue 32, first figures): ⟨s⟩ ± block error
after the transient and the CPU time per avalanche under each unjamming rule, with
recirculation, at one opening.

    python lab/flow_sequences.py run docs/data/flow_sequences --avalanches 400
    python lab/flow_sequences.py report docs/data/flow_sequences
    python lab/flow_sequences.py stats docs/data/flow_sequences   # granjam.stats (needs powerlaw)

``run`` deposits one silo (N disks, a box W wide, the default model), taps it once at
Γ = 1 and runs one flow per rule from it, writing each flow's avalanche table
(``<rule>.csv``) and a summary (``summary.csv``); ``report`` prints the summary as a
Markdown table. Nothing here is part of the library.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))


def run(
    out: Path,
    n: int,
    width: float,
    aperture: float,
    avalanches: int,
    rules: list[str],
    seed: int,
    blast_radius: float | None = None,
    tag: str = "",
) -> None:
    import granjam

    out.mkdir(parents=True, exist_ok=True)
    model = granjam.Model()
    packing = granjam.deposit(granjam.random_initial(n, width, seed=seed), width, model, seed=seed)
    packing = granjam.tap(packing, gamma=1.0, model=model, seed=seed + 1)
    rows = []
    for rule in rules:
        start = time.process_time()
        f = granjam.flow(
            packing, aperture, unjam=rule, avalanches=avalanches, model=model, seed=seed + 2, blast_radius=blast_radius
        )
        cpu = time.process_time() - start
        t = f.avalanches.drop(columns=["members"])
        t.to_csv(out / f"{rule}{tag}.csv", index=False)
        mean, sem = f.mean_avalanche(block=20)
        rows.append(
            {
                "label": rule + tag,
                "unjam": rule,
                "blast_radius": f.settings["blast_radius"] if rule == "blast" else float("nan"),
                "n": n,
                "width": width,
                "D": aperture,
                "avalanches": len(t),
                "transient": f.transient,
                "mean_s": mean,
                "sem_s": sem,
                "median_s": float(f.steady["s"].median()),
                "zero_s": int((f.steady["s"] == 0).sum()),
                "ran_out": int((f.steady["ended"] == "ran_out").sum()),
                "mean_time": float(f.steady["time"].mean()),
                "cpu_s": cpu,
                "cpu_ms_per_avalanche": 1000 * cpu / len(t),
                "cpu_ms_per_disk": 1000 * cpu / max(int(t["s"].sum()), 1),
                "lag1_corr": float(np.corrcoef(f.steady["s"].iloc[:-1], f.steady["s"].iloc[1:])[0, 1]),
            }
        )
        print(f"{rule}: {f}, <s> = {mean:.2f} ± {sem:.2f}, {cpu:.1f} s CPU", flush=True)
    # The summary keeps the rows of earlier runs under other labels.
    summary = pd.DataFrame(rows)
    if (out / "summary.csv").exists():
        before = pd.read_csv(out / "summary.csv")
        summary = pd.concat([before[~before["label"].isin(summary["label"])], summary], ignore_index=True)
    summary.to_csv(out / "summary.csv", index=False)


def fresh(out: Path, n: int, width: float, aperture: float, packings: int, seed: int) -> None:
    """The paper's protocol in the same silo, for comparison: one discharge of each of
    ``packings`` packings saved every 2 taps of a steady state at Γ = 1 (20 taps first)."""
    import granjam

    out.mkdir(parents=True, exist_ok=True)
    ens = granjam.steady_state(
        1.0, n=n, width=width, equilibration_taps=20, production_taps=2 * packings, save_every=2, replicas=1,
        seed=seed, progress=False,
    )  # fmt: skip
    table = granjam.discharges(ens.packings, [aperture], seed=seed + 1)
    table.to_csv(out / "fresh.csv", index=False)
    s = table["s"].to_numpy(float)
    m = len(s) // 10
    sem = s[: m * 10].reshape(m, 10).mean(axis=1).std(ddof=1) / np.sqrt(m)
    print(
        f"fresh deposits (Γ = 1): {len(s)} discharges, <s> = {s.mean():.2f} ± {sem:.2f}, ran out {(~table['jammed']).sum()}"
    )


def gaps(out: Path, n: int, width: float, aperture: float, avalanches: int, seeds: list[int]) -> None:
    """Under remove the disks on the base beside the opening never move: the opening the
    first layer leaves is the silo's for the whole sequence. One silo per seed (deposited,
    tapped once at Γ = 1), its first layer's gap, and ⟨s⟩ of a remove + recirculate
    sequence from it; the gap checked unchanged at the end."""
    import granjam

    out.mkdir(parents=True, exist_ok=True)
    model = granjam.Model()
    rows = []
    for seed in seeds:
        packing = granjam.deposit(granjam.random_initial(n, width, seed=seed), width, model, seed=seed)
        packing = granjam.tap(packing, gamma=1.0, model=model, seed=seed + 1)
        first = granjam.first_layer_opening(packing, aperture)
        f = granjam.flow(packing, aperture, unjam="remove", avalanches=avalanches, model=model, seed=seed + 2)
        last = granjam.first_layer_opening(f.packing, aperture)
        mean, sem = f.mean_avalanche(block=10)
        rows.append(
            {
                "seed": seed,
                "n": n,
                "gap": first.gap,
                "gap_at_end": last.gap,
                "transient": f.transient,
                "mean_s": mean,
                "sem_s": sem,
                "ran_out": int((f.steady["ended"] == "ran_out").sum()),
            }
        )
        print(f"seed {seed}: gap {first.gap:.3f} (end {last.gap:.3f}), <s> = {mean:.1f} ± {sem:.1f}", flush=True)
    pd.DataFrame(rows).to_csv(out / f"gaps_n{n}.csv", index=False)


def report(out: Path) -> None:
    from mdtable import markdown

    t = pd.read_csv(out / "summary.csv")
    rows = [
        [
            r.label,
            f"{r.n}",
            f"{r.avalanches}",
            f"{r.transient}",
            f"{r.mean_s:.1f} ± {r.sem_s:.1f}",
            f"{r.median_s:.0f}",
            f"{r.zero_s}",
            f"{r.ran_out}",
            f"{r.lag1_corr:.2f}",
            f"{r.mean_time:.1f}",
            f"{r.cpu_ms_per_avalanche:.0f}",
            f"{r.cpu_ms_per_disk:.1f}",
        ]
        for r in t.itertuples()
    ]
    header = ["unjam", "N", "avalanches", "transient", "⟨s⟩ ± block sem", "median s", "s = 0", "ran out", "lag-1 corr.",
              "⟨time⟩ (δ·sweeps)", "CPU ms / avalanche", "CPU ms / disk out"]  # fmt: skip
    print(markdown(pd.DataFrame(rows, columns=header), index=False))


def stats_report(out: Path, delta: float) -> None:
    """The statistics of each committed sequence's steady part (its transient cut by
    MSER-5, as ``Flow.steady``) by ``granjam.stats``: the survival's median, the lag 1,
    2 and 5 correlations (errors over blocks of 10 avalanches), the flow rate from the
    opening to the last exit (the tables keep no exits, so not ``Flow.rate``'s default
    from the first exit), the tail test, and the avalanches of s = 0 (p(s)'s bin of its
    own). Needs the ``powerlaw`` package."""
    from mdtable import markdown

    from granjam import stats
    from granjam.flowing import mser_truncation

    rows = []
    for r in pd.read_csv(out / "summary.csv").itertuples():
        t = pd.read_csv(out / f"{r.label}.csv")
        t = t.iloc[mser_truncation(t["s"]) :]
        s, jammed = t["s"].to_numpy(), (t["ended"] == "jammed").to_numpy()
        lag = stats.lag_correlation(s, lags=(1, 2, 5), block=10)
        _, rate, rate_err = stats.flow_rate(s, t["last_exit"] * delta, groups=np.arange(len(t)) // 10)
        tail = stats.tail_test(s, jammed=jammed)
        median = stats.kaplan_meier_median(s, jammed)
        rows.append(
            [r.label, f"{r.n}", f"{len(t)}", f"{int((~jammed).sum())}", "–" if np.isnan(median) else f"{median:g}"]
            + [f"{c.correlation:+.2f} ± {c.correlation_err:.2f}" for c in lag.itertuples()]
            + [f"{rate:.2f} ± {rate_err:.2f}", f"{tail.R:+.2f}", f"{tail.p:.2g}", f"{tail.xmin:g}", f"{tail.n_tail}",
               tail.preferred() + "".join(f" ({note})" for note in tail.notes),
               f"{int(stats.log_binned_pdf(s, jammed)['count'].iloc[0])}"]
        )  # fmt: skip
    header = ["unjam", "N", "steady", "ran out", "median s (KM)", "r(1)", "r(2)", "r(5)", "rate (disks / time)",
              "tail R", "tail p", "xmin", "n tail", "tail", "s = 0"]  # fmt: skip
    print(markdown(pd.DataFrame(rows, columns=header), index=False))


def cost_report(out: Path) -> None:
    """The cost per disk out along each committed sequence (issue 32, item 7): the core's
    moves per disk out in each quarter of the sequence (avalanches with s > 0), the moves
    being what the CPU time follows (98 % of it is the discharges) and, unlike it, the
    same on any machine and load."""
    from mdtable import markdown

    rows = []
    for r in pd.read_csv(out / "summary.csv").itertuples():
        t = pd.read_csv(out / f"{r.label}.csv")
        t = t[t["s"] > 0].reset_index(drop=True)
        n = len(t)
        quarters = [t.iloc[k * n // 4 : (k + 1) * n // 4] for k in range(4)]
        per_disk = [q["moves"].sum() / q["s"].sum() for q in quarters]
        rows.append([r.label, f"{r.n}", f"{n}", *(f"{v:,.0f}" for v in per_disk), f"{per_disk[3] / per_disk[1]:.2f}"])
    header = ["unjam", "N", "avalanches (s > 0)", "moves / disk out, 1st quarter", "2nd", "3rd", "4th", "4th / 2nd"]
    print(markdown(pd.DataFrame(rows, columns=header), index=False))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one flow per rule and write the tables")
    r.add_argument("out", type=Path)
    r.add_argument("--n", type=int, default=300)
    r.add_argument("--width", type=float, default=10.0)
    r.add_argument("--aperture", type=float, default=3.0)
    r.add_argument("--avalanches", type=int, default=400)
    r.add_argument("--rules", nargs="+", default=["remove", "blast", "tap"])
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--blast-radius", type=float, default=None, help="the blast's region (default: the library's)")
    r.add_argument("--tag", default="", help="appended to each rule's file name and label (a second run of a rule)")
    fr = sub.add_parser("fresh", help="one discharge per packing of a steady state at Γ = 1, in the same silo")
    fr.add_argument("out", type=Path)
    fr.add_argument("--n", type=int, default=600)
    fr.add_argument("--width", type=float, default=10.0)
    fr.add_argument("--aperture", type=float, default=3.0)
    fr.add_argument("--packings", type=int, default=200)
    fr.add_argument("--seed", type=int, default=1)
    g = sub.add_parser("gaps", help="the first layer's gap beside the opening against <s> under remove, per silo")
    g.add_argument("out", type=Path)
    g.add_argument("--n", type=int, default=300)
    g.add_argument("--width", type=float, default=10.0)
    g.add_argument("--aperture", type=float, default=3.0)
    g.add_argument("--avalanches", type=int, default=150)
    g.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)))
    p = sub.add_parser("report", help="print the summary as a Markdown table")
    p.add_argument("out", type=Path)
    st = sub.add_parser("stats", help="granjam.stats on each committed sequence's steady part (needs powerlaw)")
    st.add_argument("out", type=Path)
    st.add_argument("--delta", type=float, default=0.0062, help="the discharge step the runs used (default model's)")
    c = sub.add_parser("cost", help="moves per disk out in each quarter of each committed sequence")
    c.add_argument("out", type=Path)
    args = parser.parse_args(argv)
    if args.command == "cost":
        cost_report(args.out)
        return
    if args.command == "run":
        run(
            args.out, args.n, args.width, args.aperture, args.avalanches, args.rules, args.seed, args.blast_radius,
            args.tag,
        )  # fmt: skip
    elif args.command == "gaps":
        gaps(args.out, args.n, args.width, args.aperture, args.avalanches, args.seeds)
    elif args.command == "fresh":
        fresh(args.out, args.n, args.width, args.aperture, args.packings, args.seed)
    elif args.command == "stats":
        stats_report(args.out, args.delta)
    else:
        report(args.out)


if __name__ == "__main__":
    main()
