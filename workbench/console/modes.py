"""The console engine's mode switches: SIMULATION (simulated twins of every robot, the real
session kept aside) and GRAPHIC (layout editing), and putting a layout into use."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from robot.profile import RobotProfile
from workbench.console.errors import ConsoleError
from workbench.console.items import (
    EXECUTION,
    GRAPHIC,
    SIMULATION,
    Outcome,
    RunningProgram,
    Targets,
)
from workbench.console.simulation import simulated_copy
from workbench.session import Session


@dataclass
class Saved:
    """The real session and what went with it, kept aside during SIMULATION."""

    session: Session
    targets: Targets
    flags: dict[int, int]


class ModeSwitching:
    """The mode-switching part of :class:`workbench.console.engine.Engine` (its state lives
    there; this class only groups the methods)."""

    session: Session
    real: Session
    mode: str
    targets: Targets
    programs: list[RunningProgram]
    profile: RobotProfile
    seed: int
    out: Callable[[str], None]
    on_layout: Callable[[Any], None] | None
    _saved: Saved | None
    _flags: dict[int, int]
    _placed: set[int]
    _end_program: Callable[[RunningProgram, str], None]  # Engine's: say how a program ended

    def _enter_simulation(self) -> Outcome:
        if self.mode != EXECUTION:
            raise ConsoleError(f"SIMULATION is entered from execution mode; this is {self.mode} "
                               "mode")
        if self.programs:
            raise ConsoleError("a program is running ("
                               + ", ".join(q.label for q in self.programs)
                               + "): WAIT for it, or BREAK, before SIMULATION")
        self._saved = Saved(self.real, self.targets.copy(), dict(self._flags))
        self.session = simulated_copy(self.real, self.profile, self.seed)
        self.mode = SIMULATION
        self._placed.clear()
        self._apply_layout(new_only=True)
        ids = ", ".join(str(r) for r in sorted(self.session.handles)) or "none"
        self.out(f"ok: SIMULATION mode: simulated copies of robot {ids}; END SIMULATION "
                 "restores the robots as they are now")
        return Outcome()

    def _leave_simulation(self) -> Outcome:
        if self.mode != SIMULATION or self._saved is None:
            raise ConsoleError("not in SIMULATION mode (type SIMULATION to enter it)")
        for prog in list(self.programs):
            self._end_program(prog, "stopped (END SIMULATION)")
        self.session.close()
        saved = self._saved
        self.session, self.targets = saved.session, saved.targets
        self._saved = None
        self.mode = EXECUTION
        self._flags = saved.flags
        self._placed = set(self.session.handles)
        self.session.resync_clock()
        self.out("ok: execution mode: every robot restored to its state at SIMULATION")
        return Outcome()

    def _enter_graphic(self) -> Outcome:
        if self.mode != EXECUTION:
            raise ConsoleError(f"GRAPHIC is entered from execution mode; this is {self.mode} "
                               "mode (END SIMULATION first)")
        self.mode = GRAPHIC
        return Outcome(data=self.session.layout)

    def _leave_graphic(self, note: str, layout: Any) -> Outcome:
        """Back to execution mode; ``layout`` (None: keep the one in use) goes into use."""
        self.mode = EXECUTION
        note = f"{note}; " if note else ""
        if layout is not None:
            self.session.layout = layout
            self._apply_layout(new_only=False)
            if self.on_layout is not None:
                self.on_layout(layout)
            self.out(f"ok: {note}layout {layout.name!r} in use ({len(layout.items)} items)")
        else:
            self.out(f"ok: {note}the layout in use is unchanged")
        return Outcome()


    def _apply_layout(self, new_only: bool) -> None:
        """Give the simulated robots (those new to the engine, or all) the sonar obstacles of
        the layout in use."""
        layout = self.session.layout
        obstacles = layout.to_obstacles() if layout is not None and layout.items else None
        for rid, handle in self.session.handles.items():
            if new_only and rid in self._placed:
                continue
            handle.see(obstacles)
            self._placed.add(rid)
