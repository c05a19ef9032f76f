"""The robot language of paper 4.1.3: tokenizer, parser (AST with source spans), evaluator.

Public API (see docs/language.md for the language itself)::

    parse(source, filename="<program>") -> Program      raises ProgramError (all diagnostics)
    check(source, filename="<program>") -> list[Diagnostic]          [] when the program is clean
    Evaluator(program, statement_budget=100000, gosub_depth=256)   iterate: (robot id, Command)
    run(program, statement_budget=100000, gosub_depth=256) -> Iterator[tuple[int, Command]]
    dry_run(program, limit=1000, statement_budget=100000) -> Iterator[str]     wire-unit lines

A program is parsed and checked once, before anything moves. Commands come out as
``robot.commands`` objects (mm, radians, mm/s), converted from the program's cm and degrees.
The consumer must wait until a robot is idle before acting on a fast command from a program.
"""

from __future__ import annotations

from interpreter.diagnostics import Diagnostic, format_all
from interpreter.dryrun import dry_run, format_command
from interpreter.errors import InterpreterError, ProgramError, ProgramRuntimeError
from interpreter.evaluator import (
    DEFAULT_GOSUB_DEPTH,
    DEFAULT_STATEMENT_BUDGET,
    Evaluator,
    run,
)
from interpreter.int16 import wrap16
from interpreter.nodes import Program
from interpreter.parser import parse_program


def parse(source: str, filename: str = "<program>") -> Program:
    """Parse and check ``source``; raises :class:`ProgramError` holding every diagnostic."""
    program, diagnostics = parse_program(source, filename)
    if program is None:
        raise ProgramError(diagnostics, source)
    return program


def check(source: str, filename: str = "<program>") -> list[Diagnostic]:
    """Every static problem of ``source``, in source order; empty when it is clean."""
    _, diagnostics = parse_program(source, filename)
    return diagnostics


__all__ = [
    "DEFAULT_GOSUB_DEPTH",
    "DEFAULT_STATEMENT_BUDGET",
    "Diagnostic",
    "Evaluator",
    "InterpreterError",
    "Program",
    "ProgramError",
    "ProgramRuntimeError",
    "check",
    "dry_run",
    "format_all",
    "format_command",
    "parse",
    "run",
    "wrap16",
]
