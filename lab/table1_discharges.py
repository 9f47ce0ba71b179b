"""Table 1 under any model whose tap rules are those of a finished set of chains
(``lab/paper_chains.py``): discharge every saved packing once through every opening
of the paper, resumably, then report φ and ⟨s⟩ with block errors, the paper's values and
z-scores.

    python lab/table1_discharges.py run CHAINS OUT --model unac2012 [--threads 1]
    python lab/table1_discharges.py report CHAINS OUT

The discharges are those :func:`granjam.study.run_study` would run for the model (the
same seed, streams and batches), so the result is the model's paper-scale study; only
the chains are shared. The script refuses a model whose tap rules differ from the
chains'.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
from paper_chains import chains_model, packing_of, provenance, read_chains

import granjam
from granjam import Model, block_sem
from granjam.study import SCALES, StudySpec

# The fields the chains depend on besides the kernel (the discharges may run another
# kernel: the two kernels share the rules and the statistics).
TAP_FIELDS = ("delta", "move_order", "support_loss", "roll_arc", "scale_from", "mc_loops", "mc_order", "mc_step")
TABLE1 = Path(granjam.__file__).parent / "data" / "unac2012_table1.csv"
BATCH = 50
BLOCK = 50  # 10 blocks of 50 successive packings (500 taps), as `granjam report`


# The protocol fields the chains' files must share with the paper-scale spec.
PROTOCOL_FIELDS = ("n", "width", "equilibration_taps", "production_taps", "save_every", "replicas", "seed")


def chains_spec(chains: Path) -> StudySpec:
    """The paper-scale study of the chains' model; refuses chains run with another protocol."""
    spec = StudySpec(model=chains_model(chains), scale="paper", **SCALES["paper"])
    ran = provenance(chains)["spec"]
    differ = [f"{f}: {ran.get(f)!r} != {getattr(spec, f)!r}" for f in PROTOCOL_FIELDS if ran.get(f) != getattr(spec, f)]
    if differ:
        raise SystemExit(f"{chains}: not paper-scale chains ({'; '.join(differ)})")
    return spec


def packings_table(chains: Path, gamma: float) -> pd.DataFrame:
    """The saved packings of one Γ (none yet: an empty table)."""
    try:
        return read_chains(chains, "packings", gamma)
    except FileNotFoundError:
        return pd.DataFrame(columns=["gamma", "index", "positions", "supports"])


def run(chains: Path, out: Path, model: Model, threads: int, gammas: list[float] | None = None) -> None:
    spec = chains_spec(chains)
    tap_rules = {f: getattr(spec.model, f) for f in TAP_FIELDS}
    mine = {f: getattr(model, f) for f in TAP_FIELDS}
    if tap_rules != mine:
        raise SystemExit(f"the model's tap rules {mine} differ from the chains' {tap_rules}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "model.json").write_text(model.to_json())
    # Two processes may share the work, e.g. one from each end of the Γ list: a batch
    # both happen to run is written twice with the same content.
    for gamma in gammas or spec.gammas:
        table = packings_table(chains, gamma)
        if len(table) < spec.saves_per_replica:
            print(f"gamma {gamma:g}: {len(table)} packings saved so far; skipped", flush=True)
            continue
        table = table.sort_values("index")
        for first in range(0, len(table), BATCH):
            path = out / f"g{gamma:g}_p{first:04d}.csv"
            if path.exists():
                continue
            rows = table.iloc[first : first + BATCH]
            packings = [packing_of(r, spec.width) for r in rows.itertuples()]
            c0 = time.process_time()
            d = granjam.discharges(
                packings, spec.apertures, None, model, spec.seed, threads=threads, first_packing=first
            )
            d["packing"] += first
            d.insert(0, "gamma", gamma)
            d["cpu_s"] = (time.process_time() - c0) / len(d)
            tmp = path.with_suffix(".tmp")
            d.to_csv(tmp, index=False)
            tmp.rename(path)
        print(f"gamma {gamma:g}: done", flush=True)


def report(chains: Path, out: Path, other: Path | None = None) -> pd.DataFrame:
    spec = chains_spec(chains)
    model = Model.from_json((out / "model.json").read_text())
    paper = pd.read_csv(TABLE1, comment="#")
    series = read_chains(chains, "series")
    packings = pd.concat([packings_table(chains, g) for g in spec.gammas], ignore_index=True)
    d = pd.concat([pd.read_csv(p) for p in sorted(out.glob("g*_p*.csv"))], ignore_index=True)
    # Another run's discharges of the same packings (e.g. at another step), paired.
    o = pd.read_parquet(other) if other is not None else None
    rows = []
    for gamma in spec.gammas:
        pk = packings[packings.gamma == gamma].sort_values("index")
        pk = pk.assign(phi_column=[column_phi(r, spec) for r in pk.itertuples()])
        ref = paper[np.isclose(paper.gamma, gamma)]
        row = dict(gamma=gamma, packings=len(pk))
        for col, name in (("phi", "phi_bulk"), ("phi_column", "phi_column")):
            m, e = pk[col].mean(), block_sem(pk, col, BLOCK)
            row[name], row[name + "_err"] = m, e
            if len(ref):
                row[name + "_z"] = (m - ref.phi.iloc[0]) / e
        row["phi_paper"] = ref.phi.iloc[0] if len(ref) else np.nan
        for aperture in spec.apertures:
            g = d[(d.gamma == gamma) & np.isclose(d.D, aperture)].sort_values("packing")
            g = g.assign(replica=0, tap=g["packing"])
            if g.empty:
                continue
            m, e = g["s"].mean(), block_sem(g, "s", block_for(len(g)))
            paper_s = ref[f"s_D{aperture:.2f}"].iloc[0] if len(ref) else np.nan
            row.update({f"s_{aperture:g}": m, f"s_{aperture:g}_err": e, f"s_{aperture:g}_paper": paper_s,
                        f"s_{aperture:g}_z": (m - paper_s) / e, f"s_{aperture:g}_ratio": m / paper_s,
                        f"jam_{aperture:g}": g["jammed"].mean(), f"n_{aperture:g}": len(g)})  # fmt: skip
            if o is not None:
                og = o[np.isclose(o.gamma, gamma) & np.isclose(o.D, aperture)].set_index("packing")["s"]
                pair = g.set_index("packing")["s"] - og.reindex(g["packing"]).to_numpy()
                pair = pair.dropna().reset_index().rename(columns={"s": "diff"}).assign(replica=0)
                pair["tap"] = pair["packing"]
                row[f"s_{aperture:g}_other"] = og.reindex(g["packing"]).mean()
                row[f"s_{aperture:g}_diff"] = pair["diff"].mean()
                row[f"s_{aperture:g}_diff_err"] = block_sem(pair, "diff", block_for(len(pair)))
        rows.append(row)
    result = pd.DataFrame(rows)
    result.to_csv(out / "table1.csv", index=False)
    cpu = d["cpu_s"].sum() / 3600
    print(f"model {model!r} (key {model.key}); chains {chains} (tap rules of {spec.model!r})")
    print(f"discharges: {len(d)}, CPU {cpu:.2f} h; taps: {int(series.tap.max() if len(series) else 0)} per Γ")
    print(to_markdown(result, spec.apertures))
    counts = {g: sorted({int(r[f"n_{a:g}"]) for a in spec.apertures if f"n_{a:g}" in r and not pd.isna(r[f"n_{a:g}"])})
              for g, r in zip(result.gamma, result.to_dict("records"))}  # fmt: skip
    print(f"\ndischarges per (Γ, D): {counts}")
    if o is not None:
        print(f"\npaired against {other}: ⟨s⟩ here − there on the same packings and seeds (± block error)\n")
        lines = ["| Γ | " + " | ".join(f"D={a:g}: there → here (diff)" for a in spec.apertures) + " |",
                 "|" + "---|" * (1 + len(spec.apertures))]  # fmt: skip
        for r in result.to_dict("records"):
            cells = [f"{r['gamma']:g}"]
            for a in spec.apertures:
                k = f"s_{a:g}"
                if k + "_diff" in r and not pd.isna(r[k + "_diff"]):
                    cells.append(
                        f"{r[k + '_other']:.1f} → {r[k]:.1f} ({r[k + '_diff']:+.1f} ± {r[k + '_diff_err']:.1f})"
                    )
                else:
                    cells.append("–")
            lines.append("| " + " | ".join(cells) + " |")
        print("\n".join(lines))
    return result


def block_for(count: int) -> int:
    """Blocks of 50 packings when there are at least 5 of them, else of 10."""
    return BLOCK if count >= 5 * BLOCK else 10


def column_phi(row, spec: StudySpec) -> float:
    """The whole column under its surface: N π/4 over W × (h + 0.5), h the mean height
    of the int(W) highest centres (docs/notebook/rules-study.md, "two packing fractions")."""
    y = np.sort(np.asarray(row.positions, dtype=float).reshape(-1, 2)[:, 1])
    h = y[-int(spec.width) :].mean()
    return spec.n * np.pi / 4 / (spec.width * (h + 0.5))


def to_markdown(t: pd.DataFrame, apertures) -> str:
    head = "| Γ | φ bulk | φ column | paper φ | " + " | ".join(f"⟨s⟩ D={a:g} (paper, z)" for a in apertures) + " |"
    lines = [head, "|" + "---|" * (4 + len(apertures))]
    for r in t.to_dict("records"):
        cells = [f"{r['gamma']:g}", f"{r['phi_bulk']:.4f} ± {r['phi_bulk_err']:.5f}",
                 f"{r['phi_column']:.4f} ± {r['phi_column_err']:.5f}", f"{r['phi_paper']:.4f}"]  # fmt: skip
        for a in apertures:
            k = f"s_{a:g}"
            if k in r and not pd.isna(r[k]):
                cells.append(f"{r[k]:.1f} ± {r[k + '_err']:.1f} ({r[k + '_paper']:g}, {r[k + '_z']:+.1f})")
            else:
                cells.append("–")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("chains", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--model", default="natural", help="a preset name, or a TOML file")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--gammas", default=None, help="comma-separated Γ, in the order to run them")
    ap.add_argument("--paired", type=Path, default=None, help="report: a discharges.parquet of the same packings")
    args = ap.parse_args()
    if args.what == "run":
        model = (
            Model.from_toml(Path(args.model).read_text()) if args.model.endswith(".toml") else Model.preset(args.model)
        )
        for item in args.set:
            k, v = item.split("=", 1)
            model = model.replace(**{k: json.loads(v) if v[:1] in "0123456789-[{" else v})
        gammas = [float(g) for g in args.gammas.split(",")] if args.gammas else None
        run(args.chains, args.out, model, args.threads, gammas)
    else:
        report(args.chains, args.out, args.paired)


if __name__ == "__main__":
    main()
