"""The paper's study end to end: steady states at each Γ, one discharge per packing per
opening, and the tables and figures compared with the paper (``granjam reproduce``).

The defaults are the paper's protocol (1000 + 5000 taps, a packing every 10, N = 1500,
W = 24.78, δ = 0.0062); shorten it with the arguments and say so when quoting numbers.
Each Γ is written to its own folder as soon as it is done, so a long run can be
reported on (``granjam report``) while it goes on.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .arch_analysis import arch_statistics, p_arch
from .discharging import PAPER_APERTURES, discharge, jamming, mean_avalanche
from .model import Model, as_model
from .packing import Packing
from .stats import block_sem
from .tapping import steady_state

__all__ = ["PAPER_GAMMAS", "paper_table1", "report", "run_gamma"]

PAPER_GAMMAS = (0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414)
"""The Γ of the paper's Table 1."""


def paper_table1(path: str | Path | None = None) -> pd.DataFrame | None:
    """The paper's Table 1 (``shared/reference-data/unac2012_table1.csv``) in long form
    (``gamma``, ``phi``, ``D``, ``s``), or None if the file is not found."""
    candidates = (
        [Path(path)]
        if path
        else [
            Path.cwd() / "shared" / "reference-data" / "unac2012_table1.csv",
            Path.cwd().parent / "shared" / "reference-data" / "unac2012_table1.csv",
            Path(__file__).resolve().parents[3] / "shared" / "reference-data" / "unac2012_table1.csv",
        ]
    )
    for c in candidates:
        if c.exists():
            wide = pd.read_csv(c, comment="#")
            long = wide.melt(id_vars=["phi", "gamma"], var_name="col", value_name="s")
            long["D"] = long["col"].str.replace("s_D", "").astype(float)
            return long.drop(columns="col")
    return None


def run_gamma(gamma: float, out: str | Path, apertures=PAPER_APERTURES, model: Model | None = None, **protocol) -> Path:
    """Run one Γ of the study under ``model`` and write its folder ``out/gamma_<Γ>``:
    ``series.csv``, ``discharges.csv``, ``bulk_arches.csv``, ``p_arch.csv``,
    ``packings.npz`` and ``meta.json`` (with ``model.to_dict()`` and the protocol).
    ``protocol`` goes to :func:`granjam.steady_state`."""
    model = as_model(model)
    folder = Path(out) / f"gamma_{gamma:g}"
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    ens = steady_state(gamma, model=model, **protocol)
    t1 = time.perf_counter()
    table = jamming(ensemble=ens, apertures=apertures)
    t2 = time.perf_counter()
    ens.series.to_csv(folder / "series.csv", index=False)
    table.to_csv(folder / "discharges.csv", index=False)
    stats = arch_statistics(ens.packings)
    stats.arches.to_csv(folder / "bulk_arches.csv", index=False)
    pd.DataFrame({"gamma": gamma, "D": list(apertures), "p_arch": [p_arch(ens.packings, d) for d in apertures]}).to_csv(
        folder / "p_arch.csv", index=False
    )
    np.savez_compressed(
        folder / "packings.npz",
        positions=np.stack([p.positions for p in ens.packings]),
        supports=np.stack([p.supports for p in ens.packings]).astype(np.int32),
        width=ens.protocol.width,
    )
    meta = dict(
        ens.protocol.to_dict(),
        model=model.to_dict(),
        model_key=model.key,
        apertures=list(apertures),
        seconds_tapping=t1 - t0,
        seconds_discharging=t2 - t1,
    )
    (folder / "meta.json").write_text(json.dumps(meta, indent=1))
    return folder


def report_block(packings_per_replica: int) -> int:
    """The block of the standard errors :func:`report` quotes: ten blocks of successive
    saved packings per replica (one packing per block below ten packings)."""
    return max(1, packings_per_replica // 10)


def _done(out: Path) -> list[Path]:
    """The Γ folders whose run is complete (``meta.json`` is written last)."""
    return sorted(f for f in out.glob("gamma_*") if (f / "meta.json").exists())


def _load(out: Path, name: str) -> pd.DataFrame:
    frames = [pd.read_csv(f / name) for f in _done(out)]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_packings(folder: str | Path) -> list[Packing]:
    """The saved packings of one Γ folder."""
    data = np.load(Path(folder) / "packings.npz")
    w = float(data["width"])
    return [Packing(p, s.astype(np.int64), w) for p, s in zip(data["positions"], data["supports"])]


def report(out: str | Path, figures: bool = True) -> dict[str, pd.DataFrame]:
    """Tables (and figures, as PNG in ``out``) from a study folder: φ and arches against
    Γ, ⟨s⟩ against Γ and D, and Table 1 side by side with the paper. Standard errors
    are block errors (:func:`report_block`): successive packings of a chain are
    correlated."""
    out = Path(out)
    discharges = _load(out, "discharges.csv")
    parch = _load(out, "p_arch.csv")
    rows = []
    for f in _done(out):
        m = json.loads((f / "meta.json").read_text())
        s = pd.read_csv(f / "series.csv")
        p = s[s["phase"] == "production"]
        saved = pd.read_csv(f / "discharges.csv")[["replica", "tap"]].drop_duplicates()
        kept = p.merge(saved, on=["replica", "tap"])
        n = len(kept)
        block = report_block(n // max(1, m["replicas"]))
        rows.append(
            dict(
                gamma=m["gamma"],
                production_taps=m["production_taps"],
                equilibration_taps=m["equilibration_taps"],
                replicas=m["replicas"],
                packings=n,
                block=block,
                model_key=m.get("model_key", ""),
                phi=p["phi"].mean(),
                phi_sem=block_sem(kept, "phi", block),
                arches_per_particle=p["arches_per_particle"].mean(),
                arches_per_particle_sem=block_sem(kept, "arches_per_particle", block),
                mean_arch_size=p["mean_arch_size"].mean(),
                mean_arch_size_sem=block_sem(kept, "mean_arch_size", block),
                seconds_per_tap=m["seconds_tapping"]
                / (m["replicas"] * (m["equilibration_taps"] + m["production_taps"] + 1)),
            )
        )
    phi_table = pd.DataFrame(rows)
    if len(discharges):
        per_replica = discharges.groupby(["gamma", "D", "replica"]).size().min()
        s_table = mean_avalanche(discharges, block=report_block(int(per_replica)))
    else:
        s_table = pd.DataFrame()
    paper = paper_table1()
    comparison = s_table.copy()
    if paper is not None and len(comparison):
        comparison = comparison.merge(
            paper.rename(columns={"s": "s_paper", "phi": "phi_paper"}), on=["gamma", "D"], how="left"
        )
    result = dict(phi=phi_table, avalanches=comparison, p_arch=parch)
    if figures and len(phi_table):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from . import plots

        ref = paper[["gamma", "phi"]].drop_duplicates() if paper is not None else None
        ax = plots.plot_phi_vs_gamma(phi_table, reference=ref)
        ax.figure.savefig(out / "fig2_phi_vs_gamma.png", dpi=130, bbox_inches="tight")
        ax = plots.plot_arch_trends(phi_table)
        ax.figure.savefig(out / "fig3_arches_vs_gamma.png", dpi=130, bbox_inches="tight")
        folders = sorted(_done(out), key=lambda f: abs(float(f.name[6:]) - 0.39))
        if folders:
            # Fig. 1: a steady-state packing near Γ = 0.39 with its arches, and the same
            # packing after a discharge through D = 2.75 with the blocking arch filled.
            packing = load_packings(folders[0])[-1]
            d = discharge(packing, 2.75, seed=0)
            fig, (a, b) = plt.subplots(1, 2, figsize=(8, 8))
            plots.plot_packing(packing, ax=a)
            plots.plot_packing(d.packing, ax=b, highlight=d.blocking_arch)
            a.set_title(f"{folders[0].name.replace('_', ' = ')}: before")
            b.set_title(f"after D = 2.75: s = {d.avalanche_size}")
            fig.savefig(out / "fig1_packing_before_after.png", dpi=130, bbox_inches="tight")
        if len(discharges):
            axes = plots.plot_avalanche_distribution(discharges, 2.25)
            axes[0].figure.savefig(out / "fig4_p_of_s.png", dpi=130, bbox_inches="tight")
            ax = plots.plot_mean_avalanche(s_table)
            if paper is not None:
                for k, (_d, g) in enumerate(paper.groupby("D")):
                    # One legend entry names the paper's points (the same mark for every D).
                    ax.plot(g["gamma"], g["s"], "x", color="k", label="paper (Table 1)" if k == 0 else None)
                ax.legend(fontsize=8)
            ax.figure.savefig(out / "fig5_mean_s_vs_gamma.png", dpi=130, bbox_inches="tight")
            axes = plots.plot_avalanche_and_p_arch(s_table, parch)
            axes[0].figure.savefig(out / "fig6_s_and_p_arch.png", dpi=130, bbox_inches="tight")
            for target, name in [(0.387, "fig7_n_of_k.png"), (0.707, "fig8_span_distributions.png")]:
                gammas = np.array(sorted(discharges["gamma"].unique()))
                g = float(gammas[np.argmin(np.abs(gammas - target))])
                folder = out / f"gamma_{g:g}"
                b = pd.read_csv(folder / "bulk_arches.csv")
                d = discharges[(discharges["gamma"] == g) & discharges["jammed"]]
                if name.startswith("fig7"):
                    from .arch_analysis import size_distribution

                    ax = plots.plot_arch_size_distribution(size_distribution(b["k"]), {D: t for D, t in d.groupby("D")})
                    ax.set_title(f"Γ = {g:g}")
                    ax.figure.savefig(out / name, dpi=130, bbox_inches="tight")
                else:
                    axes = plots.plot_span_distributions(b, d[np.isclose(d["D"], 2.5)])
                    axes[0].figure.suptitle(f"Γ = {g:g}, D = 2.5")
                    axes[0].figure.savefig(out / name, dpi=130, bbox_inches="tight")
        plt.close("all")
    for name, table in result.items():
        if len(table):
            table.to_csv(out / f"{name}.csv", index=False)
    return result
