"""The entity tree of a recording and the calls that fill it (docs/recording.md).

Every function takes the ``rerun.RecordingStream`` to write to and imports rerun itself, so
that importing this module stays cheap. World entities are in cm; wheel speeds in mm/s.
Batches of rows go out with ``send_columns``: one call per entity per batch, never per tick.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from robot.units import rad_to_deg
from workbench.recording.columns import SIM_TIME, WALL_TIME, ColumnKit
from workbench.recording.geometry import (
    LayoutDrawing,
    body_outlines,
    layout_drawing,
)
from workbench.recording.grid import Grid

WORLD = "world"
LAYOUT = "world/layout"
GRID = "world/grid"
CONSOLE = "console"

Rgba = tuple[int, int, int, int]

ROBOT_COLORS: tuple[tuple[int, int, int], ...] = (
    (64, 156, 255), (255, 140, 40), (90, 210, 120), (225, 90, 210), (240, 215, 60),
    (80, 220, 230), (255, 90, 90), (170, 130, 255),
)
WALL_COLOR: Rgba = (215, 215, 215, 255)
OBSTACLE_COLOR: Rgba = (150, 110, 70, 150)
LABEL_COLOR: Rgba = (200, 200, 200, 255)
PATH_COLOR: Rgba = (245, 225, 120, 200)
TARGET_COLOR: Rgba = (255, 80, 80, 255)
SONAR_COLOR: Rgba = (120, 255, 180, 160)
CONTACT_COLOR: Rgba = (255, 50, 50, 255)
CONTACTS_DRAWN = 100
"""A robot's contact entity shows at most its newest this many contacts."""
WHEEL_COLORS: tuple[Rgba, Rgba] = ((64, 156, 255, 255), (255, 140, 40, 255))

COMMAND_WIDTH_PX = 3.0
ACTUAL_WIDTH_PX = 1.0
ACTUAL_MARKER_PX = 1.5

GRID_COLOR: Rgba = (110, 115, 125, 150)
GRID_LABEL_COLOR: Rgba = (150, 155, 165, 255)
SCALE_COLOR: Rgba = (175, 180, 190, 255)

WALL_RADIUS_CM = 1.2
PATH_RADIUS_CM = 0.35
TRAIL_RADIUS_CM = 1.2


def robot_entity(robot_id: int, part: str) -> str:
    """``world/robots/<n>/<part>``: true, estimate, trail, path, target, sonar."""
    return f"world/robots/{robot_id}/{part}"


def wheel_entity(robot_id: int, side: str, kind: str) -> str:
    """``robots/<n>/wheels/<left|right>/<command|actual>`` (Scalars, mm/s)."""
    return f"robots/{robot_id}/wheels/{side}/{kind}"


def status_entity(robot_id: int) -> str:
    """``robots/<n>/status`` (TextLog of status changes)."""
    return f"robots/{robot_id}/status"


def robot_color(robot_id: int, alpha: int = 255) -> Rgba:
    """The robot's colour (one per id, cycling)."""
    r, g, b = ROBOT_COLORS[(robot_id - 1) % len(ROBOT_COLORS)]
    return (r, g, b, alpha)


def _light(rgba: Rgba, alpha: int = 255) -> Rgba:
    r, g, b, _ = rgba
    return ((r + 255) // 2, (g + 255) // 2, (b + 255) // 2, alpha)


def time_indexes(sim_s: np.ndarray, wall_s: np.ndarray | None,
                 kit: ColumnKit | None = None) -> list[Any]:
    """Time columns: ``sim_time`` (duration, s) and, for live sessions, ``wall_time``
    (timestamp, seconds since the epoch); either may be given already converted
    (:func:`time_stamps`)."""
    sim, wall = (sim_s, wall_s) if sim_s.dtype.kind == "m" else time_stamps(sim_s, wall_s)
    return (kit or ColumnKit()).times(sim, wall)


def time_stamps(sim_s: np.ndarray, wall_s: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray | None]:
    """``sim_s`` (n,) s as ``timedelta64[ns]`` and ``wall_s`` (n,) s since the epoch (or
    None) as ``datetime64[ns]``, converted as ``rr.TimeColumn`` converts seconds (so the
    same whole nanoseconds): for a batch whose rows go to several entities, once."""
    sim = (np.asarray(sim_s, dtype=np.float64) * 1e9).astype("timedelta64[ns]")
    if wall_s is None:
        return sim, None
    wall = wall_s if wall_s.dtype.kind == "M" else \
        (np.asarray(wall_s, dtype=np.float64) * 1e9).astype("datetime64[ns]")
    return sim, wall


def set_time(rec: Any, sim_s: float, wall_s: float | None) -> None:
    """Set the stream's time for a single ``log`` call."""
    rec.set_time(SIM_TIME, duration=sim_s)
    if wall_s is not None:
        rec.set_time(WALL_TIME, timestamp=wall_s)


# ---------------------------------------------------------------------- static


def log_world_frame(rec: Any) -> None:
    """Rerun's 2D views put +y down; the robot's reference frame has +y up (CCW angles).
    A static mirror transform on the world subtrees makes the Layout view show y up;
    the logged coordinates themselves are the reference frame's, in cm."""
    import rerun as rr

    for path in (LAYOUT, "world/robots", GRID):
        rec.log(path, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)


def log_layout(rec: Any, layout: Any, *, replace: bool = False) -> None:
    """``world/layout`` (static): walls, obstacles, labels and named poses, in cm. With
    ``replace`` (a session whose layout changed, or was removed: ``layout`` None) every
    part is written, empty ones too, so nothing of the old layout stays."""
    import rerun as rr

    d = layout_drawing(layout) if layout is not None else LayoutDrawing()
    if d.walls or replace:
        rec.log(f"{LAYOUT}/walls", rr.LineStrips2D(d.walls, radii=WALL_RADIUS_CM,
                                                   colors=WALL_COLOR, draw_order=10.0),
                static=True)
    if len(d.pillar_r) or replace:
        rec.log(f"{LAYOUT}/pillars", rr.Points2D(d.pillar_xy, radii=d.pillar_r,
                                                 colors=OBSTACLE_COLOR, draw_order=5.0),
                static=True)
    if d.label_text or replace:
        rec.log(f"{LAYOUT}/labels", rr.Points2D(d.label_xy, radii=0.8, colors=LABEL_COLOR,
                                                labels=d.label_text, show_labels=True),
                static=True)
    if d.pose_names or replace:
        rec.log(f"{LAYOUT}/poses", rr.Arrows2D(origins=d.pose_xy, vectors=d.pose_dir * 15.0,
                                               radii=0.8, colors=LABEL_COLOR,
                                               labels=d.pose_names, show_labels=True),
                static=True)
    name = "(none)" if layout is None else getattr(layout, "name", "") or "(unnamed)"
    rec.log(LAYOUT, rr.AnyValues(layout_name=name), static=True)


def log_grid(rec: Any, grid: Grid, entity: str = GRID) -> None:
    """``entity`` (static, replaced when logged again): the grid lines (``lines``), their
    coordinate labels in cm (``labels``) and the scale bar (``scale``); line widths are in
    screen points, so the grid stays thin at any zoom."""
    import rerun as rr

    rec.log(f"{entity}/lines", rr.LineStrips2D(grid.lines, radii=rr.Radius.ui_points(0.5),
                                               colors=GRID_COLOR, draw_order=1.0),
            static=True)
    rec.log(f"{entity}/labels", rr.Points2D(grid.label_xy, radii=rr.Radius.ui_points(0.1),
                                            colors=GRID_LABEL_COLOR, labels=grid.labels,
                                            show_labels=True, draw_order=2.0), static=True)
    rec.log(f"{entity}/scale", rr.LineStrips2D([grid.bar], radii=rr.Radius.ui_points(2.0),
                                               colors=SCALE_COLOR, draw_order=3.0),
            static=True)
    rec.log(f"{entity}/scale", rr.Points2D(grid.bar_label_xy, radii=rr.Radius.ui_points(0.1),
                                           colors=SCALE_COLOR, labels=[grid.bar_label],
                                           show_labels=True, draw_order=3.0), static=True)
    rec.log(entity, rr.AnyValues(grid_step_cm=grid.step_cm), static=True)


def log_robot_styles(rec: Any, robot_id: int, body_cm: tuple[float, float] | None,
                     *, wheels: bool = True) -> None:
    """Static shapes, colours and sizes of one robot's entities (the data rows carry poses
    and positions only). The body (``true/body``) and the estimate's marker
    (``estimate/marker``) are drawn in the robot's own frame, which each row of ``true``
    and ``estimate`` places with its transform. ``body_cm`` is (length, width) of the body,
    or None when unknown (a serial robot); ``wheels``: the robot reports wheel speeds."""
    import rerun as rr

    col = robot_color(robot_id)
    length, width = body_cm if body_cm else (24.0, 22.0)
    arrow = length * 0.75
    e = robot_entity
    origin = [[0.0, 0.0]]
    rec.log(f"{e(robot_id, 'true')}/body", rr.LineStrips2D(
        [body_outlines(np.zeros(1), np.zeros(1), np.zeros(1), length, width)[0]],
        radii=0.8, colors=col, draw_order=40.0), static=True)
    rec.log(f"{e(robot_id, 'true')}/body", rr.Points2D(origin, radii=1.5, colors=col,
                                                       draw_order=40.0), static=True)
    rec.log(f"{e(robot_id, 'true')}/body", rr.Arrows2D(
        origins=origin, vectors=[[arrow, 0.0]], radii=1.0, colors=col,
        labels=[f"robot {robot_id}"], show_labels=True, draw_order=41.0), static=True)
    est = _light(col, 230)
    rec.log(f"{e(robot_id, 'estimate')}/marker", rr.Points2D(
        origin, radii=max(width, length) * 0.12, colors=est, draw_order=45.0), static=True)
    rec.log(f"{e(robot_id, 'estimate')}/marker", rr.Arrows2D(
        origins=origin, vectors=[[arrow * 0.8, 0.0]], radii=0.7, colors=est,
        draw_order=46.0), static=True)
    rec.log(e(robot_id, "trail"), rr.LineStrips2D.from_fields(
        radii=TRAIL_RADIUS_CM, colors=robot_color(robot_id, 150), draw_order=20.0),
        static=True)
    rec.log(e(robot_id, "path"), rr.LineStrips2D.from_fields(
        radii=PATH_RADIUS_CM, colors=PATH_COLOR, draw_order=25.0), static=True)
    rec.log(e(robot_id, "path"), rr.Points2D.from_fields(
        radii=1.8, colors=PATH_COLOR, draw_order=26.0), static=True)
    rec.log(e(robot_id, "target"), rr.Points2D.from_fields(
        radii=2.0, colors=TARGET_COLOR, draw_order=50.0), static=True)
    rec.log(e(robot_id, "sonar"), rr.LineStrips2D.from_fields(
        radii=0.4, colors=SONAR_COLOR, draw_order=30.0), static=True)
    rec.log(e(robot_id, "sonar"), rr.Points2D.from_fields(
        radii=2.0, colors=(120, 255, 180, 255), draw_order=31.0), static=True)
    rec.log(e(robot_id, "contact"), rr.Points2D.from_fields(
        radii=2.5, colors=CONTACT_COLOR, show_labels=True, draw_order=60.0), static=True)
    if wheels:
        log_wheel_styles(rec, robot_id)


def log_wheel_styles(rec: Any, robot_id: int) -> None:
    """Wheel speed plots: the side by hue (left blue, right orange); the command a thick
    line, the actual speed a thin lighter line with a dot at each recorded value, so the
    two are told apart without colour too."""
    import rerun as rr

    for side, base in (("left", WHEEL_COLORS[0]), ("right", WHEEL_COLORS[1])):
        rec.log(wheel_entity(robot_id, side, "command"), rr.SeriesLines(
            colors=base, widths=COMMAND_WIDTH_PX, names=f"{side} command"), static=True)
        actual = wheel_entity(robot_id, side, "actual")
        light = _light(base)
        rec.log(actual, rr.SeriesLines(colors=light, widths=ACTUAL_WIDTH_PX,
                                       names=f"{side} actual"), static=True)
        rec.log(actual, rr.SeriesPoints(colors=light, markers="circle",
                                        marker_sizes=ACTUAL_MARKER_PX,
                                        names=f"{side} actual"), static=True)


# ---------------------------------------------------------------------- rows


def f64_array(values: np.ndarray) -> Any:
    """A float64 arrow array: AnyValues takes it as is (a numpy array it converts element
    by element in Python, thousands of times slower)."""
    import pyarrow as pa

    return pa.array(np.asarray(values, dtype=np.float64))


def send_pose_rows(rec: Any, entity: str, idx: list[Any], x_cm: np.ndarray,
                   y_cm: np.ndarray, theta_rad: np.ndarray, *, kit: ColumnKit | None = None
                   ) -> None:
    """Poses, one per row: the entity's transform (a translation in cm and a rotation about
    the z axis), which places the static shapes logged under it, and the exact values as
    ``x_cm``, ``y_cm``, ``theta_deg`` (float64)."""
    k = kit or ColumnKit()
    n = len(x_cm)
    theta = np.asarray(theta_rad, dtype=np.float64)
    half = theta / 2.0
    translation = np.zeros((n, 3), dtype=np.float32)  # rerun's own type: no conversion
    translation[:, 0], translation[:, 1] = x_cm, y_cm
    quaternion = np.zeros((n, 4), dtype=np.float32)  # x, y, z, w: about z
    np.sin(half, out=quaternion[:, 2], casting="same_kind")  # float64, then float32
    np.cos(half, out=quaternion[:, 3], casting="same_kind")
    unit = k.unit_offsets(n)
    rec.send_columns(entity, indexes=idx, columns=[
        k.column(k.translation, k.vec3(translation), unit),
        k.column(k.quaternion, k.quat(quaternion), unit),
        k.column(k.named("x_cm"), k.f64(x_cm), unit),
        k.column(k.named("y_cm"), k.f64(y_cm), unit),
        k.column(k.named("theta_deg"), k.f64(rad_to_deg(theta)), unit),
    ])


def send_points(rec: Any, entity: str, idx: list[Any], x_cm: np.ndarray, y_cm: np.ndarray,
                *, kit: ColumnKit | None = None) -> None:
    """At most one point per row; a NaN row holds no point (nothing drawn then)."""
    k = kit or ColumnKit()
    valid = np.isfinite(x_cm) & np.isfinite(y_cm)
    count = int(np.count_nonzero(valid))
    xy = np.empty((count, 2), dtype=np.float32)
    if count == len(valid):
        xy[:, 0], xy[:, 1] = x_cm, y_cm
        offsets = k.unit_offsets(count)
    else:
        xy[:, 0], xy[:, 1] = x_cm[valid], y_cm[valid]
        offsets = k.offsets(valid)
    rec.send_columns(entity, indexes=idx, columns=[k.column(k.positions, k.vec2(xy), offsets)])


def send_sonar(rec: Any, entity: str, idx: list[Any], sensor_xy_cm: np.ndarray,
               echo_xy_cm: np.ndarray, range_cm: np.ndarray) -> None:
    """The sonar per row: the ray from the sensor to the echo and the echo point (nothing
    drawn when nothing echoes), and ``range_cm`` (inf when nothing echoes)."""
    import rerun as rr

    valid = np.isfinite(echo_xy_cm).all(axis=1)
    lengths = valid.astype(np.int32)
    rays = np.stack([sensor_xy_cm[valid], echo_xy_cm[valid]], axis=1)
    cols = [
        *rr.LineStrips2D.columns(strips=rays).partition(lengths),
        *rr.Points2D.columns(positions=echo_xy_cm[valid]).partition(lengths),
        *rr.AnyValues.columns(range_cm=f64_array(range_cm)),
    ]
    rec.send_columns(entity, indexes=idx, columns=cols)


def send_scalars(rec: Any, entity: str, idx: list[Any], values: np.ndarray,
                 *, kit: ColumnKit | None = None) -> None:
    """One scalar per row (a time series)."""
    k = kit or ColumnKit()
    rec.send_columns(entity, indexes=idx, columns=[
        k.column(k.scalars, k.f64(values), k.unit_offsets(len(values)))])


def send_contacts(rec: Any, robot_id: int, idx: list[Any], xy_cm: Sequence[np.ndarray],
                  labels: Sequence[list[str]]) -> None:
    """``world/robots/<n>/contact``: per row (a contact's time) the points where the body
    has hit obstacles so far (the newest :data:`CONTACTS_DRAWN`), each labelled with what
    it hit."""
    import rerun as rr

    lengths = np.array([len(p) for p in xy_cm], dtype=np.int32)
    cols = rr.Points2D.columns(positions=np.concatenate(xy_cm),
                               labels=[s for row in labels for s in row])
    rec.send_columns(robot_entity(robot_id, "contact"), indexes=idx,
                     columns=cols.partition(lengths))


def send_text(rec: Any, entity: str, idx: list[Any], text: Sequence[str],
              level: Sequence[str]) -> None:
    """One text line per row (a TextLog)."""
    import rerun as rr

    rec.send_columns(entity, indexes=idx, columns=rr.TextLog.columns(
        text=list(text), level=list(level)))


def log_strips(rec: Any, entity: str, strips: list[np.ndarray] | np.ndarray, sim_s: float,
               wall_s: float | None, points: np.ndarray | None = None, *,
               kit: ColumnKit | None = None) -> None:
    """Replace an entity's line strips (and points, labels not shown) at one time: a trail
    or the paths. ``strips``: a list of (k, 2) arrays, or one (n, k, 2) array of strips of
    one length (cm). What ``rr.LineStrips2D(strips)`` and ``rr.Points2D(points)`` log, made
    by ``kit`` (rerun's own takes 4.4 ms for the 500 paths of the long square)."""
    k = kit or ColumnKit()
    set_time(rec, sim_s, wall_s)
    parts = k.strips(strips)
    if points is not None:
        parts += k.points(points)
    rec.log(entity, parts)


def status_level(flags: int) -> str:
    """TextLog level of a status: ERROR, WARN (HOLD, OBSTACLE), else INFO."""
    from robot.status import Status

    if flags & Status.ERROR:
        return "ERROR"
    if flags & (Status.HOLD | Status.OBSTACLE):
        return "WARN"
    return "INFO"


def wrap_deg(theta_deg: float) -> float:
    """An angle in degrees within [-180, 180)."""
    return (theta_deg + 180.0) % 360.0 - 180.0

