"""Figures (matplotlib). Each function draws on an Axes it is given, or a new one, and
returns the Axes."""

from __future__ import annotations

import numpy as np

from .packing import Packing

__all__ = ["plot_arch_trends", "plot_packing", "plot_phi_vs_gamma"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 8))
    return ax


def plot_packing(packing: Packing, ax=None, color: str = "0.75", window=None, arches: bool = True, highlight=None):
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
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    ax = _axes(ax)
    pos = packing.positions
    disks = [Circle((x, y), 0.5) for x, y in pos]
    ax.add_collection(PatchCollection(disks, facecolor=color, edgecolor="0.3", linewidth=0.3))
    if highlight is not None and len(highlight):
        ax.add_collection(PatchCollection([Circle(tuple(pos[i]), 0.5) for i in highlight], facecolor="tab:orange", edgecolor="0.3", linewidth=0.3))
    if arches and len(pos):
        from matplotlib.collections import LineCollection

        from .arches import arches as find_arches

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
    ax.errorbar(t["gamma"], t["arches_per_particle"], yerr=t.get("arches_per_particle_sem"), marker="o", color="tab:red", label="arches per particle")
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel("arches per particle", color="tab:red")
    ax2 = ax.twinx()
    ax2.errorbar(t["gamma"], t["mean_arch_size"], yerr=t.get("mean_arch_size_sem"), marker="s", color="k", label="mean arch size")
    ax2.set_ylabel("mean arch size (disks)")
    return ax
