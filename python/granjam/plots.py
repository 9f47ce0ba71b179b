"""Figures (matplotlib). Each function draws on an Axes it is given, or a new one, and
returns the Axes."""

from __future__ import annotations

import numpy as np

from .packing import Packing

__all__ = [
    "plot_arch_size_distribution",
    "plot_arch_trends",
    "plot_avalanche_and_p_arch",
    "plot_avalanche_distribution",
    "plot_mean_avalanche",
    "plot_packing",
    "plot_phi_vs_gamma",
    "plot_span_distributions",
]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 8))
    return ax


def plot_packing(
    packing: Packing,
    ax=None,
    color: str = "0.75",
    window=None,
    arches: bool = True,
    highlight=None,
    legend: bool = False,
):
    """Draw a packing to scale: the disks, the base and the walls.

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
        Add a legend naming each mark drawn.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    ax = _axes(ax)
    pos = packing.positions
    disks = [Circle((x, y), 0.5) for x, y in pos]
    ax.add_collection(PatchCollection(disks, facecolor=color, edgecolor="0.3", linewidth=0.3))
    if highlight is not None and len(highlight):
        ax.add_collection(
            PatchCollection(
                [Circle(tuple(pos[i]), 0.5) for i in highlight], facecolor="tab:orange", edgecolor="0.3", linewidth=0.3
            )
        )
    if arches and len(pos):
        from matplotlib.collections import LineCollection

        from .arch_analysis import arches as find_arches

        segments = [pos[m] for m in find_arches(packing)["members"]]
        ax.add_collection(LineCollection(segments, colors="red", linewidths=1.2))
    top = float(pos[:, 1].max()) + 1.0 if len(pos) else 1.0
    ax.plot([0, 0, packing.width, packing.width], [top, 0, 0, top], color="k", linewidth=1.0)
    if window is not None:
        x0, x1, y0, y1 = window
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="tab:blue", linestyle="--"))
    ax.set_xlim(-0.5, packing.width + 0.5)
    ax.set_ylim(-0.5, top + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    if legend:
        from matplotlib.lines import Line2D

        marks = [Line2D([], [], marker="o", ls="", color=color, mec="0.3", label="disks (diameter d)")]
        if arches:
            marks.append(Line2D([], [], color="red", lw=1.2, label="arches (mutually stable disks)"))
        if highlight is not None and len(highlight):
            marks.append(Line2D([], [], marker="o", ls="", color="tab:orange", label="highlighted disks"))
        if window is not None:
            marks.append(Line2D([], [], color="tab:blue", ls="--", label="bulk window of φ"))
        marks.append(Line2D([], [], color="k", lw=1, label="base and walls"))
        ax.legend(handles=marks, loc="upper center", bbox_to_anchor=(0.5, -0.08), fontsize=7, ncol=2)
    return ax


def plot_phi_vs_gamma(table, ax=None, reference=None):
    """φ against Γ (the paper's Fig. 2) from a table with columns ``gamma``, ``phi`` and
    optionally ``phi_sem``; ``reference`` (columns ``gamma``, ``phi``) is drawn for
    comparison (e.g. the paper's Table 1)."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 3.5))
    t = table.sort_values("gamma")
    ax.errorbar(t["gamma"], t["phi"], yerr=t.get("phi_sem"), marker="o", label="granjam")
    if reference is not None:
        r = reference.sort_values("gamma")
        ax.plot(r["gamma"], r["phi"], "s", mfc="none", color="k", label="paper, Table 1")
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"$\phi$")
    ax.legend()
    return ax


def plot_arch_trends(table, ax=None):
    """Arches per particle and mean arch size against Γ (the paper's Fig. 3) from a table
    with columns ``gamma``, ``arches_per_particle``, ``mean_arch_size`` (and ``*_sem``)."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 3.5))
    t = table.sort_values("gamma")
    ax.errorbar(
        t["gamma"],
        t["arches_per_particle"],
        yerr=t.get("arches_per_particle_sem"),
        marker="o",
        color="tab:red",
        label="arches per particle",
    )
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel("arches per particle", color="tab:red")
    ax2 = ax.twinx()
    ax2.errorbar(
        t["gamma"], t["mean_arch_size"], yerr=t.get("mean_arch_size_sem"), marker="s", color="k", label="mean arch size"
    )
    ax2.set_ylabel("mean arch size (disks)")
    handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax2.legend(handles, [h.get_label() for h in handles], fontsize=8)
    return ax


def _new(ax, size=(5, 3.5)):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=size)
    return ax


def plot_avalanche_distribution(table, aperture=2.25, axes=None, max_s=100):
    """p(s) for each Γ at one opening, log-lin and log-log (the paper's Fig. 4), from a
    :func:`granjam.jamming` table (several Γ concatenated)."""
    import numpy as np

    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    sub = table[np.isclose(table["D"], aperture)]
    for gamma, g in sub.groupby("gamma"):
        counts = g["s"].value_counts().sort_index()
        p = counts / counts.sum()
        p = p[p.index <= max_s]
        for ax in axes:
            ax.plot(p.index, p.values, "o-", ms=3, label=f"Γ = {gamma:g}")
    axes[0].set_yscale("log")
    axes[1].set_xscale("log")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("s")
        ax.set_ylabel("p(s)")
    if axes[0].lines:
        axes[0].legend(fontsize=7)
    axes[0].set_title(f"D = {aperture}")
    return axes


def plot_mean_avalanche(summary, ax=None, reference=None):
    """⟨s⟩ against Γ for each D (the paper's Fig. 5), from :func:`granjam.mean_avalanche`;
    ``reference`` (columns ``gamma``, ``D``, ``s``, e.g. the paper's Table 1) is drawn as
    crosses in the colour of the same D."""
    ax = _new(ax)
    for d, g in summary.groupby("D"):
        g = g.sort_values("gamma")
        line = ax.errorbar(g["gamma"], g["s_mean"], yerr=g["s_sem"], marker="o", label=f"D = {d:g}")
        if reference is not None:
            r = reference[np.isclose(reference["D"], d)].sort_values("gamma")
            if len(r):
                ax.plot(r["gamma"], r["s"], "x", ms=7, color=line[0].get_color(), label=f"paper, D = {d:g}")
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"$\langle s \rangle$")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    return ax


def plot_avalanche_and_p_arch(summary, p_arch_table, axes=None):
    """⟨s⟩ and P_arch(D) against Γ, one panel per D (the paper's Fig. 6). ``p_arch_table``
    has columns ``gamma``, ``D``, ``p_arch``."""
    ds = sorted(summary["D"].unique())
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, len(ds), figsize=(4.4 * len(ds), 3.4), squeeze=False)
        axes = axes[0]
    for ax, d in zip(axes, ds):
        g = summary[summary["D"] == d].sort_values("gamma")
        ax.errorbar(g["gamma"], g["s_mean"], yerr=g["s_sem"], marker="o", color="k", label=r"$\langle s \rangle$")
        ax.set_title(f"D = {d:g}")
        ax.set_xlabel(r"$\Gamma$")
        ax.set_ylabel(r"$\langle s \rangle$")
        ax2 = ax.twinx()
        pa = p_arch_table[p_arch_table["D"] == d].sort_values("gamma")
        ax2.plot(pa["gamma"], pa["p_arch"], "s--", color="tab:red", label=r"$P_\mathrm{arch}(D)$")
        ax2.set_ylabel(r"$P_\mathrm{arch}(D)$", color="tab:red")
        handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
        ax2.legend(handles, [h.get_label() for h in handles], fontsize=7)
    axes[0].figure.tight_layout()
    return axes


def plot_arch_size_distribution(bulk_nk, blocking_tables, ax=None):
    """n(k) of blocking arches for several D against k − D, with bulk arches (the paper's
    Fig. 7). ``bulk_nk`` has columns ``k``, ``n_k``; ``blocking_tables`` maps D to a
    table of jammed discharges with column ``k``."""
    from .arch_analysis import size_distribution

    ax = _new(ax)
    ax.plot(bulk_nk["k"], bulk_nk["n_k"], "ko-", label="bulk (shift 0)")
    for d, t in sorted(blocking_tables.items()):
        nk = size_distribution(t["k"])
        ax.plot(nk["k"] - d, nk["n_k"], "o-", ms=3, label=f"blocking, D = {d:g}")
    ax.set_yscale("log")
    ax.set_xlabel("k − D (bulk: k)")
    ax.set_ylabel("n(k)")
    ax.legend(fontsize=7)
    return ax


def plot_span_distributions(bulk_arches, blocking, ks=(2, 3, 4, 5), axes=None, bin_width=0.1):
    """n_k(x) of blocking arches (red dashed) against bulk arches (black), one panel per k
    (the paper's Fig. 8). Both tables have columns ``k`` and ``span``."""
    from .arch_analysis import span_density

    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, len(ks), figsize=(3 * len(ks), 3), squeeze=False)
        axes = axes[0]
    b = span_density(bulk_arches, bin_width)
    j = span_density(blocking.dropna(subset=["span"]), bin_width)
    for ax, k in zip(axes, ks):
        bk, jk = b[b["k"] == k], j[j["k"] == k]
        ax.plot(bk["x"], bk["density"], "k-", label="bulk")
        ax.plot(jk["x"], jk["density"], "r--", label="blocking")
        ax.set_title(f"k = {k}")
        ax.set_xlabel("span x")
    axes[0].set_ylabel(r"$n_k(x)$")
    axes[0].legend(fontsize=7)
    axes[0].figure.tight_layout(rect=(0, 0, 1, 0.92))
    return axes
