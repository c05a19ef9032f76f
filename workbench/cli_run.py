"""`workbench run PROGRAM`: run a program on simulated or serial robots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from workbench.cli import app


@app.command()
def run(
    program: Annotated[Path, typer.Argument(help="Program file (robot language).")],
    robot: Annotated[list[str] | None, typer.Option(
        "--robot", help="N=SPEC: robot N is 'sim' (default) or 'serial:URL'. Repeatable.")] = None,
    profile: Annotated[str, typer.Option(help="Robot profile name or TOML path.")] = "ideal",
    seed: Annotated[int, typer.Option(help="Seed of the simulated robots' randomness.")] = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Run PROGRAM and report where each robot ended."""
    from workbench.programs import load_program
    from workbench.runner import final_report, make_session

    session = make_session(robot or [], profile=profile, seed=seed)
    try:
        session.execute(load_program(program))
        report = final_report(session)
    finally:
        session.close()
    if json_out:
        typer.echo(json.dumps(report))
    else:
        for rid, state in report["robots"].items():
            est = state["estimated"]
            typer.echo(f"robot {rid}: x={est['x_cm']} cm y={est['y_cm']} cm "
                       f"theta={est['theta_deg']} deg  {' '.join(state['status'])}")
        typer.echo(f"simulated time {report['sim_time_s']} s")
