"""Why a plan cannot be made, in one line: a pose inside or too near an obstacle, a closed
room, or a gap narrower than the body and its clearance.

- A pose inside a solid item (polygon, rectangle, circle) names it; a pose nearer to an
  obstacle than the body's circle plus the clearance names the obstacle and both distances.
- Unreachable: the free floor (a box around the layout, start and goal, less the obstacles
  grown by r) falls apart as r grows. The largest r at which start and goal still share a
  piece is the bottleneck of the widest way between them (bisection to 1 mm). At r near 0 it
  is a closed room: the message names the items around the goal's (or start's) piece.
  Otherwise the gap is 2 r wide, between the two obstacle elements (edges of walls or
  outlines, circles) whose distance is 2 r; the message gives both and where they are.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from robot.units import cm_to_mm, mm_to_cm
from workbench.planning.errors import BlockedPoseError, UnreachableError
from workbench.planning.poses import EndPose
from workbench.planning.shapes import Obstacle, bounds_mm, nearest_obstacle

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

CLOSED_MM = 0.5
"""Growth at which the obstacles are taken as they are, for telling a closed room."""


def _cm(mm: float) -> str:
    return f"{mm_to_cm(mm):.1f}"


def need_text(body_radius_mm: float, clearance_mm: float) -> str:
    """``26.3 cm (the body's circle 16.3 cm + clearance 10 cm)``: what the body needs."""
    return (f"{_cm(body_radius_mm + clearance_mm)} cm (the body's circle, radius "
            f"{_cm(body_radius_mm)} cm, plus the clearance {_cm(clearance_mm)} cm)")


def check_pose(obstacles: list[Obstacle], pose: EndPose, role: str, body_radius_mm: float,
               clearance_mm: float, tolerance_mm: float = 1.0) -> None:
    """Raise :class:`BlockedPoseError` when ``pose`` (``role``: start or goal) is inside a
    solid obstacle or nearer to one than the body's circle plus the clearance."""
    from shapely.geometry import Point

    point = Point(cm_to_mm(pose.x_cm), cm_to_mm(pose.y_cm))
    for ob in obstacles:
        if ob.core.geom_type in ("Polygon", "MultiPolygon", "Point") and ob.grown(0.0).contains(
                point):
            raise BlockedPoseError(f"the {role} {pose.describe()} is inside {ob.describe()}")
    nearest, dist = nearest_obstacle(obstacles, point)
    need = body_radius_mm + clearance_mm
    if nearest is not None and dist < need - tolerance_mm:
        raise BlockedPoseError(
            f"the {role} {pose.describe()} is {_cm(dist)} cm from {nearest.describe()}; the body "
            f"needs {need_text(body_radius_mm, clearance_mm)}")


def _elements(obstacles: list[Obstacle]) -> list[tuple[Obstacle, BaseGeometry, float, int]]:
    """(obstacle, element core, radius, position along its outline) for each edge of the
    walls and outlines and each circle."""
    from shapely.geometry import LineString

    out = []
    for ob in obstacles:
        if ob.core.geom_type == "Point":
            out.append((ob, ob.core, ob.radius_mm, 0))
            continue
        rings = []
        polys = getattr(ob.core, "geoms", [ob.core])
        for g in polys:
            if g.geom_type == "Polygon":
                rings += [np.asarray(g.exterior.coords)]
                rings += [np.asarray(r.coords) for r in g.interiors]
            elif g.geom_type == "LineString":
                rings.append(np.asarray(g.coords))
        k = 0
        for ring in rings:
            for a, b in itertools.pairwise(ring):
                if np.any(a != b):
                    out.append((ob, LineString([a, b]), 0.0, k))
                k += 1
    return out


def _piece(free: BaseGeometry, x: float, y: float) -> BaseGeometry | None:
    from shapely.geometry import Point

    p = Point(x, y)
    for g in getattr(free, "geoms", [free]):
        if g.covers(p):
            return g
    return None


def _free(obstacles: list[Obstacle], box: BaseGeometry, grow_mm: float) -> BaseGeometry:
    import shapely

    return box.difference(shapely.union_all([ob.grown(grow_mm, 8) for ob in obstacles]))


def _joined(obstacles: list[Obstacle], box: BaseGeometry, grow_mm: float, a: EndPose,
            b: EndPose) -> bool:
    piece = _piece(_free(obstacles, box, grow_mm), cm_to_mm(a.x_cm), cm_to_mm(a.y_cm))
    if piece is None:
        return False
    from shapely.geometry import Point

    return bool(piece.covers(Point(cm_to_mm(b.x_cm), cm_to_mm(b.y_cm))))


def _box(obstacles: list[Obstacle], start: EndPose, goal: EndPose, pad_mm: float
         ) -> BaseGeometry:
    import shapely

    x0, y0, x1, y1 = bounds_mm(obstacles, start.pose_mm[:2], goal.pose_mm[:2])
    return shapely.box(x0 - pad_mm, y0 - pad_mm, x1 + pad_mm, y1 + pad_mm)


def bottleneck_mm(obstacles: list[Obstacle], start: EndPose, goal: EndPose,
                  top_mm: float) -> float:
    """The largest growth (mm, to 1 mm, at most ``top_mm``) at which start and goal still
    share a piece of free floor; 0 when they do not even with the obstacles as they are."""
    box = _box(obstacles, start, goal, 2.0 * top_mm + 1000.0)
    if not _joined(obstacles, box, CLOSED_MM, start, goal):
        return 0.0
    lo, hi = CLOSED_MM, top_mm
    if _joined(obstacles, box, hi, start, goal):
        return hi
    while hi - lo > 1.0:
        mid = 0.5 * (lo + hi)
        if _joined(obstacles, box, mid, start, goal):
            lo = mid
        else:
            hi = mid
    return lo


def _gap_between(obstacles: list[Obstacle], width_mm: float, start: EndPose,
                 goal: EndPose) -> tuple[Obstacle, np.ndarray, Obstacle, np.ndarray]:
    """The two elements whose distance is nearest ``width_mm`` (of those within 2 mm of it,
    the one nearest the straight line from start to goal), with their nearest points."""
    import shapely
    from shapely.geometry import LineString
    from shapely.ops import nearest_points

    elems = _elements(obstacles)
    cores = np.array([e[1] for e in elems], dtype=object)
    radii = np.array([e[2] for e in elems])
    line = LineString([(cm_to_mm(start.x_cm), cm_to_mm(start.y_cm)),
                       (cm_to_mm(goal.x_cm), cm_to_mm(goal.y_cm))])
    best: tuple[float, float, int, int] | None = None
    for i, (ob, core, radius, k) in enumerate(elems):
        d = shapely.distance(core, cores[i + 1:]) - radius - radii[i + 1:]
        for off in np.flatnonzero(np.abs(d - width_mm) <= 2.0):
            j = i + 1 + int(off)
            other = elems[j]
            if other[0] is ob and abs(other[3] - k) <= 1:
                continue  # neighbouring edges of one outline meet at a corner
            pa, pb = nearest_points(core, other[1])
            mid = LineString([pa, pb]).centroid
            key = (float(abs(d[off] - width_mm) > 1.0), float(line.distance(mid)), i, j)
            if best is None or key < best:
                best = key
    if best is None:
        raise ValueError("no gap of that width")
    i, j = best[2], best[3]
    pa, pb = nearest_points(elems[i][1], elems[j][1])
    a = np.array(pa.coords[0])
    b = np.array(pb.coords[0])
    # points on the elements' surfaces (circles: towards each other)
    if elems[i][2]:
        a = a + (b - a) / np.hypot(*(b - a)) * elems[i][2]
    if elems[j][2]:
        b = b + (a - b) / np.hypot(*(a - b)) * elems[j][2]
    return elems[i][0], a, elems[j][0], b


def _enclosing(obstacles: list[Obstacle], box: BaseGeometry, pose: EndPose) -> list[int]:
    piece = _piece(_free(obstacles, box, CLOSED_MM), cm_to_mm(pose.x_cm), cm_to_mm(pose.y_cm))
    if piece is None:
        return []
    edge = piece.boundary.buffer(2.0 * CLOSED_MM)
    return sorted({ob.item_id for ob in obstacles if ob.core.intersects(edge)})


def unreachable(obstacles: list[Obstacle], start: EndPose, goal: EndPose,
                body_radius_mm: float, clearance_mm: float, margin_mm: float
                ) -> UnreachableError:
    """The error that says why no path joins ``start`` and ``goal``."""
    need = body_radius_mm + clearance_mm
    r = bottleneck_mm(obstacles, start, goal, need + margin_mm)
    if r <= CLOSED_MM:
        box = _box(obstacles, start, goal, 2.0 * need + 1000.0)
        ids = _enclosing(obstacles, box, goal)
        inner, who = goal, "goal"
        whole = _free(obstacles, box, CLOSED_MM)
        piece = _piece(whole, cm_to_mm(goal.x_cm), cm_to_mm(goal.y_cm))
        start_piece = _piece(whole, cm_to_mm(start.x_cm), cm_to_mm(start.y_cm))
        if piece is not None and start_piece is not None and piece.area > start_piece.area:
            ids, inner, who = _enclosing(obstacles, box, start), start, "start"
        walls = ", ".join(f"#{i}" for i in ids) or "the walls"
        return UnreachableError(
            f"the goal is unreachable: the {who} {inner.describe()} is shut in by items "
            f"{walls} (a closed room: no opening at all)")
    if r >= need:
        return UnreachableError(
            f"the goal is unreachable: its way leaves the body less than the planner's "
            f"{_cm(margin_mm)} cm rounding margin beyond the clearance (narrowest gap "
            f"{_cm(2 * r)} cm)")
    a_ob, a, b_ob, b = _gap_between(obstacles, 2.0 * r, start, goal)
    return UnreachableError(
        f"the goal is unreachable: the widest way passes a gap {_cm(2 * r)} cm wide between "
        f"{a_ob.describe()} at ({_cm(a[0])}, {_cm(a[1])}) and {b_ob.describe()} at "
        f"({_cm(b[0])}, {_cm(b[1])}); the body needs {_cm(2 * need)} cm (its circle is "
        f"{_cm(2 * body_radius_mm)} cm across, and {_cm(clearance_mm)} cm clearance on each "
        "side)")


def path_length_mm(path: np.ndarray) -> float:
    """Length (mm) of a polyline (k, 2)."""
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0

