"""The layout's obstacles as shapely geometry in mm, for the planner.

Each shape item of a layout becomes one :class:`Obstacle`: its *core* geometry (a point for a
circle, a line string for a segment or polyline, a polygon for a polygon or rectangle) and a
radius (the circle's; 0 for the others). Its points lie within ``radius_mm`` of the core, so
the distance of anything to the obstacle is ``distance(core) - radius_mm`` and the obstacle
grown by ``d`` is ``core.buffer(radius_mm + d)``, exactly (no polygon approximation of the
circle is involved).

Polygons, rectangles and circles are solid: the planner keeps the body out of their inside
(the sonar sees only their outline). Segments and polylines are walls with no thickness.
A self-crossing polygon is cleaned with ``shapely.make_valid``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from robot.units import cm_to_mm
from workbench.layout.model import Circle, Layout, Polygon, Polyline, Rect, Segment

if TYPE_CHECKING:
    import numpy as np
    from shapely.geometry.base import BaseGeometry


@dataclass(frozen=True)
class Obstacle:
    """One shape item of the layout in mm: ``core`` grown by ``radius_mm`` is the shape."""

    item_id: int
    kind: str
    core: BaseGeometry
    radius_mm: float

    def grown(self, by_mm: float, quad_segs: int = 16) -> BaseGeometry:
        """The shape grown by ``by_mm`` (round joins and caps, ``quad_segs`` segments per
        quarter circle, vertices on the exact outline)."""
        return self.core.buffer(self.radius_mm + by_mm, quad_segs=quad_segs)

    def circumscribed(self, by_mm: float, quad_segs: int) -> BaseGeometry:
        """The shape grown by ``by_mm`` as a polygon whose edges never come nearer than
        ``by_mm`` to the shape: the round parts drawn with ``quad_segs`` segments per quarter
        circle, each tangent to the exact arc (the vertices lie outside it by a factor of
        1 / cos(pi / (4 quad_segs)))."""
        grow = (self.radius_mm + by_mm) / math.cos(math.pi / (4 * quad_segs))
        return self.core.buffer(grow, quad_segs=quad_segs)

    def describe(self) -> str:
        """``item #3 (circle)``: how messages name the obstacle."""
        return f"item #{self.item_id} ({self.kind})"


def layout_obstacles(layout: Layout) -> list[Obstacle]:
    """The layout's shape items (not labels or poses) as obstacles in mm, in file order."""
    import shapely
    from shapely.geometry import LineString, Point
    from shapely.geometry import Polygon as ShapelyPolygon

    out: list[Obstacle] = []
    for it in layout.items:
        core: BaseGeometry
        radius = 0.0
        if isinstance(it, Segment):
            core = LineString([(cm_to_mm(it.x0_cm), cm_to_mm(it.y0_cm)),
                               (cm_to_mm(it.x1_cm), cm_to_mm(it.y1_cm))])
        elif isinstance(it, Polyline):
            core = LineString([(cm_to_mm(x), cm_to_mm(y)) for x, y in it.points_cm])
        elif isinstance(it, Polygon):
            core = shapely.make_valid(
                ShapelyPolygon([(cm_to_mm(x), cm_to_mm(y)) for x, y in it.points_cm]))
        elif isinstance(it, Rect):
            x0, y0 = cm_to_mm(it.x_cm), cm_to_mm(it.y_cm)
            x1, y1 = x0 + cm_to_mm(it.width_cm), y0 + cm_to_mm(it.height_cm)
            core = shapely.box(x0, y0, x1, y1)
        elif isinstance(it, Circle):
            core = Point(cm_to_mm(it.x_cm), cm_to_mm(it.y_cm))
            radius = cm_to_mm(it.radius_cm)
        else:
            continue
        out.append(Obstacle(it.id, it.kind, core, radius))
    return out


def distances_mm(obstacles: list[Obstacle], geometries: np.ndarray) -> np.ndarray:
    """Distance (mm) of each geometry in ``geometries`` (shape (n,)) to the nearest obstacle,
    0 for one that touches or lies inside an obstacle; inf when there are no obstacles."""
    import numpy as np
    import shapely

    best = np.full(len(geometries), np.inf)
    for ob in obstacles:
        d = shapely.distance(ob.core, geometries) - ob.radius_mm
        np.minimum(best, np.maximum(d, 0.0), out=best)
    return best


def nearest_obstacle(obstacles: list[Obstacle], geometry: BaseGeometry
                     ) -> tuple[Obstacle | None, float]:
    """The obstacle nearest to ``geometry`` and its distance (mm; 0 when they touch or
    overlap); (None, inf) when there are none."""
    import shapely

    best: tuple[Obstacle | None, float] = (None, math.inf)
    for ob in obstacles:
        d = max(0.0, float(shapely.distance(ob.core, geometry)) - ob.radius_mm)
        if d < best[1]:
            best = (ob, d)
    return best


def bounds_mm(obstacles: list[Obstacle], *points: tuple[float, float]
              ) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) in mm around every obstacle and the given points."""
    xs: list[float] = [p[0] for p in points]
    ys: list[float] = [p[1] for p in points]
    for ob in obstacles:
        x0, y0, x1, y1 = ob.core.bounds
        xs += [x0 - ob.radius_mm, x1 + ob.radius_mm]
        ys += [y0 - ob.radius_mm, y1 + ob.radius_mm]
    if not xs:
        return (0.0, 0.0, 0.0, 0.0)
    return (min(xs), min(ys), max(xs), max(ys))
