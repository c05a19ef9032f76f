"""A plan drawn over the layout's figure (``workbench layout show --png --from A --to B``).

On the axes of :func:`workbench.layout.figure.layout_figure`: the obstacles grown by the
body's circle and the clearance (light red, what the planned lines keep out of), the
program's reference lines leg by leg (blue) with its waypoints named, and the body's trail
as the planner's own check drove it (orange). matplotlib is imported by the layout figure.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from robot.units import mm_to_cm
from workbench.planning.program import waypoint_name

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from workbench.planning.planner import Plan

GROWN = "#e8a0a0"
PATH = "#1e64dc"
TRAIL = "#f08c1e"


def draw_plan(fig: Figure, plan: Plan) -> None:
    """Draw ``plan`` on the layout axes of ``fig`` (its first axes)."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    ax = fig.axes[0]
    polys = getattr(plan.roadmap.blocked, "geoms", [plan.roadmap.blocked])
    for poly in polys:
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        rings = [np.asarray(poly.exterior.coords), *(np.asarray(r.coords)
                                                     for r in poly.interiors)]
        verts = np.vstack([mm_to_cm(r) for r in rings])
        codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 2)
                                + [MplPath.CLOSEPOLY] for r in rings])
        ax.add_patch(PathPatch(MplPath(verts, codes), facecolor=GROWN, edgecolor="#c86464",
                               alpha=0.35, lw=0.8, zorder=1.5))
    trail = np.stack([plan.drive.x_mm, plan.drive.y_mm], axis=1)
    ax.plot(*mm_to_cm(trail).T, color=TRAIL, lw=1.2, zorder=3.5, label="driven (check)")
    for k, leg in enumerate(plan.legs):
        ax.plot(*mm_to_cm(leg.reference_mm).T, color=PATH, lw=2.0, zorder=3,
                label="reference lines" if k == 0 else None)
    wp = mm_to_cm(plan.waypoints_mm)
    n = len(wp) - 1
    ax.plot(wp[:, 0], wp[:, 1], "o", color=PATH, ms=5, zorder=4)
    r = plan.request
    for k, (x, y) in enumerate(wp):
        if (k == 0 and r.start.from_layout) or (k == n and r.goal.from_layout):
            continue  # the layout's own pose label names it
        name = waypoint_name(k, n, r.start.name, r.goal.name)
        ax.annotate(name, (x, y), xytext=(5, -11), textcoords="offset points", fontsize=8,
                    color=PATH, zorder=4)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    ax.set_title(f"{ax.get_title(loc='left')}: {r.start.name} -> {r.goal.name}, "
                 f"{len(plan.legs)} legs, {mm_to_cm(plan.length_mm):.0f} cm, clearance "
                 f"{r.clearance_cm:g} cm", loc="left", fontsize=11)
