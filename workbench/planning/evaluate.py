"""Measuring the planner on many start and goal pairs (the tests and
``benchmarks/bench_planning.py``).

For each pair: plan it, drive the written program the way ``workbench run`` does (a
``Session`` with a ``SimHandle``, the layout's obstacles for the sonar) with the ideal profile
and with the paper profile (seeded), and measure each drive's body against the layout. The
clearance here is measured independently of the planner's own check: points every 5 mm
around the body's rectangle at every tick, their distance to the obstacles by shapely. The
path length is compared with the shortest path on a fine grid (:class:`Grid`).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robot.units import cm_to_mm, mm_to_cm, rad_to_deg
from workbench.planning.errors import PlanError
from workbench.planning.poses import EndPose
from workbench.planning.shapes import Obstacle, bounds_mm, distances_mm

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from workbench.layout.model import Layout
    from workbench.planning.planner import Plan, PlanRequest
    from workbench.planning.visibility import Roadmap

OUTLINE_STEP_MM = 5.0


def random_poses(obstacles: list[Obstacle], rng: np.random.Generator, count: int,
                 keep_mm: float, bounds: tuple[float, float, float, float]) -> list[EndPose]:
    """``count`` poses on whole cm and whole degrees, uniform in ``bounds`` (mm), each at least
    ``keep_mm`` from every obstacle and outside the solid ones."""
    import shapely

    solid = [ob for ob in obstacles if ob.core.geom_type != "LineString"]
    out: list[EndPose] = []
    x0, y0, x1, y1 = bounds
    while len(out) < count:
        x = rng.integers(math.ceil(mm_to_cm(x0)), math.floor(mm_to_cm(x1)), size=64)
        y = rng.integers(math.ceil(mm_to_cm(y0)), math.floor(mm_to_cm(y1)), size=64)
        t = rng.integers(-180, 180, size=64)
        pts = shapely.points(cm_to_mm(x), cm_to_mm(y))
        ok = distances_mm(obstacles, pts) >= keep_mm
        for ob in solid:
            ok &= ~shapely.contains(ob.grown(0.0), pts)
        for k in np.flatnonzero(ok):
            if len(out) < count:
                out.append(EndPose(f"p{len(out)}", float(x[k]), float(y[k]), float(t[k])))
    return out


def outline_points(length_mm: float, width_mm: float, step_mm: float = OUTLINE_STEP_MM
                   ) -> np.ndarray:
    """Points every ``step_mm`` around a rectangle centred at the origin: (k, 2) mm."""
    hl, hw = length_mm / 2.0, width_mm / 2.0
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    pts = []
    for a, b in itertools.pairwise(corners):
        n = max(1, math.ceil(np.hypot(*(b - a)) / step_mm))
        s = np.arange(n) / n
        pts.append(a + s[:, None] * (b - a))
    return np.vstack(pts)


def body_clearance_mm(obstacles: list[Obstacle], x_mm: np.ndarray, y_mm: np.ndarray,
                      theta_rad: np.ndarray, length_mm: float, width_mm: float) -> float:
    """The smallest distance (mm) of the body's outline, at any of the poses, to an obstacle
    (0 when it touches or crosses one). Only poses that can hold the smallest are measured
    point by point: the body lies within its circle and holds the circle of half its width,
    so a pose whose axle is farther than the circle's radius beyond the nearest axle distance
    less half the width cannot."""
    import shapely

    if not obstacles or len(x_mm) == 0:
        return math.inf
    radius = math.hypot(length_mm, width_mm) / 2.0
    centre = distances_mm(obstacles, shapely.points(x_mm, y_mm))
    best_possible = float(np.min(centre)) - min(length_mm, width_mm) / 2.0
    close = np.flatnonzero(centre - radius <= best_possible + 1.0)
    local = outline_points(length_mm, width_mm)
    c, s = np.cos(theta_rad[close]), np.sin(theta_rad[close])
    xs = x_mm[close, None] + c[:, None] * local[:, 0] - s[:, None] * local[:, 1]
    ys = y_mm[close, None] + s[:, None] * local[:, 0] + c[:, None] * local[:, 1]
    d = distances_mm(obstacles, shapely.points(xs.ravel(), ys.ravel()))
    inside = np.zeros(len(d), dtype=bool)
    for ob in obstacles:
        if ob.core.geom_type != "LineString":
            inside |= shapely.contains_xy(ob.grown(0.0), xs.ravel(), ys.ravel())
    d[inside] = 0.0
    return float(np.min(d))


@dataclass(frozen=True)
class RunOutcome:
    """One drive of a plan's program: the body's smallest clearance (mm), the end pose's
    distance (mm) and heading error (degrees) from the goal, and whether the robot came to
    rest within the time allowed (False: the sonar held it, say)."""

    clearance_mm: float
    end_error_mm: float
    end_error_deg: float
    finished: bool


def drive_session(text: str, layout: Layout, profile: RobotProfile, start: EndPose,
                  goal: EndPose, seed: int, max_s: float, recorder: Any = None
                  ) -> tuple[RunOutcome, np.ndarray]:
    """Drive the program ``text`` as ``workbench run`` does (robot 1, simulated, its random
    stream from ``seed``) and measure it; also returns the trajectory (n, 3): x_mm, y_mm,
    theta_rad. ``recorder``: a ``SessionRecorder`` to attach to the session (the caller
    closes it)."""
    from interpreter import parse, run
    from protocol.in_process import SimHandle, robot_rng
    from robot.sim import SimRobot
    from workbench.planning.shapes import layout_obstacles
    from workbench.session import Session, SessionTimeout

    robot = SimRobot(profile, robot_rng(seed, 1), start_pose=start.pose_mm,
                     obstacles=layout.to_obstacles())  # at rest: a row a second is enough
    session = Session({1: SimHandle(1, robot)}, period_s=profile.timing.control_period_s,
                      max_s=max_s, layout=layout)
    if recorder is not None:
        recorder.attach(session)
    finished = True
    try:
        session.execute(run(parse(text, "<plan>")))
    except SessionTimeout:
        finished = False
    assert robot.telemetry is not None
    cols = robot.telemetry.columns()
    x, y, t = cols["true_x_mm"], cols["true_y_mm"], cols["true_theta_rad"]
    g = profile.geometry
    clearance = body_clearance_mm(layout_obstacles(layout), x, y, t, g.body_length_mm,
                                  g.body_width_mm)
    gx, gy, gt = goal.pose_mm
    ex, ey, et = robot.true_pose
    d_deg = abs(rad_to_deg((et - gt + math.pi) % (2 * math.pi) - math.pi))
    outcome = RunOutcome(clearance, math.hypot(ex - gx, ey - gy), d_deg, finished)
    return outcome, np.stack([x, y, t], axis=1)


@dataclass(frozen=True)
class PairResult:
    """One start and goal: the plan (None with ``error`` when planning failed), its planning
    time (s), its program's length and the grid's shortest (mm), and the drives."""

    start: EndPose
    goal: EndPose
    error: str | None
    plan_s: float
    length_mm: float
    grid_mm: float
    legs: int
    changes: int
    ideal: RunOutcome | None
    paper: RunOutcome | None


def evaluate_pair(request: PlanRequest, roadmap: Roadmap, grid_mm: float,
                  ideal: RobotProfile, paper: RobotProfile | None, seed: int) -> PairResult:
    """Plan one pair and drive its program with ``ideal`` and (if given) ``paper``."""
    from workbench.planning.planner import plan

    t0 = time.perf_counter()
    try:
        result: Plan = plan(request, roadmap)
    except PlanError as exc:
        return PairResult(request.start, request.goal, str(exc), time.perf_counter() - t0,
                          math.nan, grid_mm, 0, 0, None, None)
    plan_s = time.perf_counter() - t0
    max_s = 3.0 * result.drive.time_s + 30.0
    ideal_run, _ = drive_session(result.text, request.layout, ideal, request.start,
                                 request.goal, seed, max_s)
    paper_run = None
    if paper is not None:
        paper_run, _ = drive_session(result.text, request.layout, paper, request.start,
                                     request.goal, seed, max_s)
    return PairResult(request.start, request.goal, None, plan_s, result.length_mm, grid_mm,
                      len(result.legs), len(result.changes), ideal_run, paper_run)


def layout_bounds(layout: Layout, obstacles: list[Obstacle]) -> tuple[float, float, float,
                                                                      float]:
    """The box (mm) around the obstacles and the layout's poses."""
    poses = [(cm_to_mm(p.x_cm), cm_to_mm(p.y_cm)) for p in layout.poses.values()]
    return bounds_mm(obstacles, *poses)
