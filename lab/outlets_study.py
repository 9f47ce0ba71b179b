"""Issue 22, item 6, third study: where the opening sits on the first layer, and two
openings open at once.

    python lab/outlets_study.py run OUT [--part chains|position|pairs|all] [--threads 1]
    python lab/outlets_study.py report OUT --data docs/data/outlets --figure docs/figures/outlets.png

(a) **Position.** ⟨s⟩ at D = 2.5 against the opening's centre over one first-layer
spacing, 11 centres from W/2 to W/2 + 1, in an ordered (Γ = 0.274) and a disordered
(Γ = 1.0) ensemble of the paper's box (W = 24.78, N = 1500). The same packings are
discharged at every centre, so the differences to the centre W/2 are paired.

(b) **Two openings.** Two openings of D = 2.0 centred at W/2 ∓ L/2, for the
centre-to-centre separations L = 2.5, 3, 4, 6, 10, opened at once
(``granjam.discharge(p, openings=[a, b])``), beside each of them alone and one opening
of D = 2.0 at W/2, on the same packings: ⟨s⟩ in total and by opening, whether each
opening ends blocked, and whether the two end under one shared arch.

The ensembles are tapping chains of ``granjam.steady_state`` (the model's defaults: the
paper's δ = 0.0062 for taps and discharges): REPLICAS chains of EQUILIBRATION[Γ] +
PRODUCTION taps, a packing every SAVE_EVERY taps (1000 + 150 at Γ = 0.274, 100 + 150
at Γ = 1.0). Errors are block errors
(``granjam.stats.block_sem``, blocks of BLOCK successive packings of a chain).

``run`` is resumable: each part and Γ writes its own file in OUT when it finishes, and a
file that exists is not made again (``--part`` runs one part; the chains come first).
OUT keeps the chains' packings (``chains_g*.npz``, tens of MB, not committed); ``report``
writes the per-discharge tables, the summary tables and a figure under ``--data`` and
``--figure`` and prints the summary as Markdown.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Opening, Packing, Scene

# The Markdown tables are the doc tooling's (tools/mdtable.py); the lab runs as scripts, not a package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from mdtable import markdown

GAMMAS = (0.274, 1.0)
N = 1500
WIDTH = 24.78
REPLICAS = 2
# Taps before the first saved packing. The ordered ensemble needs the paper's 1000: after
# 100 taps at Γ = 0.274 φ still rose through the production taps (0.846 → 0.857) and the
# first layer held 23 disks, not the steady state's 24. The disordered one is steady
# after 100 (its φ flat from the first saved packing).
EQUILIBRATION = {0.274: 1000, 1.0: 100}
PRODUCTION = 150
SAVE_EVERY = 2
BLOCK = 5
SEED = 2212
POSITION_D = 2.5
SHIFTS = tuple(round(0.1 * k, 1) for k in range(11))
PAIR_D = 2.0
SEPARATIONS = (2.5, 3.0, 4.0, 6.0, 10.0)
PARTS = ("chains", "position", "pairs")


def chains_path(out: Path, gamma: float) -> Path:
    return out / f"chains_g{gamma:g}.npz"


def run_chains(out: Path, gamma: float, threads: int) -> None:
    path = chains_path(out, gamma)
    if path.exists():
        return
    c0, t0 = time.process_time(), time.time()
    ens = granjam.steady_state(
        gamma,
        scene=Scene(WIDTH),
        n=N,
        replicas=REPLICAS,
        equilibration_taps=EQUILIBRATION.get(gamma, 1000),
        production_taps=PRODUCTION,
        save_every=SAVE_EVERY,
        seed=SEED,
        threads=threads,
    )
    phi = ens.series.merge(ens.saved, on=["replica", "tap"])["phi"].to_numpy()
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(
        tmp,
        equilibration=EQUILIBRATION.get(gamma, 1000),
        positions=np.stack([p.positions for p in ens.packings]),
        supports=np.stack([p.supports for p in ens.packings]),
        replica=ens.saved["replica"].to_numpy(),
        tap=ens.saved["tap"].to_numpy(),
        phi=phi,
    )
    tmp.rename(path)
    print(
        f"{path.name}: {len(ens.packings)} packings, φ = {np.nanmean(phi):.4f}, "
        f"{time.process_time() - c0:.0f} s CPU, {time.time() - t0:.0f} s wall",
        flush=True,
    )


def read_chains(out: Path, gamma: float) -> tuple[list[Packing], pd.DataFrame]:
    with np.load(chains_path(out, gamma)) as z:
        scene = Scene(WIDTH)
        packings = [Packing(p, s, scene) for p, s in zip(z["positions"], z["supports"])]
        saved = pd.DataFrame({"replica": z["replica"], "tap": z["tap"], "phi": z["phi"]})
    return packings, saved


def seed_of(gamma: float) -> int:
    """The discharges' seed of ensemble Γ (one per ensemble: its packings are numbered
    from 0, and the streams are by identity)."""
    return SEED + 1 + GAMMAS.index(gamma) if gamma in GAMMAS else SEED + 1 + int(round(gamma * 1000))


def run_position(out: Path, gamma: float, threads: int) -> None:
    path = out / f"position_g{gamma:g}.csv"
    if path.exists():
        return
    packings, saved = read_chains(out, gamma)
    c0 = time.process_time()
    openings = [Opening(POSITION_D, WIDTH / 2 + shift) for shift in SHIFTS]
    jam = granjam.discharges(packings, openings, seed=seed_of(gamma), threads=threads)
    jam["shift"] = np.tile(SHIFTS, len(packings))
    jam["center"] = WIDTH / 2 + jam["shift"]
    first = [granjam.first_layer_opening(packings[p], opening=o) for p in range(len(packings)) for o in openings]
    jam["freed"] = [len(f.freed) for f in first]
    jam["gap"] = [f.gap for f in first]
    jam = jam.merge(saved.drop(columns="phi").rename_axis("packing").reset_index(), on="packing")
    jam.insert(0, "gamma", gamma)
    jam.to_csv(path, index=False)
    print(f"{path.name}: {len(jam)} discharges, {time.process_time() - c0:.0f} s CPU", flush=True)


def run_pairs(out: Path, gamma: float, threads: int) -> None:
    del threads  # one discharge at a time, each timed
    path = out / f"pairs_g{gamma:g}.csv"
    if path.exists():
        return
    packings, saved = read_chains(out, gamma)
    seed = seed_of(gamma)
    c0 = time.process_time()
    rows = []

    def timed(p: int, **where: object) -> tuple[granjam.Discharge, float]:
        t = time.process_time()
        d = granjam.discharge(packings[p], seed=seed, packing_index=p, **where)  # type: ignore[arg-type]
        return d, time.process_time() - t

    for p in range(len(packings)):
        base = {"packing": p, "replica": int(saved["replica"][p]), "tap": int(saved["tap"][p])}
        d, cpu = timed(p, opening=Opening(PAIR_D, WIDTH / 2))
        rows.append(base | {"sep": 0.0, "kind": "one", "s": d.avalanche_size, "s_left": d.avalanche_size})
        rows[-1] |= {"blocked_left": d.jammed, "jammed": d.jammed, "moves": d.moves, "cpu_s": cpu}
        for sep in SEPARATIONS:
            left, right = Opening(PAIR_D, WIDTH / 2 - sep / 2), Opening(PAIR_D, WIDTH / 2 + sep / 2)
            two, cpu = timed(p, openings=[left, right])
            s_left, s_right = (int(v) for v in two.avalanche_by_opening)
            b_left, b_right = (bool(v) for v in two.blocked)
            arches = two.blocking_arches
            shared = bool(len(arches[0]) and np.array_equal(arches[0], arches[1]))
            rows.append(
                base
                | {"sep": sep, "kind": "two", "s": two.avalanche_size, "s_left": s_left, "s_right": s_right}
                | {"blocked_left": b_left, "blocked_right": b_right, "shared": shared, "jammed": two.jammed}
                | {"moves": two.moves, "cpu_s": cpu}
            )
            for side, o in (("left", left), ("right", right)):
                alone, cpu = timed(p, opening=o)
                rows.append(
                    base
                    | {"sep": sep, "kind": side, "s": alone.avalanche_size, f"s_{side}": alone.avalanche_size}
                    | {f"blocked_{side}": alone.jammed, "jammed": alone.jammed, "moves": alone.moves, "cpu_s": cpu}
                )
    table = pd.DataFrame(rows)
    table.insert(0, "gamma", gamma)
    table.to_csv(path, index=False)
    print(f"{path.name}: {len(table)} discharges, {time.process_time() - c0:.0f} s CPU", flush=True)


def run(out: Path, parts: tuple[str, ...], gammas: tuple[float, ...], threads: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for gamma in gammas:
        if "chains" in parts:
            run_chains(out, gamma, threads)
    for gamma in gammas:
        if "position" in parts:
            run_position(out, gamma, threads)
        if "pairs" in parts:
            run_pairs(out, gamma, threads)


def sem(table: pd.DataFrame, column: str) -> float:
    return granjam.stats.block_sem(table, column, BLOCK)


def pm(mean: float, error: float, digits: int = 1) -> str:
    return f"{mean:.{digits}f} ± {error:.{digits}f}"


def position_summary(jam: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (gamma, shift), g in jam.groupby(["gamma", "shift"]):
        ref = jam[(jam.gamma == gamma) & (jam["shift"] == 0.0)].set_index("packing")["s"]
        paired = g.assign(diff=g["s"].to_numpy() - ref.loc[g["packing"]].to_numpy())
        freed = g["freed"].value_counts().sort_index()
        rows.append(
            {
                "Γ": gamma,
                "centre − W/2": shift,
                "⟨s⟩": pm(g["s"].mean(), sem(g, "s")),
                "⟨s⟩ − ⟨s⟩(W/2), paired": "0" if shift == 0 else pm(paired["diff"].mean(), sem(paired, "diff")),
                "P(jam)": f"{g['jammed'].mean():.2f}",
                "disks freed (packings)": ", ".join(f"{k}: {v}" for k, v in freed.items()),
                "mean gap": f"{g['gap'].mean():.2f}",
                "discharges": len(g),
            }
        )
    return pd.DataFrame(rows)


def layer_summary(jam: pd.DataFrame) -> pd.DataFrame:
    """⟨s⟩ against the centre for each chain apart, with the disks its first layer holds
    (a chain whose layer is full, 24 disks, against one with a vacancy)."""
    rows = []
    for (gamma, replica), g in jam.groupby(["gamma", "replica"]):
        row: dict[str, object] = {"Γ": gamma, "chain": replica, "disks on the base": layer_counts(g)}
        for shift, h in g.groupby("shift"):
            row[f"{shift:g}"] = pm(h["s"].mean(), sem(h, "s"))
        rows.append(row)
    return pd.DataFrame(rows)


def layer_counts(g: pd.DataFrame) -> str:
    counts = g.drop_duplicates("packing")["on_base"].value_counts().sort_index()
    return ", ".join(f"{k}: {v}" for k, v in counts.items())


def with_layers(jam: pd.DataFrame, out: Path) -> pd.DataFrame:
    """``jam`` with ``on_base``, the disks on the base of each packing (from the chains in
    OUT; NaN where they are not there)."""
    parts = []
    for gamma, g in jam.groupby("gamma"):
        path = chains_path(out, gamma)
        if path.exists():
            with np.load(path) as z:
                on_base = (z["supports"][:, :, 0] == granjam.BASE).sum(axis=1)
            g = g.assign(on_base=on_base[g["packing"].to_numpy()])
        else:
            g = g.assign(on_base=np.nan)
        parts.append(g)
    return pd.concat(parts, ignore_index=True)


def pairs_summary(pairs: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for gamma, g in pairs.groupby("gamma"):
        one = g[g.kind == "one"]
        rows.append(
            {
                "Γ": gamma,
                "L": "one opening (W/2)",
                "⟨s⟩ two": "—",
                "⟨s_left⟩ + ⟨s_right⟩ alone": "—",
                "two − alone, paired": "—",
                "⟨s_left⟩; ⟨s_right⟩ (two)": "—",
                "⟨s⟩ one": pm(one["s"].mean(), sem(one, "s")),
                "P(both blocked)": f"{one['jammed'].mean():.2f}",
                "P(L)·P(R) alone": "—",
                "corr(s_left, s_right)": "—",
                "shared arch": "—",
            }
        )
        for sep, h in g[g.kind != "one"].groupby("sep"):
            two = h[h.kind == "two"].set_index("packing")
            left = h[h.kind == "left"].set_index("packing").loc[two.index]
            right = h[h.kind == "right"].set_index("packing").loc[two.index]
            alone = two[["replica", "tap"]].assign(
                s=left["s"].to_numpy() + right["s"].to_numpy(),
                diff=two["s"].to_numpy() - (left["s"].to_numpy() + right["s"].to_numpy()),
            )
            corr = np.corrcoef(two["s_left"], two["s_right"])[0, 1] if len(two) > 2 else np.nan
            rows.append(
                {
                    "Γ": gamma,
                    "L": sep,
                    "⟨s⟩ two": pm(two["s"].mean(), sem(two, "s")),
                    "⟨s_left⟩ + ⟨s_right⟩ alone": pm(alone["s"].mean(), sem(alone, "s")),
                    "two − alone, paired": pm(alone["diff"].mean(), sem(alone, "diff")),
                    "⟨s_left⟩; ⟨s_right⟩ (two)": f"{pm(two['s_left'].mean(), sem(two, 's_left'))}; "
                    f"{pm(two['s_right'].mean(), sem(two, 's_right'))}",
                    "⟨s⟩ one": "—",
                    "P(both blocked)": f"{(two['blocked_left'] & two['blocked_right']).mean():.2f}",
                    "P(L)·P(R) alone": f"{left['jammed'].mean() * right['jammed'].mean():.2f}",
                    "corr(s_left, s_right)": f"{corr:.2f}",
                    "shared arch": f"{two['shared'].mean():.2f}",
                }
            )
    return pd.DataFrame(rows)


def cost_summary(pairs: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (gamma, kind), g in pairs.groupby(["gamma", "kind"]):
        rows.append(
            {
                "Γ": gamma,
                "discharge": kind,
                "mean CPU ms": f"{1000 * g['cpu_s'].mean():.1f}",
                "mean moves": f"{g['moves'].mean():.0f}",
                "⟨s⟩": f"{g['s'].mean():.1f}",
                "discharges": len(g),
            }
        )
    return pd.DataFrame(rows)


def figure(jam: pd.DataFrame, pairs: pd.DataFrame | None, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for gamma, g in jam.groupby("gamma"):
        cells = [(shift, h["s"].mean(), sem(h, "s")) for shift, h in g.groupby("shift")]
        x, m, e = (np.array(v) for v in zip(*cells))
        a.errorbar(x, m, e, marker="o", capsize=3, label=f"Γ = {gamma:g}, both chains")
        if "on_base" in g:
            for replica, h in g.groupby("replica"):
                layer = int(h["on_base"].mode().iloc[0])
                means = h.groupby("shift")["s"].mean()
                a.plot(
                    means.index, means.to_numpy(), ":", label=f"Γ = {gamma:g}, chain {replica} ({layer} on the base)"
                )
    a.set_xlabel("opening's centre − W/2 (diameters)")
    a.set_ylabel(f"⟨s⟩ at D = {POSITION_D}")
    a.legend(fontsize=7)
    for gamma, g in (pairs if pairs is not None else pd.DataFrame(columns=["gamma"])).groupby("gamma"):
        two = g[g.kind == "two"]
        cells = [(sep, h["s"].mean(), sem(h, "s")) for sep, h in two.groupby("sep")]
        x, m, e = (np.array(v) for v in zip(*cells))
        (line,) = b.plot([], [])
        b.errorbar(x, m, e, marker="o", capsize=3, color=line.get_color(), label=f"two, Γ = {gamma:g}")
        alone = g[g.kind.isin(["left", "right"])].groupby("sep")["s"].mean() * 2
        b.plot(alone.index, alone.to_numpy(), "--", color=line.get_color(), label=f"each alone, summed, Γ = {gamma:g}")
    b.set_xlabel(f"centre-to-centre separation L (two openings of D = {PAIR_D})")
    b.set_ylabel("⟨s⟩ in total")
    b.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def report(out: Path, data: Path | None, figure_path: Path | None) -> None:
    position = sorted(out.glob("position_g*.csv"))
    pairs = sorted(out.glob("pairs_g*.csv"))
    texts = []
    jam = pd.concat([pd.read_csv(p) for p in position], ignore_index=True) if position else None
    two = pd.concat([pd.read_csv(p) for p in pairs], ignore_index=True) if pairs else None
    if two is not None:
        for column in ("blocked_left", "blocked_right", "shared"):
            two[column] = two[column].fillna(False).astype(bool)
    if jam is not None:
        if "on_base" not in jam:
            jam = with_layers(jam, out)
        texts.append(
            f"(a) ⟨s⟩ at D = {POSITION_D} against the opening's centre\n\n"
            + markdown(position_summary(jam), index=False)
        )
        texts.append(
            "(a') The same, chain by chain (centre − W/2 in the columns)\n\n"
            + markdown(layer_summary(jam), index=False)
        )
    if two is not None:
        texts.append(
            f"(b) Two openings of D = {PAIR_D}, centres W/2 ∓ L/2\n\n" + markdown(pairs_summary(two), index=False)
        )
        texts.append("Cost of a discharge (CPU per call, this machine)\n\n" + markdown(cost_summary(two), index=False))
    missing = [
        f"{part} Γ = {g:g}"
        for part in ("position", "pairs")
        for g in GAMMAS
        if not (out / f"{part}_g{g:g}.csv").exists()
    ]
    if missing:
        texts.append("INCOMPLETE: missing " + ", ".join(missing))
    text = "\n\n".join(texts) + "\n"
    print(text)
    if data is not None:
        data.mkdir(parents=True, exist_ok=True)
        for p in position:
            table = pd.read_csv(p)
            table = table if "on_base" in table else with_layers(table, out)
            table.to_csv(data / (p.name + ".gz"), index=False)
        for p in pairs:
            pd.read_csv(p).to_csv(data / (p.name + ".gz"), index=False)
        (data / "report.md").write_text(text)
    if figure_path is not None and jam is not None:
        figure(jam, two, figure_path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the chains and the discharges (resumable)")
    r.add_argument("out", type=Path)
    r.add_argument("--part", choices=(*PARTS, "all"), default="all")
    r.add_argument("--gammas", type=float, nargs="+", default=list(GAMMAS))
    r.add_argument("--threads", type=int, default=1)
    p = sub.add_parser("report", help="summarise OUT; write the tables and the figure")
    p.add_argument("out", type=Path)
    p.add_argument("--data", type=Path, default=None, help="write the tables here (e.g. docs/data/outlets)")
    p.add_argument("--figure", type=Path, default=None, help="write the figure here (PNG)")
    args = ap.parse_args()
    if args.command == "run":
        parts = PARTS if args.part == "all" else ("chains", args.part) if args.part != "chains" else ("chains",)
        run(args.out, parts, tuple(args.gammas), args.threads)
    else:
        report(args.out, args.data, args.figure)


if __name__ == "__main__":
    main()
