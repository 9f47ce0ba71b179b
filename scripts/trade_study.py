"""The speed/accuracy trade: φ, arches per particle, mean arch size and ⟨s⟩ at D = 2.5
(with standard errors) and the cost per tap, against the step δ, the number of Monte
Carlo loops per tap and the number of equilibration taps.

Usage:
    python scripts/trade_study.py delta --out docs/data/trade          # δ scan
    python scripts/trade_study.py loops --out docs/data/trade          # mc_loops scan
    python scripts/trade_study.py equilibration --out docs/data/trade  # φ against taps
    python scripts/trade_study.py cost --out docs/data/trade           # time per tap, quiet machine
    python scripts/trade_study.py discharge-delta --gammas 0.447 1.0 --deltas 0.0062 0.02 0.05 \
        --equilibration 300 --production 500 --save-every 5 --out docs/data/trade   # the discharge's own δ
    python scripts/trade_study.py report --out docs/data/trade --figure docs/figures/trade_delta.png

Each scan point is a steady-state ensemble (``replicas`` chains run in parallel) with the
fast kernel and one discharge per saved packing. Standard errors come from means of 10
successive saved packings of a chain (successive packings are correlated); the
per-packing rows are kept in ``<out>/<scan>/packings.csv``. ``core_seconds_per_tap`` is the wall time
of the ensemble times the threads, over the taps: the cost of a tap on one core.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import numpy as np
import pandas as pd

import granjam

DELTAS = [0.2, 0.1, 0.05, 0.02, 0.01, 0.0062, 0.003, 0.001]
LOOPS = [0, 2, 5, 10, 20, 40]
GAMMAS = [0.316, 0.447, 1.0]
MEASURES = ["phi", "arches_per_particle", "mean_arch_size", "s"]


def point(gamma: float, args: argparse.Namespace, **options) -> dict:
    """One scan point: means and block standard errors of the measures, ⟨s⟩ at D = 2.5
    and the cost per tap; the per-packing rows are written beside the table."""
    threads = min(args.replicas, granjam.get_num_threads())
    t0 = time.perf_counter()
    ens = granjam.steady_state(
        gamma, equilibration_taps=args.equilibration, production_taps=args.production, save_every=args.save_every,
        replicas=args.replicas, seed=args.seed, threads=threads, kernel="fast", **options,
    )
    taps = args.replicas * (1 + args.equilibration + args.production)
    cost = (time.perf_counter() - t0) * threads / taps
    t0 = time.perf_counter()
    jam = granjam.discharges(ens.packings, [2.5], delta=ens.params["delta"], seed=args.seed, threads=threads, kernel="fast")
    discharge_cost = (time.perf_counter() - t0) * threads / len(jam)
    rows = ens.saved.merge(ens.series, on=["replica", "tap"], how="left")
    rows["s"] = jam["s"].to_numpy()
    key, value = next(iter(options.items()))
    rows.insert(0, key, value)
    rows.insert(0, "gamma", gamma)
    packings_path = pathlib.Path(args.out) / "packings.csv"
    rows[["gamma", key, "replica", "tap", *MEASURES]].to_csv(
        packings_path, mode="a", header=not packings_path.exists(), index=False
    )
    row = dict(gamma=gamma, **options, packings=len(ens.packings), core_seconds_per_tap=cost,
               core_seconds_per_discharge=discharge_cost)
    for m in MEASURES:
        row[m], row[m + "_sem"] = rows[m].mean(), granjam.block_sem(rows, m, 10)
    return row


def scan(args: argparse.Namespace, name: str, values: list, key: str) -> None:
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.csv"
    args.out = str(out / name)
    pathlib.Path(args.out).mkdir(parents=True, exist_ok=True)
    rows = pd.read_csv(path).to_dict("records") if path.exists() else []
    done = {(r["gamma"], r[key]) for r in rows}
    for gamma in args.gammas:
        for v in values:
            if (gamma, v) in done:
                continue
            row = point(gamma, args, **{key: v})
            rows.append(row)
            pd.DataFrame(rows).to_csv(path, index=False)
            print(f"{name}: gamma={gamma} {key}={v}: phi={row['phi']:.4f}±{row['phi_sem']:.4f} "
                  f"arches={row['arches_per_particle']:.4f} <s>={row['s']:.1f}±{row['s_sem']:.1f} "
                  f"{row['core_seconds_per_tap']:.3f} core-s/tap", flush=True)


def equilibration(args: argparse.Namespace) -> None:
    """φ, arches per particle and mean arch size against the tap number from long chains."""
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frames = []
    for gamma in args.gammas:
        ens = granjam.steady_state(
            gamma, equilibration_taps=0, production_taps=args.taps, save_every=args.taps, replicas=args.replicas,
            seed=args.seed, threads=min(args.replicas, granjam.get_num_threads()), kernel="fast",
        )
        s = ens.series[["replica", "tap", "phi", "arches_per_particle", "mean_arch_size"]].copy()
        s.insert(0, "gamma", gamma)
        frames.append(s)
        print(f"equilibration: gamma={gamma} done", flush=True)
    pd.concat(frames).to_csv(out / "equilibration.csv", index=False)


def extrapolate(table: pd.DataFrame, measure: str, upto: float = 0.01) -> tuple[float, float]:
    """Weighted linear fit of ``measure`` against δ for δ <= ``upto``: value at δ = 0 and
    its standard error."""
    t = table[table["delta"] <= upto]
    w = 1.0 / np.maximum(t[measure + "_sem"].to_numpy(), 1e-12) ** 2
    X = np.column_stack([np.ones(len(t)), t["delta"].to_numpy()])
    cov = np.linalg.inv(X.T @ (X * w[:, None]))
    beta = cov @ (X.T @ (w * t[measure].to_numpy()))
    return float(beta[0]), float(np.sqrt(cov[0, 0]))


def cost(args: argparse.Namespace) -> None:
    """Time per tap and per discharge against δ, one thread, measured back to back (run it
    on a quiet machine: the scans' own timings share the cores with other work)."""
    out = pathlib.Path(args.out)
    rows = []
    for gamma in args.gammas:
        base = granjam.deposit(granjam.random_initial(1500, 24.78, seed=1), 24.78, seed=1)
        for s in range(30):
            base = granjam.tap(base, gamma, seed=100 + s)
        for delta in args.deltas:
            p = granjam.tap(base, gamma, delta=delta, seed=1)
            taps = []
            for s in range(3):
                t0 = time.perf_counter()
                p = granjam.tap(p, gamma, delta=delta, seed=2 + s)
                taps.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            jam = granjam.discharges([p] * 4, [2.5], delta=delta, seed=3, threads=1)
            rows.append(dict(gamma=gamma, delta=delta, seconds_per_tap=float(np.median(taps)),
                             seconds_per_discharge=(time.perf_counter() - t0) / len(jam), mean_s_of_4=jam["s"].mean()))
            print(rows[-1], flush=True)
    pd.DataFrame(rows).to_csv(out / "cost.csv", index=False)


def discharge_delta(args: argparse.Namespace) -> None:
    """The discharge's own step: the same steady-state packings (tapped at δ = 0.0062)
    discharged at D = 2.5 with several δ, compared pair by pair with δ = 0.0062."""
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for gamma in args.gammas:
        ens = granjam.steady_state(
            gamma, equilibration_taps=args.equilibration, production_taps=args.production, save_every=args.save_every,
            replicas=args.replicas, seed=args.seed, kernel="fast",
        )
        table = ens.saved.copy()
        for delta in args.deltas:
            t0 = time.perf_counter()
            jam = granjam.jamming(ensemble=ens, apertures=[2.5], seed=args.seed, discharge_delta=delta)
            table[f"s_{delta:g}"] = jam["s"].to_numpy()
            table[f"core_seconds_{delta:g}"] = (time.perf_counter() - t0) * granjam.get_num_threads() / len(jam)
        table.insert(0, "gamma", gamma)
        table.to_csv(out / f"discharge_delta_gamma_{gamma}.csv", index=False)
        ref = table["s_0.0062"]
        for delta in args.deltas:
            d = table[f"s_{delta:g}"] - ref
            print(f"gamma={gamma} discharge delta={delta:g}: <s> = {table[f's_{delta:g}'].mean():.1f}, "
                  f"paired difference from 0.0062 {d.mean():+.1f} ± {d.std(ddof=1) / np.sqrt(len(d)):.1f}, "
                  f"{table[f'core_seconds_{delta:g}'].iloc[0]:.3f} core-s per discharge", flush=True)


def report(args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = pathlib.Path(args.out)
    table = pd.read_csv(out / "delta.csv")
    cost_path = out / "cost.csv"
    if cost_path.exists():
        table = table.merge(pd.read_csv(cost_path)[["gamma", "delta", "seconds_per_tap", "seconds_per_discharge"]],
                            on=["gamma", "delta"], how="left")
    else:
        table["seconds_per_tap"] = table["core_seconds_per_tap"]
    rows = []
    labels = {"phi": "φ", "arches_per_particle": "arches per particle", "s": "⟨s⟩ at D = 2.5"}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for gamma, t in table.groupby("gamma"):
        t = t.sort_values("delta")
        for m in MEASURES:
            v0, e0 = extrapolate(t, m)
            rows.append(dict(gamma=gamma, measure=m, at_delta_0=v0, sem=e0))
            t[m + "_error"] = t[m] - v0
        for ax, m in zip(axes, labels):
            ax.errorbar(t["seconds_per_tap"], t[m + "_error"], yerr=t[m + "_sem"], marker="o", capsize=2,
                        label=f"Γ = {gamma}")
            for _, r in t.iterrows():
                ax.annotate(f"{r['delta']:g}", (r["seconds_per_tap"], r[m + "_error"]), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
    for ax, m in zip(axes, labels.values()):
        ax.set_xscale("log")
        ax.axhline(0.0, color="grey", lw=0.8)
        ax.set_xlabel("seconds per tap, one core (N = 1500)")
        ax.set_ylabel(f"{m}(δ) − {m}(δ → 0)")
        ax.legend(fontsize=8)
    axes[0].set_title("fast kernel; points labelled by δ; δ → 0 from a fit over δ ≤ 0.01", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=120)
    ext = pd.DataFrame(rows)
    ext.to_csv(out / "delta_extrapolated.csv", index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30, "display.float_format", "{:.4g}".format):
        print(table)
        print(ext)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["delta", "loops", "equilibration", "cost", "discharge-delta", "report"])
    ap.add_argument("--gammas", type=float, nargs="+", default=GAMMAS)
    ap.add_argument("--deltas", type=float, nargs="+", default=DELTAS)
    ap.add_argument("--loops", type=int, nargs="+", default=LOOPS)
    ap.add_argument("--equilibration", type=int, default=200)
    ap.add_argument("--production", type=int, default=150)
    ap.add_argument("--save-every", type=int, default=3)
    ap.add_argument("--taps", type=int, default=1000, help="chain length of the equilibration study")
    ap.add_argument("--replicas", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="docs/data/trade")
    ap.add_argument("--figure", default="docs/figures/trade_delta.png")
    args = ap.parse_args()
    if args.command == "delta":
        scan(args, "delta", args.deltas, "delta")
    elif args.command == "loops":
        scan(args, "loops", args.loops, "mc_loops")
    elif args.command == "equilibration":
        equilibration(args)
    elif args.command == "cost":
        cost(args)
    elif args.command == "discharge-delta":
        discharge_delta(args)
    else:
        report(args)


if __name__ == "__main__":
    main()
