"""What study a report reads: its scene (walls, obstacles, polygons, openings), its disks' sizes and
its protocol, in words; and whether it is the paper's setting, the only one Table 1 has
values for.

The paper (Uñac, Vidales & Pugnaloni) measured one setting: a flat-bottomed box 24.78
diameters wide, no walls but the box's, no obstacles, 1500 equal disks, and one opening
at a time in the middle of the base. A study in any other scene, with other sizes or
another number of disks, is a study the paper has no values for: its report describes
it and gives its own tables, and judges no cell of Table 1.
"""

from __future__ import annotations

import math

import numpy as np

from .. import paper
from ..scene import Opening
from ..sizes import Bidisperse

__all__ = ["describe_openings", "describe_scene", "describe_sizes", "not_paper_setting", "study_lines"]


def _angle(wall) -> float:
    """A wall's angle from the horizontal, in degrees (0 to 90)."""
    (ax, ay), (bx, by) = wall.a, wall.b
    return math.degrees(math.atan2(abs(by - ay), abs(bx - ax)))


def _hopper_wall(wall, width: float) -> bool:
    """Whether a wall runs from the base to a side of the box, as a hopper's walls do."""
    ends = (wall.a, wall.b)
    on_base = any(math.isclose(y, 0.0, abs_tol=1e-9) for _, y in ends)
    on_side = any(math.isclose(x, 0.0, abs_tol=1e-9) or math.isclose(x, width, abs_tol=1e-9) for x, _ in ends)
    return on_base and on_side


def _point(p) -> str:
    return f"({p[0]:.4g}, {p[1]:.4g})"


def describe_scene(scene) -> list[str]:
    """The scene in words, one item per body: the box, each wall (its ends and angle from
    the horizontal), each obstacle (centre and radius), each polygon (its vertices, or
    their span when it has many, and its area). The openings are the study's
    (:func:`describe_openings`): a study's scene keeps its base closed."""
    out = [f"a box {scene.width:g} d wide with a flat base" + (" (the paper's width)" if _paper_width(scene) else "")]
    if not scene.walls and not scene.obstacles and not scene.polygons:
        out[0] += ", no walls but its two sides, no obstacles"
    elif scene.walls and all(_hopper_wall(w, scene.width) for w in scene.walls):
        angles = " and ".join(f"{_angle(w):.4g}°" for w in scene.walls)
        out[0] = (
            f"a hopper: {out[0]}, {len(scene.walls)} inclined wall(s) from the base up to the box's sides ({angles})"
        )
    for i, w in enumerate(scene.walls):
        out.append(f"wall {i}: from {_point(w.a)} to {_point(w.b)}, {_angle(w):.4g}° from the horizontal")
    for i, o in enumerate(scene.obstacles):
        out.append(
            f"obstacle {i}: a fixed disk of radius {o.radius:g} d centred at ({o.x:g}, {o.y:g}) "
            f"(its lowest point {o.y - o.radius:.4g} d above the base)"
        )
    for i, p in enumerate(scene.polygons):
        xs, ys = [x for x, _ in p.vertices], [y for _, y in p.vertices]
        where = (
            "vertices " + ", ".join(_point(v) for v in p.vertices)
            if len(p.vertices) <= _LISTED_VERTICES
            else f"x from {min(xs):.4g} to {max(xs):.4g}, y from {min(ys):.4g} to {max(ys):.4g}"
        )
        out.append(
            f"polygon {i}: a fixed polygonal obstacle of {len(p.vertices)} vertices ({where}), area {p.area:.4g} d² "
            f"(its lowest point {min(ys):.4g} d above the base)"
        )
    return out


_LISTED_VERTICES = 8
"""The most vertices a polygon's description lists one by one (beyond, their span)."""


def describe_openings(spec) -> str:
    """The study's openings (each item discharged alone), in words: width and centre,
    "in the middle" where it is; a group of openings opened at once joined by "+"."""
    middle = spec.scene.width / 2

    def one(o: Opening) -> str:
        where = "in the middle" if math.isclose(o.center, middle, abs_tol=1e-9) else f"centred at x = {o.center:g}"
        return f"D = {o.width:g} {where}"

    items = [one(o) if isinstance(o, Opening) else " + ".join(one(x) for x in o) + " at once" for o in spec.openings]
    return "; ".join(items)


def describe_sizes(sizes, n: int) -> str:
    """The disks' sizes in words: equal disks, a bidisperse mixture, or explicit diameters."""
    if sizes is None:
        return f"{n} equal disks of diameter d = 1"
    if isinstance(sizes, Bidisperse):
        large = sizes.large(n)
        return (
            f"a bidisperse mixture of {n} disks: {n - large} small (diameter 1) and {large} large (diameter "
            f"{sizes.ratio:g}), size ratio {sizes.ratio:g}, large number fraction {sizes.fraction:g}"
        )
    d = np.asarray(sizes, dtype=float)
    distinct = np.unique(d)
    if len(distinct) == 1:
        return f"{n} equal disks of diameter {distinct[0]:g}"
    return f"{n} disks of {len(distinct)} diameters from {d.min():g} to {d.max():g} (mean {d.mean():.4g})"


def _paper_width(scene) -> bool:
    return math.isclose(scene.width, paper.WIDTH, rel_tol=0, abs_tol=1e-9)


def _equal_unit_disks(sizes) -> bool:
    return sizes is None or (not isinstance(sizes, Bidisperse) and all(d == 1.0 for d in sizes))


def not_paper_setting(spec) -> list[str]:
    """How ``spec`` (a :class:`granjam.StudySpec`) leaves the paper's setting, one phrase
    per difference; empty when it is the paper's setting (its box 24.78 d wide, no walls,
    obstacles or polygons, 1500 equal disks of diameter 1, every opening alone in the middle of the
    base), the only study Table 1 has values for. The taps, the Γ list, the widths D and
    the model do not leave the setting: a shorter protocol is a reduced run of it, and
    the Γ and D the paper lacks are cells "not in the study"."""
    scene, p = spec.scene, spec.protocol
    out = []
    if not _paper_width(scene):
        out.append(f"a box {scene.width:g} d wide (the paper's: {paper.WIDTH:g})")
    if scene.walls:
        hopper = "a hopper's " if all(_hopper_wall(w, scene.width) for w in scene.walls) else ""
        out.append(f"{hopper}{len(scene.walls)} inclined wall{'s' if len(scene.walls) > 1 else ''} (the paper: none)")
    if scene.obstacles:
        out.append(f"{len(scene.obstacles)} obstacle{'s' if len(scene.obstacles) > 1 else ''} (the paper: none)")
    if scene.polygons:
        k = len(scene.polygons)
        out.append(f"{k} polygonal obstacle{'s' if k > 1 else ''} (the paper: none)")
    if not _equal_unit_disks(p.sizes):
        out.append(f"{describe_sizes(p.sizes, p.n)} (the paper: equal disks)")
    if p.n != paper.PROTOCOL.n:
        out.append(f"N = {p.n} disks (the paper's: {paper.PROTOCOL.n})")
    middle = scene.width / 2
    groups = [o for o in spec.openings if not isinstance(o, Opening)]
    moved = [o for o in spec.openings if isinstance(o, Opening) and not math.isclose(o.center, middle, abs_tol=1e-9)]
    if groups:
        out.append(f"{len(groups)} item(s) of several openings at once (the paper: one opening)")
    if moved:
        out.append(
            f"opening(s) off the middle of the base ({', '.join(f'D = {o.width:g} at x = {o.center:g}' for o in moved)}; "
            "the paper's is in the middle)"
        )
    return out


def study_lines(spec) -> list[tuple[str, str]]:
    """The report's description of the study it reads: (label, value) pairs for the
    scene, the openings, the sizes, the protocol and the Γ list."""
    p = spec.protocol
    return [
        ("scene", "; ".join(describe_scene(spec.scene))),
        ("openings", describe_openings(spec)),
        ("sizes", describe_sizes(p.sizes, p.n)),
        (
            "protocol",
            f"{p.replicas} chain(s) per Γ of {p.equilibration_taps} equilibration + {p.production_taps} production "
            f"taps, a packing saved every {p.save_every} ({p.packings} per Γ), each saved packing discharged once "
            f"through each opening; seed {p.seed}",
        ),
        ("Γ", ", ".join(f"{g:g}" for g in spec.gammas)),
    ]
