"""Plan a path through a layout and write it as a checked robot program.

:func:`plan` runs the whole method of ``docs/planning.md``:

1. check the start and the goal (inside an obstacle? nearer than the body's circle plus the
   clearance?);
2. the shortest path for the body's circle plus the clearance (:class:`Roadmap`, a
   visibility graph), or a one-line reason why there is none;
3. fewer legs (:func:`simplify`), corners rounded to whole cm;
4. the legs: frames, speeds and exit distances from the measured corner rule
   (:mod:`workbench.planning.corners`);
5. the program text, driven in the simulator with the sonar on (:func:`drive_program`,
   the profile without its error sources); if the swept body comes nearer than
   :data:`ACCEPT_SHARE` of the clearance to an obstacle, gets stuck, or ends off the goal,
   the planner changes the draft (a corner slower, a stop and spin at a corner, an extra
   waypoint on a long leg) and drives it again, and says what it changed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from robot.units import cm_to_mm, mm_to_cm
from workbench.planning.check import Drive, drive_program
from workbench.planning.corners import TURNS_DEG, exit_rule
from workbench.planning.diagnose import check_pose, path_length_mm, unreachable
from workbench.planning.errors import PlanCheckError, PlanError
from workbench.planning.legs import STOP, Draft, Leg, build_legs
from workbench.planning.poses import EndPose
from workbench.planning.program import program_lines, waypoint_name
from workbench.planning.shapes import Obstacle, distances_mm, layout_obstacles, nearest_obstacle
from workbench.planning.simplify import simplify
from workbench.planning.visibility import Roadmap

if TYPE_CHECKING:
    from robot.frames import Pose
    from robot.profile import RobotProfile
    from workbench.layout.model import Layout

BUDGET_SHARE = 0.35
"""Share of the clearance a corner's deviation may use (the exit rule's budget)."""
ACCEPT_SHARE = 0.55
"""The simulated body must keep this share of the clearance from every obstacle."""
LEG_SHARE_MM = 2.0
"""A leg's reference line may keep this much less than the clearance (whole-cm round-off)
before the planner splits it with an extra waypoint."""
END_TOLERANCE_MM = 8.0
END_TOLERANCE_DEG = 0.8
"""The simulated drive must end this near the goal (the measure asks 1 cm and 1 degree)."""
MIN_SPLIT_MM = 600.0
"""Legs shorter than this are not split."""
MERGE_MAX_TURN_DEG = 60.0
"""Largest corner the simplification makes out of a run of small ones."""
FIX_ROUNDS = 40
BLAME_RADIUS_MM = 1000.0
"""A problem this near a corner is put down to that corner."""
MARGIN_MM = 10.0
"""The graph's nodes keep this much more than the clearance (room for rounding to cm)."""


@dataclass(frozen=True)
class PlanRequest:
    """What to plan: ``layout`` (``layout_path`` for messages and the header), the start
    and the goal, the robot's profile (its body, speeds, controller), the clearance (cm) and
    the cruise speed (mm/s; None: the profile's default)."""

    layout: Layout
    layout_path: str
    start: EndPose
    goal: EndPose
    profile: RobotProfile
    profile_name: str
    clearance_cm: float = 10.0
    speed_mm_s: float | None = None
    output: str | None = None
    """Where the program will be written (for the header's command lines), if anywhere."""

    @property
    def body_radius_mm(self) -> float:
        """Radius of the circle around the body's rectangle (centred on the axle)."""
        g = self.profile.geometry
        return math.hypot(g.body_length_mm, g.body_width_mm) / 2.0

    @property
    def clearance_mm(self) -> float:
        return cm_to_mm(self.clearance_cm)

    @property
    def cruise_mm_s(self) -> float:
        return (self.speed_mm_s if self.speed_mm_s is not None
                else self.profile.motion.speed_default_mm_s)

    def command(self) -> str:
        """The ``workbench plan`` command line that makes this plan."""
        words = ["workbench plan", self.layout_path, "--from", self.start.words(),
                 "--to", self.goal.words()]
        if self.profile_name != "ideal":
            words += ["--robot-profile", self.profile_name]
        if self.clearance_cm != 10.0:
            words += ["--clearance", f"{self.clearance_cm:g}"]
        if self.speed_mm_s is not None:
            words += ["--speed", f"{self.speed_mm_s:g}"]
        if self.output is not None:
            words += ["-o", self.output]
        return " ".join(words)


@dataclass(frozen=True)
class Plan:
    """A checked plan: the shortest path (``path_mm``), the waypoints of the program
    (``waypoints_mm``, start and goal included), its legs, the program ``text``, the check's
    drive, what the check made the planner change, and the roadmap (grown obstacles)."""

    request: PlanRequest
    path_mm: np.ndarray
    waypoints_mm: np.ndarray
    legs: list[Leg]
    text: str
    drive: Drive
    changes: list[str]
    roadmap: Roadmap = field(repr=False)

    @property
    def length_mm(self) -> float:
        """Length of the program's path through its waypoints."""
        return path_length_mm(self.waypoints_mm)

    @property
    def shortest_mm(self) -> float:
        """Length of the visibility graph's shortest path."""
        return path_length_mm(self.path_mm)


def legs_text(count: int) -> str:
    """``1 leg``, ``3 legs``."""
    return f"{count} leg{'' if count == 1 else 's'}"


def build_roadmap(request: PlanRequest, obstacles: list[Obstacle] | None = None) -> Roadmap:
    """The visibility graph for the request's layout, body and clearance (reusable for other
    starts and goals with the same layout, profile body and clearance)."""
    obs = obstacles if obstacles is not None else layout_obstacles(request.layout)
    return Roadmap.build(obs, request.body_radius_mm + request.clearance_mm, MARGIN_MM)


def _check_request(request: PlanRequest) -> None:
    m = request.profile.motion
    v = request.cruise_mm_s
    if not (m.speed_min_mm_s <= v <= m.speed_max_mm_s) or not math.isfinite(v):
        raise PlanError(f"--speed {v:g}: must lie in {m.speed_min_mm_s:g}..{m.speed_max_mm_s:g}"
                        " mm/s (the robot's VELOCITY range)")
    c = request.clearance_cm
    if not (math.isfinite(c) and 0.0 <= c <= 200.0):
        raise PlanError(f"--clearance {c:g}: must lie in 0..200 cm")


def _max_merge_turn(speed_mm_s: float, budget_mm: float) -> float:
    best = 0.0
    for t in TURNS_DEG:
        if t <= MERGE_MAX_TURN_DEG and exit_rule(t, speed_mm_s)[1] <= budget_mm:
            best = t
    return max(best, 5.0)


def _seq_legs(text: str) -> dict[int, int]:
    """Which leg each slow command of the program belongs to (its sequence number, 1 for the
    first slow command): a VELOCITY or the first SPIN to the leg after it, a GO or STOP to its
    own leg, a SPIN after a STOP to that STOP's leg."""
    from interpreter import parse, run
    from robot import commands as c

    out: dict[int, int] = {}
    pending: list[int] = []
    seq = 0
    leg = 0
    after_stop = False
    for _, command in run(parse(text, "<plan>")):
        if not command.slow:
            continue
        seq += 1
        if isinstance(command, c.Go | c.GoRel | c.Stop):
            leg += 1
            out[seq] = leg
            for s in pending:
                out[s] = leg
            pending = []
            after_stop = isinstance(command, c.Stop)
        elif isinstance(command, c.Spin) and after_stop:
            out[seq] = leg
        else:
            pending.append(seq)
    for s in pending:
        out[s] = leg
    return out


def leg_clearances(drive: Drive, seq_to_leg: dict[int, int]) -> dict[int, float]:
    """The swept body's smallest clearance (mm) per leg of a drive."""
    out: dict[int, float] = {}
    for s, leg in seq_to_leg.items():
        mask = drive.seq == s
        if mask.any():
            out[leg] = min(out.get(leg, math.inf), float(np.min(drive.clearance_mm[mask])))
    return out


class _Planner:
    """One planning run: the draft and the changes made to it."""

    def __init__(self, request: PlanRequest, roadmap: Roadmap | None) -> None:
        self.request = request
        self.obstacles = (roadmap.obstacles if roadmap is not None
                          else layout_obstacles(request.layout))
        self.roadmap = roadmap
        self.changes: list[str] = []
        self.radius = request.body_radius_mm
        self.clearance = request.clearance_mm
        self.nominal = request.profile.error_free()
        self.shortest_mm = math.nan
        self.kept_low: set[int] = set()  # legs whose low clearance a split does not mend

    def path(self) -> np.ndarray:
        r = self.request
        check_pose(self.obstacles, r.start, "start", self.radius, self.clearance)
        check_pose(self.obstacles, r.goal, "goal", self.radius, self.clearance)
        if self.roadmap is None:
            self.roadmap = build_roadmap(r, self.obstacles)
        path = self.roadmap.shortest_path(r.start.pose_mm[:2], r.goal.pose_mm[:2])
        if path is None:
            raise unreachable(self.obstacles, r.start, r.goal, self.radius, self.clearance,
                              MARGIN_MM)
        self.shortest_mm = path_length_mm(path)
        return path

    def draft(self, path: np.ndarray) -> Draft:
        r = self.request
        budget = BUDGET_SHARE * self.clearance
        assert self.roadmap is not None
        simple = simplify(path, self.roadmap.slack, _max_merge_turn(r.cruise_mm_s, budget))
        wp = simple.copy()
        for k in range(1, len(wp) - 1):
            wp[k] = self.round_corner(wp[k])
        wp[-1] = cm_to_mm(np.round(mm_to_cm(wp[-1])))
        return Draft(r.start.pose_mm, r.goal.pose_mm, wp, r.cruise_mm_s, budget)

    def round_corner(self, point_mm: np.ndarray) -> np.ndarray:
        """The whole-cm point next to ``point_mm`` (of the four around it) farthest from the
        obstacles."""
        import shapely

        lo = cm_to_mm(np.floor(mm_to_cm(point_mm)))
        options = lo + np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]])
        d = distances_mm(self.obstacles, shapely.points(options))
        return options[int(np.argmax(d))]

    def name(self, k: int, n: int) -> str:
        return waypoint_name(k, n, self.request.start.name, self.request.goal.name)

    def split_long_legs(self, draft: Draft, legs: list[Leg]) -> bool:
        """Split the first leg whose reference line keeps less than the clearance (the
        heading's round-off turned it) with an extra waypoint halfway; True if one was."""
        n = len(draft.waypoints_mm) - 1
        for leg in legs:
            if (leg.clearance_mm < self.clearance - LEG_SHARE_MM
                    and leg.length_mm >= MIN_SPLIT_MM and leg.index not in self.kept_low):
                i = leg.index
                halfway_mm = (draft.waypoints_mm[i - 1] + draft.waypoints_mm[i]) / 2.0
                mid = cm_to_mm(np.round(mm_to_cm(halfway_mm)))
                trial = Draft(draft.start, draft.goal,
                              np.insert(draft.waypoints_mm, i, mid, axis=0), draft.speed_mm_s,
                              draft.budget_mm)
                halves = build_legs(trial, self.nominal, self.obstacles, self.radius)[i - 1:i + 1]
                if min(h.clearance_mm for h in halves) <= leg.clearance_mm + 1.0:
                    self.kept_low.add(i)  # the round-off is at its ends: splitting won't help
                    continue
                self._shift(draft, i)
                self.kept_low = {k + (k >= i) for k in self.kept_low}
                draft.waypoints_mm = trial.waypoints_mm
                self.changes.append(
                    f"leg {i} ({self.name(i - 1, n)} -> {self.name(i, n)}): an extra waypoint "
                    f"halfway, at ({mm_to_cm(mid[0]):g}, {mm_to_cm(mid[1]):g}): with its heading "
                    f"rounded to {leg.heading_deg} deg the line kept only "
                    f"{mm_to_cm(leg.clearance_mm):.1f} cm")
                return True
        return False

    @staticmethod
    def _shift(draft: Draft, index: int) -> None:
        """Renumber caps and stops for a waypoint inserted before ``index``."""
        draft.caps = {k + (k >= index): v for k, v in draft.caps.items()}
        draft.stops = {k + (k >= index) for k in draft.stops}

    def fix(self, draft: Draft, legs: list[Leg], drive: Drive, problem: str, at: int | None
            ) -> None:
        """Change the draft for a problem near tick ``at`` (None: at the end)."""
        n = len(draft.waypoints_mm) - 1
        drivable = [k for k in draft.corners if legs[k - 1].end != STOP]
        if at is None:
            if not drivable:
                raise PlanCheckError(f"{problem}, and no corner is left to stop at")
            k = max(drivable)
            reason = problem
        else:
            p = np.array([drive.x_mm[at], drive.y_mm[at]])
            near = [(float(np.hypot(*(draft.waypoints_mm[k] - p))), k) for k in drivable]
            near = [(d, k) for d, k in near if d <= BLAME_RADIUS_MM]
            if not near:
                raise PlanCheckError(
                    f"{problem} at ({mm_to_cm(p[0]):.1f}, {mm_to_cm(p[1]):.1f}) cm, away from any "
                    "corner the planner could slow down or stop at")
            k = min(near)[1]
            reason = problem
        speed = min(legs[k - 1].speed_mm_s, legs[k].speed_mm_s)
        lower = speed - 100.0
        name = self.name(k, n)
        turn = legs[k - 1].turn_deg
        if at is not None and lower >= self.request.profile.motion.speed_min_mm_s:
            draft.caps[k] = lower
            self.changes.append(f"corner {name} (turn {turn:+d} deg): {lower:.0f} mm/s instead "
                                f"of {speed:.0f} ({reason} at {speed:.0f})")
        else:
            draft.stops.add(k)
            self.changes.append(f"corner {name} (turn {turn:+d} deg): stop and spin there "
                                f"({reason} at {speed:.0f} mm/s)")

    def time_allowed_s(self, draft: Draft) -> float:
        """Simulated time after which the drive counts as stuck: twice the path at the
        slowest speed, plus half a minute for spins and ramps."""
        slowest = self.request.profile.motion.speed_min_mm_s
        return 2.0 * path_length_mm(draft.waypoints_mm) / slowest + 30.0

    def judge(self, drive: Drive) -> tuple[str, int | None] | None:
        """What is wrong with a drive (message, tick index or None for the end), or None."""
        if drive.stuck is not None:
            why = "the sonar stopped the robot" if drive.obstacle_flag else "the robot stuck"
            return why, len(drive.x_mm) - 1
        accept = ACCEPT_SHARE * self.clearance
        if drive.min_clearance_mm < accept:
            k = int(np.argmin(drive.clearance_mm))
            p = (drive.x_mm[k], drive.y_mm[k])
            from shapely.geometry import Point

            ob, _ = nearest_obstacle(self.obstacles, Point(p))
            what = ob.describe() if ob is not None else "an obstacle"
            return (f"the body came within {mm_to_cm(drive.min_clearance_mm):.1f} cm of {what}", k)
        d, t = drive.end_error(self.request.goal.pose_mm)
        if d > END_TOLERANCE_MM or t > END_TOLERANCE_DEG:
            return f"the robot ended {mm_to_cm(d):.1f} cm and {t:.1f} deg off the goal", None
        return None

    def run(self) -> Plan:
        path = self.path()
        draft = self.draft(path)
        r = self.request
        for _ in range(FIX_ROUNDS):
            legs = build_legs(draft, self.nominal, self.obstacles, self.radius)
            if self.split_long_legs(draft, legs):
                continue
            text = self.text(draft, legs, None, None)
            drive = drive_program(text, r.layout, self.obstacles, self.nominal, r.start.pose_mm,
                                  near_mm=2.0 * self.clearance + 100.0,
                                  max_s=self.time_allowed_s(draft))
            problem = self.judge(drive)
            if problem is None:
                final = self.text(draft, legs, drive, leg_clearances(drive, _seq_legs(text)))
                assert self.roadmap is not None
                return Plan(r, path, draft.waypoints_mm.copy(), legs, final, drive,
                            list(self.changes), self.roadmap)
            self.fix(draft, legs, drive, *problem)
        raise PlanCheckError(f"no program passed the check after {FIX_ROUNDS} changes "
                             f"(last: {self.changes[-1] if self.changes else 'none'})")

    def text(self, draft: Draft, legs: list[Leg], drive: Drive | None,
             driven: dict[int, float] | None) -> str:
        r = self.request
        header = self.header(draft, legs, drive)
        lines = program_lines(
            legs, start_heading_deg=r.start.theta_deg, goal_heading_deg=r.goal.theta_deg,
            start_name=r.start.name, goal_name=r.goal.name,
            start_xy_cm=(r.start.x_cm, r.start.y_cm), header=header, driven_mm=driven)
        return "\n".join(lines) + "\n"

    def header(self, draft: Draft, legs: list[Leg], drive: Drive | None) -> list[str]:
        r = self.request
        g = r.profile.geometry
        lines = [
            f"A path from {r.start.describe()} to {r.goal.describe()}",
            f"through {r.layout_path}" + (f" ({r.layout.name})" if r.layout.name else "") + ".",
            f"Made by: {r.command()}",
            f"Robot: profile {r.profile_name}, body {mm_to_cm(g.body_length_mm):g} x "
            f"{mm_to_cm(g.body_width_mm):g} cm (its circle {mm_to_cm(2 * self.radius):.1f} cm "
            f"across); clearance {r.clearance_cm:g} cm.",
            f"{legs_text(len(legs))}, {mm_to_cm(path_length_mm(draft.waypoints_mm)):.1f} cm (the "
            f"shortest path for the body and clearance is {mm_to_cm(self.shortest_mm):.1f} cm).",
        ]
        if drive is not None:
            d, t = drive.end_error(r.goal.pose_mm)
            lines.append(f"Checked in simulation (sonar on, no error sources): the body keeps "
                         f"{mm_to_cm(drive.min_clearance_mm):.1f} cm or more from every obstacle")
            lines.append(f"and ends {mm_to_cm(d):.1f} cm and {t:.1f} deg off the goal after "
                         f"{drive.time_s:.1f} s.")
        if self.changes:
            lines.append("The check made the planner change:")
            lines += [f"  - {c}" for c in self.changes]
        if r.start.from_layout:
            lines.append(f"Run it: workbench run {r.output or 'FILE'} --layout {r.layout_path} "
                         f"--start {r.start.name}")
        else:
            lines.append("Put the robot down at the start first (or add --run to the command "
                         "above).")
        lines.append("")
        return lines


def plan(request: PlanRequest, roadmap: Roadmap | None = None) -> Plan:
    """Plan, write and check a program for ``request`` (see the module's docstring). Raises
    :class:`PlanError` subclasses with one-line messages: the start or goal blocked, no way
    between them, or no program that passes the check. ``roadmap``: a graph from
    :func:`build_roadmap` for the same layout, body and clearance, to save building it."""
    _check_request(request)
    planner = _Planner(request, roadmap)
    return planner.run()


def plan_words(layout: Layout, layout_name: str, start: str, goal: str,
               profile: RobotProfile, profile_name: str, *, clearance_cm: float = 10.0,
               speed_mm_s: float | None = None, output: str | None = None,
               here: Pose | None = None, start_option: str = "--from",
               goal_option: str = "--to") -> Plan:
    """Plan from words as a person types them (``dock``, ``"100 50 90"``, ``HERE``): the
    command line's and the console's way in."""
    from workbench.planning.poses import parse_pose

    request = PlanRequest(
        layout=layout, layout_path=layout_name,
        start=parse_pose(start, layout, start_option, "start", layout_name, here),
        goal=parse_pose(goal, layout, goal_option, "goal", layout_name, here),
        profile=profile, profile_name=profile_name, clearance_cm=clearance_cm,
        speed_mm_s=speed_mm_s, output=output)
    return plan(request)
