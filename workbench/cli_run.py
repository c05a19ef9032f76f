"""`workbench run PROGRAM`: run a program on simulated or serial robots.

Prints each GET/GGET reply as the program reaches it, progress while robots drive in real
time, and at the end each robot's estimated and true pose, and where a recording was saved;
exits 1 with the reason when the run failed (:mod:`workbench.running`), in text and
``--json`` alike.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from workbench.cli import app
from workbench.dialect_option import DialectName, DialectOption
from workbench.recording.options import (
    ConnectOption,
    ConnectUrlOption,
    SaveOption,
    SpawnOption,
)

if TYPE_CHECKING:
    from workbench.session import Session


@app.command()
def run(
    program: Annotated[Path, typer.Argument(metavar="PROGRAM",
                                            help="Program file (robot language, or .cmd).")],
    robot: Annotated[list[str] | None, typer.Option(
        "--robot", metavar="N=SPEC",
        help="Robot N (1..255) is 'sim' (default) or 'serial:URL'. Repeatable.")] = None,
    profile: Annotated[str, typer.Option(help="Robot profile name or TOML path.")] = "ideal",
    seed: Annotated[int, typer.Option(
        help="Seed (0 or more) of the simulated robots' randomness.")] = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="Print each robot's command stream in wire units; move nothing.")
    ] = False,
    limit: Annotated[int, typer.Option(
        help="With --dry-run: stop after this many commands (endless programs).")] = 1000,
    max_s: Annotated[float, typer.Option(
        "--max-s", help="Stop with an error after this much session time (s, finite).")
    ] = 3600.0,
    save: SaveOption = None,
    spawn: SpawnOption = False,
    connect: ConnectOption = False,
    connect_url: ConnectUrlOption = None,
    realtime: Annotated[bool, typer.Option(
        "--realtime", help="Pace simulated robots to the wall clock.")] = False,
    layout: Annotated[Path | None, typer.Option(
        metavar="FILE", help="Workspace layout (JSON): drawn in the recording, seen by the "
        "sonar.")] = None,
    start: Annotated[str | None, typer.Option(
        metavar="NAME", help="Put the simulated robots down at this named pose of the layout."
    )] = None,
    baud: Annotated[int, typer.Option(
        help="Line speed (8N1) of serial robots, and of the line modelled for simulated "
        "robots' fast commands.")] = 9600,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", show_default=False,
        help="Show where the robots are while they drive in real time (default: on a "
        "terminal, when a robot is serial or --realtime).")] = None,
    dialect: DialectOption = DialectName.paper,
) -> None:
    """Run PROGRAM and report where each robot ended (estimated and true pose)."""
    from interpreter import ProgramError, format_all
    from workbench import option_checks as check
    from workbench.programs import load_program, parse_program_file

    check.seed(seed)
    check.seconds(max_s, "--max-s")
    check.count(limit, "--limit")
    if save is not None and not (dry_run or realtime or spawn or connect or connect_url):
        from workbench.recording.forked import fork_ahead

        fork_ahead()  # the recording child imports rerun while this command starts
    try:
        if dry_run:
            from interpreter import dry_run as wire_lines

            for line in wire_lines(parse_program_file(program), limit=limit):
                typer.echo(line)
            return
        stream = load_program(program)
    except ProgramError as exc:
        typer.echo(format_all(exc.diagnostics, exc.source), err=True)
        raise typer.Exit(1) from None
    from workbench.runner import make_session

    recording = save is not None or spawn or connect or connect_url is not None
    session = make_session(robot or [], profile=profile, seed=seed, max_s=max_s,
                           realtime=realtime, layout=layout, start=start, baud=baud,
                           record=recording, dialect=dialect.value)
    _run_session(session, stream, program, json_out=json_out, save=save, spawn=spawn,
                 connect=connect, connect_url=connect_url, progress=progress)


def _run_session(session: Session, stream: Any, program: Path, *, json_out: bool,
                 save: Path | None, spawn: bool, connect: bool, connect_url: str | None,
                 progress: bool | None) -> None:
    """Carry out ``stream`` with the replies, progress and recording asked for; print the
    end; exit 1 with the reason when the run failed."""
    from workbench.errors import RecordingError
    from workbench.interrupts import Interrupted
    from workbench.progress import DriveProgress
    from workbench.recording.options import recorder_from_options
    from workbench.runner import final_report, report_lines
    from workbench.running import Replies, carry_out, reply_text

    replies = Replies(on_reply=None if json_out else lambda e: typer.echo(reply_text(e)))
    session.listeners.append(replies)
    shown = None
    if progress or (progress is None and session.realtime and sys.stderr.isatty()):
        shown = DriveProgress()
        session.step_hooks.append(shown)
    recorder = None
    failure: str | None = None
    try:
        try:
            recorder = recorder_from_options(save, spawn, connect, name=program.name,
                                             session=session,
                                             connect_url=connect_url)
            if recorder is not None:
                recorder.attach(session)
            failure = carry_out(session, stream)
        finally:
            if shown is not None:
                shown.close()
            try:
                if recorder is not None:
                    recorder.close()
            except RecordingError as exc:
                failure = f"{failure}\n{exc}" if failure else str(exc)
            finally:
                session.close()
    except KeyboardInterrupt as exc:
        kept = (f"; the recording so far is in {save}" if save is not None and recorder
                else "")
        raise Interrupted.of(exc, f"workbench run {program} at session time "
                                  f"{session.now_s:.2f} s{kept}") from None
    report = final_report(session)
    whole = recorder is not None and recorder.whole  # a failed one is not said saved
    saved = str(save) if save is not None and whole else None
    if json_out:
        report.update(ok=failure is None, replies=list(replies.kept),
                      replies_total=replies.total)
        if failure is not None:
            report["error"] = failure
        if saved is not None:
            report["recording"] = saved
        typer.echo(json.dumps(report))
    else:
        for line in report_lines(session):
            typer.echo(line)
        if saved is not None:
            typer.echo(f"recording saved to {saved} (open it with: workbench view {saved})")
    if failure is not None:
        for line in failure.splitlines():
            typer.echo(line if ": error: " in line or line.startswith(" ")
                       else f"workbench: error: {line}", err=True)
        raise typer.Exit(1)
