"""Seeing a discharge: snapshots of the flow and a GIF or MP4 of it (matplotlib.animation)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from ._checks import as_count, as_seed
from .model import Model, as_model
from .packing import Packing
from .records import checked_discharge_args

__all__ = ["DischargeFrames", "animate_discharge", "discharge_frames"]


@dataclass(eq=False)
class DischargeFrames:
    """Snapshots of one discharge (:func:`discharge_frames`).

    Attributes
    ----------
    positions : numpy.ndarray
        (F, N, 2) centres of every disk of the input packing at each snapshot; a disk
        that has left stays where it left.
    exited_count : numpy.ndarray
        (F,) how many disks had left at each snapshot: the first ``exited_count[f]`` of
        ``exited`` are gone in frame ``f``.
    exited : numpy.ndarray
        Input indices of the disks that left, in order.
    kept, blocking_arch : numpy.ndarray
        Input indices of the disks left, and the blocking arch as indices into ``kept``
        (empty if the flow did not jam).
    packing : Packing
        The input packing.
    aperture, center : float
        The opening.
    every : int
        Sweeps between snapshots.
    """

    positions: np.ndarray
    exited_count: np.ndarray
    exited: np.ndarray
    kept: np.ndarray
    blocking_arch: np.ndarray
    packing: Packing
    aperture: float
    center: float
    every: int

    def __len__(self) -> int:
        return len(self.positions)

    def present(self, frame: int) -> np.ndarray:
        """A boolean mask of the disks still in the box at ``frame``."""
        mask = np.ones(len(self.packing), dtype=bool)
        mask[self.exited[: self.exited_count[frame]]] = False
        return mask


def discharge_frames(
    packing: Packing,
    aperture: float,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    every: int = 20,
) -> DischargeFrames:
    """Discharge ``packing`` as :func:`granjam.discharge` does and keep a snapshot of the
    positions every ``every`` sweeps.

    The snapshots are recorded by the plain kernel with the sweeps move order, whatever
    ``model.kernel`` says: the fast kernel's lazy disks have no position between their
    wakes. (The plain kernel's discharge is statistically the fast one's; the final
    state is exactly ``granjam.discharge(packing, ..., model=model.replace(kernel="plain"))``.)
    """
    placed, _ = checked_discharge_args(packing, aperture, center, ())
    model = as_model(model).replace(kernel="plain")
    every = as_count(every, "every", minimum=1)
    pos, counts, exited, kept, blocking = _core.discharge_frames(
        packing.positions,
        packing.supports,
        packing.scene.with_opening(placed).to_dict(),
        model.to_dict(),
        as_seed(seed),
        every,
    )
    return DischargeFrames(pos, counts, exited, kept, blocking, packing, placed.width, placed.center, every)


def animate_discharge(
    frames: DischargeFrames,
    path: str | Path,
    *,
    fps: int = 15,
    dpi: int = 90,
    window: float | None = 7.0,
) -> Path:
    """Write ``frames`` as a GIF (``.gif``, Pillow) or an MP4 (``.mp4``, ffmpeg).

    The opening is drawn as a gap in the base, the bulk arches of the initial packing in
    red in the first frame, disks that move in grey and disks at rest in light grey, and
    the blocking arch filled in orange in the last frame. ``window`` is the height shown
    above the base (``None``: the whole packing).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import EllipseCollection
    from matplotlib.lines import Line2D

    from .arch_analysis import arches

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"the animation is written as .gif or .mp4, got {path.name!r}")
    width = frames.packing.width
    top = window if window is not None else float(frames.positions[0][:, 1].max()) + 1.0
    fig, ax = plt.subplots(figsize=(6, 6 * top / width if window is None else 6 * top / min(width, 2 * top)))
    lo, hi = frames.center - frames.aperture / 2, frames.center + frames.aperture / 2
    ax.plot([0, lo], [0, 0], "k-", lw=2)
    ax.plot([hi, width], [0, 0], "k-", lw=2)
    ax.plot([0, 0, width, width], [top, 0, 0, top], "k-", lw=1)
    ax.set_xlim(-0.5, width + 0.5)
    ax.set_ylim(-1.5, top)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    disks = EllipseCollection(
        np.ones(len(frames.packing)), np.ones(len(frames.packing)), np.zeros(len(frames.packing)),
        units="xy", offsets=frames.positions[0], offset_transform=ax.transData, edgecolors="0.3", linewidths=0.3,
    )  # fmt: skip
    ax.add_collection(disks)
    arch_lines = []
    for members in arches(frames.packing)["members"]:
        xy = frames.positions[0][np.asarray(members)]
        (line,) = ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red", lw=1)
        arch_lines.append(line)
    title = ax.set_title("")
    legend = [
        Line2D([], [], color="k", lw=2, label=f"base, opening D = {frames.aperture:g}"),
        Line2D([], [], color="tab:red", lw=1, label="bulk arches (start)"),
        Line2D([], [], marker="o", ls="", color="0.55", label="moving disks"),
        Line2D([], [], marker="o", ls="", color="0.85", mec="0.3", label="disks at rest"),
        Line2D([], [], marker="o", ls="", color="tab:orange", label="blocking arch (end)"),
    ]
    ax.legend(handles=legend, loc="upper right", fontsize=6, framealpha=0.9)
    blocking = frames.kept[frames.blocking_arch] if len(frames.blocking_arch) else np.array([], dtype=np.int64)

    def draw(f: int):
        here = frames.present(f)
        xy = frames.positions[f]
        moved = np.zeros(len(here), dtype=bool)
        if f > 0:
            moved = np.any(xy != frames.positions[f - 1], axis=1)
        colours = np.where(moved[:, None], [[0.55, 0.55, 0.55, 1.0]], [[0.85, 0.85, 0.85, 1.0]])
        colours[~here] = [0, 0, 0, 0]
        if f == len(frames) - 1 and len(blocking):
            colours[blocking] = matplotlib.colors.to_rgba("tab:orange")
        disks.set_offsets(xy)
        disks.set_facecolors(colours)
        disks.set_edgecolors(np.where(here[:, None], [[0.3, 0.3, 0.3, 1.0]], [[0, 0, 0, 0]]))
        for line in arch_lines:
            line.set_visible(f == 0)
        gone = int(frames.exited_count[f])
        title.set_text(
            f"sweep {f * frames.every}: s = {gone} disks out"
            + ("  (jammed)" if f == len(frames) - 1 and len(blocking) else "")
        )
        return [disks, title, *arch_lines]

    fig.tight_layout()
    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    tmp = path.with_name(f".{path.stem}.tmp{suffix}")
    try:
        anim.save(tmp, writer=writer, dpi=dpi)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return path
