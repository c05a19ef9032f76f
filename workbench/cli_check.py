"""`workbench check FILE`: every static problem of a robot program, before anything runs.

Imports only the interpreter (no rerun, no pandas), so it starts fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from workbench.cli import app, fail


def read_program(path: Path) -> str:
    """The text of the program at ``path``; raises typer.Exit with a clear message."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise fail(f"{path}: no such file") from None
    except IsADirectoryError:
        raise fail(f"{path}: is a directory, not a program file") from None
    except PermissionError:
        raise fail(f"{path}: permission denied") from None
    except OSError as exc:
        raise fail(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise fail(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                   f"{exc.start}, line {line})") from None


@app.command()
def check(
    program: Annotated[Path, typer.Argument(help="The robot program (.rob) to check.")],
) -> None:
    """Report every problem in PROGRAM (FILE:LINE:COL: error: message); exit 1 if any."""
    from interpreter import check as check_source
    from interpreter import parse

    source = read_program(program)
    if source.startswith("\ufeff"):
        source = source[1:]  # a UTF-8 byte-order mark is not part of the program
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
