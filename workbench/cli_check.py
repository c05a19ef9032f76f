"""`workbench check FILE`: every static problem of a robot program, before anything runs.

Imports only the interpreter (no rerun, no pandas), so it starts fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from workbench.cli import app, fail


@app.command()
def check(
    program: Annotated[Path, typer.Argument(help="The robot program (.rob) to check.")],
) -> None:
    """Report every problem in PROGRAM (FILE:LINE:COL: error: message); exit 1 if any."""
    from interpreter import check as check_source
    from interpreter import parse
    from workbench.programs import ProgramFileError, read_text

    try:
        source = read_text(program)
    except ProgramFileError as exc:
        raise fail(str(exc)) from None
    name = str(program)
    diagnostics = check_source(source, name)
    if diagnostics:
        for diag in diagnostics:
            typer.echo(diag.format(source))
        count = len(diagnostics)
        typer.echo(f"{name}: {count} error{'s' if count != 1 else ''}")
        raise typer.Exit(1)
    parsed = parse(source, name)
    n = len(parsed.statements)
    typer.echo(f"{name}: ok ({n} statement{'s' if n != 1 else ''}, "
               f"{len(parsed.labels)} label{'s' if len(parsed.labels) != 1 else ''})")
