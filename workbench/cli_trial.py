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
    """Write every run into a Rerun recording: per maneuver the reference path (static),
    each recorded run's true trajectory on the timelines ``run`` and ``sim_time``, and the
    end point and errors of every run on ``run``.

    (workbench/recording was not there when this was written: logged with rerun directly,
    one ``send_columns`` call per run and entity.)"""
    import numpy as np
    import rerun as rr
    import rerun.blueprint as rrb

    from trials.maneuvers import load_maneuver

    rec = rr.RecordingStream("workbench", recording_id=f"trial-{spec}-seed{ts.seed}-n{ts.n}")
    rec.save(str(path))
    rec.send_blueprint(rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial2DView(origin="/trials", name="Runs"),
                       rrb.TimeSeriesView(origin="/errors", name="End errors"),
                       column_shares=[2, 1]),
        rrb.TimePanel(timeline="run", play_state="following"), collapse_panels=True))
    for name in ts.maneuvers:
        m = load_maneuver(name)
        rec.log(f"trials/{name}/path", rr.LineStrips2D([np.array(line) for line in m.path_cm],
                                                      colors=[(0, 0, 0)]), static=True)
        runs = ts.runs_of(name)
        run_idx = np.array([r.run for r in runs], dtype=np.int64)
        for r in runs:
            if r.trace is None:
                continue
            t = r.trace["time_s"]
            xy = np.column_stack((r.trace["true_x_mm"], r.trace["true_y_mm"])) / 10.0
            est = np.column_stack((r.trace["est_x_mm"], r.trace["est_y_mm"])) / 10.0
            idx = [rr.TimeColumn("run", sequence=np.full(len(t), r.run, dtype=np.int64)),
                   rr.TimeColumn("sim_time", duration=t)]
            rec.send_columns(f"trials/{name}/robots/1/true", indexes=idx,
                             columns=rr.Points2D.columns(positions=xy))
            rec.send_columns(f"trials/{name}/robots/1/estimate", indexes=idx,
                             columns=rr.Points2D.columns(positions=est))
        ends = np.array([(r.true_end[0] / 10.0, r.true_end[1] / 10.0) for r in runs])
        rec.send_columns(f"trials/{name}/end", indexes=[rr.TimeColumn("run", sequence=run_idx)],
                         columns=rr.Points2D.columns(positions=ends))
        for err in ("x_e_cm", "y_e_cm", "theta_e_deg"):
            vals = np.array([getattr(r, err) for r in runs], dtype=np.float64)
            rec.send_columns(f"errors/{name}/{err}",
                             indexes=[rr.TimeColumn("run", sequence=run_idx)],
                             columns=rr.Scalars.columns(scalars=vals))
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


def _run_serial(spec_text: str, names: tuple[str, ...], n: int, profile: str, seed: int,
                progress: bool) -> list[Any]:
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
            typer.prompt(f"{m.name} run {i + 1}/{n}: put robot {rid} on the start pose "
                         f"({m.start_pose[0] / 10:g} cm, {m.start_pose[1] / 10:g} cm, "
                         f"{math.degrees(m.start_pose[2]):g} deg), then press Enter",
                         default="", show_default=False, err=True)

    def measure(m: Any, i: int) -> Pose:
        while True:
            text = typer.prompt(f"{m.name} run {i + 1}/{n}: measured end pose "
                                "'x_cm y_cm theta_deg'", err=True)
            try:
                return parse_measured_pose(text)
            except Exception as exc:  # TrialError: ask again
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
    from workbench.runner import parse_robot_spec

    _, spec = parse_robot_spec(robot)
    if save is not None and save.suffix != ".rrd":
        raise fail(f"--save {save}: the recording must be a .rrd file", 2)
    progress = not json_out and sys.stdout.isatty()
    try:
        ts, files = _trial(maneuver, n, seed, profile, robot, spec, out, save, ablation,
                           progress)
    except (TrialError, RobotError) as exc:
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
