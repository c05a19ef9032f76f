"""What a recording draws, as pure numpy geometry (no rerun here).

Inputs are in the robot's units (mm, radians) or the layout's (cm); outputs are in cm, the
unit of every ``world/`` entity of a recording.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from robot import commands as c
from robot.commands import Command
from robot.frames import Pose, compose, to_frame
from robot.units import deg_to_rad, mm_to_cm

# ---------------------------------------------------------------------- layout


@dataclass
class LayoutDrawing:
    """A layout as drawable pieces, all in cm.

    ``walls``: every outline as a polyline (k, 2) (segments, polylines, polygons,
    rectangles, circles); ``pillar_xy`` (p, 2) and ``pillar_r`` (p,) for filling circles;
    ``label_xy`` (n, 2) with ``label_text``; ``pose_xy`` (m, 2), ``pose_dir`` (m, 2) unit
    vectors and ``pose_names`` for named poses.
    """

    walls: list[np.ndarray] = field(default_factory=list)
    pillar_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    pillar_r: np.ndarray = field(default_factory=lambda: np.zeros(0))
    label_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    label_text: list[str] = field(default_factory=list)
    pose_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    pose_dir: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    pose_names: list[str] = field(default_factory=list)


def layout_drawing(layout: object) -> LayoutDrawing:
    """Split a ``workbench.layout.Layout`` (items in cm) into drawable pieces; the outlines
    are the layout package's own (``workbench.layout.rerun_log.layout_strips``)."""
    from workbench.layout import Circle, Label, NamedPose
    from workbench.layout.rerun_log import layout_strips

    out = LayoutDrawing()
    out.walls = [np.array(s, dtype=np.float64).reshape(-1, 2)
                 for s in layout_strips(layout, units_per_cm=1.0)]  # type: ignore[arg-type]
    items = list(getattr(layout, "items", ()))
    pillars = [(it.x_cm, it.y_cm, it.radius_cm) for it in items if isinstance(it, Circle)]
    if pillars:
        arr = np.array(pillars, dtype=np.float64)
        out.pillar_xy, out.pillar_r = arr[:, :2], arr[:, 2]
    labels = [it for it in items if isinstance(it, Label)]
    if labels:
        out.label_xy = np.array([(it.x_cm, it.y_cm) for it in labels], dtype=np.float64)
        out.label_text = [it.text for it in labels]
    poses = [it for it in items if isinstance(it, NamedPose)]
    if poses:
        arr = np.array([(p.x_cm, p.y_cm, deg_to_rad(p.theta_deg)) for p in poses])
        out.pose_xy = arr[:, :2]
        out.pose_dir = np.column_stack([np.cos(arr[:, 2]), np.sin(arr[:, 2])])
        out.pose_names = [p.name for p in poses]
    return out


def drawing_points(d: LayoutDrawing) -> np.ndarray:
    """Every point a layout drawing reaches, (k, 2) cm (pillars by their bounding boxes)."""
    parts = [w.reshape(-1, 2) for w in d.walls] + [d.label_xy, d.pose_xy]
    if len(d.pillar_r):
        r = d.pillar_r[:, None]
        parts += [d.pillar_xy - r, d.pillar_xy + r]
    return np.concatenate(parts) if parts else np.zeros((0, 2))


# ---------------------------------------------------------------------- robots


def body_outlines(x_cm: np.ndarray, y_cm: np.ndarray, theta_rad: np.ndarray,
                  length_cm: float, width_cm: float) -> np.ndarray:
    """The robot body as a closed rectangle per pose: (n, 5, 2) in cm, centred on the axle
    midpoint, long side along the heading."""
    hl, hw = length_cm / 2.0, width_cm / 2.0
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    cos, sin = np.cos(theta_rad)[:, None], np.sin(theta_rad)[:, None]
    xs = x_cm[:, None] + cos * corners[None, :, 0] - sin * corners[None, :, 1]
    ys = y_cm[:, None] + sin * corners[None, :, 0] + cos * corners[None, :, 1]
    return np.stack([xs, ys], axis=-1)


def heading_vectors(theta_rad: np.ndarray, length_cm: float) -> np.ndarray:
    """Arrows of ``length_cm`` along each heading: (n, 2)."""
    return np.column_stack([np.cos(theta_rad), np.sin(theta_rad)]) * length_cm


class TrailSegments:
    """The path a robot has driven, handed out a new stretch at a time.

    Of the positions given to :meth:`extend`, a point is kept each time the distance
    travelled passes another multiple of ``step_cm``, and the newest position always; each
    call returns the stretch from the end of the previous one to the newest position, so
    that the stretches laid end to end are the whole trail. A recording sends each stretch
    once, as its own row (the viewer shows every row up to its time cursor), instead of the
    whole trail with every batch.
    """

    def __init__(self, step_cm: float = 1.0) -> None:
        self.step_cm = step_cm
        self._end: np.ndarray | None = None  # the newest position handed out
        self._travel_cm = 0.0  # along the trail, up to ``_end``

    def extend(self, x_cm: np.ndarray, y_cm: np.ndarray) -> np.ndarray:
        """Add positions (1-D arrays, cm, in time order); the new stretch, (k, 2) cm, from
        the previous stretch's end (k = 1 for the first position, 0 when nothing moved)."""
        n = len(x_cm)
        if n == 0:
            return np.zeros((0, 2))
        x, y = np.asarray(x_cm, dtype=np.float64), np.asarray(y_cm, dtype=np.float64)
        start = self._end
        prev_x, prev_y = (x[0], y[0]) if start is None else (start[0], start[1])
        steps = np.hypot(np.diff(x, prepend=prev_x), np.diff(y, prepend=prev_y))
        travel = np.cumsum(steps)
        travel += self._travel_cm
        bins = np.floor(travel / self.step_cm)
        keep = np.empty(n, dtype=bool)  # where the travel passes another step, and the end
        keep[0] = bins[0] > math.floor(self._travel_cm / self.step_cm)
        np.greater(bins[1:], bins[:-1], out=keep[1:])
        keep[-1] = True
        if start is None:
            keep[0] = True  # the very first position starts the trail
        self._end = np.array([x[-1], y[-1]])
        self._travel_cm = float(travel[-1])
        if start is not None and not steps.any():
            return np.zeros((0, 2))  # nothing moved
        k = int(np.count_nonzero(keep))
        first = 0 if start is None else 1
        out = np.empty((first + k, 2))
        if start is not None:
            out[0] = start
        out[first:, 0], out[first:, 1] = x[keep], y[keep]
        return out


# ---------------------------------------------------------------------- reference paths


@dataclass(frozen=True)
class PathLine:
    """One path frame's reference line in the reference frame, in mm: from where the robot
    enters the frame to its exit point (GO, GOREL) or rest point (STOP)."""

    start_mm: tuple[float, float]
    end_mm: tuple[float, float]
    frame: Pose
    label: str


PATH_COMMANDS: tuple[type[Command], ...] = (c.Go, c.GoRel, c.Stop)
"""The commands that give a robot a path line (:meth:`PathTracker.add`)."""


def draws_path(command: Command) -> bool:
    """True when ``command`` gives its robot a path line (GO, GOREL, STOP)."""
    return isinstance(command, PATH_COMMANDS)


class PathTracker:
    """The path frames a robot was given, rebuilt from its commands as the executive does.

    GO and STOP give a frame in the reference frame; GOREL composes onto the previous frame
    (``robot.frames.compose``). A frame's line starts where the robot enters it, taken as the
    previous path's exit point (a SPIN turns on that spot), or for the first path the robot's
    estimated pose when it is commanded, projected onto the frame's X axis.
    """

    def __init__(self) -> None:
        self.frame: Pose = (0.0, 0.0, 0.0)
        self.lines: list[PathLine] = []
        self._point: tuple[float, float] | None = None
        self._strips_cm = np.zeros((0, 2, 2))  # of the first lines, made by strips_cm

    def add(self, command: Command, robot_xy_mm: tuple[float, float] | None) -> bool:
        """Take one command; True when it added a path line (:func:`draws_path`)."""
        if isinstance(command, c.Go):
            frame: Pose = (command.x_mm, command.y_mm, command.theta_rad)
            end_x = command.exit_mm
        elif isinstance(command, c.GoRel):
            frame = compose(self.frame, (command.x_mm, command.y_mm, command.theta_rad))
            end_x = command.exit_mm
        elif isinstance(command, c.Stop):
            frame = (command.x_mm, command.y_mm, command.theta_rad)
            end_x = 0.0
        else:
            return False
        start = self._point if self._point is not None else robot_xy_mm
        entry_x = to_frame(frame, (*start, 0.0))[0] if start is not None else end_x
        entry_x = min(entry_x, end_x)  # a robot past the end does not reverse
        sx, sy, _ = compose(frame, (entry_x, 0.0, 0.0))
        ex, ey, _ = compose(frame, (end_x, 0.0, 0.0))
        self.lines.append(PathLine((sx, sy), (ex, ey), frame, command.mnemonic))
        self.frame = frame
        self._point = (ex, ey)
        return True

    def strips_cm(self) -> np.ndarray:
        """Every line, (n, 2, 2) cm: its start and its end (one array, which rerun takes
        whole; a list of n small arrays it converts one by one, 25 us each). Made from the
        lines added since the last call and the array of the others (a recording asks for
        every line at each batch that added one)."""
        have = len(self._strips_cm)
        if have < len(self.lines):
            new = mm_to_cm(np.array([(ln.start_mm, ln.end_mm) for ln in self.lines[have:]],
                                    dtype=np.float64).reshape(-1, 2, 2))
            self._strips_cm = np.concatenate([self._strips_cm, new])
        return self._strips_cm

    def ends_cm(self) -> np.ndarray:
        """Exit and rest points, (n, 2) cm (the ends of :meth:`strips_cm`)."""
        return self.strips_cm()[:, 1]
