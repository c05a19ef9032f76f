"""`workbench run PROGRAM`: run a program on simulated or serial robots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from workbench.cli import app
from workbench.recording.options import (
    ConnectOption,
    ConnectUrlOption,
    SaveOption,
    SpawnOption,
)


@app.command()
def run(
    program: Annotated[Path, typer.Argument(help="Program file (robot language).")],
    robot: Annotated[list[str] | None, typer.Option(
        "--robot", help="N=SPEC: robot N is 'sim' (default) or 'serial:URL'. Repeatable.")] = None,
    profile: Annotated[str, typer.Option(help="Robot profile name or TOML path.")] = "ideal",
    seed: Annotated[int, typer.Option(help="Seed of the simulated robots' randomness.")] = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="Print each robot's command stream in wire units; move nothing.")
    ] = False,
    limit: Annotated[int, typer.Option(
        help="With --dry-run: stop after this many commands (endless programs).")] = 1000,
    max_s: Annotated[float, typer.Option(
        "--max-s", help="Stop with an error after this much session time (s).")] = 3600.0,
    save: SaveOption = None,
    spawn: SpawnOption = False,
    connect: ConnectOption = False,
    connect_url: ConnectUrlOption = None,
    realtime: Annotated[bool, typer.Option(
        "--realtime", help="Pace simulated robots to the wall clock.")] = False,
    layout: Annotated[Path | None, typer.Option(
        help="Workspace layout (JSON): drawn in the recording, seen by the sonar.")] = None,
    start: Annotated[str | None, typer.Option(
        help="Put the simulated robots down at this named pose of the layout.")] = None,
    baud: Annotated[int, typer.Option(help="Line speed of serial robots (8N1).")] = 9600,
) -> None:
    """Run PROGRAM and report where each robot ended."""
    from interpreter import ProgramError, ProgramRuntimeError, format_all
    from workbench.programs import load_program, parse_program_file
    from workbench.runner import final_report, make_session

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
    from workbench.recording.options import recorder_from_options
    from workbench.recording.signals import terminate_as_interrupt

    session = make_session(robot or [], profile=profile, seed=seed, max_s=max_s,
                           realtime=realtime, layout=layout, start=start, baud=baud)
    recorder = None
    try:
        with terminate_as_interrupt():
            recorder = recorder_from_options(save, spawn, connect, name=program.name,
                                             connect_url=connect_url)
            if recorder is not None:
                recorder.attach(session)
            session.execute(stream)
    except ProgramRuntimeError as exc:
        typer.echo(exc.diagnostic.format(exc.source), err=True)
        raise typer.Exit(1) from None
    finally:
        report = final_report(session)
        try:
            if recorder is not None:
                recorder.close()
        finally:
            session.close()
    if json_out:
        typer.echo(json.dumps(report))
    else:
        for rid, state in report["robots"].items():
            est = state["estimated"]
            typer.echo(f"robot {rid}: x={est['x_cm']} cm y={est['y_cm']} cm "
                       f"theta={est['theta_deg']} deg  {' '.join(state['status'])}")
        typer.echo(f"session time {report['sim_time_s']} s")
