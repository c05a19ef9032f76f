"""``workbench calibrate umbmark --layout FILE [--start POSE]``: the square put down in a room.

The square starts at the layout pose ``--start`` (default: the pose ``start`` if the layout
has one, else its origin), as the trials' maneuvers do (``workbench.trial_layout``). Both
squares (clockwise and counter-clockwise) must keep the body clear of every obstacle with room
to drift: its circumscribed radius plus :data:`DRIFT_FRACTION` of the side (an uncalibrated
robot comes back as far as that from the start: the paper's robot about 12% of the side).
"""

from __future__ import annotations

import math
from pathlib import Path

from robot.frames import compose
from robot.profile import RobotProfile
from robot.sonar import Obstacles
from robot.units import cm_to_mm, mm_to_cm
from trials.umbmark.square import DIRECTIONS, corners_cm
from workbench.errors import LayoutError
from workbench.layout import load
from workbench.trial_layout import DEFAULT_START, placement

DRIFT_FRACTION = 0.15
"""Room to drift beside the square's path, as a fraction of its side."""
WORDS = {"cw": "clockwise", "ccw": "counter-clockwise"}


def square_room(path: Path, start_name: str | None, side_cm: float, profile: RobotProfile
                ) -> Obstacles:
    """The layout's obstacles in the square's frame (what the simulated sonar sees);
    LayoutError when a square does not fit (it names the direction, the nearest item and
    the room the body needs)."""
    from shapely.geometry import LineString

    from workbench.planning.shapes import layout_obstacles, nearest_obstacle

    layout = load(path)
    at = placement(layout, start_name, (0.0, 0.0, 0.0))
    shapes = layout_obstacles(layout)
    g = profile.geometry
    body_mm = 0.5 * math.hypot(g.body_length_mm, g.body_width_mm)
    need_mm = body_mm + DRIFT_FRACTION * cm_to_mm(side_cm)
    name = start_name or (DEFAULT_START if DEFAULT_START in layout.poses else None)
    where = f"pose {name!r}" if name else "the layout's origin"
    for d in DIRECTIONS:
        points = [(0.0, 0.0)] + [(cm_to_mm(x), cm_to_mm(y)) for x, y, _ in corners_cm(side_cm, d)]
        line = LineString([compose(at, (x, y, 0.0))[:2] for x, y in points])
        item, dist_mm = nearest_obstacle(shapes, line)
        if item is not None and dist_mm < need_mm:
            raise LayoutError(
                f"{path}: --side {side_cm:g}: the {WORDS[d]} square from {where} passes "
                f"{mm_to_cm(dist_mm):.1f} cm from {item.describe()}; the body needs "
                f"{mm_to_cm(body_mm):.1f} cm and room to drift {mm_to_cm(need_mm - body_mm):g} "
                f"cm ({100 * DRIFT_FRACTION:g}% of the side): a smaller --side or another "
                "--start")
    return layout.to_obstacles().in_frame(*at)
