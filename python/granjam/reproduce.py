"""The paper's study end to end: steady states at each Γ, one discharge per packing per
opening, and the tables and figures compared with the paper (``granjam reproduce`` and
``granjam report``).

The study runs through :mod:`granjam.study` (resumable units, Parquet, provenance, Dask);
this module turns a finished (or partly finished) study into its report: what study it
is, then for the paper's setting the paper's Table 1 side by side with a one-line answer
and a verdict (for any other study its own tables, and a statement that the paper has no
values for it), Figs. 1–8 and two more, written beside the study's tables as
``report.md`` and a self-contained ``report.html`` (:mod:`granjam.report`).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from . import paper
from .report import document, provenance
from .report.flows import flow_displays
from .report.setting import not_paper_setting, study_lines
from .report.tables import report_block, study_tables
from .report.verdict import answer_line, status, verdict_lines
from .study import PAPER_GAMMAS, Study, load
from .study.manifest import MANIFEST
from .study.storage import StudyFileError, atomic_write
from .study.units import pending

__all__ = [
    "PAPER_GAMMAS",
    "Report",
    "paper_table1",
    "reduced",
    "reduced_note",
    "report",
    "report_block",
    "study_status",
    "write_report",
]

CSV_TABLES = ("phi", "avalanches", "hazard", "p_arch", "equilibration", "table1", "cells", "flows", "flow_hazard",
              "flow_survival", "flow_pdf", "flow_tails", "note")  # fmt: skip
"""The tables written as CSV beside the study (``hazard.csv``: the jam probability per
disk against the disks out; for a study in the paper's setting only, ``table1.csv``:
Table 1 side by side, a row per Γ, and ``cells.csv``: every cell of it judged, a row
per cell; for a study with flows, ``flows.csv`` and the hazard in bins, the
Kaplan–Meier survival, p(s) in logarithmic bins and the tail test of its steady
avalanches per Γ and opening, ``flow_hazard.csv``, ``flow_survival.csv``,
``flow_pdf.csv`` and ``flow_tails.csv``: :mod:`granjam.report.flows`)."""


def paper_table1() -> pd.DataFrame:
    """The paper's Table 1 in long form (``gamma``, ``phi``, ``D``, ``s``):
    :func:`granjam.paper.table1`."""
    return paper.table1()


def reduced(study: Study) -> str | None:
    """Why the study's protocol is not the paper's (its taps, saves, replicas), or None
    if it is. The scene, the sizes and N are the setting (:func:`granjam.report.setting.not_paper_setting`),
    said apart."""
    return reduced_note(study.spec)


def reduced_note(spec) -> str | None:
    """The REDUCED RUN note of ``spec``, or None when its protocol is the paper's."""
    p, ref = spec.protocol, paper.PROTOCOL
    fields = ("equilibration_taps", "production_taps", "save_every", "replicas")
    if all(getattr(p, f) == getattr(ref, f) for f in fields):
        return None
    return (
        f"REDUCED RUN ({spec.described_scale}): {p.replicas} chain(s) of {p.equilibration_taps} + {p.production_taps} "
        f"taps, a packing every {p.save_every} ({p.packings} packings per Γ); the paper: {ref.equilibration_taps} + "
        f"{ref.production_taps} taps, {ref.packings} packings per Γ"
    )


def study_status(study: Study):
    """How much of ``study`` is recorded (:class:`granjam.report.Status`)."""
    spec = study.spec
    units = None
    if (study.folder / MANIFEST).is_dir():
        total = spec.units()
        units = (total - sum(n for _, n in pending(study.folder, spec)), total)
    return status(spec.gammas, spec.packings_per_gamma, len(spec.openings), study.packings, study.discharges, units)


class Report(dict):
    """The report's tables by name (a dict of DataFrames: ``phi``, ``avalanches``,
    ``hazard``, ``p_arch``, ``equilibration``; ``cells`` and ``table1`` for a study in the
    paper's setting only; ``flows``, ``flow_hazard``, ``flow_survival``, ``flow_pdf`` and
    ``flow_tails`` for a study with flows; ``note`` for a reduced or incomplete study),
    with the report itself.

    Attributes
    ----------
    text : str
        The report as Markdown without its figures: what ``granjam report`` prints.
    files : list of Path
        Every file written (empty when the folder could not be written).
    html, markdown : Path or None
        ``report.html`` and ``report.md``, when written.
    error : str or None
        Why the report's files were not written (the folder and the error), or None when
        they were: ``granjam report`` and ``granjam reproduce`` then exit nonzero.
    """

    text: str = ""
    files: list[Path]
    html: Path | None = None
    markdown: Path | None = None
    error: str | None = None


def _doc_root() -> Path | None:
    """The repository checkout granjam runs from, if its notebook pages are there."""
    root = Path(__file__).resolve().parents[2]
    return root if (root / "docs" / "notebook").is_dir() else None


def report(
    study: Study | str | Path, figures: bool = True, formats: tuple[str, ...] = ("png",), figure_style: str = "study"
) -> Report:
    """The report of a study: what study it is (scene, openings, sizes, protocol), then,
    for a study in the paper's setting, a one-line answer on Table 1 and Table 1 side by
    side with the paper and a verdict per table; for any other study, a plain statement
    that the paper has no values for it. Then its own tables (φ and arches against Γ,
    ⟨s⟩ and the hazard against Γ and D, P_arch(D), the drift of φ in production), the
    figures, the provenance, and REDUCED and INCOMPLETE notes; written into the study's
    folder as CSV tables, figures (``formats``: ``"png"``, ``"svg"``, ``"pdf"``),
    ``report.md`` and a self-contained ``report.html`` (figures embedded).
    ``figure_style`` is ``"study"`` (the provenance burned into each figure) or
    ``"paper"`` (for print: no band, 300 dpi PNG, vector PDF/SVG; the provenance in each
    file's metadata and the report): :mod:`granjam.report.figures`.

    Standard errors are block errors (:func:`report_block`): successive packings of a
    chain are correlated. A folder with no study raises FileNotFoundError; a damaged one
    :class:`granjam.StudyFileError`. A folder that cannot be written still reports: the
    tables are returned, with a RuntimeWarning.
    """
    from .report.figures import check_style

    check_style(figure_style)  # before any work
    study = study if isinstance(study, Study) else load(study)
    tables = study_tables(study)
    notes = [n for n in (reduced(study), study_status(study).note()) if n]

    def draw(doc):
        if not figures or not len(tables["phi"]):
            return []
        from .report.figures import draw_figures
        from .report.scene_figures import draw_scene_figure

        stamp = provenance.stamp_lines(study, bool(reduced(study)))
        drawn = draw_figures(study, tables, stamp, formats, style=figure_style)
        if not not_paper_setting(study.spec):
            return drawn  # the paper's box: Fig. 1 draws it, with a packing in it
        return [draw_scene_figure(study.spec, study.folder, stamp, formats, style=figure_style), *drawn]

    return write_report(study.folder, study.spec, tables, provenance.provenance(study), notes, draw=draw)


def write_report(folder: Path, spec, tables: dict, header: list[tuple[str, str]], notes: list[str], draw=None,
                 html: bool = True, title: str | None = None) -> Report:  # fmt: skip
    """Write the report of the study ``spec`` whose tables are ``tables``
    (:func:`granjam.report.tables.tables_of`) into ``folder``: the CSV tables,
    ``report.md`` and (``html``) ``report.html``, with ``header`` as its provenance and
    ``notes`` (REDUCED, INCOMPLETE) under its answer. ``draw(doc)`` draws the figures
    (a list of :class:`granjam.report.figures.Figure`, written by it), or None for a
    report without figures. :func:`report` calls it for a study folder; a report of a
    study whose folder is not kept (only its tables are) calls it directly."""
    folder = Path(folder)
    setting = not_paper_setting(spec)
    cells = tables.get("cells")
    result = Report({k: v for k, v in tables.items()})
    if notes:
        result["note"] = pd.DataFrame({"note": notes})
    reduced_run = reduced_note(spec) is not None
    doc = document.Document(
        title=title or f"granjam report: {folder.name}",
        provenance=header,
        notes=list(notes),
        verdicts=verdict_lines(cells) if cells is not None else {},
        cells=cells,
        tables=_display_tables(tables),
        folder=folder,
        doc_root=_doc_root(),
        study=study_lines(spec),
        answer=answer_line(cells, reduced=reduced_run) if cells is not None else None,
        not_paper=setting,
    )
    result.files = []
    try:
        # Every file is written to a temporary name and renamed: a full disk or a killed
        # run leaves the last good file, never a truncated one.
        for name in CSV_TABLES:
            table = result.get(name)
            if table is not None and len(table):
                path = folder / f"{name}.csv"
                atomic_write(path, lambda tmp, t=table: t.to_csv(tmp, index=False))
                result.files.append(path)
        if draw is not None:
            doc.figures = draw(doc)
            doc.notes += [n for f in doc.figures for n in f.notes]
            result.files += [p for f in doc.figures for p in f.files]
        result.markdown = folder / "report.md"
        result.html = folder / "report.html" if html else None
        written = [p for p in (result.markdown, result.html) if p is not None]
        doc.files = result.files + written
        atomic_write(result.markdown, lambda tmp: tmp.write_text(document.render_markdown(doc), encoding="utf-8"))
        if result.html is not None:
            atomic_write(result.html, lambda tmp: tmp.write_text(document.render_html(doc), encoding="utf-8"))
        result.files += written
    except (OSError, StudyFileError) as exc:
        # A read-only study still reports: the tables are returned (and printed by the CLI).
        result.error = f"{folder}: the report's files were not written ({exc})"
        warnings.warn(result.error, RuntimeWarning, stacklevel=3)
        result.markdown = result.html = None
        doc.files = result.files = []
    result.text = document.render_markdown(doc, figures=False)
    return result


def _display_tables(tables: dict[str, pd.DataFrame]) -> list[tuple[str, pd.DataFrame, str]]:
    """The report's other tables, formatted: every Γ of the study, not only Table 1's."""
    fmt = document.fmt_pm
    phi = tables["phi"]
    out = []
    if len(phi):
        t = pd.DataFrame({
            "Γ": [f"{g:g}" for g in phi["gamma"]], "packings": phi["packings"],
            "φ": [fmt(v, e) for v, e in zip(phi["phi"], phi["phi_sem"])],
            "arches per particle": [fmt(v, e) for v, e in zip(phi["arches_per_particle"], phi["arches_per_particle_sem"])],
            "mean arch size (disks)": [fmt(v, e) for v, e in zip(phi["mean_arch_size"], phi["mean_arch_size_sem"])],
        })  # fmt: skip
        block = int(phi["block"].iloc[0])
        out.append(
            (
                "φ and arches at every Γ",
                t,
                f"Means over every production tap; ± block errors over the saved packings (blocks of {block}).",
            )
        )
    s = tables["avalanches"]
    if len(s):
        wide = s.pivot_table(index="gamma", columns="D", values="s_mean", aggfunc="first")
        sem = s.pivot_table(index="gamma", columns="D", values="s_sem", aggfunc="first")
        count = s.groupby("gamma")["discharges"].min()
        t = pd.DataFrame({"Γ": [f"{g:g}" for g in wide.index]})
        for d in wide.columns:
            t[f"⟨s⟩ D = {d:g}"] = [fmt(v, e) for v, e in zip(wide[d], sem[d])]
        t["discharges per D"] = [int(count[g]) for g in wide.index]
        out.append(
            ("⟨s⟩ at every Γ and D", t, "Mean avalanche size in disks; ± block errors over successive packings.")
        )
    hz = tables.get("hazard")
    if hz is not None and len(hz):
        out.append(_hazard_display(s, hz))
    flows = tables.get("flows")
    if flows is not None and len(flows):
        t = pd.DataFrame({
            "Γ": [f"{g:g}" for g in flows["gamma"]], "opening": flows["item"], "sequences": flows["sequences"],
            "avalanches (steady)": [f"{a} ({b})" for a, b in zip(flows["avalanches"], flows["steady"])],
            "⟨s⟩": [fmt(v, e) for v, e in zip(flows["s_mean"], flows["s_sem"])],
            "jam probability per disk": [fmt(v, e) for v, e in zip(flows["hazard"], flows["hazard_err"])],
            "ran out": flows["ran_out"],
            "median s (survival)": [f"{v:g}" if pd.notna(v) else "–" for v in flows["s_median"]],
            "lag-1 corr.": [fmt(v, e) for v, e in zip(flows["lag1"], flows["lag1_err"])],
            "tail R (p)": [
                f"{r:.2f} ({p:.2g})" if pd.notna(r) else "–" for r, p in zip(flows["tail_R"], flows["tail_p"])
            ],
            "tail": flows["tail"],
            "flow rate": [fmt(v, e) for v, e in zip(flows["rate"], flows["rate_err"])],
        })  # fmt: skip
        out.append(
            (
                "Flow sequences at every Γ and opening",
                t,
                "The steady avalanches of the study's flow sequences (each sequence's transient dropped by the "
                "MSER-5 rule under recirculation); ⟨s⟩ with block errors over 10 successive avalanches; the jam "
                "probability per disk out over the whole avalanche, run-outs censored, with the cluster-robust error "
                "over the same blocks; the median of the Kaplan–Meier survival P(S > k) (run-outs censored); the "
                "lag-1 correlation of successive avalanches within each sequence, with the error over the same "
                "blocks (1/√pairs for independent avalanches is in flows.csv, lag1_white_err); the likelihood-ratio "
                "test of a power-law against an exponential tail (Clauset, Shalizi & Newman, by the powerlaw "
                "package): R > 0 favours the power law, R < 0 the exponential, believed when p < 0.1 (tail); the flow "
                "rate in disks per unit of the model's time (a disk falls δ a sweep), from the opening to the last "
                "exit of each avalanche, with the error over the same blocks.",
            )
        )
        out += flow_displays(tables)
    pa = tables["p_arch"]
    if len(pa):
        wide = pa.pivot_table(index="gamma", columns="D", values="p_arch", aggfunc="first")
        t = pd.DataFrame({"Γ": [f"{g:g}" for g in wide.index]})
        for d in wide.columns:
            t[f"P_arch({d:g})"] = [f"{v:.4f}" for v in wide[d]]
        out.append(
            ("P_arch(D)", t, "The fraction of bulk structures (arches and single disks) wide enough to block D.")
        )
    eq = tables["equilibration"]
    if len(eq):
        t = pd.DataFrame({
            "Γ": [f"{g:g}" for g in eq["gamma"]], "drift of φ": [fmt(v, e) for v, e in zip(eq["drift"], eq["drift_sem"])],
            "z": [document._z(z) for z in eq["z"]],
            "equilibrated?": ["–" if not pd.notna(z) else "drifting" if abs(z) > 2 else "yes" for z in eq["z"]],
        })  # fmt: skip
        out.append(
            (
                "Equilibration",
                t,
                "The mean φ of the later half of production minus that of the earlier half (ten runs per chain); beyond 2 errors the chains still drift (Fig. 10).",
            )
        )
    return out


def _hazard_display(s: pd.DataFrame, hz: pd.DataFrame) -> tuple[str, pd.DataFrame, str]:
    """The hazard table as the report shows it: a row per (Γ, D), the fraction jammed,
    the hazard over the whole discharge and in each bin of disks out, per 1000 disks."""

    def per_1000(jams: int, exposure: int) -> str:
        if exposure == 0:
            return "–"
        rate, err = 1000 * jams / exposure, 1000 * np.sqrt(jams) / exposure
        return document.fmt_pm(rate, err) if jams else f"0 (< {1000 * 3 / exposure:.2g})"

    bins = hz[["lo", "hi"]].drop_duplicates().sort_values("lo")
    rows = []
    for (g, d), group in hz.groupby(["gamma", "D"], sort=True):
        row = {"Γ": f"{g:g}", "D": f"{d:g}"}
        mine = s[np.isclose(s["gamma"], g) & np.isclose(s["D"], d)]
        if len(mine):
            m = mine.iloc[0]
            row["discharges"] = int(m["discharges"])
            row["jammed"] = f"{m['jam_fraction']:.3f}"
            if "s_median" in mine:
                row["s: median / 90 % / max"] = f"{m['s_median']:g} / {m['s_q90']:g} / {int(m['s_max'])}"
        row["whole discharge"] = per_1000(int(group["jams"].sum()), int(group["exposure"].sum()))
        for lo, hi in bins.itertuples(index=False):
            cell = group[group["lo"] == lo]
            name = f"{lo}–{int(hi) - 1} out" if np.isfinite(hi) else f"≥ {lo} out"
            row[name] = (
                f"{per_1000(int(cell['jams'].iloc[0]), int(cell['exposure'].iloc[0]))} [{int(cell['at_risk'].iloc[0])}]"
                if len(cell)
                else "–"
            )
        rows.append(row)
    about = (
        "s: the median, the 90th percentile and the largest avalanche. "
        "The hazard: jams per 1000 disks at risk, the probability (× 1000) that a discharge that has let m disks out "
        "jams before the next, over the whole discharge and in bins of m (in brackets: the discharges that reached "
        "the bin). ± counting errors √jams (successive packings are correlated: a lower bound); 0 (< x): no jam, x "
        "the 95 % upper bound. A discharge that ran out of disks is censored, not a jam. When every discharge jams, "
        "the whole-discharge hazard is 1/(⟨s⟩ + 1): ⟨s⟩ again; how it changes from bin to bin is what ⟨s⟩ does not say."
    )
    return ("Avalanche sizes and jamming per disk out (the hazard)", pd.DataFrame(rows), about)
