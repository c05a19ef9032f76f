"""Where a session's command stream comes from: a program file in the robot language.

This is the seam between the workbench and the language: :func:`load_program` reads and
parses a program once, before anything moves, and gives the lazy stream of (robot id,
command) that the session carries out. ``plain_commands`` reads the plain-command files of
the first end-to-end run (``.cmd``: one command per line, cm and degrees, for robot 1).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from robot import commands as c
from robot.commands import Command
from robot.errors import OutOfRange
from workbench.errors import WorkbenchError

if TYPE_CHECKING:
    from interpreter import Program


class ProgramFileError(WorkbenchError):
    """A program file can't be read or holds a bad line; the message says file:line:col."""


_PLAIN: dict[str, tuple[type[Command], str]] = {
    # mnemonic: (class, parameter kinds: l = length in cm, a = angle in deg, v = mm/s)
    "GO": (c.Go, "llal"), "GOREL": (c.GoRel, "llal"), "STOP": (c.Stop, "lla"),
    "SPIN": (c.Spin, "a"), "VELOCITY": (c.Velocity, "v"), "SET": (c.SetPose, "lla"),
    "GSET": (c.GSetPose, "lla"), "HOLD": (c.Hold, ""), "START": (c.Start, ""),
    "CANCEL": (c.Cancel, ""),
}


def plain_commands(text: str, filename: str) -> list[tuple[int, Command]]:
    """Parse plain commands (e.g. ``GO 100 0 0 -20``) for robot 1; LOGON 1 comes first."""
    out: list[tuple[int, Command]] = [(1, c.Logon())]
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words or words[0].startswith("'"):
            continue
        name = words[0].upper()
        where = f"{filename}:{number}:{line.index(words[0]) + 1}"
        if name not in _PLAIN:
            raise ProgramFileError(f"{where}: unknown command {words[0]!r}")
        cls, kinds = _PLAIN[name]
        if len(words) - 1 != len(kinds):
            raise ProgramFileError(
                f"{where}: {name} takes {len(kinds)} parameters, got {len(words) - 1}")
        values = []
        for word, kind in zip(words[1:], kinds, strict=True):
            try:
                value = float(word)
            except ValueError:
                raise ProgramFileError(
                    f"{filename}:{number}:{line.index(word) + 1}: {word!r} is not a number"
                ) from None
            values.append(value * 10.0 if kind == "l" else
                          math.radians(value) if kind == "a" else value)
        try:
            out.append((1, cls(*values)))
        except OutOfRange as exc:
            raise ProgramFileError(f"{where}: {exc}") from None
    return out


def read_text(path: Path) -> str:
    """A program file's text without a UTF-8 byte-order mark (not part of the program).
    Raises :class:`ProgramFileError` naming the file and the cause (no such file, a
    directory, permission, or the first byte that is not UTF-8, with its offset and line)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ProgramFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ProgramFileError(f"{path}: is a directory, not a program file") from None
    except PermissionError:
        raise ProgramFileError(f"{path}: permission denied") from None
    except OSError as exc:
        raise ProgramFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ProgramFileError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                               f"offset {exc.start}, line {line})") from None


def parse_program_file(path: Path) -> Program:
    """Read and parse a robot-language program; raises ``interpreter.ProgramError`` with every
    static problem, or :class:`ProgramFileError` when the file can't be read."""
    from interpreter import parse

    return parse(read_text(path), str(path))


def load_program(path: Path, statement_budget: int | None = None
                 ) -> Iterator[tuple[int, Command]]:
    """The command stream of a program file (``.cmd``: plain commands; else the language).
    ``statement_budget``: statements a program may run between two commands (default the
    interpreter's)."""
    if path.suffix == ".cmd":
        return iter(plain_commands(read_text(path), str(path)))
    from interpreter import DEFAULT_STATEMENT_BUDGET, run

    program = parse_program_file(path)
    return run(program, statement_budget=statement_budget or DEFAULT_STATEMENT_BUDGET)
