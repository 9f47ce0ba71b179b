"""The report's drawing of the study's scene: the box, its walls, obstacles and polygons to scale,
and every opening the study discharges through, so that a reader sees the study the
tables are of before reading them (:func:`draw_scene_figure`)."""

from __future__ import annotations

from pathlib import Path

from .. import plots
from ..scene import Opening
from . import figures
from .setting import describe_openings, describe_scene, not_paper_setting

__all__ = ["draw_scene_figure"]

NAME = "fig0_scene"
"""The file stem of the scene's drawing."""


def draw_scene_figure(spec, folder: Path, stamp: list[str], formats=("png",), style: str = "study"):
    """Draw the scene of ``spec`` (a :class:`granjam.StudySpec`) empty: the box's sides
    and base, its walls, obstacles and polygons (as every drawing of a packing draws them,
    :func:`granjam.plots.draw_walls`, :func:`granjam.plots.draw_obstacles`,
    :func:`granjam.plots.draw_polygons`) and each
    opening of the study in blue; write it into ``folder`` in ``formats`` with the
    provenance ``stamp`` in the figure ``style`` of every other figure
    (:func:`granjam.report.figures.write_figure`), and return it as a
    :class:`granjam.report.figures.Figure`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    style = figures.check_style(style)
    with matplotlib.rc_context(figures.PAPER_RC if style == "paper" else {}):
        return _draw(spec, Path(folder), stamp, formats, style, plt, Line2D)


def _draw(spec, folder: Path, stamp: list[str], formats, style: str, plt, Line2D):
    scene = spec.scene
    w = scene.width
    top = max(w * 0.6, plots.fixed_top(scene) + 1.0)
    fig, ax = plt.subplots(figsize=(6, max(2.5, min(8.0, 6 * top / w)) + 0.8), layout="constrained")
    marks = []
    for mark in (plots.draw_walls(ax, scene), plots.draw_obstacles(ax, scene), plots.draw_polygons(ax, scene)):
        if mark is not None:
            marks.append(mark)
    ax.plot([0, 0], [top, 0], color="k", lw=1.0)
    ax.plot([w, w], [0, top], color="k", lw=1.0)
    ax.plot([0, w], [0, 0], color="k", lw=1.0)
    marks.append(Line2D([], [], color="k", lw=1, label="base and sides of the box"))
    # Every opening the study discharges through (a group's together), drawn on the base.
    openings = [o for item in spec.openings for o in ((item,) if isinstance(item, Opening) else item)]
    for o in dict.fromkeys(openings):
        a, b = o.interval
        ax.plot([a, b], [0, 0], color="tab:blue", lw=3.0, solid_capstyle="butt")
    marks.append(Line2D([], [], color="tab:blue", lw=3, label="the study's openings (one at a time)"))
    ax.set_xlim(-0.5, w + 0.5)
    ax.set_ylim(-0.8, top + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    fig.legend(handles=marks, loc="outside lower center", fontsize=7, ncol=2)
    setting = not_paper_setting(spec)
    caption = (
        "Fig. 0. The study's scene, empty, to scale: "
        + "; ".join(describe_scene(scene))
        + f". Openings: {describe_openings(spec)}."
        + (" The paper's setting." if not setting else " Not the paper's setting: " + "; ".join(setting) + ".")
    )
    return figures.write_figure(fig, figures.Figure(NAME, caption), folder, stamp, formats, style)
