"""The workspace layout: frozen items in cm and degrees, and the frozen ``Layout`` holding them.

Shapes (``Segment``, ``Polyline``, ``Polygon``, ``Rect``, ``Circle``) are what the sonar sees
(walls and obstacles alike); ``Label`` is text for people; ``NamedPose`` is a named place (a dock,
a start point) that programs and trials refer to by name. Every item has a positive integer
``id``, unique in its layout. ``check_item`` says what is wrong with an item; the file reader
and the editing functions both use it, so a layout that exists is always valid.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from robot.sonar import Obstacles, polygon_segments, rectangle_segments
from robot.units import cm_to_mm
from workbench.errors import LayoutError

FORMAT_NAME = "workbench-layout"
FORMAT_VERSION = 1
MAX_COORD_CM = 100_000.0  # 1 km: farther than any workspace, nearer than nonsense
MAX_TEXT = 200
MAX_ITEMS = 1000
"""Most items a layout holds (a room with its furniture has tens)."""
MAX_POINTS = 1000
"""Most points of one polyline or polygon."""
MAX_WALLS = 4000
"""Most wall segments the sonar sees in all (segments, polyline and polygon sides, rectangle
sides): it looks at every one each 5 ms, so this bounds what a layout costs the simulation."""
POSE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]{0,63}")

Point = tuple[float, float]


@dataclass(frozen=True)
class Segment:
    """A straight wall from (x0_cm, y0_cm) to (x1_cm, y1_cm)."""

    id: int
    x0_cm: float
    y0_cm: float
    x1_cm: float
    y1_cm: float
    kind = "segment"


@dataclass(frozen=True)
class Polyline:
    """An open chain of walls through ``points_cm`` (at least 2 points)."""

    id: int
    points_cm: tuple[Point, ...]
    kind = "polyline"


@dataclass(frozen=True)
class Polygon:
    """A closed obstacle outline through ``points_cm`` (at least 3 points; the last joins the
    first)."""

    id: int
    points_cm: tuple[Point, ...]
    kind = "polygon"


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle with its lower-left corner at (x_cm, y_cm); its four sides
    are walls."""

    id: int
    x_cm: float
    y_cm: float
    width_cm: float
    height_cm: float
    kind = "rect"


@dataclass(frozen=True)
class Circle:
    """A round obstacle (pillar) centred at (x_cm, y_cm)."""

    id: int
    x_cm: float
    y_cm: float
    radius_cm: float
    kind = "circle"


@dataclass(frozen=True)
class Label:
    """Text at (x_cm, y_cm), for people only; the sonar does not see it."""

    id: int
    x_cm: float
    y_cm: float
    text: str
    kind = "label"


@dataclass(frozen=True)
class NamedPose:
    """A named pose (dock, start point): position in cm, heading in degrees (CCW from +x)."""

    id: int
    name: str
    x_cm: float
    y_cm: float
    theta_deg: float
    kind = "pose"


Item = Segment | Polyline | Polygon | Rect | Circle | Label | NamedPose
SHAPES = (Segment, Polyline, Polygon, Rect, Circle)
KINDS: dict[str, type] = {
    c.kind: c for c in (Segment, Polyline, Polygon, Rect, Circle, Label, NamedPose)
}


def is_one_line(text: str) -> bool:
    """No control characters, no unpaired surrogates (which UTF-8 cannot hold)."""
    return not any(ord(ch) < 32 or 0xD800 <= ord(ch) <= 0xDFFF for ch in text)


def _coord_problem(v: float) -> str | None:
    if not math.isfinite(v):
        return "must be a finite number"
    if abs(v) > MAX_COORD_CM:
        return f"must lie within +-{MAX_COORD_CM:g} cm, got {v:g}"
    return None


def field_name(field: str | int | tuple[str | int, ...]) -> str:
    """The key a problem's field names (the first part of a tuple such as
    ``("points_cm", 2, 0)``)."""
    return str(field[0]) if isinstance(field, tuple) else str(field)


ItemProblem = tuple[str | int | tuple[str | int, ...], str]
"""``(field, message)``: ``field`` a key such as ``"radius_cm"`` or a tuple such as
``("points_cm", 2, 0)``."""


def check_item(item: Item) -> list[ItemProblem]:
    """Problems with one item's values, as ``(field, message)``; empty when it is valid: the
    id and plain coordinates of every kind, then the checks of the item's own kind
    (:data:`_KIND_CHECKS`)."""
    out: list[ItemProblem] = []
    if isinstance(item.id, bool) or not isinstance(item.id, int) or item.id < 1:
        out.append(("id", f"must be a positive integer, got {item.id!r}"))
    for f in ("x0_cm", "y0_cm", "x1_cm", "y1_cm", "x_cm", "y_cm"):
        msg = _coord_problem(getattr(item, f)) if hasattr(item, f) else None
        if msg:
            out.append((f, msg))
    kind_check = _KIND_CHECKS.get(type(item))
    if kind_check is not None:
        out.extend(kind_check(item))
    out += _zero_length_edges(item)
    return out


def _check_points(item: Any) -> list[ItemProblem]:
    need = 2 if isinstance(item, Polyline) else 3
    n = len(item.points_cm)
    if n > MAX_POINTS:
        return [("points_cm", f"a {item.kind} has at most {MAX_POINTS} points, got {n}")]
    out: list[ItemProblem] = []
    if n < need:
        out.append(("points_cm", f"a {item.kind} needs at least {need} points, got {n}"))
    for i, p in enumerate(item.points_cm):
        for j, v in enumerate(p):
            msg = _coord_problem(v)
            if msg:
                out.append((("points_cm", i, j), msg))
    return out


def _check_rect(item: Any) -> list[ItemProblem]:
    return [(f, f"must be > 0 (and finite), got {v:g}")
            for f, v in (("width_cm", item.width_cm), ("height_cm", item.height_cm))
            if not (math.isfinite(v) and 0 < v <= 2 * MAX_COORD_CM)]


def _check_circle(item: Any) -> list[ItemProblem]:
    v = item.radius_cm
    if math.isfinite(v) and 0 < v <= MAX_COORD_CM:
        return []
    return [("radius_cm", f"must be > 0 (and finite), got {v:g}")]


def _check_label(item: Any) -> list[ItemProblem]:
    if not item.text.strip():
        return [("text", "must not be empty")]
    if len(item.text) > MAX_TEXT:
        return [("text", f"must be at most {MAX_TEXT} characters")]
    if not is_one_line(item.text):
        return [("text", "must be one line of text (no control characters or unpaired "
                         "surrogates)")]
    return []


def _check_pose(item: Any) -> list[ItemProblem]:
    out: list[ItemProblem] = []
    if not POSE_NAME.fullmatch(item.name):
        out.append(("name", "must be a name of letters, digits, '_' or '-', starting "
                            f"with a letter or '_' (at most 64), got {item.name!r}"))
    if not (math.isfinite(item.theta_deg) and abs(item.theta_deg) <= 360.0):
        out.append(("theta_deg", f"must lie within +-360 degrees, got {item.theta_deg:g}"))
    return out


_KIND_CHECKS: dict[type, Callable[[Any], list[ItemProblem]]] = {
    Polyline: _check_points, Polygon: _check_points, Rect: _check_rect,
    Circle: _check_circle, Label: _check_label, NamedPose: _check_pose,
}
"""The checks of each kind's own values, beyond the id and plain coordinates."""


def _zero_length_edges(item: Item) -> list[ItemProblem]:
    """A wall of zero length (a segment whose ends coincide, a polyline or polygon point
    that repeats the one before it): a layout mistake, refused so that every wall the sonar
    and the body meet has a direction."""
    if isinstance(item, Segment):
        if (item.x0_cm, item.y0_cm) == (item.x1_cm, item.y1_cm):
            return [("x1_cm", f"a segment's ends must differ, both are at ({item.x0_cm:g}, "
                              f"{item.y0_cm:g})")]
        return []
    if not isinstance(item, Polyline | Polygon) or len(item.points_cm) > MAX_POINTS:
        return []
    pts = item.points_cm
    out: list[ItemProblem] = [
        (("points_cm", i), f"repeats the point before it, ({p[0]:g}, {p[1]:g})")
        for i, p in enumerate(pts) if i and tuple(p) == tuple(pts[i - 1])]
    if isinstance(item, Polygon) and len(pts) > 2 and tuple(pts[-1]) == tuple(pts[0]):
        out.append((("points_cm", len(pts) - 1), "repeats the first point (a polygon "
                    "closes by itself: leave the last point out)"))
    return out


def wall_count(item: Item) -> int:
    """Wall segments the sonar sees of ``item``."""
    if isinstance(item, Segment):
        return 1
    if isinstance(item, Polyline):
        return max(0, len(item.points_cm) - 1)
    if isinstance(item, Polygon):
        return len(item.points_cm)
    if isinstance(item, Rect):
        return 4
    return 0


def size_problem(n_items: int, n_walls: int) -> str | None:
    """What is wrong with a layout of ``n_items`` items and ``n_walls`` wall segments in all,
    or None (:data:`MAX_ITEMS`, :data:`MAX_WALLS`)."""
    if n_items > MAX_ITEMS:
        return f"{n_items} items; a layout holds at most {MAX_ITEMS}"
    if n_walls > MAX_WALLS:
        return (f"{n_walls} wall segments in all; a layout holds at most {MAX_WALLS} (the "
                "sonar looks at every one each 5 ms)")
    return None


def item_points(item: Item) -> list[Point]:
    """The item's defining points in cm (corners, ends, centre), for bounds and moves."""
    if isinstance(item, Segment):
        return [(item.x0_cm, item.y0_cm), (item.x1_cm, item.y1_cm)]
    if isinstance(item, Polyline | Polygon):
        return list(item.points_cm)
    if isinstance(item, Rect):
        return [(item.x_cm, item.y_cm), (item.x_cm + item.width_cm, item.y_cm + item.height_cm)]
    if isinstance(item, Circle):
        r = item.radius_cm
        return [(item.x_cm - r, item.y_cm - r), (item.x_cm + r, item.y_cm + r)]
    return [(item.x_cm, item.y_cm)]


def anchor(item: Item) -> Point:
    """Where the item's id is drawn: a segment's midpoint, a shape's first point or centre."""
    if isinstance(item, Segment):
        return ((item.x0_cm + item.x1_cm) / 2, (item.y0_cm + item.y1_cm) / 2)
    if isinstance(item, Polyline | Polygon):
        return item.points_cm[0]
    return (item.x_cm, item.y_cm)


@dataclass(frozen=True)
class Layout:
    """A workspace: a name and items (in file order). Units cm and degrees.

    Build one with ``workbench.layout.load`` / ``parse_layout`` or the editing functions;
    the constructor checks ids are unique and items valid (raises ``LayoutError``).
    """

    name: str = ""
    items: tuple[Item, ...] = field(default=())

    def __post_init__(self) -> None:
        problems: list[str] = []
        too_big = size_problem(len(self.items), sum(wall_count(it) for it in self.items))
        if too_big:
            raise LayoutError(too_big)
        if not isinstance(self.name, str) or len(self.name) > MAX_TEXT or not is_one_line(
                self.name):
            problems.append(f"name: must be one line of at most {MAX_TEXT} characters")
        seen: set[int] = set()
        names: set[str] = set()
        for item in self.items:
            for f, msg in check_item(item):
                problems.append(f"item {item.id}: {field_name(f)}: {msg}")
            if item.id in seen:
                problems.append(f"item {item.id}: id used twice")
            seen.add(item.id)
            if isinstance(item, NamedPose):
                if item.name in names:
                    problems.append(f"item {item.id}: pose name {item.name!r} used twice")
                names.add(item.name)
        if problems:
            raise LayoutError("; ".join(problems))

    def item(self, item_id: int) -> Item:
        """The item with this id; ``LayoutError`` if there is none."""
        for it in self.items:
            if it.id == item_id:
                return it
        ids = ", ".join(str(it.id) for it in self.items) or "none"
        raise LayoutError(f"no item {item_id} (ids: {ids})")

    @property
    def poses(self) -> dict[str, NamedPose]:
        """Named poses by name."""
        return {it.name: it for it in self.items if isinstance(it, NamedPose)}

    def pose(self, name: str) -> NamedPose:
        """The named pose; ``LayoutError`` naming the known poses if there is none."""
        poses = self.poses
        if name not in poses:
            known = ", ".join(sorted(poses)) or "none"
            raise LayoutError(f"no pose named {name!r} (poses: {known})")
        return poses[name]

    def next_id(self) -> int:
        """The id the next added item gets: one more than the largest."""
        return max((it.id for it in self.items), default=0) + 1

    def bounds(self) -> tuple[float, float, float, float] | None:
        """``(x_min, y_min, x_max, y_max)`` in cm over every item, or None when empty."""
        pts = [p for it in self.items for p in item_points(it)]
        if not pts:
            return None
        xs = [p[0] for p in pts]
        ys = [p[1] for p in pts]
        return min(xs), min(ys), max(xs), max(ys)

    def to_obstacles(self) -> Obstacles:
        """What the sonar sees and the body collides with, in mm: segments, polylines,
        polygons and rectangles as segments, circles as circles, each row named for its
        item (``item 3 (circle)``). Labels and poses are not obstacles."""
        import numpy as np

        segs: list[np.ndarray] = [np.zeros((0, 4))]
        seg_names: list[str] = []
        circles: list[tuple[float, float, float]] = []
        circle_names: list[str] = []
        for it in self.items:
            if isinstance(it, Circle):
                circles.append((it.x_cm, it.y_cm, it.radius_cm))
                circle_names.append(obstacle_name(it))
                continue
            if isinstance(it, Segment):
                rows = np.array([[it.x0_cm, it.y0_cm, it.x1_cm, it.y1_cm]])
            elif isinstance(it, Polyline):
                rows = polygon_segments(it.points_cm, closed=False)
            elif isinstance(it, Polygon):
                rows = polygon_segments(it.points_cm, closed=True)
            elif isinstance(it, Rect):
                rows = rectangle_segments(it.x_cm, it.y_cm, it.width_cm, it.height_cm)
            else:
                continue
            segs.append(rows)
            seg_names += [obstacle_name(it)] * len(rows)
        seg_mm = cm_to_mm(np.vstack(segs))
        cir_mm = cm_to_mm(np.array(circles, dtype=np.float64).reshape(-1, 3))
        return Obstacles(segments=seg_mm, circles=cir_mm, segment_names=tuple(seg_names),
                         circle_names=tuple(circle_names))


def obstacle_name(item: Item) -> str:
    """How messages name an obstacle: ``item 3 (circle)``."""
    return f"item {item.id} ({item.kind})"
