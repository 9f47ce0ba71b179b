"""Figures (matplotlib). Each function draws on an Axes it is given, or a new one, and
returns the Axes."""

from __future__ import annotations

import numpy as np

from .packing import Packing

__all__ = ["plot_packing"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 8))
    return ax


def plot_packing(packing: Packing, ax=None, color: str = "0.75", window=None):
    """Draw a packing to scale: the disks, the base and the walls.

    Parameters
    ----------
    packing : Packing
    ax : matplotlib.axes.Axes, optional
    color : str
        Face colour of the disks.
    window : (x0, x1, y0, y1), optional
        A rectangle to outline (e.g. the bulk window of the packing fraction).
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    ax = _axes(ax)
    pos = packing.positions
    disks = [Circle((x, y), 0.5) for x, y in pos]
    ax.add_collection(PatchCollection(disks, facecolor=color, edgecolor="0.3", linewidth=0.3))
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
