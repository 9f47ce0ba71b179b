"""Screening study of issue 10: which rule readings move the paper's φ and ⟨s⟩.

Usage:
    python lab/rules_screen.py run [--equilibration 300 --production 800 --save-every 4]
    python lab/rules_screen.py report
    python lab/rules_screen.py design

A two-level Plackett–Burman design of 12 runs (``DESIGN``) over seven rule factors
(``FACTORS``); the four unused columns of the 12-run matrix (``d1``–``d4``) are dummy
factors whose "effects" estimate the noise. Runs 13–24 are its fold-over (every sign
reversed; ``python lab/rules_screen.py run --runs 13 ... 24 --gammas 0.387 0.447``):
with them the main effects are free of two-factor interactions. Every run is measured at the diagnostic
points of issue 10: φ at Γ = 0.173, 0.387, 0.447 and 1.0, and ⟨s⟩ at D = 2.0 and 2.75 for
Γ = 0.447 and 1.0 (the paper's box: N = 1500, W = 24.78, δ = 0.0062 for taps, fast
kernel). One tapping chain per (run, Γ); a packing is saved every ``save_every``
production taps and, at the discharge Γ, discharged once through each opening at the
run's discharge step.

``run`` is resumable: each (run, Γ) unit is written to ``docs/data/rules/`` as
``runRR_gammaG.csv`` (one row per saved packing: both φ definitions, arches, and s, jam,
k and span of the blocking arch at each D), ``runRR_gammaG_series.csv`` (every tap) and
``runRR_gammaG.json`` (model, protocol, seeds, seconds); each file is written to a
temporary name and renamed, the packing CSV last, and a unit whose packing CSV exists is
skipped. Units run Γ by Γ (0.447, 1.0, 0.387, 0.173), so a partial study has all 12 runs
at the points it reached.

``report`` computes, for every run and observable, the mean over the saved packings and
its block standard error (``granjam.block_sem``: blocks of ``--block-phi`` successive
packings for φ, ``--block-s`` for s), then every column's effect, mean(high) − mean(low)
of the 12 run means, with two errors: propagated from the runs' block errors
(sqrt(Σ sem²)/6) and from the dummy columns (the root mean square of their effects). It
writes ``run_means.csv`` and ``effects.csv`` and prints the tables of
``docs/notebook/rules-study.md``.

Two packing fractions are measured on every saved packing:
- ``phi_bulk``: granjam's φ, the area fraction of the bulk window (2 diameters in from
  the walls, the base and the free surface; ``granjam.packing_fraction``);
- ``phi_column``: the whole column, N π/4 over W × (h + 0.5), where h is the mean height
  of the int(W) highest centres (issue 10, lead 2; ``lab/phi_window.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "rules"

N, WIDTH, DELTA = 1500, 24.78, 0.0062
GAMMAS = (0.447, 1.0, 0.387, 0.173)  # the order units run in
DISCHARGE_GAMMAS = (0.447, 1.0)
APERTURES = (2.0, 2.75)

# Factor: (Model field, low, high). discharge_delta is the step of the discharges only.
FACTORS = {
    "mc_loops": ("mc_loops", 20, 40),
    "mc_step": ("mc_step", "length", "axes"),
    "mc_order": ("mc_order", "index", "shuffled"),
    "scale_from": ("scale_from", 0.0, 0.5),
    "support_loss": ("support_loss", "keep", "fall"),
    "roll_arc": ("roll_arc", "centre", "contact"),
    "discharge_delta": ("discharge_delta", 0.0062, 0.02),
}
DUMMIES = ("d1", "d2", "d3", "d4")
COLUMNS = tuple(FACTORS) + DUMMIES
TAP_ONLY = ("mc_loops", "mc_step", "mc_order", "scale_from")
DISCHARGE_ONLY = ("discharge_delta",)

# Plackett & Burman (1946), N = 12: the generator row, its 10 further cyclic shifts, and
# a row of all low levels.
_GENERATOR = [+1, +1, -1, +1, +1, +1, -1, -1, -1, +1, -1]
DESIGN = np.array([np.roll(_GENERATOR, r) for r in range(11)] + [[-1] * 11], dtype=int)
assert (DESIGN.T @ DESIGN == 12 * np.eye(11)).all(), "the PB matrix must be orthogonal"
assert (DESIGN.sum(axis=0) == 0).all(), "every column must be balanced"
# The fold-over (runs 13–24: every sign of runs 1–12 reversed). PB12 with its fold-over
# is a resolution-IV design: main effects are then free of two-factor interactions.
FULL = np.vstack([DESIGN, -DESIGN])
RUNS = tuple(range(1, 25))

# Table 1 of the paper (python/granjam/data/unac2012_table1.csv) at the diagnostic points.
PAPER_PHI = {0.173: 0.8425, 0.447: 0.7540, 1.0: 0.7354}
PAPER_S = {(0.447, 2.0): 10.0, (0.447, 2.75): 130.0, (1.0, 2.0): 47.0, (1.0, 2.75): 104.0}


def base_model() -> granjam.Model:
    return granjam.Model(delta=DELTA, kernel="fast", move_order="sweeps")


def run_model(run: int) -> granjam.Model:
    """The model of run ``run`` (1-based)."""
    levels = FULL[run - 1]
    changes = {}
    for j, (_name, (field, low, high)) in enumerate(FACTORS.items()):
        changes[field] = high if levels[j] > 0 else low
    return base_model().replace(**changes)


def design_table() -> pd.DataFrame:
    rows = []
    for run in RUNS:
        m = run_model(run)
        row = {"run": run}
        for j, c in enumerate(COLUMNS):
            row[c + "_level"] = int(FULL[run - 1, j])
        for name, (field, _, _) in FACTORS.items():
            row[name] = getattr(m, field)
        row["model_key"] = m.key
        rows.append(row)
    return pd.DataFrame(rows)


def phi_column(packing: granjam.Packing) -> float:
    """Whole-column packing fraction: N π/4 over W × (mean height of the int(W) highest
    centres + 0.5)."""
    y = packing.positions[:, 1]
    top = float(np.mean(np.sort(y)[-int(packing.width) :])) + 0.5
    return len(packing) * math.pi / 4 / (packing.width * top)


def unit_name(run: int, gamma: float) -> str:
    return f"run{run:02d}_gamma{gamma:.3f}"


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def seeds(run: int, gamma: float) -> tuple[int, int]:
    """Seeds of the chain and the discharges of a unit (distinct for every unit)."""
    g = GAMMAS.index(gamma)
    base = 100_000 + 1000 * run + 10 * g
    return base, base + 5


def run_unit(run: int, gamma: float, protocol: dict) -> dict:
    model = run_model(run)
    seed, dseed = seeds(run, gamma)
    c0, w0 = time.process_time(), time.perf_counter()
    ens = granjam.steady_state(
        gamma,
        n=N,
        width=WIDTH,
        equilibration_taps=protocol["equilibration_taps"],
        production_taps=protocol["production_taps"],
        save_every=protocol["save_every"],
        replicas=1,
        seed=seed,
        model=model,
        threads=1,
    )
    cpu_taps, wall_taps = time.process_time() - c0, time.perf_counter() - w0
    saved = ens.saved.merge(ens.series, on=["replica", "tap"], how="left")
    table = pd.DataFrame(
        {
            "run": run,
            "gamma": gamma,
            "replica": saved["replica"],
            "tap": saved["tap"],
            "phi_bulk": saved["phi"].to_numpy(),
            "phi_column": [phi_column(p) for p in ens.packings],
            "arches_per_particle": saved["arches_per_particle"].to_numpy(),
            "mean_arch_size": saved["mean_arch_size"].to_numpy(),
        }
    )
    cpu_dis = wall_dis = 0.0
    discharges = 0
    if gamma in DISCHARGE_GAMMAS:
        c0, w0 = time.process_time(), time.perf_counter()
        jam = granjam.jamming(ensemble=ens, apertures=list(APERTURES), seed=dseed, model=model, threads=1)
        cpu_dis, wall_dis = time.process_time() - c0, time.perf_counter() - w0
        discharges = len(jam)
        for d in APERTURES:
            g = jam[jam["D"] == d].sort_values("packing")
            tag = f"D{d:.2f}"
            table[f"s_{tag}"] = g["s"].to_numpy()
            table[f"jammed_{tag}"] = g["jammed"].to_numpy().astype(int)
            table[f"k_{tag}"] = g["k"].to_numpy()
            table[f"span_{tag}"] = g["span"].to_numpy()
    series = ens.series[["tap", "phase", "phi", "arches_per_particle", "mean_arch_size", "moves"]]
    meta = {
        "run": run,
        "gamma": gamma,
        "model": model.to_dict(),
        "model_key": model.key,
        "protocol": protocol,
        "seed": seed,
        "discharge_seed": dseed,
        "apertures": list(APERTURES),
        "packings": len(ens.packings),
        "discharges": discharges,
        "cpu_seconds_tapping": cpu_taps,
        "wall_seconds_tapping": wall_taps,
        "cpu_seconds_discharging": cpu_dis,
        "wall_seconds_discharging": wall_dis,
        "granjam_version": getattr(granjam, "__version__", None),
    }
    name = unit_name(run, gamma)
    _write_atomic(OUT / f"{name}_series.csv", series.to_csv(index=False, float_format="%.6g"))
    _write_atomic(OUT / f"{name}.json", json.dumps(meta, indent=1) + "\n")
    _write_atomic(OUT / f"{name}.csv", table.to_csv(index=False, float_format="%.6g"))
    return meta


def cmd_run(args: argparse.Namespace) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    _write_atomic(OUT / "design.csv", design_table().to_csv(index=False))
    protocol = {
        "n": N,
        "width": WIDTH,
        "equilibration_taps": args.equilibration,
        "production_taps": args.production,
        "save_every": args.save_every,
    }
    gammas = [g for g in GAMMAS if args.gammas is None or g in args.gammas]
    runs = args.runs or list(range(1, 13))
    t_start = time.perf_counter()
    for gamma in gammas:
        for run in runs:
            name = unit_name(run, gamma)
            if (OUT / f"{name}.csv").exists():
                meta = json.loads((OUT / f"{name}.json").read_text())
                if meta["protocol"] != protocol:
                    sys.exit(f"{name} was run with protocol {meta['protocol']}, not {protocol}: move it away first")
                continue
            meta = run_unit(run, gamma, protocol)
            elapsed = time.perf_counter() - t_start
            print(
                f"{name}: taps {meta['cpu_seconds_tapping']:.0f} cpu-s, discharges {meta['cpu_seconds_discharging']:.0f} "
                f"cpu-s; elapsed {elapsed / 60:.1f} min",
                flush=True,
            )


# -- report ---------------------------------------------------------------------------


def observables() -> list[tuple[str, float, str, float | None]]:
    """(name, gamma, column, D) of every observable."""
    out = []
    for g in sorted(GAMMAS):
        out.append((f"phi_bulk@{g:g}", g, "phi_bulk", None))
        out.append((f"phi_column@{g:g}", g, "phi_column", None))
    for g in DISCHARGE_GAMMAS:
        for d in APERTURES:
            out.append((f"s@{g:g},D{d:g}", g, f"s_D{d:.2f}", d))
    return out


def load_units() -> dict[tuple[int, float], pd.DataFrame]:
    units = {}
    for run in RUNS:
        for g in GAMMAS:
            f = OUT / f"{unit_name(run, g)}.csv"
            if f.exists():
                units[(run, g)] = pd.read_csv(f)
    return units


def run_means(units, block_phi: int, block_s: int) -> pd.DataFrame:
    rows = []
    for name, g, col, d in observables():
        block = block_s if d is not None else block_phi
        for run in RUNS:
            t = units.get((run, g))
            if t is None or col not in t:
                continue
            mean = float(t[col].mean())
            sem = granjam.block_sem(t, col, block)
            row = {
                "observable": name,
                "gamma": g,
                "D": d,
                "run": run,
                "mean": mean,
                "sem": sem,
                "n": len(t),
                "block": block,
            }
            if d is not None:
                row["jam_fraction"] = float(t[f"jammed_D{d:.2f}"].mean())
            rows.append(row)
            if d is not None:  # ln⟨s⟩: multiplicative effects, error by the delta method
                rows.append(
                    {
                        "observable": f"ln_s@{g:g},D{d:g}",
                        "gamma": g,
                        "D": d,
                        "run": run,
                        "mean": math.log(mean),
                        "sem": sem / mean,
                        "n": len(t),
                        "block": block,
                    }
                )
    # The transition's drop, φ(0.387) − φ(0.447) (independent chains: errors in quadrature).
    by = {(r["observable"], r["run"]): r for r in rows}
    for kind in ("phi_bulk", "phi_column"):
        for run in RUNS:
            a, b = by.get((f"{kind}@0.387", run)), by.get((f"{kind}@0.447", run))
            if a and b:
                rows.append(
                    {
                        "observable": f"{kind}_drop",
                        "gamma": float("nan"),
                        "D": None,
                        "run": run,
                        "mean": a["mean"] - b["mean"],
                        "sem": math.hypot(a["sem"], b["sem"]),
                        "n": min(a["n"], b["n"]),
                        "block": block_phi,
                    }
                )
    return pd.DataFrame(rows)


def effects(means: pd.DataFrame) -> pd.DataFrame:
    """Every column's effect on every observable: from the 12 PB runs (``design`` "PB12")
    and, where the fold-over is complete, from all 24 runs ("PB12+foldover", with
    ``alias``: half the difference of the two halves' effects, the two-factor
    interactions aliased with the column in the PB12 design)."""
    from scipy import stats as sst

    rows = []
    for obs, g in means.groupby("observable", sort=False):
        g = g.set_index("run").sort_index()
        sets = []
        if all(r in g.index for r in range(1, 13)):
            sets.append(("PB12", list(range(1, 13))))
        if all(r in g.index for r in range(1, 25)):
            sets.append(("PB12+foldover", list(range(1, 25))))
        is_phi = obs.startswith("phi")
        # For φ the discharge-only column is a dummy too: the chains do not use it.
        noise_cols = [c for c in COLUMNS if c in DUMMIES or (is_phi and c in DISCHARGE_ONLY)]
        for design, runs in sets:
            X = FULL[np.array(runs) - 1]
            y, e = g.loc[runs, "mean"].to_numpy(), g.loc[runs, "sem"].to_numpy()
            half = len(runs) / 2
            eff = {c: float(X[:, j] @ y / half) for j, c in enumerate(COLUMNS)}
            err_prop = float(np.sqrt(np.sum(e**2)) / half)
            err_dummy = float(np.sqrt(np.mean([eff[c] ** 2 for c in noise_cols])))
            dof = len(noise_cols)
            t_crit = float(sst.t.ppf(0.975, dof))
            alias = {}
            if design == "PB12+foldover":
                yp, yf = y[:12], y[12:]
                for j, c in enumerate(COLUMNS):
                    alias[c] = float((FULL[:12, j] @ yp / 6 - FULL[12:, j] @ yf / 6) / 2)
            for j, c in enumerate(COLUMNS):
                z_p, z_d = eff[c] / err_prop, eff[c] / err_dummy
                sig = abs(z_p) > 2 and abs(z_d) > t_crit
                rows.append(
                    {
                        "design": design,
                        "observable": obs,
                        "column": c,
                        "kind": "dummy" if c in noise_cols else "factor",
                        "effect": eff[c],
                        "err_propagated": err_prop,
                        "err_dummy": err_dummy,
                        "dummy_dof": dof,
                        "z_propagated": z_p,
                        "z_dummy": z_d,
                        "t_crit_dummy": t_crit,
                        "significant": bool(sig and c not in noise_cols),
                        "alias_2fi": alias.get(c, float("nan")),
                        "grand_mean": float(y.mean()),
                        "mean_low": float(y[X[:, j] < 0].mean()),
                        "mean_high": float(y[X[:, j] > 0].mean()),
                    }
                )
    return pd.DataFrame(rows)


def _fmt(v: float, err: float) -> str:
    if not np.isfinite(err) or err <= 0:
        return f"{v:.4g}"
    digits = max(0, -int(math.floor(math.log10(err))) + 1)
    return f"{v:+.{digits}f} ± {err:.{digits}f}"


def cmd_report(args: argparse.Namespace) -> None:
    units = load_units()
    print(
        f"{len(units)} units done (the design: 12 runs at {len(GAMMAS)} Γ, and the fold-over runs 13–24 at Γ = 0.387 and 0.447)"
    )
    means = run_means(units, args.block_phi, args.block_s)
    _write_atomic(OUT / "run_means.csv", means.to_csv(index=False, float_format="%.6g"))
    eff = effects(means)
    if len(eff):
        _write_atomic(OUT / "effects.csv", eff.to_csv(index=False, float_format="%.6g"))

    # Per-run table (the run means of every observable).
    print("\n## Run means (± block error)\n")
    obs_names = list(dict.fromkeys(means["observable"]))
    print("| run | " + " | ".join(obs_names) + " |")
    print("|---|" + "---|" * len(obs_names))
    have = sorted(set(means["run"]))
    for run in have:
        cells = []
        for o in obs_names:
            r = means[(means["observable"] == o) & (means["run"] == run)]
            cells.append("" if r.empty else f"{r['mean'].iloc[0]:.4g} ± {r['sem'].iloc[0]:.2g}")
        print(f"| {run} | " + " | ".join(cells) + " |")

    for design in [] if eff.empty else list(dict.fromkeys(eff["design"])):
        e_d = eff[eff["design"] == design]
        print(f"\n## Effects ({design}): mean(high) − mean(low) ± propagated error [dummy error]; ** significant\n")
        obs_done = list(dict.fromkeys(e_d["observable"]))
        print("| column | " + " | ".join(obs_done) + " |")
        print("|---|" + "---|" * len(obs_done))
        for c in COLUMNS:
            cells = []
            for o in obs_done:
                r = e_d[(e_d["observable"] == o) & (e_d["column"] == c)].iloc[0]
                mark = " **" if r["significant"] else (" (d)" if r["kind"] == "dummy" else "")
                extra = f" {{2fi {r['alias_2fi']:+.2g}}}" if np.isfinite(r["alias_2fi"]) else ""
                cells.append(f"{_fmt(r['effect'], r['err_propagated'])} [{r['err_dummy']:.2g}]{mark}{extra}")
            print(f"| {c} | " + " | ".join(cells) + " |")

    # Against Table 1: φ − paper under both definitions, ⟨s⟩ / paper.
    print("\n## Against Table 1: φ − φ_paper (bulk / column), ⟨s⟩ / ⟨s⟩_paper\n")
    heads = [f"Γ={g:g} φ" for g in PAPER_PHI] + [f"Γ={g:g} D={d:g} ⟨s⟩" for g, d in PAPER_S]
    print("| run | " + " | ".join(heads) + " |")
    print("|---|" + "---|" * len(heads))
    get = lambda o, run: means[(means["observable"] == o) & (means["run"] == run)]["mean"]
    for run in have:
        cells = []
        for g, ref in PAPER_PHI.items():
            b, c = get(f"phi_bulk@{g:g}", run), get(f"phi_column@{g:g}", run)
            cells.append("" if b.empty else f"{b.iloc[0] - ref:+.4f} / {c.iloc[0] - ref:+.4f}")
        for (g, d), ref in PAPER_S.items():
            s = get(f"s@{g:g},D{d:g}", run)
            cells.append("" if s.empty else f"{s.iloc[0] / ref:.2f}")
        print(f"| {run} | " + " | ".join(cells) + " |")

    # Block-size check of the errors.
    print("\n## Block-size check: median over runs of sem(block) / sem(default block)\n")
    for name, g, col, d in observables():
        ratios = {}
        for b in (1, 5, 10, 20, 40):
            r = []
            for run in RUNS:
                t = units.get((run, g))
                if t is None or col not in t:
                    continue
                ref = granjam.block_sem(t, col, args.block_s if d is not None else args.block_phi)
                if np.isfinite(ref) and ref > 0:
                    r.append(granjam.block_sem(t, col, b) / ref)
            if r:
                ratios[b] = float(np.nanmedian(r))
        if ratios:
            print(f"{name}: " + ", ".join(f"b={b}: {v:.2f}" for b, v in ratios.items()))

    # Drift check: production second half minus first half (from the per-tap series).
    print("\n## Drift: φ_bulk (2nd half − 1st half of production) / its error, per run\n")
    for g in sorted(GAMMAS):
        cells = []
        for run in RUNS:
            f = OUT / f"{unit_name(run, g)}_series.csv"
            if not f.exists():
                cells.append("")
                continue
            s = pd.read_csv(f)
            p = s[s["phase"] == "production"].reset_index(drop=True)
            h = len(p) // 2
            a, b = p["phi"].iloc[:h], p["phi"].iloc[h:]
            bm = lambda v: np.array([v.iloc[i : i + 80].mean() for i in range(0, len(v) - 79, 80)])
            ea, eb = bm(a), bm(b)
            err = (
                math.sqrt(ea.var(ddof=1) / len(ea) + eb.var(ddof=1) / len(eb))
                if min(len(ea), len(eb)) > 1
                else float("nan")
            )
            cells.append(f"{(b.mean() - a.mean()) / err:+.1f}")
        print(f"Γ = {g:g}: " + " ".join(cells))

    # Compute used.
    metas = [json.loads(f.read_text()) for f in sorted(OUT.glob("run*_gamma*.json"))]
    if metas:
        ct = sum(m["cpu_seconds_tapping"] for m in metas)
        cd = sum(m["cpu_seconds_discharging"] for m in metas)
        taps = sum(m["protocol"]["equilibration_taps"] + m["protocol"]["production_taps"] + 1 for m in metas)
        dis = sum(m["discharges"] for m in metas)
        print(
            f"\n## Compute\n\n{len(metas)} units; {taps} taps in {ct:.0f} cpu-s ({ct / taps * 1000:.1f} ms per tap); "
            f"{dis} discharges in {cd:.0f} cpu-s; total {(ct + cd) / 60:.1f} cpu-min"
        )
        by_g = {}
        for m in metas:
            by_g.setdefault(m["gamma"], []).append(m)
        for g, ms in sorted(by_g.items()):
            t = np.array(
                [
                    m["cpu_seconds_tapping"]
                    / (m["protocol"]["equilibration_taps"] + m["protocol"]["production_taps"] + 1)
                    for m in ms
                ]
            )
            line = f"Γ = {g:g}: {1000 * t.mean():.1f} ms per tap (runs {1000 * t.min():.1f}–{1000 * t.max():.1f})"
            if ms[0]["discharges"]:
                dd = [(m["cpu_seconds_discharging"] / m["discharges"], m["model"]["discharge_delta"]) for m in ms]
                for step in sorted({x[1] for x in dd}):
                    v = [x[0] for x in dd if x[1] == step]
                    line += f"; discharge δ={step:g}: {1000 * np.mean(v):.0f} ms each"
            print(line)


def cmd_design(args: argparse.Namespace) -> None:
    t = design_table()
    cols = list(FACTORS) + list(DUMMIES)
    print("| run | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    for _, r in t.iterrows():
        cells = [str(r[c]) for c in FACTORS] + ["+" if r[d + "_level"] > 0 else "−" for d in DUMMIES]
        print(f"| {r['run']} | " + " | ".join(cells) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--equilibration", type=int, default=300)
    r.add_argument("--production", type=int, default=800)
    r.add_argument("--save-every", type=int, default=4)
    r.add_argument("--gammas", type=float, nargs="*", default=None)
    r.add_argument("--runs", type=int, nargs="*", default=None)
    p = sub.add_parser("report")
    p.add_argument("--block-phi", type=int, default=20, help="packings per block for φ errors")
    p.add_argument("--block-s", type=int, default=10, help="packings per block for ⟨s⟩ errors")
    sub.add_parser("design")
    ap.add_argument("--out", type=Path, default=None, help="data folder (default docs/data/rules)")
    args = ap.parse_args()
    if args.out is not None:
        global OUT
        OUT = args.out
    {"run": cmd_run, "report": cmd_report, "design": cmd_design}[args.cmd](args)


if __name__ == "__main__":
    main()
