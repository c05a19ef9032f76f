"""The planner's own check: drive the program in the simulator and measure the swept body.

The program text (exactly what will be written) is parsed by the interpreter and carried out
on a ``robot.sim.SimRobot`` put down at the start, with the layout's obstacles for its sonar,
by ``protocol.dispatch.drive`` (program order, the FIFO fed from a ``SimHandle`` as it
drains, as every session does). The simulation has no
contact model: the clearance is measured here, from the true trajectory and the layout.
For every pair of successive ticks the body's rectangle (``body_length_mm`` by
``body_width_mm``, centred on the axle) at both poses is wrapped in its convex hull (what the
body sweeps over in 10 ms, to well under a millimetre), and its distance to the nearest
obstacle taken with shapely. Ticks whose axle is farther than the body's circle plus twice the
clearance from everything get the axle's distance less the circle's radius instead (the
hull cannot be nearer than that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robot.frames import Pose
from robot.units import rad_to_deg
from workbench.planning.shapes import Obstacle, distances_mm

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from workbench.layout.model import Layout


@dataclass(frozen=True)
class Drive:
    """What one simulated drive of a program did. ``clearance_mm`` per tick (n,) is the swept
    body's distance to the nearest obstacle (inf where far); ``seq`` (n,) the slow command
    being carried out (1 for the first slow command of the program, 0 at rest); ``x_mm``,
    ``y_mm``, ``theta_rad`` (n,) the true poses; ``stuck`` a message when the robot did not
    come to rest (the sonar stopped it, say), else None."""

    x_mm: np.ndarray
    y_mm: np.ndarray
    theta_rad: np.ndarray
    seq: np.ndarray
    clearance_mm: np.ndarray
    end: Pose
    stuck: str | None
    obstacle_flag: bool
    time_s: float

    @property
    def min_clearance_mm(self) -> float:
        return float(np.min(self.clearance_mm)) if len(self.clearance_mm) else math.inf

    def end_error(self, goal: Pose) -> tuple[float, float]:
        """(distance in mm, heading error in degrees) of the true end pose from ``goal``."""
        d = math.hypot(self.end[0] - goal[0], self.end[1] - goal[1])
        t = (self.end[2] - goal[2] + math.pi) % (2 * math.pi) - math.pi
        return d, abs(rad_to_deg(t))


def body_corners(x_mm: np.ndarray, y_mm: np.ndarray, theta_rad: np.ndarray,
                 length_mm: float, width_mm: float) -> np.ndarray:
    """The body rectangle's four corners per pose: (n, 4, 2) in mm."""
    hl, hw = length_mm / 2.0, width_mm / 2.0
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    c, s = np.cos(theta_rad)[:, None], np.sin(theta_rad)[:, None]
    xs = x_mm[:, None] + c * local[:, 0] - s * local[:, 1]
    ys = y_mm[:, None] + s * local[:, 0] + c * local[:, 1]
    return np.stack([xs, ys], axis=2)


def swept_clearance(obstacles: list[Obstacle], x_mm: np.ndarray, y_mm: np.ndarray,
                    theta_rad: np.ndarray, length_mm: float, width_mm: float,
                    near_mm: float) -> np.ndarray:
    """Clearance (mm) of the body swept from each pose to the next ((n,) for n poses; the
    last pose alone), exact where the axle is within ``near_mm`` plus the body's circle of an
    obstacle; elsewhere the axle's distance less the circle's radius (a lower bound); inf
    with no obstacles."""
    import shapely

    n = len(x_mm)
    out = np.full(n, np.inf)
    if n == 0 or not obstacles:
        return out
    radius = math.hypot(length_mm, width_mm) / 2.0
    centre = distances_mm(obstacles, shapely.points(x_mm, y_mm))
    out = centre - radius
    close = np.flatnonzero(centre - radius < near_mm)
    if len(close) == 0:
        return out
    corners = body_corners(x_mm, y_mm, theta_rad, length_mm, width_mm)
    nxt = np.minimum(close + 1, n - 1)
    pts = np.concatenate([corners[close], corners[nxt]], axis=1)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    out[close] = distances_mm(obstacles, hulls)
    return out


def drive_program(text: str, layout: Layout, obstacles: list[Obstacle],
                  profile: RobotProfile, start: Pose, near_mm: float,
                  rng: np.random.Generator | None = None, max_s: float = 900.0) -> Drive:
    """Carry out the program ``text`` on a simulated robot of ``profile`` put down at
    ``start`` (mm, rad) in ``layout`` (its sonar on) and measure the swept body's clearance
    (exact within ``near_mm``)."""
    from interpreter import parse, run
    from protocol.dispatch import Stuck, drive
    from protocol.in_process import SimHandle
    from robot.sim import SimRobot
    from robot.status import Status

    robot = SimRobot(profile, rng if rng is not None else np.random.default_rng(0),
                     start_pose=start, obstacles=layout.to_obstacles(),
                     rest_row_period_s=0.0)
    stuck = None
    try:
        drive(SimHandle(1, robot), run(parse(text, "<plan>")), max_s)
    except Stuck as exc:
        stuck = str(exc)
    assert robot.telemetry is not None
    cols = robot.telemetry.columns()
    x, y, t = cols["true_x_mm"], cols["true_y_mm"], cols["true_theta_rad"]
    g = profile.geometry
    clearance = swept_clearance(obstacles, x, y, t, g.body_length_mm, g.body_width_mm, near_mm)
    flagged = bool(np.any((cols["status"].astype(np.int64) & int(Status.OBSTACLE)) != 0))
    return Drive(x, y, t, cols["active_seq"].astype(np.int64), clearance, robot.true_pose,
                 stuck, flagged, robot.time_s)
