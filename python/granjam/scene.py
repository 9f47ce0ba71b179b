"""The scene: the container the disks live in, the fixed bodies in it (obstacles and
inclined walls) and the openings in its base.

A :class:`Scene` is the third value of a job, beside the :class:`granjam.Model` (the
rules) and the :class:`granjam.Protocol` (the taps and saves). The container is the
paper's box (a flat base at ``y = 0`` and two vertical walls at ``x = 0`` and
``x = width``), with fixed circular :class:`Obstacle` and wall segments at any angle
(:class:`Wall`; :meth:`Scene.hopper` builds a hopper's two) in it and any number of
:class:`Opening` in the base; a discharge opens the one it is given, or all of them at
once. ``Scene()`` is the paper's box, 24.78 diameters wide, and a bare width is accepted
wherever a scene is (``granjam.deposit(pos, 24.78)`` is ``deposit(pos, Scene(24.78))``).

A scene is frozen, validated once when it is made, compared and hashed by value, and
crosses into the Rust core as one value (``rust/python/scene.rs``), which checks it
again: the core trusts no caller.
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Iterable, Mapping, Sized
from dataclasses import dataclass, field
from typing import Any

from . import _core
from ._checks import as_real, as_width
from ._value import FrozenValue

__all__ = ["MAX_POLYGON_VERTICES", "Obstacle", "Opening", "Polygon", "Scene", "Wall", "as_scene", "scene_or_width"]


@dataclass(frozen=True)
class Opening:
    """An opening of width ``width`` in the base, centred at ``center``.

    Disks whose centres reach the base inside ``[center - width/2, center + width/2]``
    fall through it (``docs/reference/model.md``, "Discharge").

    Parameters
    ----------
    width : float
        The opening's width D, in diameters (> 0).
    center : float, optional
        Its centre on the base; ``None`` (the default) places it in the middle of the
        base of whatever scene it is put in (:meth:`placed`).
    """

    width: float
    center: float | None = None

    def __post_init__(self) -> None:
        d = as_real(self.width, "opening width (aperture)")
        if d <= 0:
            raise ValueError(f"an opening's width (aperture) must be > 0, got {d}")
        object.__setattr__(self, "width", d)
        if self.center is not None:
            object.__setattr__(self, "center", as_real(self.center, "opening center"))

    def placed(self, scene_width: float) -> Opening:
        """This opening with its centre set (the middle of a base ``scene_width`` wide
        when it has none) and checked to lie on that base."""
        c = scene_width / 2 if self.center is None else self.center
        if not 0.0 <= c <= scene_width:
            raise ValueError(f"the opening's center must lie on the base [0, {scene_width}], got {c}")
        return Opening(self.width, c)

    @property
    def interval(self) -> tuple[float, float]:
        """The centres that fall through: ``(center - width/2, center + width/2)``."""
        if self.center is None:
            raise ValueError("this opening has no centre yet; place it in a scene (Opening.placed)")
        return (self.center - 0.5 * self.width, self.center + 0.5 * self.width)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain values."""
        return {"width": self.width, "center": self.center}


def _as_opening(value: object) -> Opening:
    if isinstance(value, Opening):
        return value
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return Opening(float(value))
    if isinstance(value, Mapping):
        unknown = set(value) - {"width", "center"}
        if unknown:
            raise ValueError(
                f"unknown opening field(s) {sorted(map(str, unknown))}; the fields are ['width', 'center']"
            )
        return Opening(**value)
    raise TypeError(f"an opening must be a granjam.Opening, a width or a mapping, got {type(value).__name__}")


@dataclass(frozen=True, init=False)
class Obstacle(FrozenValue):
    """A fixed circular obstacle: an immobile disk of radius ``radius`` centred at
    ``(x, y)``, which the disks touch at centre distance ``0.5 + radius``, rest and roll
    on like a disk that never moves (``docs/reference/model.md``, "Obstacles").

    Parameters
    ----------
    x, y : float
        Its centre, in diameters.
    radius : float
        Its radius, in diameters of the mobile disks (> 0, at most 64).
    diameter : float
        Its diameter instead, in diameters of the mobile disks (keyword only): give
        exactly one of ``radius`` and ``diameter`` (both, or neither, is a TypeError). The
        obstacle keeps its radius: its dict, JSON and TOML forms are ``x``, ``y`` and
        ``radius`` whichever was given.

    Notes
    -----
    The scene it is put in checks where it stands (inside the box, it may touch a wall
    or the base, its centre at ``y >= 0.5``, not overlapping another obstacle).

    Examples
    --------
    >>> import granjam
    >>> granjam.Obstacle(12.39, 4.0, 1.0).center
    (12.39, 4.0)
    >>> granjam.Obstacle(12.39, 4.0, diameter=2.0) == granjam.Obstacle(12.39, 4.0, radius=1.0)
    True
    """

    x: float
    y: float
    radius: float

    WHAT = "obstacle"

    def __init__(self, x: float, y: float, radius: float | None = None, *, diameter: float | None = None) -> None:
        # The paper's disks are sized by their diameter (the length unit) and an
        # obstacle is often said the same way: one of the two, the radius kept.
        if (radius is None) == (diameter is None):
            said = "both" if radius is not None else "neither"
            raise TypeError(f"an obstacle takes exactly one of radius and diameter, got {said}")
        if diameter is not None:
            d = as_real(diameter, "obstacle diameter")
            if d <= 0:
                raise ValueError(f"an obstacle's diameter must be > 0, got {d}")
            radius = d / 2
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "radius", radius)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", as_real(self.x, "obstacle x"))
        object.__setattr__(self, "y", as_real(self.y, "obstacle y"))
        r = as_real(self.radius, "obstacle radius")
        if r <= 0:
            raise ValueError(f"an obstacle's radius must be > 0, got {r}")
        object.__setattr__(self, "radius", r)

    @property
    def center(self) -> tuple[float, float]:
        """Its centre ``(x, y)``."""
        return (self.x, self.y)

    @property
    def diameter(self) -> float:
        """Its diameter, ``2 * radius``."""
        return 2 * self.radius


def _as_obstacle(value: object) -> Obstacle:
    if isinstance(value, Obstacle):
        return value
    if isinstance(value, Mapping):
        return Obstacle.from_dict(value)
    if isinstance(value, (tuple, list)) and len(value) == 3:
        return Obstacle(*value)
    raise TypeError(
        f"an obstacle must be a granjam.Obstacle, an (x, y, radius) triple or a mapping, got {type(value).__name__}"
    )


def _as_point(value: object, what: str) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise TypeError(f"{what} must be a point (x, y), got {type(value).__name__}")
    xy = tuple(value)
    if len(xy) != 2:
        raise ValueError(f"{what} must be a point (x, y), got {len(xy)} coordinates")
    return (as_real(xy[0], f"{what} x"), as_real(xy[1], f"{what} y"))


@dataclass(frozen=True)
class Wall(FrozenValue):
    """A fixed wall segment from ``a`` to ``b`` at any angle (not horizontal), which the
    disks touch at centre distance 1/2: they land on it, slide down its face and roll
    over its ends (``docs/reference/model.md``, "Inclined walls").

    Parameters
    ----------
    a, b : (float, float)
        Its two ends, in diameters.

    Notes
    -----
    The scene it is put in checks it (inside the box, its ends on the base or at
    ``y >= 0.5`` or on a wall of the box, crossing no other wall; walls may meet at
    their ends).

    Examples
    --------
    >>> import granjam
    >>> granjam.Wall((0.0, 5.0), (5.0, 0.0)).b
    (5.0, 0.0)
    """

    a: tuple[float, float]
    b: tuple[float, float]

    WHAT = "wall"

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _as_point(self.a, "wall end a"))
        object.__setattr__(self, "b", _as_point(self.b, "wall end b"))

    def to_dict(self) -> dict[str, Any]:
        """The ends as ``{"a": [x, y], "b": [x, y]}``."""
        return {"a": list(self.a), "b": list(self.b)}


def _as_wall(value: object) -> Wall:
    if isinstance(value, Wall):
        return value
    if isinstance(value, Mapping):
        return Wall.from_dict(value)
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return Wall(*value)
    raise TypeError(f"a wall must be a granjam.Wall, an (a, b) pair of points or a mapping, got {type(value).__name__}")


MAX_POLYGON_VERTICES: int = _core.MAX_POLYGON_VERTICES
"""The most vertices a :class:`Polygon` may have (every move scans its faces and vertices,
as a wall's)."""


@dataclass(frozen=True)
class Polygon(FrozenValue):
    """A fixed polygonal obstacle or insert: a simple polygon, convex or not, its vertices
    in either orientation. Disks land on its faces, slide down the inclined ones, rest on
    the horizontal ones (as on the base: a flat plate, the top of an insert) and roll over
    its vertices (``docs/reference/model.md``, "Polygonal obstacles").

    Parameters
    ----------
    vertices : iterable of (float, float)
        Its vertices in order, in diameters (3 to ``granjam.MAX_POLYGON_VERTICES``); the
        last joins the first.

    Notes
    -----
    A polygon goes wherever an obstacle goes: ``Scene(obstacles=[...])`` takes it beside
    circular obstacles and keeps it in :attr:`Scene.polygons` (the circles keep their
    support codes, ``obstacle_code(k)`` by their order among circles). To the kernels it
    is a closed chain of wall segments after the scene's walls: face ``j`` of polygon
    ``m`` is the support code :meth:`Scene.face_code` ``(m, j)``. The scene checks it:
    simple (no two faces cross or touch but at a shared vertex), with an area, inside the
    box (it may touch the base and the box's walls), its vertices on the base, on a wall
    of the box or at ``y >= 0.5``, crossing no wall, obstacle or other polygon and
    enclosing none, leaving a gap of at least one diameter to a wall of the box, and not
    lying over an opening.

    Examples
    --------
    >>> import granjam
    >>> plate = granjam.Polygon([(10.0, 3.0), (14.0, 3.0), (14.0, 3.5), (10.0, 3.5)])
    >>> len(plate.vertices)
    4
    >>> granjam.Scene(24.78, obstacles=[plate]).polygons == (plate,)
    True
    """

    vertices: tuple[tuple[float, float], ...]

    WHAT = "polygon"

    def __post_init__(self) -> None:
        if isinstance(self.vertices, (str, bytes)) or not isinstance(self.vertices, Iterable):
            raise TypeError(
                f"a polygon's vertices must be an iterable of points (x, y), got {type(self.vertices).__name__}"
            )
        limit = MAX_POLYGON_VERTICES
        taken = tuple(itertools.islice(self.vertices, limit + 1))
        if len(taken) > limit:
            raise ValueError(f"a polygon has at most {limit} vertices, got more")
        if len(taken) < 3:
            raise ValueError(f"a polygon has at least 3 vertices, got {len(taken)}")
        object.__setattr__(self, "vertices", tuple(_as_point(v, f"polygon vertex {i}") for i, v in enumerate(taken)))

    def to_dict(self) -> dict[str, Any]:
        """The vertices as ``{"vertices": [[x, y], ...]}``."""
        return {"vertices": [list(v) for v in self.vertices]}

    @property
    def faces(self) -> tuple[Wall, ...]:
        """Its faces as wall segments, face ``j`` from vertex ``j`` to vertex ``j + 1``
        (the last back to the first): what the kernels touch."""
        n = len(self.vertices)
        return tuple(Wall(self.vertices[j], self.vertices[(j + 1) % n]) for j in range(n))

    @property
    def area(self) -> float:
        """Its area (the shoelace formula)."""
        v = self.vertices
        n = len(v)
        return abs(sum(v[j][0] * v[(j + 1) % n][1] - v[(j + 1) % n][0] * v[j][1] for j in range(n))) / 2


def _as_polygon(value: object) -> Polygon:
    if isinstance(value, Polygon):
        return value
    if isinstance(value, Mapping):
        return Polygon.from_dict(value)
    raise TypeError(f"a polygon must be a granjam.Polygon or a mapping with vertices, got {type(value).__name__}")


def _is_polygon(value: object) -> bool:
    return isinstance(value, Polygon) or (isinstance(value, Mapping) and "vertices" in value)


_BODY_LIMITS = {"walls": _core.MAX_WALLS, "obstacles": _core.MAX_OBSTACLES, "polygons": _core.MAX_OBSTACLES}
"""The most walls and obstacles a scene holds (the core's ``MAX_WALLS``, ``MAX_OBSTACLES``:
every move scans them one by one; docs/reference/limits.md, "Fixed bodies")."""


def _bounded(items: Iterable[Any], what: str) -> tuple[Any, ...]:
    """At most the core's limit of ``what`` (walls or obstacles) taken from ``items``,
    or a ValueError naming the count and the limit: counted before any is converted, so
    that a million walls are refused at once, not after a million conversions."""
    limit = _BODY_LIMITS[what]
    taken = tuple(itertools.islice(items, limit + 1))
    if len(taken) > limit:
        count = len(items) if isinstance(items, Sized) else f"more than {limit}"
        raise ValueError(
            f"a scene holds at most {limit} {what}, got {count}: every move scans them one by one and the scene's "
            'check compares every pair (docs/reference/limits.md, "Fixed bodies")'
        )
    return taken


@dataclass(frozen=True)
class Scene(FrozenValue):
    """The container, the fixed obstacles in it and the openings in its base (today:
    the paper's box).

    Parameters
    ----------
    width : float
        Width of the box in diameters, in [1, 8192] (the paper's: 24.78). The walls
        stand at ``x = 0`` and ``x = width``, the flat base at ``y = 0``.
    openings : iterable of Opening (or widths)
        Openings in the base, left to right, not overlapping; an opening without a
        centre goes in the middle of the base. A bare number is an opening of that
        width in the middle. A deposit or a tap keeps the base closed; a discharge
        opens the opening(s) it is given, or else every opening of the scene at once.
    obstacles : iterable of Obstacle (or (x, y, radius) triples) or Polygon
        Fixed circular obstacles in the box, in the order their support codes number
        them (obstacle ``k`` is the support code ``-5 - k``); a :class:`Polygon` among
        them is kept in ``polygons`` (after those given there), so the circles keep their
        codes by their order among circles. Without any (the default)
        the scene is the paper's box and its dict, TOML and key are those of a scene
        made before obstacles existed.
    walls : iterable of Wall (or (a, b) pairs of points)
        Fixed wall segments at any angle (a hopper's inclined walls:
        :meth:`hopper`), in the order their support codes number them (wall ``k`` is
        the support code ``granjam.wall_code(k) = -2**33 - k``). Without any the dict,
        TOML and key are those of a scene made before walls existed. At most 4096
        walls and 4096 obstacles (every move scans them one by one:
        docs/reference/limits.md, "Fixed bodies").
    polygons : iterable of Polygon (or mappings with ``vertices``)
        Fixed polygonal obstacles and inserts. To the kernels each is a closed chain of
        wall segments after the walls (:attr:`segments`; face ``j`` of polygon ``m`` is
        the support code :meth:`face_code` ``(m, j)``); their faces count among the 4096
        walls. Without any the dict, TOML and key are those of a scene made before
        polygons existed.

    Examples
    --------
    >>> import granjam
    >>> granjam.Scene().width
    24.78
    >>> granjam.Scene(10.0, openings=[2.5]).openings
    (Opening(width=2.5, center=5.0),)
    >>> granjam.Scene(10.0, obstacles=[(5.0, 3.0, 1.0)]).obstacles
    (Obstacle(x=5.0, y=3.0, radius=1.0),)
    """

    width: float = 24.78
    openings: tuple[Opening, ...] = field(default=())
    obstacles: tuple[Obstacle, ...] = field(default=())
    walls: tuple[Wall, ...] = field(default=())
    polygons: tuple[Polygon, ...] = field(default=())

    WHAT = "scene"

    def __post_init__(self) -> None:
        width = as_width(self.width)
        object.__setattr__(self, "width", width)
        if isinstance(self.openings, (str, bytes)) or not isinstance(self.openings, Iterable):
            raise TypeError(f"openings must be an iterable of openings, got {type(self.openings).__name__}")
        openings = tuple(_as_opening(o).placed(width) for o in self.openings)
        object.__setattr__(self, "openings", openings)
        if isinstance(self.obstacles, (str, bytes)) or not isinstance(self.obstacles, Iterable):
            raise TypeError(f"obstacles must be an iterable of obstacles, got {type(self.obstacles).__name__}")
        given = _bounded(self.obstacles, "obstacles")
        # Polygons given among the obstacles are kept with the polygons (after those
        # given as polygons=); the circles keep their order, and so their support codes.
        object.__setattr__(self, "obstacles", tuple(_as_obstacle(o) for o in given if not _is_polygon(o)))
        if isinstance(self.polygons, (str, bytes)) or not isinstance(self.polygons, Iterable):
            raise TypeError(f"polygons must be an iterable of polygons, got {type(self.polygons).__name__}")
        polygons = (*_bounded(self.polygons, "polygons"), *(o for o in given if _is_polygon(o)))
        object.__setattr__(self, "polygons", tuple(_as_polygon(p) for p in _bounded(polygons, "polygons")))
        if isinstance(self.walls, (str, bytes)) or not isinstance(self.walls, Iterable):
            raise TypeError(f"walls must be an iterable of walls, got {type(self.walls).__name__}")
        object.__setattr__(self, "walls", tuple(_as_wall(w) for w in _bounded(self.walls, "walls")))
        # The core holds the rules of a valid scene (width range, openings on the base,
        # left to right and apart); its messages name the problem.
        _core.check_scene(self.to_dict())

    # -- copies (replace, dict/JSON/TOML, key: granjam._value.FrozenValue) ----------

    def closed(self) -> Scene:
        """The same container and obstacles with the base closed (no openings)."""
        return (
            self
            if not self.openings
            else Scene(self.width, obstacles=self.obstacles, walls=self.walls, polygons=self.polygons)
        )

    def with_opening(self, opening: Opening | float) -> Scene:
        """The closed container (with its obstacles) with ``opening`` (an
        :class:`Opening` or a width, placed in the middle when it has no centre) as its
        one opening."""
        return Scene(self.width, (_as_opening(opening),), self.obstacles, self.walls, self.polygons)

    @classmethod
    def hopper(
        cls,
        angle: float | tuple[float, float],
        opening: float = 2.5,
        width: float = 24.78,
        center: float | None = None,
        obstacles: Iterable[object] = (),
    ) -> Scene:
        """A hopper: the box ``width`` wide with an opening ``opening`` wide centred at
        ``center`` (the middle by default) and two inclined walls at ``angle`` degrees
        from the horizontal, each from the opening's edge on the base up to the box's
        wall on its side. ``angle=(left, right)`` is an asymmetric hopper; a side at 90°
        has no wall (``Scene.hopper(90, ...)`` is the flat silo, the box with its
        opening). Refused (ValueError) when no disk can reach the opening between the
        walls' feet: a disk on the base beside a wall of angle θ keeps its centre
        ``tan(θ/2) / 2`` from the foot, so the opening must be wider than the sum over
        its two sides.

        Examples
        --------
        >>> import granjam
        >>> s = granjam.Scene.hopper(60, opening=3.0, width=12.0)
        >>> [w.b for w in s.walls]
        [(4.5, 0.0), (12.0, 7.794228634059945)]
        """
        import math

        pair = angle if isinstance(angle, (tuple, list)) else (angle, angle)
        if len(pair) != 2:
            raise ValueError(f"a hopper's angle is one angle or a (left, right) pair, got {angle!r}")
        left, right = (as_real(a, "hopper angle") for a in pair)
        for a in (left, right):
            if not 0.0 < a <= 90.0:
                raise ValueError(f"a hopper's angles must be in (0, 90] degrees from the horizontal, got {a}")
        w = as_width(width)
        placed = Opening(opening, center).placed(w)
        lo, hi = placed.interval
        tan_l = 0.0 if left == 90.0 else math.tan(math.radians(left))
        tan_r = 0.0 if right == 90.0 else math.tan(math.radians(right))
        room = sum(math.tan(math.radians(a) / 2) / 2 for a in (left, right) if a != 90.0)
        if placed.width <= room:
            raise ValueError(
                f"a hopper of angles {left:g} and {right:g} degrees with an opening {placed.width:g} wide is too "
                f"narrow for a disk: its centre cannot reach the base between the walls' feet (the opening must be "
                f"wider than {room:.6g})"
            )
        walls = []
        if left != 90.0:
            if lo <= 0.0:
                raise ValueError(f"the opening [{lo:g}, {hi:g}] leaves no room for the hopper's left wall")
            walls.append(Wall((0.0, lo * tan_l), (lo, 0.0)))
        if right != 90.0:
            if hi >= w:
                raise ValueError(f"the opening [{lo:g}, {hi:g}] leaves no room for the hopper's right wall")
            walls.append(Wall((hi, 0.0), (w, (w - hi) * tan_r)))
        return cls(w, (placed,), tuple(obstacles), tuple(walls))

    def with_openings(self, openings: Iterable[Opening | float]) -> Scene:
        """The closed container (with its obstacles) with ``openings`` (left to right,
        not overlapping; each placed in the middle when it has no centre) as its
        openings: what a discharge through them at once opens."""
        return Scene(self.width, tuple(openings), self.obstacles, self.walls, self.polygons)

    @property
    def opening(self) -> Opening:
        """The scene's one opening (a ValueError if it has none or several)."""
        if len(self.openings) != 1:
            raise ValueError(f"the scene has {len(self.openings)} openings; give the opening (this call takes one)")
        return self.openings[0]

    # -- serialisation ------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain values (what :meth:`from_dict` reads and the core takes).
        ``obstacles`` is left out when there is none, so that a scene without obstacles
        has the dict, and the key, it had before obstacles existed."""
        out: dict[str, Any] = {"width": self.width, "openings": [o.to_dict() for o in self.openings]}
        if self.obstacles:
            out["obstacles"] = [o.to_dict() for o in self.obstacles]
        if self.walls:
            out["walls"] = [w.to_dict() for w in self.walls]
        if self.polygons:
            out["polygons"] = [p.to_dict() for p in self.polygons]
        return out

    def to_toml(self) -> str:
        """The scene as a TOML document: ``width = W``, one ``[[openings]]`` table per
        opening and one ``[[obstacles]]`` table per obstacle (what :meth:`from_toml`
        reads)."""
        lines = [f"width = {self.width!r}"]
        for o in self.openings:
            lines += ["", "[[openings]]", f"width = {o.width!r}", f"center = {o.center!r}"]
        for b in self.obstacles:
            lines += ["", "[[obstacles]]", f"x = {b.x!r}", f"y = {b.y!r}", f"radius = {b.radius!r}"]
        for w in self.walls:
            lines += ["", "[[walls]]", f"a = [{w.a[0]!r}, {w.a[1]!r}]", f"b = [{w.b[0]!r}, {w.b[1]!r}]"]
        for p in self.polygons:
            lines += ["", "[[polygons]]", "vertices = [" + ", ".join(f"[{x!r}, {y!r}]" for x, y in p.vertices) + "]"]
        return "\n".join(lines) + "\n"

    def __repr__(self) -> str:
        parts = [f"width={self.width!r}"]
        if self.openings:
            parts.append(f"openings={list(self.openings)!r}")
        if self.obstacles:
            parts.append(f"obstacles={list(self.obstacles)!r}")
        if self.walls:
            parts.append(f"walls={list(self.walls)!r}")
        if self.polygons:
            parts.append(f"polygons={list(self.polygons)!r}")
        return f"Scene({', '.join(parts)})"

    @property
    def segments(self) -> tuple[Wall, ...]:
        """Every wall segment the kernels touch: the scene's walls, then each polygon's
        faces in order (:attr:`Polygon.faces`). Segment ``k`` is the support code
        ``granjam.wall_code(k)``."""
        return (*self.walls, *(f for p in self.polygons for f in p.faces))

    def face_code(self, polygon: int, face: int) -> int:
        """The support code of face ``face`` of polygon ``polygon`` (``wall_code`` of its
        place among :attr:`segments`)."""
        from .packing import wall_code

        m, j = int(polygon), int(face)
        if not 0 <= m < len(self.polygons) or not 0 <= j < len(self.polygons[m].vertices):
            raise ValueError(f"the scene has no face {j} of polygon {m}")
        return wall_code(len(self.walls) + sum(len(p.vertices) for p in self.polygons[:m]) + j)


def as_scene(scene: object) -> Scene:
    """``scene`` as a :class:`Scene`: a scene itself, a bare width (the box of that
    width), or ``None`` (the paper's box). Anything else is a TypeError."""
    if scene is None:
        return _PAPER_BOX
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, numbers.Real) and not isinstance(scene, bool):
        return Scene(float(scene))
    raise TypeError(f"scene must be a granjam.Scene or a box width, got {type(scene).__name__}")


_PAPER_BOX = Scene()


def scene_or_width(scene: object, width: object) -> Scene:
    """The scene of a call that takes ``scene`` or the keyword shorthand ``width=`` (one
    of them; neither is the paper's box)."""
    if width is not None:
        if scene is not None:
            raise ValueError("give the box as scene= or as width=, not both")
        if isinstance(width, bool) or not isinstance(width, numbers.Real):
            raise TypeError(f"width must be a real number, got {type(width).__name__}")
        return Scene(float(width))
    return as_scene(scene)
