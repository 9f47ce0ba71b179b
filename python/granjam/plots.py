"""Figures (matplotlib). Each function draws on the Axes it is given, or on a new figure
with constrained layout, and returns the Axes (or the array of Axes).

Lengths are in disk diameters d; Γ = sqrt(A − 1), φ, ⟨s⟩ and the probabilities are
dimensionless, and the axis labels say so. Where the paper gives values (its Table 1:
φ and ⟨s⟩ at eight Γ and four D) they are drawn as open black-edged markers; a figure
whose quantity the paper gives only as a picture says "no values in the paper".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .packing import Packing

__all__ = [
    "GAMMA_LABEL",
    "NO_PAPER_VALUES",
    "log_binned_density",
    "no_paper_values",
    "panel_label",
    "plot_arch_size_distribution",
    "plot_arch_trends",
    "plot_avalanche_and_p_arch",
    "plot_avalanche_distribution",
    "plot_mean_avalanche",
    "plot_packing",
    "plot_phi_vs_gamma",
    "plot_phi_vs_tap",
    "plot_s_vs_phi",
    "plot_span_distributions",
    "poisson_interval",
    "survival",
    "survival_steps",
]

GAMMA_LABEL = r"tap intensity $\Gamma = \sqrt{A - 1}$ (dimensionless)"
PHI_LABEL = r"packing fraction $\phi$ (dimensionless)"
S_LABEL = r"mean avalanche size $\langle s \rangle$ (disks)"
NO_PAPER_VALUES = "no values in the paper"
"""The note on a panel whose quantity the paper shows only as a picture."""


def _axes(ax, size=(5, 3.6)):
    """``ax``, or the Axes of a new figure of ``size`` inches with constrained layout."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=size, layout="constrained")
    return ax


def _panels(axes, count: int, size, **kw):
    """``axes`` (flattened), or ``count`` side-by-side Axes of a new constrained figure."""
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, count, figsize=size, layout="constrained", squeeze=False, **kw)
    return np.ravel(axes)


def panel_label(ax, text: str) -> None:
    """A panel's label (``"(a) k = 2"``) as its left title: above the axes, where no
    data can be under it."""
    ax.set_title(text, loc="left", fontsize=9, fontweight="bold")


def no_paper_values(ax, text: str = NO_PAPER_VALUES) -> None:
    """Say on a panel that the paper gives no values to compare with: its right title,
    above the axes."""
    ax.set_title(text, loc="right", fontsize=7, color="0.35", style="italic")


GAMMA_MARKERS = ("o", "s", "^", "v", "D", "<", ">", "p", "h", "X")
"""Markers of the curves of one figure, one per Γ (with :func:`_distinct_colors`)."""


def _distinct_colors(gammas):
    """A colour and a marker per Γ, told apart at a glance: the qualitative tab10
    colours (viridis gives eight Γ eight near shades) in the order of Γ, and a marker of
    its own each; beyond ten Γ, :func:`_gamma_colors`'s map, the markers cycling."""
    import matplotlib

    gammas = [float(g) for g in sorted(gammas)]
    if len(gammas) <= 10:
        cmap = matplotlib.colormaps["tab10"]
        colors = {g: cmap(i) for i, g in enumerate(gammas)}
    else:
        colors = _gamma_colors(gammas)
    return {g: (colors[g], GAMMA_MARKERS[i % len(GAMMA_MARKERS)]) for i, g in enumerate(gammas)}


def _gamma_colors(gammas):
    """A colour per Γ, from a perceptually ordered map over log Γ."""
    import matplotlib

    gammas = np.asarray(sorted(gammas), dtype=float)
    cmap = matplotlib.colormaps["viridis"]
    if len(gammas) == 1:
        return {float(gammas[0]): cmap(0.3)}
    lo, hi = np.log(gammas.min()), np.log(gammas.max())
    return {float(g): cmap(0.9 * (np.log(g) - lo) / (hi - lo)) for g in gammas}


OBSTACLE_COLOR = "0.15"
"""Face colour of the fixed obstacles in every drawing: dark, so they read as solid."""


def draw_obstacles(ax, scene):
    """Draw the fixed obstacles of ``scene`` on ``ax`` to scale, filled dark, under the
    disks; return their legend mark, or None for a scene without any."""
    if not scene.obstacles:
        return None
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    circles = [Circle((o.x, o.y), o.radius) for o in scene.obstacles]
    ax.add_collection(PatchCollection(circles, facecolor=OBSTACLE_COLOR, edgecolor="k", linewidth=0.5, zorder=0.9))
    return Line2D([], [], marker="o", ls="", color=OBSTACLE_COLOR, mec="k", label="fixed obstacles")


WALL_COLOR = "0.15"
"""Colour of the scene's wall segments in every drawing (as the obstacles: fixed)."""


def draw_walls(ax, scene):
    """Draw the wall segments of ``scene`` on ``ax`` as thick dark lines; return their
    legend mark, or None for a scene without any."""
    if not scene.walls:
        return None
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    ax.add_collection(LineCollection([[w.a, w.b] for w in scene.walls], colors=WALL_COLOR, linewidths=2.0, zorder=0.9))
    return Line2D([], [], color=WALL_COLOR, lw=2.0, label="walls")


def draw_polygons(ax, scene):
    """Draw the polygonal obstacles of ``scene`` on ``ax`` to scale, filled dark as the
    circular ones, under the disks; return their legend mark, or None for a scene without
    any."""
    if not scene.polygons:
        return None
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Patch
    from matplotlib.patches import Polygon as PolygonPatch

    patches = [PolygonPatch(p.vertices, closed=True) for p in scene.polygons]
    ax.add_collection(PatchCollection(patches, facecolor=OBSTACLE_COLOR, edgecolor="k", linewidth=0.5, zorder=0.9))
    return Patch(facecolor=OBSTACLE_COLOR, edgecolor="k", label="fixed polygons")


def fixed_top(scene) -> float:
    """The height of the highest point of the fixed bodies of ``scene`` (an obstacle's
    top, a wall's higher end, a polygon's highest vertex), 0 without any: what a drawing
    of the scene must reach."""
    return max(
        [
            0.0,
            *(o.y + o.radius for o in scene.obstacles),
            *(max(w.a[1], w.b[1]) for w in scene.walls),
            *(y for p in scene.polygons for _, y in p.vertices),
        ]
    )


def plot_packing(
    packing: Packing,
    ax=None,
    color: str = "0.75",
    window=None,
    arches: bool = True,
    highlight=None,
    legend: bool = False,
    opening=None,
    highlight_label: str = "highlighted disks",
):
    """Draw a packing to scale: the disks, the base, the walls, the scene's fixed
    obstacles (filled dark) and its wall segments (thick dark lines).

    Parameters
    ----------
    packing : Packing
    ax : matplotlib.axes.Axes, optional
    color : str
        Face colour of the disks.
    window : (x0, x1, y0, y1), optional
        A rectangle to outline (e.g. the bulk window of the packing fraction).
    arches : bool
        Draw every arch as red segments joining its members' centres (the paper's Fig. 1).
    highlight : array of int, optional
        Disks to fill in a second colour (e.g. a blocking arch).
    legend : bool
        Add a legend naming each mark drawn, below the axes.
    opening : Opening or (center, width), optional
        An opening in the base: the base is drawn with a gap there, marked in blue.
    highlight_label : str
        The legend's name for the highlighted disks.
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle

    ax = _axes(ax, (5, 8))
    pos = packing.positions
    radii = packing.radii.tolist()
    ax.add_collection(
        PatchCollection(
            [Circle((x, y), r) for (x, y), r in zip(pos.tolist(), radii)],
            facecolor=color,
            edgecolor="0.3",
            linewidth=0.3,
        )
    )
    marks = [Line2D([], [], marker="o", ls="", color=color, mec="0.3", label="disks (diameter d)")]
    obstacles = draw_obstacles(ax, packing.scene)
    if obstacles is not None:
        marks.append(obstacles)
    walls = draw_walls(ax, packing.scene)
    if walls is not None:
        marks.append(walls)
    polygons = draw_polygons(ax, packing.scene)
    if polygons is not None:
        marks.append(polygons)
    if highlight is not None and len(highlight):
        ax.add_collection(
            PatchCollection(
                [Circle(tuple(pos[i]), radii[i]) for i in highlight],
                facecolor="tab:orange",
                edgecolor="0.3",
                linewidth=0.3,
            )
        )
        marks.append(Line2D([], [], marker="o", ls="", color="tab:orange", mec="0.3", label=highlight_label))
    if arches and len(pos):
        from .arch_analysis import arches as find_arches

        segments = [pos[m] for m in find_arches(packing)["members"]]
        ax.add_collection(LineCollection(segments, colors="red", linewidths=1.2))
        marks.append(Line2D([], [], color="red", lw=1.2, label="arches (mutually stable disks)"))
    top = float((pos[:, 1] + 2 * packing.radii).max()) if len(pos) else 1.0
    if packing.scene.obstacles or packing.scene.walls or packing.scene.polygons:
        top = max(top, fixed_top(packing.scene) + 0.5)
    w = packing.width
    ax.plot([0, 0], [top, 0], color="k", linewidth=1.0)
    ax.plot([w, w], [0, top], color="k", linewidth=1.0)
    if opening is not None:
        center, width = (opening.center, opening.width) if hasattr(opening, "center") else opening
        a, b = center - width / 2, center + width / 2
        ax.plot([0, a], [0, 0], color="k", linewidth=1.0)
        ax.plot([b, w], [0, 0], color="k", linewidth=1.0)
        ax.plot([a, b], [0, 0], color="tab:blue", linewidth=3.0, solid_capstyle="butt")
        marks.append(Line2D([], [], color="tab:blue", lw=3, label=f"opening, D = {width:g} d"))
    else:
        ax.plot([0, w], [0, 0], color="k", linewidth=1.0)
    marks.append(Line2D([], [], color="k", lw=1, label="base and walls"))
    if window is not None:
        x0, x1, y0, y1 = window
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="tab:blue", linestyle="--"))
        marks.append(Line2D([], [], color="tab:blue", ls="--", label="bulk window of φ"))
    ax.set_xlim(-0.5, w + 0.5)
    ax.set_ylim(-0.8, top + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    if legend:
        ax.legend(handles=marks, loc="upper center", bbox_to_anchor=(0.5, -0.08), fontsize=7, ncol=2)
    return ax


def plot_phi_vs_gamma(table, ax=None, reference=None):
    """φ against Γ (the paper's Fig. 2) from a table with columns ``gamma``, ``phi`` and
    optionally ``phi_sem``; ``reference`` (columns ``gamma``, ``phi``) is drawn as open
    squares (e.g. the paper's Table 1, its only values of φ)."""
    ax = _axes(ax)
    t = table.sort_values("gamma")
    ax.errorbar(t["gamma"], t["phi"], yerr=t.get("phi_sem"), marker="o", ms=4, capsize=2, label="granjam")
    if reference is not None:
        r = reference.sort_values("gamma")
        ax.plot(r["gamma"], r["phi"], "s", mfc="none", mec="k", ms=7, ls="", label="paper (Table 1)")
    ax.set_xscale("log")
    _gamma_ticks(ax)
    ax.set_xlabel(GAMMA_LABEL)
    ax.set_ylabel(PHI_LABEL)
    ax.legend(fontsize=8)
    return ax


def _gamma_ticks(ax) -> None:
    """Plain tick labels on a log Γ axis (0.2, 0.3, 0.5, 1, 1.5), not powers of ten."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    ax.xaxis.set_major_locator(FixedLocator([0.2, 0.3, 0.5, 0.7, 1.0, 1.5]))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())


def plot_arch_trends(table, ax=None):
    """Arches per particle (red circles) and mean arch size (black squares) against Γ
    (the paper's Fig. 3) from a table with columns ``gamma``, ``arches_per_particle``,
    ``mean_arch_size`` (and ``*_sem``). The paper gives no values."""
    ax = _axes(ax)
    t = table.sort_values("gamma")
    ax.errorbar(t["gamma"], t["arches_per_particle"], yerr=t.get("arches_per_particle_sem"), marker="o", ms=4,
                color="tab:red", capsize=2, label="arches per particle")  # fmt: skip
    ax.set_xscale("log")
    _gamma_ticks(ax)
    ax.set_xlabel(GAMMA_LABEL)
    ax.set_ylabel("arches per particle (arches / disk)", color="tab:red")
    ax2 = ax.twinx()
    ax2.errorbar(t["gamma"], t["mean_arch_size"], yerr=t.get("mean_arch_size_sem"), marker="s", ms=4, color="k",
                 capsize=2, label="mean arch size")  # fmt: skip
    ax2.set_ylabel("mean arch size (disks per arch)")
    handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    # Lower left: arches are many and large at light taps and few at strong ones.
    ax2.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="lower left")
    no_paper_values(ax)
    return ax


def log_binned_density(s, per_decade: int = 5, top: int | None = None) -> pd.DataFrame:
    """p(s) as a density per unit s in logarithmic bins, over the whole range of s ≥ 1.

    The bins are runs of whole numbers ``[lo, hi]`` whose edges are the integer parts of
    10^(k/per_decade) (each bin at least one integer wide), up to the first edge above
    ``top`` (default: the largest s; give several samples the same ``top`` to bin them
    alike); the density of a bin is its count over the number of all discharges (s = 0
    included) and over the number of integers it holds, so it sums to P(s ≥ 1) and reads
    as p(s) at every scale.

    Returns
    -------
    DataFrame
        ``lo``, ``hi`` (the bin's first and last s), ``s`` (its geometric centre),
        ``count``, ``density``, and ``density_lo``, ``density_hi``: the density's 1σ
        interval from the bin's count alone (:func:`poisson_interval`); bins with no
        discharge are left out.
    """
    s = np.asarray(s, dtype=np.int64)
    if not len(s) or s.max() < 1:
        return pd.DataFrame(columns=["lo", "hi", "s", "count", "density"])
    top = int(s.max() if top is None else max(top, s.max()))
    steps = int(np.ceil(np.log10(top + 1) * per_decade))
    # floor(10^(steps/per_decade)) >= top + 1: the last bin is a whole bin, not a sliver.
    edges = np.unique(np.floor(10.0 ** (np.arange(steps + 1) / per_decade)).astype(np.int64))
    if edges[-1] <= top:
        edges = np.append(edges, top + 1)
    counts = np.histogram(s, bins=edges)[0]
    lo, hi = edges[:-1], edges[1:] - 1
    out = pd.DataFrame({"lo": lo, "hi": hi, "s": np.sqrt(lo * hi), "count": counts})
    per_count = 1.0 / len(s) / (out["hi"] - out["lo"] + 1)
    out["density"] = out["count"] * per_count
    low, high = poisson_interval(out["count"].to_numpy())
    out["density_lo"], out["density_hi"] = low * per_count, high * per_count
    return out[out["count"] > 0].reset_index(drop=True)


def poisson_interval(counts) -> tuple[np.ndarray, np.ndarray]:
    """The 1σ (84.13 % one-sided) confidence limits of the mean of a Poisson count, by
    Gehrels' approximations (Astrophys. J. 303, 336, 1986, eqs. 7 and 12): within 1 % of
    the exact limits for every count, and, unlike count ± √count, a lower limit above
    zero for a bin of one count, so that it can be drawn on a log axis.

    Returns
    -------
    tuple of ndarray
        ``(lower, upper)``, the limits for each count; ``lower`` is 0 for a count of 0.
    """
    n = np.asarray(counts, dtype=float)
    upper = n + np.sqrt(n + 0.75) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        lower = np.where(n > 0, n * (1.0 - 1.0 / (9.0 * n) - 1.0 / (3.0 * np.sqrt(n))) ** 3, 0.0)
    return lower, upper


def survival(s) -> tuple[np.ndarray, np.ndarray]:
    """The survival function P(S ≥ s) at every distinct s observed: ``(s, P)``."""
    s = np.sort(np.asarray(s, dtype=np.int64))
    values = np.unique(s)
    return values, 1.0 - np.searchsorted(s, values, side="left") / len(s)


def survival_steps(s) -> tuple[np.ndarray, np.ndarray]:
    """The staircase of P(S ≥ s) for drawing: from (0, 1) to (s_max, 1/n).

    Over (s_i, s_(i+1)] (distinct observed sizes) P(S ≥ s) is P(S ≥ s_(i+1)): each step
    drops at an observed size and runs on to the next one, so the staircase ends with
    the step at 1/n reaching s_max, where the largest avalanche was seen (beyond it
    P = 0, off a log axis). Drawing the steps after each size instead would put every
    value one step too early and end each curve in a vertical drop.
    """
    values, p = survival(s)
    # (0, 1), (s0, 1), (s0, P1), (s1, P1), (s1, P2), ..., (s_max, P_max): P_i = P(S >= s_i).
    x = np.concatenate([[0], np.repeat(values, 2)[:-1]])
    y = np.concatenate([[1.0], np.repeat(p, 2)[1:]])
    return x, y


def plot_avalanche_distribution(table, aperture=2.25, axes=None, gammas=None):
    """The avalanche sizes at one opening for each Γ (the paper's Fig. 4, D = 2.25),
    from a :func:`granjam.jamming` table (several Γ concatenated): (a) p(s) in
    logarithmic bins (:func:`log_binned_density`) on log–log axes, the whole tail;
    (b) the survival function P(S ≥ s) on semi-log axes, where an exponential tail is a
    straight line (:func:`survival_steps`: each curve ends at its largest s). Each bin of
    (a) carries the 1σ interval of its count (:func:`poisson_interval`); each Γ has a
    colour and a marker of its own. ``gammas`` chooses the Γ drawn (default: all). The
    paper shows p(s) only up to s = 100 and as a picture: no values to compare."""
    axes = _panels(axes, 2, (9.5, 3.8))
    sub = table[np.isclose(table["D"], aperture)]
    if gammas is not None:
        sub = sub[np.isclose(sub["gamma"].to_numpy()[:, None], np.asarray(gammas, dtype=float)[None, :]).any(axis=1)]
    styles = _distinct_colors(sub["gamma"].unique()) if len(sub) else {}
    zeros = 0
    top = int(sub["s"].max()) if len(sub) else None
    for gamma, g in sub.groupby("gamma"):
        c, marker = styles[float(gamma)]
        p = log_binned_density(g["s"], top=top)  # the same bins for every Γ
        yerr = np.vstack([p["density"] - p["density_lo"], p["density_hi"] - p["density"]])
        axes[0].errorbar(p["s"], p["density"], yerr=yerr, marker=marker, ms=3.5, lw=1, elinewidth=0.7, capsize=1.5,
                         color=c, label=f"Γ = {gamma:g} ({len(g)})")  # fmt: skip
        x, surv = survival_steps(g["s"])
        axes[1].plot(x, surv, color=c, lw=1.2, label=f"Γ = {gamma:g}")
        axes[1].plot(x[-1:], surv[-1:], marker=marker, ms=3.5, color=c, ls="")  # where the largest s was seen
        zeros += int((g["s"] == 0).sum())
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlabel("avalanche size s (disks)")
    axes[0].set_ylabel("p(s) (per disk of s; log bins)")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("avalanche size s (disks)")
    axes[1].set_ylabel(r"$P(S \geq s)$ (dimensionless)")
    for ax, label in zip(axes, (f"(a) p(s), D = {aperture:g} d", f"(b) P(S ≥ s), D = {aperture:g} d")):
        panel_label(ax, label)
        no_paper_values(ax)
    if axes[0].lines:
        # Log axes have no s = 0: the legend says how many discharges that leaves out.
        title = (
            "Γ (discharges)" + (f"\n{zeros} with s = 0 not drawn" if zeros else "") + "\nbars: 1σ of each bin's count"
        )
        axes[0].legend(fontsize=7, title=title, title_fontsize=7, loc="lower left")
    return axes


def plot_mean_avalanche(summary, ax=None, reference=None):
    """⟨s⟩ against Γ for each D (the paper's Fig. 5), from :func:`granjam.mean_avalanche`;
    ``reference`` (columns ``gamma``, ``D``, ``s``, e.g. the paper's Table 1) is drawn as
    open squares in the colour of the same D. The legend goes beside the axes."""
    ax = _axes(ax, (6.4, 3.8))
    for d, g in summary.groupby("D"):
        g = g.sort_values("gamma")
        line = ax.errorbar(g["gamma"], g["s_mean"], yerr=g["s_sem"], marker="o", ms=4, capsize=2, label=f"D = {d:g} d")
        if reference is not None:
            r = reference[np.isclose(reference["D"], d)].sort_values("gamma")
            if len(r):
                ax.plot(r["gamma"], r["s"], "s", mfc="none", ms=7, mew=1.3, color=line[0].get_color(),
                        label=f"paper, D = {d:g} d")  # fmt: skip
    ax.set_xscale("log")
    _gamma_ticks(ax)
    ax.set_xlabel(GAMMA_LABEL)
    ax.set_ylabel(S_LABEL)
    ax.set_yscale("log")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), title="filled: granjam\nopen: paper (Table 1)",
              title_fontsize=7)  # fmt: skip
    return ax


def plot_avalanche_and_p_arch(summary, p_arch_table, axes=None, reference=None):
    """⟨s⟩ and P_arch(D) against Γ, one panel per D (the paper's Fig. 6). ``p_arch_table``
    has columns ``gamma``, ``D``, ``p_arch``; ``reference`` (``gamma``, ``D``, ``s``) adds
    the paper's ⟨s⟩ as open squares (it gives no values of P_arch).

    A new figure of three or more D has two columns of panels; in a grid, the left axis
    is named only on its first column and the right axis only on its last, so that the
    twin axes' labels of neighbouring panels do not meet between them."""
    ds = sorted(summary["D"].unique())
    if axes is None and len(ds) >= 3:
        import matplotlib.pyplot as plt

        rows = int(np.ceil(len(ds) / 2))
        _, grid = plt.subplots(rows, 2, figsize=(7.6, 3.0 * rows + 0.5), layout="constrained", squeeze=False)
        axes = grid.ravel()
        for ax in axes[len(ds) :]:
            ax.set_visible(False)
    axes = _panels(axes, len(ds), (3.6 * len(ds), 3.6))

    def edge(ax, side: str) -> bool:
        spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
        if spec is None:
            return True
        return spec.is_first_col() if side == "left" else spec.is_last_col()

    for i, (ax, d) in enumerate(zip(axes, ds)):
        g = summary[np.isclose(summary["D"], d)].sort_values("gamma")
        ax.errorbar(g["gamma"], g["s_mean"], yerr=g["s_sem"], marker="o", ms=4, color="k", capsize=2,
                    label=r"$\langle s \rangle$ granjam")  # fmt: skip
        if reference is not None:
            r = reference[np.isclose(reference["D"], d)]
            ax.plot(r["gamma"], r["s"], "s", mfc="none", mec="k", ms=6, ls="", label=r"$\langle s \rangle$ paper")
        ax.set_xscale("log")
        _gamma_ticks(ax)
        ax.set_xlabel(GAMMA_LABEL if len(ds) == 1 else r"$\Gamma$ (dimensionless)")
        if edge(ax, "left"):
            ax.set_ylabel(S_LABEL)
        ax2 = ax.twinx()
        pa = p_arch_table[np.isclose(p_arch_table["D"], d)].sort_values("gamma")
        ax2.plot(pa["gamma"], pa["p_arch"], "^--", ms=4, color="tab:red", label=r"$P_\mathrm{arch}(D)$ granjam")
        ax2.tick_params(axis="y", colors="tab:red")
        if edge(ax, "right"):
            ax2.set_ylabel(r"$P_\mathrm{arch}(D)$ (fraction of structures)", color="tab:red")
        panel_label(ax, f"({'abcdefgh'[i]}) D = {d:g} d")
        if i == 0:
            handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
            ax.figure.legend(handles, [h.get_label() for h in handles], fontsize=7, loc="outside lower center",
                             ncol=len(handles), title=f"P_arch: {NO_PAPER_VALUES}", title_fontsize=7)  # fmt: skip
    return axes


def plot_arch_size_distribution(bulk_nk, blocking_tables, ax=None, title=None):
    """n(k) of blocking arches for several D against k − D, with bulk arches against k
    (the paper's Fig. 7). ``bulk_nk`` has columns ``k``, ``n_k``; ``blocking_tables`` maps
    D to a table of jammed discharges with column ``k``; ``title`` labels the panel. The
    paper gives no values."""
    from .arch_analysis import size_distribution

    ax = _axes(ax, (6.6, 3.6))
    if title:
        panel_label(ax, title)
    ax.plot(bulk_nk["k"], bulk_nk["n_k"], "ko-", ms=4, label="bulk arches (against k)")
    for d, t in sorted(blocking_tables.items()):
        nk = size_distribution(t["k"])
        ax.plot(nk["k"] - d, nk["n_k"], "o-", ms=3, label=f"blocking, D = {d:g} d ({len(t)} jams)")
    ax.set_yscale("log")
    ax.set_xlabel("k − D (k: disks in the arch; D: opening in d)")
    ax.set_ylabel("n(k) (fraction of arches)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))  # beside the curves, not on them
    no_paper_values(ax)
    return ax


def plot_span_distributions(
    bulk_arches, blocking, ks=(2, 3, 4, 5), axes=None, bin_width=0.1, aperture=None, title=None
):
    """n_k(x) of blocking arches (red dashed) against bulk arches (black), one panel per k
    (the paper's Fig. 8). Both tables have columns ``k`` and ``span``. With ``aperture``
    D, a dotted line marks x = D − 1, the span an arch needs to bridge the opening;
    ``title`` heads the figure (its suptitle, inside the canvas). The paper gives no values."""
    from .arch_analysis import span_density

    axes = _panels(axes, len(ks), (3.1 * len(ks), 3.3))
    b = span_density(bulk_arches, bin_width)
    j = span_density(blocking.dropna(subset=["span"]), bin_width)
    for i, (ax, k) in enumerate(zip(axes, ks)):
        bk, jk = b[b["k"] == k], j[j["k"] == k]
        ax.plot(bk["x"], bk["density"], "k-", label="bulk arches")
        ax.plot(jk["x"], jk["density"], "r--", label="blocking arches")
        if aperture is not None:
            ax.axvline(aperture - 1, color="tab:blue", ls=":", lw=1, label="x = D − 1")
        panel_label(ax, f"({'abcdefgh'[i]}) k = {k}")
        ax.set_xlabel("horizontal span x (d)")
        ax.set_ylabel(r"$n_k(x)$ (per d)")
        no_paper_values(ax)
    handles, labels = axes[0].get_legend_handles_labels()
    fig = axes[0].figure
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncol=len(handles))
    if title:
        fig.suptitle(title, fontsize=9)
    return axes


def plot_s_vs_phi(phi_table, summary, axes=None, reference=None, gammas=None):
    """⟨s⟩ against φ, one panel per D (the paper's Table 1, whose rows it orders by φ):
    granjam's points (filled circles, with both errors) and the paper's (open squares),
    coloured by Γ, so that equal φ reached at different Γ can be told apart.

    ``phi_table`` has ``gamma``, ``phi``, ``phi_sem``; ``summary`` is
    :func:`granjam.mean_avalanche`'s; ``reference`` has ``gamma``, ``phi``, ``D``, ``s``.
    ``gammas`` chooses granjam's Γ (default: every Γ of ``summary``)."""
    import matplotlib

    ds = sorted(summary["D"].unique())
    axes = _panels(axes, len(ds), (3.3 * len(ds), 3.7), sharey=True)
    t = summary.merge(phi_table[["gamma", "phi", "phi_sem"]], on="gamma")
    if gammas is not None:
        t = t[np.isclose(t["gamma"].to_numpy()[:, None], np.asarray(gammas, dtype=float)[None, :]).any(axis=1)]
    everything = list(t["gamma"]) + ([] if reference is None else list(reference["gamma"]))
    lo, hi = min(everything), max(everything)
    norm = matplotlib.colors.LogNorm(vmin=lo, vmax=hi if hi > lo else lo * 1.01)
    cmap = matplotlib.colormaps["viridis"]
    for i, (ax, d) in enumerate(zip(axes, ds)):
        g = t[np.isclose(t["D"], d)].sort_values("gamma")
        ax.errorbar(g["phi"], g["s_mean"], xerr=g["phi_sem"], yerr=g["s_sem"], fmt="none", ecolor="0.6", lw=0.8)
        ax.scatter(g["phi"], g["s_mean"], c=g["gamma"], cmap=cmap, norm=norm, s=22, zorder=3, label="granjam")
        if reference is not None:
            r = reference[np.isclose(reference["D"], d)]
            ax.scatter(r["phi"], r["s"], facecolors="none", edgecolors=cmap(norm(r["gamma"].to_numpy())), marker="s",
                       s=45, linewidths=1.4, zorder=4, label="paper (Table 1)")  # fmt: skip
        ax.set_yscale("log")
        ax.set_xlabel(PHI_LABEL)
        panel_label(ax, f"({'abcdefgh'[i]}) D = {d:g} d")
    axes[0].set_ylabel(S_LABEL)
    handles, labels = axes[0].get_legend_handles_labels()
    fig = axes[0].figure
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncol=2)
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    bar = fig.colorbar(mappable, ax=list(axes), label=r"$\Gamma$ (dimensionless)", pad=0.01)
    # matplotlib rasterizes a colour bar's gradient; drawn as its cells (edges in their own
    # colour, no seams), a PDF or SVG of the figure is vector throughout.
    bar.solids.set_rasterized(False)
    bar.solids.set_edgecolor("face")
    bar.ax.yaxis.set_major_locator(FixedLocator([0.2, 0.3, 0.5, 0.7, 1.0, 1.5]))
    bar.ax.yaxis.set_major_formatter(ScalarFormatter())
    bar.ax.yaxis.set_minor_formatter(NullFormatter())
    return axes


def plot_phi_vs_tap(series, equilibration_taps: int, gammas=None, columns: int = 5, drift=None):
    """φ against tap number, one small panel per Γ, every chain (to judge equilibration):
    each tap's φ (thin), its running mean over a tenth of the chain (thick), the end of
    equilibration (dashed) and, with ``drift`` (:func:`granjam.report.equilibration_drift`), the drift
    of production in its errors. Returns the array of Axes."""
    import matplotlib.pyplot as plt

    gammas = sorted(series["gamma"].unique()) if gammas is None else list(gammas)
    n = len(gammas)
    cols = min(columns, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.5 * cols, 1.9 * rows + 0.6), layout="constrained",
                             squeeze=False, sharex=True)  # fmt: skip
    drifts = {} if drift is None else {float(r.gamma): r for r in drift.itertuples()}
    # A chain keeps its colour in every panel (by its replica number), and the legend names it.
    chains = sorted(series["replica"].unique())
    chain_colors = {r: f"C{i % 10}" for i, r in enumerate(chains)}
    for ax, gamma in zip(axes.ravel(), gammas):
        g = series[np.isclose(series["gamma"], gamma)]
        for replica, chain in g.sort_values("tap").groupby("replica"):
            color = chain_colors[replica]
            ax.plot(chain["tap"], chain["phi"], lw=0.4, alpha=0.5, color=color)
            window = max(1, len(chain) // 10)
            ax.plot(chain["tap"], chain["phi"].rolling(window, center=True, min_periods=1).mean(), lw=1.3, color=color)
        ax.axvline(equilibration_taps, color="k", ls="--", lw=0.8)
        title = f"Γ = {gamma:g}"
        d = drifts.get(float(gamma))
        if d is not None and np.isfinite(d.z):
            title += f"  drift {d.z:+.1f}σ"
        ax.set_title(title, fontsize=8, loc="left", color="tab:red" if d is not None and abs(d.z) > 2 else "k")
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    for ax in axes.ravel()[max(0, n - cols) : n]:
        ax.xaxis.set_tick_params(labelbottom=True)  # the lowest panel of each column shows its taps
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$\phi$ (dimensionless)", fontsize=8)
    for ax in axes.ravel()[max(0, n - cols) : n]:
        ax.set_xlabel("tap number (taps)", fontsize=8)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=chain_colors[r], lw=1.3, label=f"chain {i + 1}") for i, r in enumerate(chains)]
    handles += [
        Line2D([], [], color="0.4", lw=0.4, label="each tap"),
        Line2D([], [], color="0.4", lw=1.3, label="running mean (a tenth of the chain)"),
        Line2D([], [], color="k", ls="--", lw=0.8, label=f"end of equilibration ({equilibration_taps} taps)"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 6), fontsize=7,
               title=f"φ of every chain; {NO_PAPER_VALUES}", title_fontsize=7)  # fmt: skip
    return axes
