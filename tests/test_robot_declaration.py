"""Each command is declared once (robot/commands.py); everything else derives from it.

A toy slow command and a toy fast command are declared in a fixture; the interpreter, the dry
run, the console, ``.cmd`` files, the wire tables, the translation to packets, the link's
mnemonics and the command log's descriptions all know them at once, and forget them after.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import pytest

from interpreter import dry_run, parse, run
from interpreter.errors import ProgramError
from protocol import wire
from protocol.packets import Params, Run, mnemonic
from protocol.translate import to_command, to_packet, to_run
from robot import commands as c
from robot.commands import COMMANDS, Command, declare
from robot.units import Unit
from workbench.console.parser import RobotCommand, help_text, is_fast_command, parse_line
from workbench.programs import plain_commands
from workbench.session import describe


@dataclass(frozen=True)
class Toys:
    nudge: type[Command]
    toot: type[Command]


@pytest.fixture
def toys() -> Iterator[Toys]:
    @declare("NUDGE", wire="J", slow=True, params=(("d", Unit.LENGTH), ("a", Unit.ANGLE)))
    @dataclass(frozen=True, slots=True)
    class Nudge(Command):
        """NUDGE d a: creep d cm, turning by a degrees (a toy)."""

        distance_mm: float
        turn_rad: float

    @declare("TOOT", wire="K", params=(("v", Unit.SPEED),))
    @dataclass(frozen=True, slots=True)
    class Toot(Command):
        """TOOT n v: sound the horn at a pitch (a toy fast command with a parameter)."""

        pitch_mm_s: float

    try:
        yield Toys(Nudge, Toot)
    finally:
        COMMANDS.remove("NUDGE")
        COMMANDS.remove("TOOT")


def test_the_interpreter_parses_builds_and_checks_a_declared_toy_command(toys: Toys) -> None:
    program = parse("LOGON 1\nNUDGE 5 90\nTOOT 2 300\n", "toy.rob")
    commands = list(run(program))
    assert commands[1] == (1, toys.nudge(50.0, math.radians(90)))
    assert commands[2] == (2, toys.toot(300.0))
    with pytest.raises(ProgramError, match=r"NUDGE takes 2 parameters \(d a\), got 1"):
        parse("LOGON 1\nNUDGE 5\n", "toy.rob")
    with pytest.raises(ProgramError,
                       match=r"TOOT takes 2 parameters \(the robot number n, then v\), got 1"):
        parse("TOOT 300\n", "toy.rob")


def test_the_dry_run_shows_a_toy_command_in_wire_units(toys: Toys) -> None:
    lines = list(dry_run(parse("LOGON 1\nNUDGE 5 90\nTOOT 1 300\n", "toy.rob")))
    assert lines[1:] == ["robot 1: NUDGE d=50 a=900", "robot 1: TOOT v=300"]


def test_the_console_and_cmd_files_read_a_toy_command(toys: Toys) -> None:
    assert parse_line("nudge 5 90") == RobotCommand(None, toys.nudge(50.0, math.radians(90)))
    assert parse_line("TOOT 2 300") == RobotCommand(2, toys.toot(300.0))
    assert is_fast_command("toot") and not is_fast_command("nudge")
    assert "NUDGE d a" in help_text() and "TOOT n v" in help_text()
    assert plain_commands("NUDGE 5 90\nTOOT 300\n", "toy.cmd") == [
        (1, c.Logon()), (1, toys.nudge(50.0, math.radians(90))), (1, toys.toot(300.0))]


def test_the_wire_tables_translation_and_mnemonics_know_a_toy_command(toys: Toys) -> None:
    assert wire.B_PARAM_COUNTS["J"] == 2 and wire.B_PARAM_COUNTS["K"] == 1
    assert "J" in wire.RUN_OPCODES and "K" not in wire.RUN_OPCODES
    assert "J" in wire.ALL_CODES and "K" in wire.B_CODES
    nudge = toys.nudge(50.0, math.radians(90))
    packet = to_packet(nudge)
    assert packet == Params("J", (50, 900))
    assert to_command(packet) == nudge
    assert to_run([nudge, c.Spin(0.0)]) == Run((packet, Params("P", (0,))))
    assert to_packet(toys.toot(300.0)) == Params("K", (300,))
    assert mnemonic(packet) == "NUDGE" and mnemonic(Params("K", (1,))) == "TOOT"


def test_the_command_log_describes_a_toy_command_in_language_units(toys: Toys) -> None:
    assert describe(toys.nudge(50.0, math.radians(90))) == "NUDGE 5 90"
    assert describe(toys.toot(300.0)) == "TOOT 300"


def test_a_toy_command_is_forgotten_after_its_test() -> None:
    assert "NUDGE" not in COMMANDS and "J" not in wire.B_PARAM_COUNTS
    assert wire.RUN_OPCODES == "GQRPV" and wire.A_CODES == "LFMAHSC12345678"
    assert parse_line("GO 1 2 3 4").command == c.Go(10.0, 20.0, math.radians(3), 40.0)


def test_a_declaration_must_match_its_fields_and_codes() -> None:
    with pytest.raises(ValueError, match="field speed_mm_s does not hold a LENGTH"):
        @declare("BAD", wire="j", params=(("x", Unit.LENGTH),))
        @dataclass(frozen=True, slots=True)
        class Bad(Command):
            speed_mm_s: float
    with pytest.raises(ValueError, match="wire code 'G' is already used"):
        @declare("WORSE", wire="G")
        @dataclass(frozen=True, slots=True)
        class Worse(Command):
            pass
    assert "BAD" not in COMMANDS and "WORSE" not in COMMANDS
