"""The paper's study end to end: steady states at each Γ, one discharge per packing per
opening, and the tables and figures compared with the paper (``granjam reproduce`` and
``granjam report``).

The study runs through :mod:`granjam.study` (resumable units, Parquet, provenance, Dask);
this module turns a finished (or partly finished) study into the paper's Table 1,
Figs. 1–8 and the comparison with the paper's values, which ship with the package.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from . import paper
from .arch_analysis import arch_statistics, p_arch, size_distribution
from .discharging import discharge
from .jamming import mean_avalanche
from .stats import block_sem
from .study import PAPER_GAMMAS, Study, load
from .study.storage import StudyFileError, atomic_write

__all__ = ["PAPER_GAMMAS", "paper_table1", "report", "report_block"]


def paper_table1() -> pd.DataFrame:
    """The paper's Table 1 in long form (``gamma``, ``phi``, ``D``, ``s``):
    :func:`granjam.paper.table1`."""
    return paper.table1()


def report_block(packings_per_replica: int) -> int:
    """The block of the standard errors :func:`report` quotes: ten blocks of successive
    saved packings per replica (one packing per block below ten packings)."""
    return max(1, packings_per_replica // 10)


def reduced(study: Study) -> str | None:
    """Why the study is not the paper's protocol, or None if it is."""
    s = study.spec
    p, ref = s.protocol, paper.PROTOCOL
    fields = ("n", "equilibration_taps", "production_taps", "save_every")
    if all(getattr(p, f) == getattr(ref, f) for f in fields) and s.scene == paper.SCENE:
        return None
    return (
        f"REDUCED RUN ({s.scale}): {p.replicas} chain(s) of {p.equilibration_taps} + {p.production_taps} taps, "
        f"a packing every {p.save_every} ({p.packings} packings per Γ), N = {p.n}, W = {s.scene.width:g}; "
        f"the paper: {ref.equilibration_taps} + {ref.production_taps} taps, {ref.packings} packings per Γ, "
        f"N = {ref.n}, W = {paper.WIDTH:g}"
    )


def stamp(study: Study) -> str:
    """A one-line description of the model and protocol, stamped on every figure."""
    s = study.spec
    presets = f" (preset {' = '.join(s.model.presets)})" if s.model.presets else ""
    return (
        f"granjam {study.meta['sessions'][-1].get('granjam_version', '?')}  {s.model!r}{presets}  "
        f"taps {s.protocol.equilibration_taps}+{s.protocol.production_taps}/{s.protocol.save_every} × "
        f"{s.protocol.replicas}, N={s.protocol.n}, W={s.scene.width:g}"
    )


def report(
    study: Study | str | Path, figures: bool = True, formats: tuple[str, ...] = ("png",)
) -> dict[str, pd.DataFrame]:
    """Tables (and figures in the study folder) of a study: φ and arches against Γ, ⟨s⟩
    against Γ and D, P_arch(D), and Table 1 side by side with the paper.

    Standard errors are block errors (:func:`report_block`): successive packings of a
    chain are correlated. ``formats`` chooses the figure files (``"png"``, ``"svg"``,
    ``"pdf"``). A folder with no study raises FileNotFoundError; a damaged one
    :class:`granjam.StudyFileError`.
    """
    study = study if isinstance(study, Study) else load(study)
    spec, out = study.spec, study.folder
    block = report_block(spec.saves_per_replica)
    rows = []
    for g, prod in study.series[study.series["phase"] == "production"].groupby("gamma"):
        kept = study.packings[study.packings["gamma"] == g]
        if not len(kept):
            continue
        rows.append(
            dict(
                gamma=g, packings=len(kept), block=block, phi=prod["phi"].mean(), phi_sem=block_sem(kept, "phi", block),
                arches_per_particle=prod["arches_per_particle"].mean(),
                arches_per_particle_sem=block_sem(kept, "arches_per_particle", block),
                mean_arch_size=prod["mean_arch_size"].mean(),
                mean_arch_size_sem=block_sem(kept, "mean_arch_size", block),
            )
        )  # fmt: skip
    phi_table = pd.DataFrame(rows)
    discharges = study.discharges
    s_table = mean_avalanche(discharges, block=block) if len(discharges) else pd.DataFrame()
    paper = paper_table1()
    comparison = s_table.copy()
    if len(comparison):
        comparison = comparison.merge(
            paper.rename(columns={"s": "s_paper", "phi": "phi_paper"}), on=["gamma", "D"], how="left"
        )
        comparison["z"] = (comparison["s_mean"] - comparison["s_paper"]) / comparison["s_sem"]
    parch = pd.DataFrame(
        [
            {"gamma": g, "D": d, "p_arch": p_arch(study.packings_of(g), d)}
            for g in sorted(study.packings["gamma"].unique())
            for d in spec.apertures
        ]
    )
    result = dict(phi=phi_table, avalanches=comparison, p_arch=parch)
    note = reduced(study)
    if note:
        result["note"] = pd.DataFrame({"note": [note]})
    try:
        # Every file is written to a temporary name and renamed: a full disk or a killed
        # run leaves the last good file, never a truncated one.
        for name, table in result.items():
            if len(table):
                atomic_write(out / f"{name}.csv", lambda tmp, t=table: t.to_csv(tmp, index=False))
        if figures and len(phi_table):
            _figures(study, phi_table, s_table, parch, paper, formats)
    except (OSError, StudyFileError) as exc:
        # A read-only study still reports: the tables are returned (and printed by the CLI).
        warnings.warn(f"{out}: the report's files were not written ({exc})", RuntimeWarning, stacklevel=2)
    return result


def _figures(study: Study, phi_table, s_table, parch, paper, formats) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plots

    out, spec, discharges = study.folder, study.spec, study.discharges
    label = stamp(study) + ("  [reduced run]" if reduced(study) else "")

    def save(fig, name):
        # Above the axes, where no tick label or axis label can be under it.
        fig.text(0.01, 1.0, label, fontsize=5, color="0.4", ha="left", va="bottom", transform=fig.transFigure)
        for fmt in formats:
            atomic_write(
                out / f"{name}.{fmt}", lambda tmp, f=fmt: fig.savefig(tmp, format=f, dpi=130, bbox_inches="tight")
            )

    ax = plots.plot_phi_vs_gamma(phi_table, reference=paper[["gamma", "phi"]].drop_duplicates())
    save(ax.figure, "fig2_phi_vs_gamma")
    ax = plots.plot_arch_trends(phi_table)
    save(ax.figure, "fig3_arches_vs_gamma")
    gammas = np.array(sorted(study.packings["gamma"].unique()))
    near = float(gammas[np.argmin(np.abs(gammas - 0.39))])
    # Fig. 1: a steady-state packing near Γ = 0.39 with its arches, and the same packing
    # after a discharge through D = 2.75 with the blocking arch filled.
    packing = study.packings_of(near)[-1]
    d = discharge(packing, 2.75, model=spec.model, seed=0)
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 8))
    plots.plot_packing(packing, ax=a)
    plots.plot_packing(d.packing, ax=b, highlight=d.blocking_arch)
    a.set_title(f"Γ = {near:g}: before")
    b.set_title(f"after D = 2.75: s = {d.avalanche_size}")
    save(fig, "fig1_packing_before_after")
    if len(discharges):
        ds = sorted(discharges["D"].unique())
        target = min(ds, key=lambda x: abs(x - 2.25))
        axes = plots.plot_avalanche_distribution(discharges, target)
        save(axes[0].figure, "fig4_p_of_s")
        ax = plots.plot_mean_avalanche(s_table, reference=paper)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the data, not on it
        save(ax.figure, "fig5_mean_s_vs_gamma")
        axes = plots.plot_avalanche_and_p_arch(s_table, parch)
        save(axes[0].figure, "fig6_s_and_p_arch")
        for target, name in [(0.387, "fig7_n_of_k"), (0.707, "fig8_span_distributions")]:
            g = float(gammas[np.argmin(np.abs(gammas - target))])
            bulk = arch_statistics(study.packings_of(g)).arches
            jammed = discharges[(discharges["gamma"] == g) & discharges["jammed"]]
            if name == "fig7_n_of_k":
                ax = plots.plot_arch_size_distribution(size_distribution(bulk["k"]), dict(tuple(jammed.groupby("D"))))
                ax.set_title(f"Γ = {g:g}")
                save(ax.figure, name)
            else:
                axes = plots.plot_span_distributions(bulk, jammed[np.isclose(jammed["D"], 2.5)])
                axes[0].figure.suptitle(f"Γ = {g:g}, D = 2.5")
                save(axes[0].figure, name)
    plt.close("all")
