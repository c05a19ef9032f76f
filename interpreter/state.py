"""The evaluator's whole state, in one explicit object."""

from __future__ import annotations

from dataclasses import dataclass, field

from robot.commands import Command

N_VARIABLES = 26


@dataclass(slots=True)
class MachineState:
    """Everything a running program has.

    ``pc``: index of the next statement (valid whenever the evaluator has yielded or stopped);
    ``variables``: A..Z as 26 int16 values (the list object is never replaced);
    ``gosub_stack``: (return statement index, FOR-stack depth at the GOSUB);
    ``for_stack``: (index of the FOR statement, limit) of each running loop, innermost last;
    ``logged_on``: robots named by LOGON and not LOGOFF, most recent last (slow commands go
    to the last); ``out``: the (robot, command) being handed out; ``halted``: END reached.
    """

    pc: int = 0
    variables: list[int] = field(default_factory=lambda: [0] * N_VARIABLES)
    gosub_stack: list[tuple[int, int]] = field(default_factory=list)
    for_stack: list[tuple[int, int]] = field(default_factory=list)
    logged_on: list[int] = field(default_factory=list)
    out: tuple[int, Command] | None = None
    halted: bool = False

    def variable(self, name: str) -> int:
        """The value of variable ``name`` (a letter, either case)."""
        if len(name) != 1 or not ("A" <= name.upper() <= "Z"):
            raise ValueError(f"variables are the letters A..Z, not {name!r}")
        return self.variables[ord(name.upper()) - ord("A")]
