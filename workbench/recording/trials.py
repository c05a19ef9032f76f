"""A Rerun recording of a trial set: every run of every maneuver, on the timeline ``run``.

Per maneuver NAME (cm, the maneuver's own frame; docs/recording.md, "Trial recordings"):

- ``world/trials/NAME/path``, ``/target`` (static): the reference lines and the target;
- ``world/trials/NAME/grid`` (static): a grid with labels and a scale bar over the runs;
- ``world/trials/NAME/layout`` (static, with ``--layout``): the room in the maneuver's frame;
- ``world/trials/NAME/robots/1/true`` (+ ``/body``), ``.../estimate``: each traced run's
  pose per tick, on ``run`` and ``sim_time`` (the first :data:`TRACED_RUNS` runs);
- ``world/trials/NAME/robots/1/trail``: each traced run's whole path, one row per run;
- ``world/trials/NAME/end``: every finished run's true end point, with its exact pose
  (AnyValues ``x_cm y_cm theta_deg``), one row per run;
- ``world/trials/NAME/failed``: where each run that could not finish was given up (``run K
  failed``), or where its body hit an obstacle (``run K hit``);
- ``errors/NAME/{x_e_cm,y_e_cm,theta_e_deg}``: the end errors of every finished run;
- ``trials/NAME/failures``: TextLog, ``run K: reason`` for each run that could not finish;
- ``trials`` (static): AnyValues ``maneuvers``, ``profile``, ``seed``, ``n``, ``robot``,
  ``command``.

The blueprint frames each maneuver's view on its runs, shows every trail and end point up to
the run at the cursor, and plots position errors (cm) and heading errors (deg) apart.
The file is written as ``NAME.partial.rrd`` and renamed when whole
(:class:`workbench.recording.files.AtomicRecordingFile`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robot.units import mm_to_cm, rad_to_deg
from workbench.recording.entities import ROBOT_COLORS
from workbench.recording.grid import Bounds, make_grid

if TYPE_CHECKING:
    from robot.frames import Pose
    from trials.simrun import RunResult
    from trials.trial import TrialSet
    from workbench.layout import Layout

TRACED_RUNS = 100
"""Runs per maneuver whose per-tick poses and whole path go into a recording (the first
ones; every run's end point and errors go in)."""
RUN = "run"
TRIAL_INFO = "trials"
"""Static AnyValues of the trial: ``maneuvers`` (in order), ``profile``, ``seed``, ``n``,
``robot``, ``command`` (the command line that repeats it)."""
TRAIL_EVERY = 5
"""Every this many ticks of a traced run make its trail (a point per 50 ms)."""
POSITION_ERRORS = ("x_e_cm", "y_e_cm")
HEADING_ERRORS = ("theta_e_deg",)
ERROR_MARKERS: dict[str, Any] = {"x_e_cm": "circle", "y_e_cm": "cross",
                                 "theta_e_deg": "diamond"}


def root(name: str) -> str:
    return f"world/trials/{name}"


def error_entity(name: str, error: str) -> str:
    return f"errors/{name}/{error}"


def failures_entity(name: str) -> str:
    return f"trials/{name}/failures"


def save_recording(ts: TrialSet, path: Path, spec: str,
                   room: tuple[Layout, dict[str, Pose]] | None = None) -> None:
    """Write the trial set ``ts`` to ``path`` (module docstring); ``room``: a layout and each
    maneuver's placement in it (workbench.trial_layout), drawn in each maneuver's frame.
    Interrupted (Ctrl-C, SIGTERM), nothing is put at ``path``."""
    import rerun as rr

    from workbench.recording import APPLICATION_ID
    from workbench.recording.files import AtomicRecordingFile

    file = AtomicRecordingFile.open(path)
    try:
        rec = rr.RecordingStream(APPLICATION_ID,
                                 recording_id=f"trial-{spec}-seed{ts.seed}-n{ts.n}")
        rec.set_sinks(rr.FileSink(str(file.partial)))
        log_trial_set(rec, ts, room)
        rec.flush(timeout_sec=120.0)
        rec.disconnect()
    except BaseException:
        file.discard()
        raise
    file.commit()


def log_trial_set(rec: Any, ts: TrialSet, room: tuple[Layout, dict[str, Pose]] | None
                  ) -> None:
    """Every maneuver of ``ts`` into ``rec``, then the blueprint framed on the runs."""
    import rerun as rr

    rec.log(TRIAL_INFO, rr.AnyValues(
        maneuvers=list(ts.maneuvers), profile=ts.profile_name, seed=ts.seed, n=ts.n,
        robot=ts.robot, command=ts.command), static=True)
    # the robot's frame has +y up, rerun's 2D views +y down (as workbench.recording does)
    rec.log("world/trials", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    frames = {}
    for k, name in enumerate(ts.maneuvers):
        frames[name] = _log_maneuver(rec, name, ts.runs_of(name), k, room)
    rec.send_blueprint(trial_blueprint(list(ts.maneuvers), frames,
                                       [n for n in ts.maneuvers if any(
                                           not r.finished for r in ts.runs_of(n))]))


def _log_maneuver(rec: Any, name: str, runs: list[RunResult], k: int,
                  room: tuple[Layout, dict[str, Pose]] | None) -> Bounds:
    """Log one maneuver; what its view is framed on (cm)."""
    import rerun as rr

    from trials.maneuvers import load_maneuver
    from workbench.recording.entities import (
        PATH_COLOR,
        PATH_RADIUS_CM,
        TARGET_COLOR,
        log_grid,
    )

    m = load_maneuver(name)
    base = root(name)
    area = Bounds()
    if room is not None:
        _log_room(rec, f"{base}/layout", *room, name)
    lines = [np.array(line, dtype=np.float64) for line in m.path_cm]
    rec.log(f"{base}/path", rr.LineStrips2D(lines, radii=PATH_RADIUS_CM, colors=PATH_COLOR),
            static=True)
    target = mm_to_cm(np.array([[m.target_pose[0], m.target_pose[1]]]))
    rec.log(f"{base}/target", rr.Points2D(target, radii=1.0, colors=TARGET_COLOR),
            static=True)
    for line in lines:
        area.add(line)
    area.add(target)
    color = ROBOT_COLORS[k % len(ROBOT_COLORS)]
    _log_traces(rec, base, [r for r in runs if r.trace is not None][:TRACED_RUNS], color,
                area)
    _log_ends(rec, name, runs, color, area)
    grid = make_grid(area, margin=0.04)
    log_grid(rec, grid, entity=f"{base}/grid")
    framed = Bounds()  # the grid with its labels and scale bar: the view's frame
    for points in (grid.extent.corners(), grid.label_xy, grid.bar, grid.bar_label_xy):
        framed.add(points)
    return framed


def _log_traces(rec: Any, base: str, traced: list[RunResult], color: tuple[int, int, int],
                area: Bounds) -> None:
    """Each traced run's pose per tick and its whole path (one row per run)."""
    import rerun as rr

    from workbench.recording.columns import ColumnKit
    from workbench.recording.entities import send_points, send_pose_rows, time_indexes
    from workbench.recording.geometry import body_outlines
    from workbench.recording.robot_streams import DEFAULT_BODY_CM

    robot = f"{base}/robots/1"
    length_cm, width_cm = DEFAULT_BODY_CM
    reach_cm = 0.5 * math.hypot(length_cm, width_cm)  # the body's corners from its centre
    rec.log(f"{robot}/true/body", rr.LineStrips2D(
        [body_outlines(np.zeros(1), np.zeros(1), np.zeros(1), length_cm, width_cm)[0]],
        radii=rr.Radius.ui_points(1.0), colors=color), rr.Arrows2D(
        origins=[[0.0, 0.0]], vectors=[[15.0, 0.0]], radii=rr.Radius.ui_points(1.5),
        colors=color), static=True)
    rec.log(f"{robot}/trail", rr.LineStrips2D.from_fields(
        radii=rr.Radius.ui_points(1.0), colors=(*color, 110)), static=True)
    strips = []
    kit = ColumnKit()  # the columns' descriptors and types, made once for every run
    for r in traced:
        tr = r.trace
        assert tr is not None
        idx = [rr.TimeColumn(RUN, sequence=np.full(len(tr["time_s"]), r.run, dtype=np.int64)),
               *time_indexes(tr["time_s"], None, kit)]
        send_pose_rows(rec, f"{robot}/true", idx, mm_to_cm(tr["true_x_mm"]),
                       mm_to_cm(tr["true_y_mm"]), tr["true_theta_rad"], kit=kit)
        send_points(rec, f"{robot}/estimate", idx, mm_to_cm(tr["est_x_mm"]),
                    mm_to_cm(tr["est_y_mm"]), kit=kit)
        strip = mm_to_cm(np.column_stack((tr["true_x_mm"], tr["true_y_mm"]))[::TRAIL_EVERY])
        strips.append(strip)
        area.add(strip - reach_cm)  # the body drawn on the trail stays inside the frame
        area.add(strip + reach_cm)
    if strips:
        rec.send_columns(f"{robot}/trail", indexes=[rr.TimeColumn(RUN, sequence=np.array(
            [r.run for r in traced], dtype=np.int64))],
            columns=rr.LineStrips2D.columns(strips=strips))


def _log_ends(rec: Any, name: str, runs: list[RunResult], color: tuple[int, int, int],
              area: Bounds) -> None:
    """End points and errors of the finished runs; where and why the others stopped."""
    import rerun as rr

    from workbench.recording.entities import f64_array, send_scalars, send_text

    base = root(name)
    done = [r for r in runs if r.finished]
    if done:
        end = np.array([r.true_end for r in done], dtype=np.float64)
        xy = mm_to_cm(end[:, :2])
        area.add(xy)
        rec.log(f"{base}/end", rr.Points2D.from_fields(radii=rr.Radius.ui_points(2.5),
                                                        colors=color), static=True)
        idx = [rr.TimeColumn(RUN, sequence=np.array([r.run for r in done], dtype=np.int64))]
        rec.send_columns(f"{base}/end", indexes=idx, columns=[
            *rr.Points2D.columns(positions=xy),
            *rr.AnyValues.columns(x_cm=f64_array(xy[:, 0]), y_cm=f64_array(xy[:, 1]),
                                  theta_deg=f64_array(rad_to_deg(end[:, 2])))])
        for error in (*POSITION_ERRORS, *HEADING_ERRORS):
            rec.log(error_entity(name, error), rr.SeriesPoints(
                colors=color, markers=ERROR_MARKERS[error], marker_sizes=2.5,
                names=f"{name} {error}"), static=True)
            send_scalars(rec, error_entity(name, error), idx,
                         np.array([getattr(r, error) for r in done]))
    failed = [r for r in runs if not r.finished]
    if failed:
        xy = mm_to_cm(np.array([r.true_end[:2] if r.contact is None else r.contact for r in failed],
                      dtype=np.float64))
        area.add(xy)
        idx = [rr.TimeColumn(RUN, sequence=np.array([r.run for r in failed], dtype=np.int64))]
        rec.send_columns(f"{base}/failed", indexes=idx, columns=rr.Points2D.columns(
            positions=xy, labels=[f"run {r.run} " + ("failed" if r.contact is None else "hit")
                                  for r in failed]))
        send_text(rec, failures_entity(name), idx,
                  [f"run {r.run}: {r.failure}" for r in failed], ["WARN"] * len(failed))


def trial_blueprint(names: list[str], frames: dict[str, Bounds], failing: list[str]) -> Any:
    """One 2D view per maneuver framed on its runs (every trail and end point up to the run
    at the cursor), position errors (cm) and heading errors (deg) on separate plots, and the
    failures when there are any."""
    import rerun.blueprint as rrb

    from workbench.recording.blueprint import history

    views = []
    for name in names:
        b = frames[name]
        pad_x = (b.x_max - b.x_min) * 0.04
        pad_y = (b.y_max - b.y_min) * 0.04
        overrides: dict[Any, Any] = {f"/{root(name)}/robots/1/trail": history((RUN,)),
                                     f"/{root(name)}/end": history((RUN,)),
                                     f"/{root(name)}/failed": history((RUN,))}
        views.append(rrb.Spatial2DView(
            origin="/world", contents=[f"/{root(name)}/**"], name=f"{name} (cm, y up)",
            background=(24, 26, 30), overrides=overrides,
            # the view's space is /world's, mirrored in y below it
            visual_bounds=rrb.VisualBounds2D(x_range=[b.x_min - pad_x, b.x_max + pad_x],
                                             y_range=[-b.y_max - pad_y, -b.y_min + pad_y])))
    plots: list[Any] = [
        rrb.TimeSeriesView(origin="/errors", contents=[
            f"/{error_entity(n, e)}" for n in names for e in POSITION_ERRORS],
            name="End position errors x_e, y_e (cm) by run",
            plot_legend=rrb.PlotLegend(corner="RightTop", visible=True)),
        rrb.TimeSeriesView(origin="/errors", contents=[
            f"/{error_entity(n, e)}" for n in names for e in HEADING_ERRORS],
            name="End heading errors theta_e (deg) by run",
            plot_legend=rrb.PlotLegend(corner="RightTop", visible=True)),
    ]
    if failing:
        plots.append(rrb.TextLogView(origin="/trials", name="Runs that could not finish"))
    grid = rrb.Grid(*views) if len(views) > 1 else views[0]
    return rrb.Blueprint(
        rrb.Horizontal(grid, rrb.Vertical(*plots), column_shares=[3, 2]),
        rrb.TimePanel(timeline=RUN, play_state="following", state="collapsed"),
        collapse_panels=True)


def _log_room(rec: Any, entity: str, layout: Layout, places: dict[str, Pose],
              name: str) -> None:
    """The layout (cm) under ``entity``, moved into the maneuver's frame: the inverse of the
    maneuver's placement T in the layout."""
    import math

    import rerun as rr

    from workbench.layout.rerun_log import log_layout

    tx, ty, theta = places[name]
    c, s = math.cos(-theta), math.sin(-theta)
    rec.log(entity, rr.Transform3D(
        translation=[mm_to_cm(-(c * tx - s * ty)), mm_to_cm(-(s * tx + c * ty)), 0.0],
        rotation=rr.RotationAxisAngle(axis=[0.0, 0.0, 1.0], radians=-theta)), static=True)
    log_layout(rec, layout, entity=entity, units_per_cm=1.0)
