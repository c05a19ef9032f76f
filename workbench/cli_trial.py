"""`workbench trial MANEUVER|all`: repeated runs of the paper's basic maneuvers, the Table-2
statistics beside the paper's, the ablation, and the reports (CSV, JSON, Markdown, HTML, PNG;
a Rerun recording with --save).

Thin: the runs, statistics and reports are ``trials``; this module does the I/O: options,
the progress bar, the serial robot's session and the person's typed measurements, the Rerun
recording, and the printed table.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from workbench.cli import app, fail

if TYPE_CHECKING:
    from robot.commands import Command
    from robot.frames import Pose
    from trials.trial import TrialSet
    from workbench.session import Session


class ProgressBar:
    """A one-line progress bar on stderr: ``trial  [#####.....]  120/840 runs``."""

    def __init__(self, label: str, width: int = 30) -> None:
        self.label = label
        self.width = width
        self._shown = -1

    def __call__(self, done: int, total: int) -> None:
        filled = self.width * done // max(total, 1)
        if filled == self._shown and done != total:
            return
        self._shown = filled
        bar = "#" * filled + "." * (self.width - filled)
        sys.stderr.write(f"\r{self.label} [{bar}] {done}/{total} runs")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _print_table(ts: TrialSet) -> None:
    from trials.paper import cells

    by = {(c["maneuver"], c["error"], c["stat"]): c for c in cells(ts.summary)}
    typer.echo(f"{ts.n} runs per maneuver, seed {ts.seed}, profile {ts.profile_name}, "
               f"robot {ts.robot}. Errors at the target (its path frame); ours / paper "
               "(Table 2); * = outside a factor of 2")
    typer.echo(f"{'maneuver':<12} {'mean|x_e| cm':>15} {'sd x_e':>15} {'mean|y_e| cm':>15} "
               f"{'sd y_e':>15} {'mean|th_e| deg':>15} {'sd th_e':>15}")
    for name in ts.maneuvers:
        parts = []
        for err in ("x_e_cm", "y_e_cm", "theta_e_deg"):
            s = ts.summary[name][err]
            for stat, ours in (("mean", s["mae"]), ("std", s["std"])):
                c = by.get((name, err, stat))
                text = "n/a" if math.isnan(ours) else f"{ours:.3f}"
                if c is not None:
                    text += f"/{c['paper']:g}" + ("" if c["ok"] else "*")
                parts.append(f"{text:>15}")
        typer.echo(f"{name:<12} " + " ".join(parts))


def save_recording(ts: TrialSet, path: Path, spec: str) -> None:
    """Write every run into a Rerun recording (workbench.recording's entity helpers): per
    maneuver under ``world/trials/NAME``, the reference lines (static), each recorded run's
    true pose (point and heading) and estimated position on the timelines ``run`` and
    ``sim_time``, and the end point of every run on ``run``; the errors of every run as time
    series ``errors/NAME/{x_e_cm,y_e_cm,theta_e_deg}`` on ``run``."""
    import numpy as np
    import rerun as rr
    import rerun.blueprint as rrb

    from trials.maneuvers import load_maneuver
    from workbench.recording import APPLICATION_ID
    from workbench.recording.entities import (
        PATH_COLOR,
        PATH_RADIUS_CM,
        TARGET_COLOR,
        send_points,
        send_poses,
        send_scalars,
        time_indexes,
    )

    rec = rr.RecordingStream(APPLICATION_ID,
                             recording_id=f"trial-{spec}-seed{ts.seed}-n{ts.n}")
    rec.save(str(path))
    rec.send_blueprint(rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial2DView(origin="/world", name="Runs"),
                       rrb.TimeSeriesView(origin="/errors", name="End errors"),
                       column_shares=[2, 1]),
        rrb.TimePanel(timeline="run", play_state="following"), collapse_panels=True))
    # the robot's frame has +y up, rerun's 2D views +y down (as workbench.recording does)
    rec.log("world/trials", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    for name in ts.maneuvers:
        m = load_maneuver(name)
        root = f"world/trials/{name}"
        rec.log(f"{root}/path", rr.LineStrips2D([np.array(line) for line in m.path_cm],
                                               radii=PATH_RADIUS_CM, colors=PATH_COLOR),
                static=True)
        rec.log(f"{root}/target", rr.Points2D([[m.target_pose[0] / 10, m.target_pose[1] / 10]],
                                             radii=1.0, colors=TARGET_COLOR), static=True)
        runs = ts.runs_of(name)
        for r in runs:
            if r.trace is None:
                continue
            tr = r.trace
            idx = [rr.TimeColumn("run", sequence=np.full(len(tr["time_s"]), r.run,
                                                         dtype=np.int64)),
                   *time_indexes(tr["time_s"], None)]
            send_poses(rec, f"{root}/robots/1/true", idx, tr["true_x_mm"] / 10.0,
                       tr["true_y_mm"] / 10.0, tr["true_theta_rad"], arrow_cm=8.0)
            send_points(rec, f"{root}/robots/1/estimate", idx, tr["est_x_mm"] / 10.0,
                        tr["est_y_mm"] / 10.0)
        traced = [r for r in runs if r.trace is not None]
        if traced:  # each run's whole path as one strip, shown while that run is current
            rec.send_columns(
                f"{root}/robots/1/trail",
                indexes=[rr.TimeColumn("run", sequence=np.array([r.run for r in traced],
                                                                dtype=np.int64))],
                columns=rr.LineStrips2D.columns(strips=[
                    np.column_stack((r.trace["true_x_mm"], r.trace["true_y_mm"]))[::5] / 10.0
                    for r in traced]))
        run_idx = [rr.TimeColumn("run", sequence=np.array([r.run for r in runs],
                                                          dtype=np.int64))]
        send_points(rec, f"{root}/end", run_idx,
                    np.array([r.true_end[0] / 10.0 for r in runs]),
                    np.array([r.true_end[1] / 10.0 for r in runs]))
        for err in ("x_e_cm", "y_e_cm", "theta_e_deg"):
            send_scalars(rec, f"errors/{name}/{err}", run_idx,
                         np.array([getattr(r, err) for r in runs]))
    rec.flush(timeout_sec=30.0)
    rec.disconnect()


class SessionDriver:
    """A robot in a workbench session, as the trials' RunDriver (robot ``robot_id``; the
    maneuver programs talk to robot 1, which is mapped to it)."""

    def __init__(self, session: Session, robot_id: int) -> None:
        self.session = session
        self.robot_id = robot_id

    def execute(self, commands: Iterable[tuple[int, Command]]) -> None:
        self.session.execute((self.robot_id, c) for _, c in commands)

    def true_pose(self) -> Pose | None:
        self.session.wait_idle([self.robot_id])
        return self.session.handle(self.robot_id).latest().true

    def estimated_pose(self) -> Pose:
        return self.session.handle(self.robot_id).latest().estimated


def _ask(question: str) -> str:
    """Ask on stderr, read one line from stdin (stdout stays for the table or the JSON)."""
    from trials.errors import MeasurementError

    sys.stderr.write(f"{question}: ")
    sys.stderr.flush()
    line = sys.stdin.readline()
    if not line:
        raise MeasurementError("no answer: stdin ended while asking for a measurement")
    return line.strip()


def _run_serial(spec_text: str, names: tuple[str, ...], n: int, profile: str, seed: int,
                progress: bool) -> list[Any]:
    from trials.errors import MeasurementError
    from trials.external import parse_measured_pose, run_external
    from trials.maneuvers import load_maneuver
    from workbench.runner import make_session, parse_robot_spec

    rid, _ = parse_robot_spec(spec_text)
    session = make_session([spec_text], profile=profile, seed=seed)
    driver = SessionDriver(session, rid)
    asked: set[int] = set()

    def prepare(m: Any, i: int) -> None:
        if driver.true_pose() is None:
            asked.add(i)
            _ask(f"{m.name} run {i + 1}/{n}: put robot {rid} on the start pose "
                 f"({m.start_pose[0] / 10:g} cm, {m.start_pose[1] / 10:g} cm, "
                 f"{math.degrees(m.start_pose[2]):g} deg), then press Enter")

    def measure(m: Any, i: int) -> Pose:
        while True:
            text = _ask(f"{m.name} run {i + 1}/{n}: measured end pose 'x_cm y_cm theta_deg'")
            try:
                return parse_measured_pose(text)
            except MeasurementError as exc:  # ask again
                typer.echo(f"  {exc}", err=True)

    runs: list[Any] = []
    try:
        for name in names:
            bar = ProgressBar(name) if progress else None
            runs += run_external(driver, load_maneuver(name), n, measure=measure,
                                 prepare=prepare, progress=bar)
    finally:
        session.close()
    return runs


@app.command()
def trial(
    maneuver: Annotated[str, typer.Argument(
        help="straight, left-turn, u-turn, lane-change, or all (Table 2's four).")],
    n: Annotated[int, typer.Option("--n", min=1, help="Runs per maneuver.")] = 30,
    seed: Annotated[int, typer.Option(min=0, help="Seed; each run's random stream comes "
                                      "from (seed, maneuver, run index).")] = 0,
    profile: Annotated[str, typer.Option(help="Robot profile name or TOML path.")] = "paper",
    robot: Annotated[str, typer.Option(
        "--robot", help="N=SPEC: 'sim' (default) or 'serial:URL' (typed or emulator-read "
        "end poses).")] = "1=sim",
    out: Annotated[Path, typer.Option(help="Directory for the reports.")] = Path("reports"),
    save: Annotated[Path | None, typer.Option(help="Write a Rerun recording of all runs "
                                              "(.rrd).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object: the "
                                           "statistics by maneuver.")] = False,
    ablation: Annotated[bool, typer.Option(
        "--ablation/--no-ablation", help="Also run each error source alone (simulated "
        "robots).")] = True,
) -> None:
    """Run MANEUVER n times, compare the end-point errors with the paper's Table 2, and write
    the reports into --out."""
    from robot.errors import RobotError
    from trials.errors import TrialError
    from trials.plotting import PlotError
    from workbench.runner import parse_robot_spec

    _, spec = parse_robot_spec(robot)
    if save is not None and save.suffix != ".rrd":
        raise fail(f"--save {save}: the recording must be a .rrd file", 2)
    progress = not json_out and sys.stdout.isatty()
    try:
        ts, files = _trial(maneuver, n, seed, profile, robot, spec, out, save, ablation,
                           progress)
    except (TrialError, RobotError, PlotError) as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{exc.filename or out}: {exc.strerror or exc}") from None
    if json_out:
        from trials.report import summary_json

        typer.echo(json.dumps(summary_json(ts)))
        return
    _print_table(ts)
    typer.echo(f"report: {files[0]} and {files[1]}")
    typer.echo(f"runs: {files[2]}; statistics: {files[3]}")
    typer.echo(f"plots: {', '.join(str(p) for p in files[4:])}")
    if save is not None:
        typer.echo(f"recording: {save} (open with: workbench view {save})")


def _trial(maneuver: str, n: int, seed: int, profile: str, robot: str, spec: str, out: Path,
           save: Path | None, ablation: bool, progress: bool) -> tuple[TrialSet, list[Path]]:
    from robot.profile import load_profile
    from trials.batch import make_pool
    from trials.maneuvers import resolve_names
    from trials.report import write_reports
    from trials.trial import PLOTTED_RUNS, TrialSet, run_trial_set, summarize_runs

    names = resolve_names(maneuver)
    prof = load_profile(profile)
    with make_pool() as pool:
        pool.submit(int).result()  # start the workers before the import thread below
        _preload(["pandas"] + (["rerun", "rerun.blueprint"] if save else []))
        if spec == "sim":
            ts = run_trial_set(prof, names, n, seed, profile_name=profile, ablation=ablation,
                               record_first=n if save else PLOTTED_RUNS, pool=pool,
                               progress=ProgressBar("trial") if progress else None)
        else:
            runs = _run_serial(robot, names, n, profile, seed, progress)
            frame, summary = summarize_runs(runs, names)
            ts = TrialSet(profile, seed, n, names, runs, frame, summary, robot=spec)

        def record() -> None:
            if save is not None:
                save.parent.mkdir(parents=True, exist_ok=True)
                save_recording(ts, save, maneuver)

        files = write_reports(ts, out, maneuver, pool=pool, while_plotting=record)
    return ts, files


def _preload(modules: list[str]) -> None:
    """Import heavy modules in a background thread while the workers simulate (the main
    thread only waits then); an import in the main thread waits for it on the module lock."""
    import importlib
    import threading

    def load() -> None:
        for name in modules:
            importlib.import_module(name)

    threading.Thread(target=load, name="preload", daemon=True).start()
