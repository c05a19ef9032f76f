"""Log a layout to a Rerun recording as static 2D entities (rerun is imported here only).

Under ``entity`` (default ``world/layout``): ``walls`` (LineStrips2D: segments, polylines,
polygon and rectangle outlines), ``pillars`` (Points2D with radii: filled discs, plus their
outlines in ``walls``), ``labels`` (Points2D with their text shown), ``poses`` (Arrows2D
named by the pose, 20 cm long). Coordinates are multiplied by ``units_per_cm``: 10 (mm, the
robot's internal unit, so the layout lines up with poses logged in mm) unless told otherwise.

Rerun's 2D views draw +y downwards (rerun issue #1387, open in 0.41). ``show --rerun/--save``
therefore logs ``Transform3D(scale=[1, -1, 1])`` at ``world`` and views from ``/``; a
recorder that wants +y up must do the same (this function logs no transform).
"""

from __future__ import annotations

import math
from typing import Any

from robot.units import deg_to_rad
from workbench.layout.model import (
    Circle,
    Label,
    Layout,
    NamedPose,
    Polygon,
    Polyline,
    Rect,
    Segment,
)

WALL_COLOR = (215, 215, 215)  # light: the viewer's background is dark
PILLAR_COLOR = (150, 150, 150)
LABEL_COLOR = (200, 30, 30)
POSE_COLOR = (30, 90, 210)


def layout_strips(layout: Layout, units_per_cm: float = 10.0) -> list[list[tuple[float, float]]]:
    """Every wall outline as a point list (closed shapes repeat their first point)."""
    k = units_per_cm
    strips: list[list[tuple[float, float]]] = []
    for it in layout.items:
        if isinstance(it, Segment):
            pts = [(it.x0_cm, it.y0_cm), (it.x1_cm, it.y1_cm)]
        elif isinstance(it, Polyline):
            pts = list(it.points_cm)
        elif isinstance(it, Polygon):
            pts = [*it.points_cm, it.points_cm[0]]
        elif isinstance(it, Rect):
            x, y, w, h = it.x_cm, it.y_cm, it.width_cm, it.height_cm
            pts = [(x, y), (x + w, y), (x + w, y + h), (x, y + h), (x, y)]
        elif isinstance(it, Circle):
            n = 48
            pts = [(it.x_cm + it.radius_cm * math.cos(2 * math.pi * i / n),
                    it.y_cm + it.radius_cm * math.sin(2 * math.pi * i / n)) for i in range(n + 1)]
        else:
            continue
        strips.append([(x * k, y * k) for x, y in pts])
    return strips


def log_layout(rec: Any, layout: Layout, entity: str = "world/layout",
               units_per_cm: float = 10.0) -> None:
    """Log ``layout`` statically on the recording stream ``rec``."""
    import rerun as rr

    k = units_per_cm
    strips = layout_strips(layout, k)
    if strips:
        rec.log(f"{entity}/walls", rr.LineStrips2D(strips, colors=WALL_COLOR, radii=1.0 * k),
                static=True)
    circles = [it for it in layout.items if isinstance(it, Circle)]
    if circles:
        rec.log(f"{entity}/pillars",
                rr.Points2D([(c.x_cm * k, c.y_cm * k) for c in circles],
                            radii=[c.radius_cm * k for c in circles], colors=PILLAR_COLOR,
                            labels=[f"#{c.id}" for c in circles], show_labels=False),
                static=True)
    labels = [it for it in layout.items if isinstance(it, Label)]
    if labels:
        rec.log(f"{entity}/labels",
                rr.Points2D([(lb.x_cm * k, lb.y_cm * k) for lb in labels], radii=1.5 * k,
                            colors=LABEL_COLOR, labels=[lb.text for lb in labels],
                            show_labels=True),
                static=True)
    poses = [it for it in layout.items if isinstance(it, NamedPose)]
    if poses:
        rec.log(f"{entity}/poses",
                rr.Arrows2D(origins=[(p.x_cm * k, p.y_cm * k) for p in poses],
                            vectors=[(20 * k * math.cos(deg_to_rad(p.theta_deg)),
                                      20 * k * math.sin(deg_to_rad(p.theta_deg)))
                                     for p in poses],
                            colors=POSE_COLOR, labels=[p.name for p in poses], show_labels=True),
                static=True)
