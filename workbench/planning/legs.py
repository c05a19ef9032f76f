"""From waypoints to the reference lines of a program: whole cm and degrees, speeds, exits.

The robot language carries whole numbers only (cm, degrees), so every leg becomes the line
through its end waypoint (rounded to whole cm) at its heading rounded to a whole degree: a
GO with that frame and an exit before the corner, or a STOP at a corner where the robot must
rest and spin, or the final STOP at the goal. Rounding the heading turns the line about its
end by up to half a degree, so the leg's start moves sideways by up to 0.87 % of its length;
the corner where two legs meet is the intersection of their lines. :func:`build_legs` works
all of that out and measures each leg's reference line against the layout.

Speeds: a leg is driven at the planned speed unless a corner at either end needs less
(:func:`workbench.planning.corners.fastest_speed` for the corner's turn and the deviation
budget, or a cap the checker set). The speed the robot really has at a corner is lower near
rest points (the start, a stop, the goal): it speeds up and slows down at the profile's
``path_decel_mm_s2``; the exit comes from the rule at that speed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from robot.frames import Pose
from robot.units import cm_to_mm, deg_to_rad, mm_to_cm, rad_to_deg, wrap_deg
from workbench.planning.corners import exit_rule, fastest_speed
from workbench.planning.shapes import Obstacle, nearest_obstacle
from workbench.planning.simplify import line_intersection

if TYPE_CHECKING:
    from robot.profile import RobotProfile

SPEED_STEP_MM_S = 100.0
"""Corner speeds are whole hundreds of mm/s (the rule's table)."""

DRIVE, STOP, GOAL = "drive", "stop", "goal"
"""How a leg ends: driven through its corner, at rest at its corner (then SPIN), or at the
goal."""


@dataclass
class Draft:
    """The planner's choices, which its check may change: the waypoints (mm; start first,
    goal last, corners on whole cm), the planned speed, per-corner speed caps and the corners
    where the robot stops and spins. Corner k is ``waypoints_mm[k]``, 1 <= k < len - 1."""

    start: Pose
    goal: Pose
    waypoints_mm: np.ndarray
    speed_mm_s: float
    budget_mm: float
    caps: dict[int, float] = field(default_factory=dict)
    stops: set[int] = field(default_factory=set)

    @property
    def corners(self) -> range:
        return range(1, len(self.waypoints_mm) - 1)


@dataclass(frozen=True)
class Leg:
    """One reference line of the program. ``index`` 1..n; ``origin_cm`` the frame origin (the
    waypoint the leg ends at), ``heading_deg`` its heading; ``end`` one of DRIVE, STOP, GOAL;
    ``exit_cm`` the GO's exit (DRIVE only); ``turn_deg`` the turn at its end (0 at the goal);
    ``reference_mm`` (k, 2) the line as the robot follows it, from where it enters to where
    it leaves; ``clearance_mm`` how far the body's circle stays from the nearest obstacle
    (``nearest``) along it."""

    index: int
    origin_cm: tuple[int, int]
    heading_deg: int
    speed_mm_s: float
    end: str
    exit_cm: int | None
    turn_deg: int
    corner_speed_mm_s: float
    exit_before_mm: float
    reference_mm: np.ndarray
    length_mm: float
    clearance_mm: float
    nearest: Obstacle | None


def leg_headings(waypoints_mm: np.ndarray) -> list[int]:
    """Whole-degree heading of each leg (n legs for n + 1 waypoints)."""
    d = np.diff(waypoints_mm, axis=0)
    return [round(wrap_deg(rad_to_deg(math.atan2(dy, dx)))) for dx, dy in d]


def corner_turns(headings_deg: list[int]) -> list[int]:
    """Turn at each corner, whole degrees; index k - 1 for corner k."""
    return [int(wrap_deg(b - a)) for a, b in itertools.pairwise(headings_deg)]


def _unit(deg: float) -> np.ndarray:
    return np.array([math.cos(deg_to_rad(deg)), math.sin(deg_to_rad(deg))])


def _project(point: np.ndarray, origin: np.ndarray, heading_deg: float) -> np.ndarray:
    u = _unit(heading_deg)
    return origin + np.dot(point - origin, u) * u


def corner_speeds(draft: Draft, turns: list[int], speeds: list[float]) -> dict[int, float | None]:
    """The fastest speed at each corner that keeps its deviation within the budget and its
    cap; None where the robot must stop."""
    out: dict[int, float | None] = {}
    for k in draft.corners:
        cap = min(draft.speed_mm_s, draft.caps.get(k, math.inf))
        allowed = [v for v in speeds if v <= cap]
        out[k] = None if k in draft.stops else fastest_speed(turns[k - 1], draft.budget_mm,
                                                                allowed)
    return out


def _speed_grid(speed_mm_s: float, profile: RobotProfile) -> list[float]:
    lo = profile.motion.speed_min_mm_s
    grid = [v for v in np.arange(lo, speed_mm_s, SPEED_STEP_MM_S)]
    return [float(v) for v in grid] + [float(speed_mm_s)]


def _at_corner_speed(s_mm: np.ndarray, k: int, rests: list[int], leg_speed: float,
                     accel_mm_s2: float) -> float:
    """The speed the robot has at corner k: the leg's, or less near the rest points."""
    before = max(r for r in rests if r < k)
    after = min(r for r in rests if r > k)
    v_up = math.sqrt(2.0 * accel_mm_s2 * (s_mm[k] - s_mm[before]))
    v_down = math.sqrt(2.0 * accel_mm_s2 * (s_mm[after] - s_mm[k]))
    return min(leg_speed, v_up, v_down)


def build_legs(draft: Draft, profile: RobotProfile, obstacles: list[Obstacle],
               body_radius_mm: float) -> list[Leg]:
    """The program's legs for ``draft``: frames, speeds, exits and measured clearances."""
    import shapely

    wp = draft.waypoints_mm
    n = len(wp) - 1
    headings = leg_headings(wp)
    turns = corner_turns(headings)
    speeds = _speed_grid(draft.speed_mm_s, profile)
    allowed = corner_speeds(draft, turns, speeds)
    stops = {k for k, v in allowed.items() if v is None}
    leg_speed = []
    for i in range(1, n + 1):
        v = draft.speed_mm_s
        for k in (i - 1, i):
            cap = allowed.get(k)
            if cap is not None:
                v = min(v, cap)
        leg_speed.append(float(v))
    lengths = np.hypot(*np.diff(wp, axis=0).T)
    s_mm = np.concatenate([[0.0], np.cumsum(lengths)])
    rests = sorted({0, n} | stops)
    accel = profile.motion.path_decel_mm_s2
    legs: list[Leg] = []
    prev_end = wp[0]
    for i in range(1, n + 1):
        origin = cm_to_mm(np.round(mm_to_cm(wp[i])))
        heading = headings[i - 1]
        entry = _project(prev_end, origin, heading)
        end_kind = GOAL if i == n else STOP if i in stops else DRIVE
        exit_cm: int | None = None
        turn = 0 if i == n else turns[i - 1]
        exit_point = origin
        v_corner = 0.0
        before = 0.0
        if end_kind == DRIVE:
            nxt_origin = cm_to_mm(np.round(mm_to_cm(wp[i + 1])))
            x = line_intersection(origin, _unit(heading), nxt_origin, _unit(headings[i]))
            near = 0.3 * min(lengths[i - 1], lengths[i])
            if turn != 0 and x is not None and np.hypot(*(x - origin)) <= near:
                exit_point = x
            v_corner = _at_corner_speed(s_mm, i, rests, leg_speed[i - 1], accel)
            before = min(exit_rule(turn, v_corner)[0], 0.5 * lengths[i - 1])
            x_corner = float(np.dot(exit_point - origin, _unit(heading)))
            exit_cm = round(mm_to_cm(x_corner - before))
        reference = np.array([prev_end, entry, exit_point])
        line = shapely.linestrings(reference)
        nearest, dist = nearest_obstacle(obstacles, line)
        legs.append(Leg(
            index=i, origin_cm=(round(mm_to_cm(origin[0])), round(mm_to_cm(origin[1]))),
            heading_deg=heading, speed_mm_s=leg_speed[i - 1], end=end_kind, exit_cm=exit_cm,
            turn_deg=turn, corner_speed_mm_s=v_corner, exit_before_mm=before,
            reference_mm=reference, length_mm=float(lengths[i - 1]),
            clearance_mm=dist - body_radius_mm, nearest=nearest))
        prev_end = exit_point
    return legs
