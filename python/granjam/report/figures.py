"""The report's figures: the paper's Figs. 1–8 at the paper's own Γ where the study has
them, ⟨s⟩ against φ (Table 1 as a figure), φ against tap number (equilibration) and, for
a study with flows, the hazard, survival and p(s) of its steady avalanches.

Each figure is drawn once and written in the formats asked for, beside the study's
tables; its PNG is also kept in memory for the self-contained report.html. A figure
drawn at another Γ than the paper's says so, in its title and in the report.

Two styles (:data:`STYLES`): ``"study"`` (the default) burns the provenance into a band
at the top of every figure, at screen resolution, for the study's folder; ``"paper"``
draws them for print, without the band, at 300 dpi (PNG; PDF and SVG are vector) and
in one set of font sizes and line widths (:data:`PAPER_RC`). In both, the provenance is
also in each file's metadata (PNG text chunks, the PDF's info dictionary, the SVG's
Dublin Core metadata) and in the report's header.
"""

from __future__ import annotations

import functools
import io
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import paper, plots
from ..arch_analysis import arch_statistics, size_distribution
from ..discharging import discharge, discharge_stream
from ..study.storage import atomic_write

__all__ = ["PAPER_DPI", "PAPER_RC", "STYLES", "Figure", "check_style", "draw_figures", "pick_gamma", "write_figure"]

FIG4_APERTURE = 2.25
"""The opening of the paper's Fig. 4."""
FIG1_APERTURE = 2.75
"""The opening of the paper's Fig. 1(b)."""
FIG8_APERTURE = 2.5
"""The opening of the paper's Fig. 8."""
DPI = 130
"""Resolution of the study style's PNG, and of every figure embedded in report.html."""
PAPER_DPI = 300
"""Resolution of the paper style's PNG (print)."""
STYLES = ("study", "paper")
"""The figure styles: ``"study"`` (provenance band, screen resolution) and ``"paper"``."""
PAPER_RC = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.title_fontsize": 7,
    "figure.titlesize": 9,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "errorbar.capsize": 2,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "savefig.dpi": PAPER_DPI,
    # Fonts embedded as TrueType (type 42), not Type 3: what journals' checks ask for.
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
}
"""The paper style's matplotlib settings: the font sizes, line widths and ticks shared by
every figure (a size a figure sets itself, e.g. a panel label's 9 pt, is kept)."""
_METADATA_KEYS = {"png": ("Title", "Description"), "svg": ("Title", "Description"), "pdf": ("Title", "Subject")}
"""Where each format keeps a figure's title and its provenance: keys matplotlib's
``savefig(metadata=...)`` writes (PNG text chunks, SVG Dublin Core, the PDF info dictionary)."""


def check_style(style) -> str:
    """``style`` if it is one of :data:`STYLES`; a TypeError or ValueError naming the
    argument otherwise."""
    if not isinstance(style, str):
        raise TypeError(f"figure style: a string, one of {', '.join(map(repr, STYLES))}; got {type(style).__name__}")
    if style not in STYLES:
        raise ValueError(f"figure style: one of {', '.join(map(repr, STYLES))}, not {style!r}")
    return style


def _metadata(fmt: str, title: str, description: str) -> dict[str, str]:
    """``savefig``'s ``metadata`` for format ``fmt``: the title and the provenance."""
    keys = _METADATA_KEYS.get(fmt)
    return {} if keys is None else {keys[0]: title, keys[1]: description}


@dataclass
class Figure:
    """A figure of the report: its file stem, caption, notes (a Γ or D substituted),
    the files written and its PNG bytes (for embedding)."""

    name: str
    caption: str
    notes: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    png: bytes = b""


def pick_gamma(available, target: float, what: str) -> tuple[float, str | None]:
    """The Γ of ``available`` to draw ``what`` at: ``target`` itself if the study has
    it, else the nearest (in log Γ), with a note saying so and why."""
    gammas = np.asarray(sorted(available), dtype=float)
    exact = np.isclose(gammas, target, rtol=0, atol=1e-9)
    if exact.any():
        return float(gammas[exact][0]), None
    near = float(gammas[np.argmin(np.abs(np.log(gammas) - np.log(target)))])
    return near, (
        f"{what}: the paper draws it at Γ = {target:g}, which this study does not have; drawn at the "
        f"nearest Γ of the study, {near:g} (`granjam reproduce --gammas figures` runs the paper's own Γ)"
    )


def _pick_aperture(available, target: float, what: str) -> tuple[float, str | None]:
    ds = np.asarray(sorted(available), dtype=float)
    exact = np.isclose(ds, target)
    if exact.any():
        return float(ds[exact][0]), None
    near = float(ds[np.argmin(np.abs(ds - target))])
    return near, f"{what}: the paper uses D = {target:g}, which this study does not have; drawn at D = {near:g}"


@functools.cache
def _stamp_font_codepoints() -> frozenset[int] | None:
    """The code points the stamp's font (matplotlib's monospace on this machine) has a
    glyph for, or None when it cannot be read (then the text is drawn as it is)."""
    try:
        from matplotlib import font_manager, ft2font

        path = font_manager.findfont(font_manager.FontProperties(family="monospace"))
        return frozenset(ft2font.FT2Font(path).get_charmap())
    except Exception:  # noqa: BLE001 - no font to ask: matplotlib draws what it can
        return None


def _drawable(text: str) -> str:
    """``text`` with every character the stamp's font has no glyph for drawn as "?":
    a label is checked for what it is (``granjam.study.spec.check_label``), not for the
    fonts of the machine that draws it, and matplotlib would warn once per missing glyph."""
    glyphs = _stamp_font_codepoints()
    if glyphs is None or text.isascii():
        return text
    return "".join(c if c == "\n" or ord(c) in glyphs else "?" for c in text)


def _stamp(fig, lines: list[str]) -> None:
    """The provenance stamp at the top of the figure, wrapped to its width, in a band
    that constrained layout leaves free (its ``rect``), so nothing is drawn under it; a
    suptitle (a figure's header) is placed just below the band, inside the figure."""
    width_in, height_in = fig.get_size_inches()
    chars = max(60, int(width_in * 72 / (7 * 0.62)))
    # The stamp carries strings a user wrote (the study's scale label): plain text, never
    # mathtext, so that a "$" in them is drawn as itself.
    stamp = fig.text(0.005, 1 - 0.04 / height_in, "", fontsize=7, color="0.3", ha="left", va="top",
                     family="monospace", parse_math=False)  # fmt: skip
    renderer = fig.canvas.get_renderer()
    for _ in range(4):
        stamp.set_text(_drawable("\n".join(textwrap.fill(line, chars) for line in lines)))
        # Measured, not only estimated: a font wider than the estimate would run off the canvas.
        wide = stamp.get_window_extent(renderer).width / fig.dpi
        if wide <= 0.99 * width_in or chars <= 20:
            break
        chars = max(20, int(chars * 0.98 * width_in / wide))
    band = (stamp.get_text().count("\n") + 1) * 7 * 1.45 / 72 + 0.12  # inches: 7 pt lines at 1.2 spacing, and a margin
    header = getattr(fig, "_suptitle", None)
    if header is not None and header.get_text():
        # Constrained layout would put a suptitle at the canvas's top, in the band: it is
        # placed below the band, and the band grows by its height.
        fig.suptitle(header.get_text(), x=0.5, y=1 - band / height_in, va="top", fontsize=header.get_fontsize())
        band += header.get_fontsize() * 1.3 / 72 + 0.06
    fig.get_layout_engine().set(rect=(0, 0, 1, 1 - band / height_in))


def draw_figures(
    study, tables: dict[str, pd.DataFrame], stamp: list[str], formats=("png",), style: str = "study"
) -> list[Figure]:
    """Draw every figure of ``study``'s report (``tables`` from
    :func:`granjam.report.study_tables`), write each in ``formats`` into the study's
    folder (:func:`write_figure`: ``style``, ``stamp``), and return them."""
    import matplotlib

    matplotlib.use("Agg")
    style = check_style(style)
    figures: list[Figure] = []
    with matplotlib.rc_context(PAPER_RC if style == "paper" else {}):
        for draw in (_fig1, _fig2, _fig3, _fig4, _fig5, _fig6, _fig7, _fig8, _fig9, _fig10, _flow_figure):
            made = draw(study, tables)
            if made is not None:
                figures.append(write_figure(*made, study.folder, stamp, formats, style))
    return figures


def write_figure(fig, record: Figure, folder: Path, stamp: list[str], formats=("png",), style: str = "study") -> Figure:
    """Write ``fig`` as ``folder/<record.name>.<format>`` for each of ``formats``, close
    it, and return ``record`` with its files and its PNG (at :data:`DPI`, for report.html).

    ``style`` is ``"study"`` (``stamp``, the provenance, burned in a band at the top; PNG
    at :data:`DPI`) or ``"paper"`` (no band; PNG at :data:`PAPER_DPI`, PDF and SVG vector;
    draw the figure under :data:`PAPER_RC`, as :func:`draw_figures` does). Either way each
    file's metadata holds the figure's caption, ``stamp`` and the record's notes."""
    import matplotlib.pyplot as plt

    style = check_style(style)
    dpi = PAPER_DPI if style == "paper" else DPI
    lines = stamp + [f"{record.name}: {n}" for n in record.notes]
    if style == "study":
        _stamp(fig, lines)
    description = "\n".join([record.caption, *lines])

    def render(resolution: int) -> bytes:
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=resolution, metadata=_metadata("png", record.name, description))
        return buffer.getvalue()

    png = render(dpi) if "png" in formats or dpi == DPI else b""
    record.png = png if dpi == DPI else render(DPI)
    for fmt in formats:
        path = folder / f"{record.name}.{fmt}"
        if fmt == "png":
            atomic_write(path, lambda tmp: tmp.write_bytes(png))
        else:
            meta = _metadata(fmt, record.name, description)
            atomic_write(path, lambda tmp, f=fmt, m=meta: fig.savefig(tmp, format=f, dpi=dpi, metadata=m))
        record.files.append(path)
    plt.close(fig)
    return record


def _gammas(study) -> list[float]:
    return sorted(float(g) for g in study.packings["gamma"].unique())


def _fig1(study, tables):
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    gammas = _gammas(study)
    if not gammas:
        return None
    spec = study.spec
    g, note = pick_gamma(gammas, paper.FIGURE_POINTS["fig1"], "Fig. 1")
    d, d_note = _pick_aperture(spec.apertures, FIG1_APERTURE, "Fig. 1")
    rows = study.packings[np.isclose(study.packings["gamma"], g)]
    index = int(rows["index"].max())
    packing = study.packings_of(g)[-1]
    opening = next(o for o in spec.openings if not isinstance(o, tuple) and np.isclose(o.width, d))
    table = study.discharges
    mine = table[np.isclose(table["gamma"], g) & (table["packing"] == index) & np.isclose(table["D"], d)]
    # The study's own discharge of this packing: its seed and its stream (by the spec's
    # scheme), so that (b) is the row of the table, not another sample.
    seed = int(mine["seed"].iloc[0]) if len(mine) == 1 and "seed" in mine else spec.protocol.seed
    stream = discharge_stream(seed, index, opening, openings=spec.openings, streams=spec.discharge_streams)
    result = discharge(packing, opening=opening, model=spec.model, stream=stream)
    same = len(mine) == 1 and int(mine["s"].iloc[0]) == result.avalanche_size
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 9.6), layout="constrained")
    plots.plot_packing(packing, ax=a, opening=opening)
    plots.plot_packing(result.packing, ax=b, highlight=result.blocking_arch, opening=opening,
                       highlight_label="the blocking arch", legend=False)  # fmt: skip
    top = max(a.get_ylim()[1], b.get_ylim()[1])
    for ax in (a, b):
        # One height for both, and the boxes at the top of their cells: with a fixed
        # aspect, constrained layout may leave a cell taller than its box, and the
        # x label must stay above the legend.
        ax.set_ylim(-0.8, top)
        ax.set_anchor("N")
    plots.panel_label(a, f"(a) Γ = {g:g}: before")
    plots.panel_label(b, f"(b) after D = {d:g} d: s = {result.avalanche_size}")
    handles = [
        Line2D([], [], marker="o", ls="", color="0.75", mec="0.3", label="disks (diameter d)"),
        Line2D([], [], color="red", lw=1.2, label="arches (mutually stable disks)"),
        Line2D([], [], marker="o", ls="", color="tab:orange", mec="0.3", label="the blocking arch"),
        Line2D([], [], color="tab:blue", lw=3, label=f"the opening, D = {d:g} d"),
        Line2D([], [], color="k", lw=1, label="base and walls"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    notes = [n for n in (note, d_note) if n]
    if len(mine) == 1 and not same:
        notes.append(
            f"(b) replays the study's discharge of packing {index} through D = {d:g} (seed {seed}, its stream) but "
            f"gives s = {result.avalanche_size} where the study's table says {int(mine['s'].iloc[0])}: the study was "
            "recorded by other code"
        )
    caption = (
        f"Fig. 1. A steady-state packing at Γ = {g:g} (the study's last saved packing, number {index}) before (a) "
        f"and after (b) a discharge through D = {d:g}; red segments join the disks of each arch, the blocking arch "
        f"is orange, the opening blue." + (" The discharge is the study's own (same s as its table)." if same else "")
    )
    return fig, Figure("fig1_packing_before_after", caption, notes)


NO_PAPER_VALUES = "The paper has no values for this study's setting (not its box), so none are drawn."


def _paper_table(study):
    """The paper's Table 1 for a study in the paper's setting, or None: its values are
    drawn (open squares) beside only such a study's (:mod:`granjam.report.setting`)."""
    from .setting import not_paper_setting

    return None if not_paper_setting(study.spec) else paper.table1()


def _fig2(study, tables):
    phi = tables["phi"]
    if not len(phi):
        return None
    table = _paper_table(study)
    ref = None if table is None else table[["gamma", "phi"]].drop_duplicates()
    ax = plots.plot_phi_vs_gamma(phi, reference=ref)
    caption = f"Fig. 2. φ in the steady state against Γ, {len(phi)} Γ (bulk window; error bars: block errors). " + (
        NO_PAPER_VALUES
        if ref is None
        else "Open squares: the paper's Table 1, its only values of φ (its Fig. 2 is a picture)."
    )
    return ax.figure, Figure("fig2_phi_vs_gamma", caption)


def _fig3(study, tables):
    phi = tables["phi"]
    if not len(phi):
        return None
    ax = plots.plot_arch_trends(phi)
    caption = "Fig. 3. Arches per particle (red circles) and mean arch size (black squares) against Γ. No values in the paper."
    return ax.figure, Figure("fig3_arches_vs_gamma", caption)


def _fig4(study, tables):
    d_all = study.discharges
    if not len(d_all):
        return None
    d, d_note = _pick_aperture(d_all["D"].unique(), FIG4_APERTURE, "Fig. 4")
    available = sorted(d_all["gamma"].unique())
    table1 = [g for g in available if np.isclose(g, paper.GAMMAS).any()]
    chosen = table1 or available[:: max(1, len(available) // 8)]
    axes = plots.plot_avalanche_distribution(d_all, d, gammas=chosen)
    n = len(d_all[np.isclose(d_all["D"], d)])
    caption = (
        f"Fig. 4. Avalanche sizes at D = {d:g} for {len(chosen)} Γ"
        f"{' (those of Table 1)' if table1 else ''}, {n} discharges in all: (a) p(s) in logarithmic bins, a density "
        "per unit s, over the whole range observed (error bars: the 1σ Poisson interval of each bin's count); (b) the "
        "survival function P(S ≥ s), each curve ending at its largest s. The paper shows p(s) up to "
        "s = 100 only, as a picture: no values to compare."
    )
    return axes[0].figure, Figure("fig4_p_of_s", caption, [x for x in (d_note,) if x])


def _fig5(study, tables):
    s = tables["avalanches"]
    if not len(s):
        return None
    ref = _paper_table(study)
    ax = plots.plot_mean_avalanche(s, reference=ref)
    caption = "Fig. 5. ⟨s⟩ against Γ for each D (block errors). " + (
        NO_PAPER_VALUES if ref is None else "Open squares: the paper's Table 1."
    )
    return ax.figure, Figure("fig5_mean_s_vs_gamma", caption)


def _fig6(study, tables):
    s = tables["avalanches"]
    if not len(s):
        return None
    ref = _paper_table(study)
    axes = plots.plot_avalanche_and_p_arch(s, tables["p_arch"], reference=ref)
    caption = (
        "Fig. 6. ⟨s⟩ (black, left axis) and P_arch(D), the fraction of bulk structures wide enough to block D "
        "(red, right axis), against Γ, one panel per D. "
        + (
            NO_PAPER_VALUES
            if ref is None
            else "Open squares: the paper's ⟨s⟩ (Table 1); the paper gives no values of P_arch."
        )
    )
    return axes[0].figure, Figure("fig6_s_and_p_arch", caption)


def _arches_at(study, figure: str):
    """The Γ a figure of arches is drawn at (the paper's, or the nearest), its note, the
    bulk arches of its saved packings and its jammed discharges; None without data."""
    gammas, d_all = _gammas(study), study.discharges
    if not gammas or not len(d_all):
        return None
    g, note = pick_gamma(gammas, paper.FIGURE_POINTS[figure], f"Fig. {figure[3:]}")
    bulk = arch_statistics(study.packings_of(g)).arches
    jammed = d_all[np.isclose(d_all["gamma"], g) & d_all["jammed"]]
    return g, [note] if note else [], bulk, jammed


def _fig7(study, tables):
    found = _arches_at(study, "fig7")
    if found is None:
        return None
    g, notes, bulk, jammed = found
    ax = plots.plot_arch_size_distribution(
        size_distribution(bulk["k"]), dict(tuple(jammed.groupby("D"))), title=f"Γ = {g:g}"
    )
    caption = (
        f"Fig. 7. n(k), the distribution of arch sizes, at Γ = {g:g}: bulk arches of the saved packings against k "
        f"(black), blocking arches of the jammed discharges against k − D (colours). No values in the paper."
    )
    return ax.figure, Figure("fig7_n_of_k", caption, notes)


def _fig8(study, tables):
    found = _arches_at(study, "fig8")
    if found is None:
        return None
    g, notes, bulk, jammed = found
    d, d_note = _pick_aperture(study.spec.apertures, FIG8_APERTURE, "Fig. 8")
    jammed = jammed[np.isclose(jammed["D"], d)]
    axes = plots.plot_span_distributions(
        bulk, jammed, aperture=d, title=f"Γ = {g:g}; blocking arches at D = {d:g} d ({len(jammed)} jams)"
    )
    caption = (
        f"Fig. 8. n_k(x), the distribution of the horizontal span x of arches of k disks, at Γ = {g:g}: bulk arches "
        f"(black) and blocking arches at D = {d:g} (red dashed); dotted: x = D − 1. No values in the paper."
    )
    return axes[0].figure, Figure("fig8_span_distributions", caption, notes + ([d_note] if d_note else []))


def _fig9(study, tables):
    s, phi = tables["avalanches"], tables["phi"]
    if not len(s) or not len(phi):
        return None
    ref = _paper_table(study)
    axes = plots.plot_s_vs_phi(phi, s[["gamma", "D", "s_mean", "s_sem"]], reference=ref)
    caption = (
        "Fig. 9. ⟨s⟩ against φ, one panel per D (the paper's Table 1, whose rows it orders by φ, drawn as a figure): "
        + (
            "granjam at every Γ of the study (filled circles, block errors of both), coloured by Γ. " + NO_PAPER_VALUES
            if ref is None
            else "granjam at every Γ of the study (filled circles, block errors of both) and the paper (open squares), "
            "coloured by Γ."
        )
        + " Equal φ reached at different Γ need not give equal ⟨s⟩."
    )
    return axes[0].figure, Figure("fig9_s_vs_phi", caption)


def _fig10(study, tables):
    series = study.series
    if not len(series):
        return None
    axes = plots.plot_phi_vs_tap(series, study.spec.protocol.equilibration_taps, drift=tables["equilibration"])
    caption = (
        "Fig. 10. φ against tap number at each Γ, every chain in its colour (thin: each tap; thick: running mean over a "
        "tenth of the chain; dashed: the end of equilibration). A panel's title gives the drift of φ over production (later half "
        "minus earlier half) in its errors, red beyond 2. No values in the paper."
    )
    return axes.ravel()[0].figure, Figure("fig10_phi_vs_tap", caption)


FLOW_FIGURE = "flow_hazard_survival"
"""The file stem of the flow figure (:func:`_flow_figure`)."""


def _flow_figure(study, tables):
    """The flow sequences' steady avalanches, one curve per Γ and opening: (a) the hazard
    against the disks out since the restart, (b) the Kaplan–Meier survival, (c) p(s) in
    logarithmic bins (:mod:`granjam.report.flows`). The x axes are logarithmic above one
    disk and linear below (symlog), so that the bin of k = 0 (a jam at once) and the
    avalanches of no disk are drawn; the y axes logarithmic, where a zero is not drawn."""
    hazard, survival, pdf = (tables.get(name) for name in ("flow_hazard", "flow_survival", "flow_pdf"))
    if hazard is None or not len(hazard):
        return None
    import matplotlib.pyplot as plt

    cells = list(dict.fromkeys(zip(hazard["gamma"], hazard["item"])))
    # A colour and a marker per cell, keyed 1, 2, ...: beyond ten the map is over the
    # keys' logarithm, which has no 0.
    styles = plots._distinct_colors(range(1, len(cells) + 1))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.3), layout="constrained")
    zeros = {"hazard": 0}
    drawn: dict[int, list[float]] = {0: [], 2: []}  # the values drawn on the log axes of (a) and (c)
    for number, (g, item) in enumerate(cells):
        color, marker = styles[float(number + 1)]
        label = f"Γ = {g:g}, {item}"
        h = hazard[(hazard["gamma"] == g) & (hazard["item"] == item)]
        # Each bin at the geometric middle of its least and largest k (0 for [0, 1)).
        middle = np.sqrt(h["k_from"].to_numpy(dtype=float) * (h["k_to"].to_numpy(dtype=float) - 1))
        shown = h["hazard"].to_numpy() > 0
        zeros["hazard"] += int((~shown).sum())
        drawn[0] += list(h["hazard"][shown])
        axes[0].errorbar(middle[shown], h["hazard"][shown], yerr=h["hazard_err"][shown], marker=marker, ms=3.5,
                         lw=1, elinewidth=0.7, capsize=1.5, color=color, label=label)  # fmt: skip
        km = survival[(survival["gamma"] == g) & (survival["item"] == item)] if survival is not None else None
        if km is not None and len(km):
            # P(S > k) is 1 before the first jam and steps down at each k with a jam.
            k = np.r_[0, km["k"].to_numpy(dtype=float)]
            p = np.r_[1.0, km["survival"].to_numpy(dtype=float)]
            kept = p > 0
            axes[1].step(k[kept], p[kept], where="post", color=color, lw=1.2, label=label)
        d = pdf[(pdf["gamma"] == g) & (pdf["item"] == item)] if pdf is not None else None
        if d is not None and len(d):
            counted = d["count"].to_numpy() > 0
            drawn[2] += list(d["pdf"][counted])
            axes[2].errorbar(d["s_mid"][counted], d["pdf"][counted], yerr=d["pdf_err"][counted], marker=marker,
                             ms=3.5, lw=1, elinewidth=0.7, capsize=1.5, color=color, label=label)  # fmt: skip
    for ax in axes:
        ax.set_xscale("symlog", linthresh=1.0, linscale=0.5)
        ax.set_yscale("log")
        ax.set_xlim(left=0)
    for panel, values in drawn.items():
        # An error bar that reaches zero would stretch a log axis down to its floor: the
        # axis is set by the values, and such a bar runs off its bottom (as it should).
        if values:
            axes[panel].set_ylim(min(values) / 3, max(values) * 3)
    axes[0].set_xlabel("disks out since the restart, k")
    axes[0].set_ylabel("jam probability per disk out (hazard)")
    axes[1].set_xlabel("disks out, k")
    axes[1].set_ylabel(r"$P(S > k)$ (Kaplan–Meier)")
    axes[2].set_xlabel("avalanche size s (disks)")
    axes[2].set_ylabel("p(s) (per disk of s; log bins)")
    for ax, text in zip(axes, ("(a) hazard in bins of k", "(b) survival", "(c) p(s)")):
        plots.panel_label(ax, text)
        plots.no_paper_values(ax)
    if len(cells) <= 4:
        axes[0].legend(fontsize=7, title="steady avalanches", title_fontsize=7, loc="best")
    else:  # many curves: the legend below the panels, where it hides none
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=min(6, len(cells)), fontsize=7)
    caption = (
        "The flow sequences' steady avalanches (each sequence's transient dropped by MSER-5 under recirculation), "
        f"one curve per Γ and opening ({len(cells)}): (a) the jam probability per disk out against the disks out "
        "since the restart, in bins of 1, 2, 5 a decade (error bars: the larger of the cluster-robust error over "
        "blocks of 10 successive avalanches and the binomial one; "
        f"{zeros['hazard']} bin(s) with no jam not drawn on the log axis, their bounds in the report's table); flat "
        "is an exponential p(s), a slope of −1 a power law; (b) the Kaplan–Meier survival P(S > k), avalanches that ran out or were stopped censored "
        "(a curve ends where it reaches 0, not drawn on the log axis); (c) p(s) in logarithmic bins, 5 a decade, of "
        "the jammed avalanches (error bars: √count). x axes logarithmic above 1, linear below (k = 0, s = 0 drawn)."
    )
    return fig, Figure(FLOW_FIGURE, caption)
