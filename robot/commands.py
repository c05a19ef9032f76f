"""The locomotion commands of paper 4.1.1 and 4.1.2, in the robot's internal units.

Every package speaks this vocabulary: the interpreter yields these objects, the protocol
encodes them, the executive carries them out. Positions are mm, angles radians, speeds mm/s;
the conversion from the language's cm and degrees (and the wire's mm and 0.1 degree) happens
once, at each boundary. Commands are frozen dataclasses and validate themselves on creation:
a value the robot would refuse raises :class:`robot.errors.OutOfRange`.

Slow commands queue in the robot's FIFO; fast commands act at once.

Each command is declared once, here, with :func:`robot.command_spec.declare`: its name, its
parameters with their unit kind, slow or fast, its wire code. Everything else (the
language, the dry run, the console, ``.cmd`` files, the wire tables, the translation to
packets, mnemonics, the command log's descriptions) derives from :data:`COMMANDS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from robot.command_spec import COMMANDS, CommandSpec, declare
from robot.errors import OutOfRange
from robot.units import Unit, deg_to_rad

SPEED_MIN_MM_S = 200.0
"""Slowest VELOCITY the robot accepts (paper 4.1.1)."""
SPEED_MAX_MM_S = 1000.0
"""Fastest VELOCITY the robot accepts (paper 4.1.1)."""
SPEED_DEFAULT_MM_S = 500.0
"""Cruise speed after power-up (paper 4.1.1)."""

ROBOT_ID_MIN = 1
ROBOT_ID_MAX = 255
"""Robot numbers (the ``n`` of the fast commands, ``--robot N=``, ``--id``): 1..255 in
programs, at the console and on the command line alike. The number is the master's name for a
robot; one byte holds it (a robot address on a shared line), and 255 robots are far more than
one master supervises."""

COORD_LIMIT_MM = 32767.0
"""Largest magnitude of a position the wire's int16 in mm can carry."""
ANGLE_LIMIT_RAD = deg_to_rad(3276.7)
"""Largest magnitude of an angle the wire's int16 in 0.1 degree can carry."""


def _check_finite(name: str, value: float, limit: float) -> None:
    if not math.isfinite(value) or abs(value) > limit:
        raise OutOfRange(f"{name}={value!r} is outside +-{limit:g}")


def _check_pose(x_mm: float, y_mm: float, theta_rad: float) -> None:
    _check_finite("x_mm", x_mm, COORD_LIMIT_MM)
    _check_finite("y_mm", y_mm, COORD_LIMIT_MM)
    _check_finite("theta_rad", theta_rad, ANGLE_LIMIT_RAD)


L, A, S, K = Unit.LENGTH, Unit.ANGLE, Unit.SPEED, Unit.CODE
_POSE = (("x", L), ("y", L), ("theta", A))


@dataclass(frozen=True, slots=True)
class Command:
    """Base of every command. ``mnemonic`` is the paper's name, ``slow`` says FIFO or not,
    ``spec`` is the declaration (all three set by ``declare``)."""

    mnemonic: ClassVar[str] = ""
    slow: ClassVar[bool] = False
    spec: ClassVar[CommandSpec]


@dataclass(frozen=True, slots=True)
class _PathCommand(Command):
    """A slow command that defines a path frame (origin x, y and heading theta)."""

    x_mm: float
    y_mm: float
    theta_rad: float

    def __post_init__(self) -> None:
        _check_pose(self.x_mm, self.y_mm, self.theta_rad)


@declare("GO", wire="G", slow=True, params=(*_POSE, ("e", L)))
@dataclass(frozen=True, slots=True)
class Go(_PathCommand):
    """GO x y theta e: track the X axis of the frame (x, y, theta) in the reference frame,
    leaving it for the next path where the frame's X coordinate reaches ``exit_mm``."""

    exit_mm: float

    def __post_init__(self) -> None:
        _PathCommand.__post_init__(self)
        _check_finite("exit_mm", self.exit_mm, COORD_LIMIT_MM)


@declare("STOP", wire="Q", slow=True, params=_POSE)
@dataclass(frozen=True, slots=True)
class Stop(_PathCommand):
    """STOP x y theta: track the line through (x, y) at heading theta and rest at (x, y)."""


@declare("GOREL", wire="R", slow=True, params=(*_POSE, ("e", L)))
@dataclass(frozen=True, slots=True)
class GoRel(_PathCommand):
    """GOREL x y theta e: as GO, with the frame given relative to the previous path frame."""

    exit_mm: float

    def __post_init__(self) -> None:
        _PathCommand.__post_init__(self)
        _check_finite("exit_mm", self.exit_mm, COORD_LIMIT_MM)


@declare("SPIN", wire="P", slow=True, params=(("theta", A),))
@dataclass(frozen=True, slots=True)
class Spin(Command):
    """SPIN theta: turn on the spot, from rest, by theta (counter-clockwise positive)."""

    theta_rad: float

    def __post_init__(self) -> None:
        _check_finite("theta_rad", self.theta_rad, ANGLE_LIMIT_RAD)


@declare("VELOCITY", wire="V", slow=True, params=(("v", S),))
@dataclass(frozen=True, slots=True)
class Velocity(Command):
    """VELOCITY v: set the cruise speed of the following motions, 200..1000 mm/s."""

    speed_mm_s: float

    def __post_init__(self) -> None:
        if not (SPEED_MIN_MM_S <= self.speed_mm_s <= SPEED_MAX_MM_S):
            raise OutOfRange(
                f"VELOCITY {self.speed_mm_s:g} mm/s is outside "
                f"{SPEED_MIN_MM_S:g}..{SPEED_MAX_MM_S:g} mm/s"
            )


@declare("LOGON", wire="L")
@dataclass(frozen=True, slots=True)
class Logon(Command):
    """LOGON: the master starts talking to the robot."""


@declare("LOGOFF", wire="F")
@dataclass(frozen=True, slots=True)
class Logoff(Command):
    """LOGOFF: the robot leaves the master's control."""


@declare("MANUAL", wire="M")
@dataclass(frozen=True, slots=True)
class Manual(Command):
    """MANUAL: pause automatic motion; manual moves 1..8 drive the robot."""


@declare("AUTO", wire="A")
@dataclass(frozen=True, slots=True)
class Auto(Command):
    """AUTO: leave manual mode and resume the paused automatic motion."""


@declare("GET", wire="Z", query=True)
@dataclass(frozen=True, slots=True)
class Get(Command):
    """GET: report the pose in the current path frame and the status word."""


@declare("GGET", wire="N", query=True)
@dataclass(frozen=True, slots=True)
class GGet(Command):
    """GGET: report the pose in the reference frame and the status word."""


@declare("SET", wire="T", params=_POSE)
@dataclass(frozen=True, slots=True)
class SetPose(Command):
    """SET x y theta: set the robot's pose in the current path frame."""

    x_mm: float
    y_mm: float
    theta_rad: float

    def __post_init__(self) -> None:
        _check_pose(self.x_mm, self.y_mm, self.theta_rad)


@declare("GSET", wire="U", params=_POSE)
@dataclass(frozen=True, slots=True)
class GSetPose(Command):
    """GSET x y theta: set the robot's pose in the reference frame."""

    x_mm: float
    y_mm: float
    theta_rad: float

    def __post_init__(self) -> None:
        _check_pose(self.x_mm, self.y_mm, self.theta_rad)


@declare("HOLD", wire="H")
@dataclass(frozen=True, slots=True)
class Hold(Command):
    """HOLD: decelerate to rest and pause what is under way."""


@declare("START", wire="S")
@dataclass(frozen=True, slots=True)
class Start(Command):
    """START: resume what HOLD paused."""


@declare("CANCEL", wire="C")
@dataclass(frozen=True, slots=True)
class Cancel(Command):
    """CANCEL: empty the FIFO, stop, and become IDLE."""


MANUAL_DIRECTIONS = {
    1: "forward",
    2: "backward",
    3: "spin left",
    4: "spin right",
    5: "forward-left",
    6: "forward-right",
    7: "backward-left",
    8: "backward-right",
}
"""The manual moves of Table 1, keyed by their wire byte digit."""


@declare("MOVE", wire="".join(str(d) for d in MANUAL_DIRECTIONS), params=(("d", K),),
         language=False)
@dataclass(frozen=True, slots=True)
class ManualMove(Command):
    """A manual move 1..8 (arrow keys and diagonals), accepted only in MANUAL mode."""

    direction: int

    def __post_init__(self) -> None:
        if self.direction not in MANUAL_DIRECTIONS:
            raise OutOfRange(f"manual move {self.direction!r} is not one of 1..8")


SLOW_COMMANDS: tuple[type[Command], ...] = COMMANDS.slow()
FAST_COMMANDS: tuple[type[Command], ...] = COMMANDS.fast()
PathCommand = Go | GoRel | Stop
"""The slow commands that define a path frame."""


