"""The UMBmark square as a maneuver: a robot-language program like the other maneuvers',
generated for a side length and a direction.

From rest at the origin heading along +x, each of the four legs ends at rest on a corner
(``STOP``) and the robot turns there on the spot by 90 degrees (``SPIN``): to the left,
counter-clockwise (``ccw``, the square on the +y side), or to the right, clockwise (``cw``,
the square on the -y side). After the fourth turn it rests on the start pose it believes it
came back to; the return position error is measured there."""

from __future__ import annotations

import functools
import math
from pathlib import Path

from robot.frames import Pose
from robot.units import cm_to_mm
from trials.errors import TrialError
from trials.maneuvers import Maneuver

DIRECTIONS: tuple[str, ...] = ("cw", "ccw")
"""Clockwise, counter-clockwise: the order of the runs (cw first, then alternating)."""
TURN_SIGN = {"cw": -1, "ccw": 1}
"""The sign of each turn in this project's counter-clockwise-positive convention."""
DEFAULT_SIDE_CM = 400.0
"""Borenstein and Feng's 4 m square."""
SIDE_MIN_CM = 20.0
SIDE_MAX_CM = 3000.0
"""Sides the test takes: above the robot's own size, and the corners' coordinates within the
wire's int16 millimetres (+-3276.7 cm)."""


def check_side(side_cm: float) -> float:
    """``side_cm`` if it is a side the test takes, else TrialError saying why."""
    if not math.isfinite(side_cm) or not SIDE_MIN_CM <= side_cm <= SIDE_MAX_CM:
        raise TrialError(f"--side {side_cm:g}: the square's side must be between "
                         f"{SIDE_MIN_CM:g} and {SIDE_MAX_CM:g} cm")
    return side_cm


def corners_cm(side_cm: float, direction: str) -> list[tuple[float, float, float]]:
    """The four rest poses (x_cm, y_cm, heading_deg of the leg that ends there), in order."""
    s = TURN_SIGN[direction]
    return [(side_cm, 0.0, 0.0), (side_cm, s * side_cm, 90.0 * s),
            (0.0, s * side_cm, 180.0 * s), (0.0, 0.0, 270.0 * s)]


def _num(value: float) -> str:
    """A number as the program writes it (no float noise, every digit that matters)."""
    return f"{value:.10g}"


def square_program(side_cm: float, direction: str) -> str:
    """The robot-language program of one run (cm, degrees)."""
    s = TURN_SIGN[direction]
    way = "counter-clockwise (left turns)" if s > 0 else "clockwise (right turns)"
    lines = [f"REM UMBmark: a {_num(side_cm)} cm square, {way}, at rest on every corner and",
             "REM turning there on the spot; back at rest on the start pose.",
             "LOGON 1", "SET 1 0 0 0", "GSET 1 0 0 0"]
    for x, y, heading in corners_cm(side_cm, direction):
        lines += [f"STOP {_num(x)} {_num(y)} {_num(heading)}", f"SPIN {90 * s}"]
    return "\n".join([*lines, "END"]) + "\n"


@functools.cache
def square_maneuver(side_cm: float, direction: str) -> Maneuver:
    """The square of side ``side_cm`` driven ``direction`` (``cw`` or ``ccw``) as a
    maneuver named ``umbmark-cw`` / ``umbmark-ccw``: start and target the origin heading
    along +x, the square as its reference line. Parsed and evaluated once per process."""
    import interpreter

    if direction not in TURN_SIGN:
        raise TrialError(f"unknown direction {direction!r}; one of {', '.join(DIRECTIONS)}")
    check_side(side_cm)
    name = f"umbmark-{direction}"
    text = square_program(side_cm, direction)
    try:
        commands = tuple(interpreter.run(interpreter.parse(text, f"{name}.rob")))
    except interpreter.InterpreterError as exc:  # pragma: no cover - the program is ours
        raise TrialError(f"{name}.rob: {exc}") from None
    origin: Pose = (0.0, 0.0, 0.0)
    path = ((0.0, 0.0), *((x, y) for x, y, _ in corners_cm(side_cm, direction)))
    way = "clockwise" if direction == "cw" else "counter-clockwise"
    return Maneuver(
        name=name, title=f"UMBmark {way}", figure="UMBmark",
        description=f"a {_num(side_cm)} cm square {way}, at rest on each corner, back to the start",
        program_path=Path(f"{name}.rob"), program_text=text, start_pose=origin,
        target_pose=origin, path_cm=(path,),
        geometry={"side_cm": side_cm, "side_mm": cm_to_mm(side_cm)}, commands=commands)
