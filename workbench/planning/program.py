"""The planned legs as a program in the robot language, readable by a person.

Shape of the program (``docs/planning.md`` has a whole one)::

    ' header: what was planned, how, what the check found, what to run
    LOGON 1
    VELOCITY 500
    SPIN -37                    ' face W1 (the start heading is 0 deg)
    ' leg 1: start (100, 100) -> W1 (170, 47): 88 cm at 500 mm/s, keeps 10.2 cm (item #3 circle)
    GO 170 47 -37 -12           ' W1: turn +23 deg, leave 12 cm before it
    ...
    STOP 260 -60 -90            ' door_out
    SPIN 180                    ' goal heading 90 deg
    END

Every leg is a GO in absolute coordinates (a frame per leg, its origin the waypoint where the
leg ends, as the paper's Figure 9 puts its corners): the numbers can be read against the
layout, and no rounding adds up from leg to leg as GOREL's relative frames would. A corner the
robot cannot drive through within the clearance is a STOP there and a SPIN.
"""

from __future__ import annotations

from robot.units import mm_to_cm
from workbench.planning.legs import DRIVE, GOAL, STOP, Leg

COMMENT_COLUMN = 28


def _cm(value_mm: float) -> str:
    return f"{mm_to_cm(value_mm):.1f}"


def _statement(text: str, comment: str = "") -> str:
    if not comment:
        return text
    return f"{text:<{COMMENT_COLUMN - 1}} ' {comment}"


def waypoint_name(index: int, count: int, start_name: str, goal_name: str) -> str:
    """``start_name`` for 0, ``goal_name`` for ``count``, W1, W2, ... between."""
    if index == 0:
        return start_name
    if index == count:
        return goal_name
    return f"W{index}"


def leg_comment(leg: Leg, n: int, start_name: str, goal_name: str,
                start_xy_cm: tuple[float, float], prev_xy_cm: tuple[int, int] | None,
                driven_clearance_mm: float | None) -> str:
    """The comment line in front of a leg: from where to where, length, speed, clearance."""
    a = waypoint_name(leg.index - 1, n, start_name, goal_name)
    b = waypoint_name(leg.index, n, start_name, goal_name)
    if prev_xy_cm is None:
        pa = f"({start_xy_cm[0]:g}, {start_xy_cm[1]:g})"
    else:
        pa = f"({prev_xy_cm[0]}, {prev_xy_cm[1]})"
    pb = f"({leg.origin_cm[0]}, {leg.origin_cm[1]})"
    what = leg.nearest.describe() if leg.nearest is not None else "nothing near"
    text = (f"' leg {leg.index}: {a} {pa} -> {b} {pb}: {_cm(leg.length_mm)} cm at "
            f"{leg.speed_mm_s:.0f} mm/s; the line keeps {_cm(leg.clearance_mm)} cm from "
            f"{what}")
    if driven_clearance_mm is not None:
        text += f", the body {_cm(driven_clearance_mm)} cm driven"
    return text


def program_lines(legs: list[Leg], *, start_heading_deg: float, goal_heading_deg: float,
                  start_name: str, goal_name: str, start_xy_cm: tuple[float, float],
                  header: list[str], driven_mm: dict[int, float] | None = None,
                  robot_id: int = 1) -> list[str]:
    """The program text, line by line. ``driven_mm``: the body's clearance per leg in the
    planner's simulation, added to the leg comments when given."""
    from robot.units import wrap_deg

    n = len(legs)
    out = [f"' {line}" if line else "'" for line in header]
    out.append(f"LOGON {robot_id}")
    speed = legs[0].speed_mm_s
    out.append(_statement(f"VELOCITY {speed:.0f}"))
    first = legs[0]
    spin = round(wrap_deg(first.heading_deg - start_heading_deg))
    if spin:
        out.append(_statement(f"SPIN {spin}", f"face {waypoint_name(1, n, start_name, goal_name)}"
                              f" (the start heading is {start_heading_deg:g} deg)"))
    prev_xy: tuple[int, int] | None = None
    for leg in legs:
        if leg.speed_mm_s != speed:
            speed = leg.speed_mm_s
            out.append(_statement(f"VELOCITY {speed:.0f}", f"leg {leg.index}"))
        driven = None if driven_mm is None else driven_mm.get(leg.index)
        out.append(leg_comment(leg, n, start_name, goal_name, start_xy_cm, prev_xy, driven))
        x, y = leg.origin_cm
        name = waypoint_name(leg.index, n, start_name, goal_name)
        if leg.end == DRIVE:
            what = (f"turn {leg.turn_deg:+d} deg, leave {_cm(leg.exit_before_mm)} cm before it"
                    if leg.turn_deg else "on along the next line (no turn)")
            out.append(_statement(f"GO {x} {y} {leg.heading_deg} {leg.exit_cm}",
                                  f"{name}: {what}"))
        elif leg.end == STOP:
            out.append(_statement(f"STOP {x} {y} {leg.heading_deg}", f"{name}: rest here"))
            out.append(_statement(f"SPIN {leg.turn_deg}",
                                  f"turn {leg.turn_deg:+d} deg on the spot"))
        else:
            assert leg.end == GOAL
            out.append(_statement(f"STOP {x} {y} {leg.heading_deg}", name))
            spin = round(wrap_deg(goal_heading_deg - leg.heading_deg))
            if spin:
                out.append(_statement(f"SPIN {spin}", f"goal heading {goal_heading_deg:g} deg"))
        prev_xy = leg.origin_cm
    out.append("END")
    return out
