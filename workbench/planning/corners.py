"""How the temporary-target controller drives a corner, measured, and the exit rule from it.

At a GO's exit point the robot leaves its line for the next one and turns with its
controller (paper 3.2): it does not follow the corner of the two reference lines but a curve
that starts at the exit point. Leave at the corner itself (exit 0) and the robot, still
heading along the old line, swings wide outside the corner; leave early and it cuts inside.
How far it strays either way depends on the turn, the exit distance and the speed (the look-
ahead grows with the speed, ``k3 v + k4``, and the wheels' speed ramp lags more the faster the
robot goes).

:func:`corner_deviation` measures it with the robot's own code (``robot.sim.SimRobot``):
the robot drives 1.5 m along one line, a GO whose frame origin is the corner and whose exit
lies ``exit_before_mm`` before it, then a STOP 1.5 m along the second line; the deviation is
the largest distance of the true trajectory from the two reference lines, inside the corner
and outside it. :func:`measure_table` finds, for each turn and speed, the exit that makes the
larger of the two smallest (golden-section search over 0..600 mm, checked on a 20 mm grid
first) and the deviation left there. ``python -m workbench.planning.corners`` prints that
table; :data:`EXIT_MM` and :data:`DEVIATION_MM` below are its output for the shipped
profiles' controller (``ideal`` and ``paper`` share gains, limits and wheelbase), and
:func:`exit_rule` interpolates them.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from robot.units import deg_to_rad

if TYPE_CHECKING:
    from robot.profile import RobotProfile

LEG_MM = 1500.0
"""Length of each of the two lines of a measured corner."""

TURNS_DEG = (0.0, 2.5, 5.0, 10.0, 15.0, 22.5, 30.0, 37.5, 45.0, 60.0, 75.0, 90.0)
"""Turns of the table, degrees."""

SPEEDS_MM_S = (200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0, 900.0, 1000.0)
"""Speeds of the table, mm/s (the robot's whole range)."""

# Measured by `python -m workbench.planning.corners` (ideal profile; rows: TURNS_DEG,
# columns: SPEEDS_MM_S). The first row (no turn) repeats the 2.5 degree exits, deviation 0.
EXIT_MM = np.array([
    [36, 40, 48, 52, 60, 64, 72, 84, 92],
    [36, 40, 48, 52, 60, 64, 72, 84, 92],
    [36, 44, 48, 56, 64, 72, 80, 92, 100],
    [36, 48, 56, 68, 76, 88, 96, 112, 120],
    [40, 52, 60, 72, 84, 92, 112, 120, 132],
    [44, 56, 68, 84, 96, 108, 128, 140, 152],
    [44, 60, 76, 92, 108, 120, 144, 156, 172],
    [48, 64, 84, 104, 120, 136, 152, 176, 192],
    [52, 72, 88, 108, 132, 148, 168, 184, 200],
    [64, 80, 104, 128, 148, 172, 192, 220, 240],
    [80, 96, 116, 144, 168, 192, 224, 256, 292],
    [96, 112, 132, 164, 192, 228, 272, 320, 360],
], dtype=float)
"""Exit distance before the corner (mm) that drives it with the least deviation."""

DEVIATION_MM = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.4, 0.5, 0.6, 0.6, 0.6, 0.7, 0.9, 0.9, 1.0],
    [0.8, 1.0, 1.1, 1.2, 1.3, 1.5, 1.7, 1.8, 1.9],
    [1.6, 1.9, 2.2, 2.4, 2.6, 3.0, 3.2, 3.8, 4.1],
    [2.3, 2.7, 3.1, 3.5, 4.1, 4.7, 5.1, 5.3, 5.8],
    [3.7, 4.2, 4.7, 5.5, 6.4, 7.4, 7.5, 8.3, 9.5],
    [5.0, 5.6, 6.5, 7.8, 8.6, 9.9, 10.6, 11.7, 12.6],
    [6.0, 7.7, 8.5, 9.8, 11.0, 11.9, 13.8, 15.0, 15.8],
    [7.5, 8.9, 10.3, 12.2, 14.0, 14.9, 17.2, 16.9, 19.8],
    [10.5, 11.8, 14.4, 16.5, 19.1, 21.0, 22.4, 27.0, 28.1],
    [15.5, 16.6, 18.4, 20.5, 24.4, 26.9, 32.5, 36.6, 45.7],
    [21.1, 22.3, 24.2, 26.2, 30.4, 36.3, 47.8, 60.1, 68.4],
])
"""The deviation (mm) left at that exit: the larger of inside cut and outside swing."""


def _interp2(table: np.ndarray, turn_deg: float, speed_mm_s: float) -> float:
    t = min(abs(turn_deg), TURNS_DEG[-1])
    v = min(max(speed_mm_s, SPEEDS_MM_S[0]), SPEEDS_MM_S[-1])
    by_speed = [float(np.interp(v, SPEEDS_MM_S, row)) for row in table]
    return float(np.interp(t, TURNS_DEG, by_speed))


def exit_rule(turn_deg: float, speed_mm_s: float) -> tuple[float, float]:
    """(exit distance before the corner in mm, the deviation it leaves in mm) for a corner of
    ``turn_deg`` (either way) driven at ``speed_mm_s``: bilinear in the measured table.
    Turns beyond the table's 90 degrees get its last row (the planner never drives those
    through: it stops and spins)."""
    return _interp2(EXIT_MM, turn_deg, speed_mm_s), _interp2(DEVIATION_MM, turn_deg,
                                                                speed_mm_s)


def fastest_speed(turn_deg: float, budget_mm: float, speeds_mm_s: list[float]
                  ) -> float | None:
    """The fastest of ``speeds_mm_s`` whose corner deviation fits ``budget_mm``; None when
    even the slowest does not (then the robot must stop at the corner and spin)."""
    for v in sorted(speeds_mm_s, reverse=True):
        if exit_rule(turn_deg, v)[1] <= budget_mm:
            return v
    return None


def corner_deviation(profile: RobotProfile, turn_deg: float, exit_before_mm: float,
                     speed_mm_s: float) -> tuple[float, float]:
    """Drive one corner of ``turn_deg`` (counter-clockwise) with the exit ``exit_before_mm``
    before it at ``speed_mm_s`` and return the true trajectory's largest distance (mm) from
    the reference lines (inside the corner, outside it). Uses ``profile`` without its error
    sources: the controller's own behaviour."""
    import shapely
    from shapely.geometry import LineString

    from robot import commands as c
    from robot.sim import SimRobot

    robot = SimRobot(profile.error_free(), np.random.default_rng(0),
                     start_pose=(-LEG_MM, 0.0, 0.0))
    t = deg_to_rad(turn_deg)
    end = (LEG_MM * math.cos(t), LEG_MM * math.sin(t))
    for command in (c.Logon(), c.Velocity(speed_mm_s), c.Go(0.0, 0.0, 0.0, -exit_before_mm),
                    c.Stop(end[0], end[1], t)):
        robot.submit(command)
    robot.run_until_idle(120.0)
    assert robot.telemetry is not None
    cols = robot.telemetry.columns()
    x, y = cols["true_x_mm"], cols["true_y_mm"]
    d = shapely.distance(shapely.points(x, y), LineString([(-LEG_MM, 0.0), (0.0, 0.0), end]))
    inside = (y > 0.0) & (-math.sin(t) * x + math.cos(t) * y > 0.0)
    d_in = float(d[inside].max()) if inside.any() else 0.0
    d_out = float(d[~inside].max()) if (~inside).any() else 0.0
    return d_in, d_out


def best_exit(profile: RobotProfile, turn_deg: float, speed_mm_s: float
              ) -> tuple[float, float]:
    """(exit before the corner, deviation), both mm, minimising the larger deviation: a
    20 mm grid over 0..600 mm, then a 4 mm grid around its best."""

    def worst(e: float) -> float:
        return max(corner_deviation(profile, turn_deg, e, speed_mm_s))

    coarse = np.arange(0.0, 601.0, 20.0)
    e0 = float(coarse[int(np.argmin([worst(e) for e in coarse]))])
    fine = np.arange(max(0.0, e0 - 20.0), e0 + 21.0, 4.0)
    values = [worst(e) for e in fine]
    k = int(np.argmin(values))
    return float(fine[k]), float(values[k])


def measure_table(profile: RobotProfile) -> tuple[np.ndarray, np.ndarray]:
    """The exit and deviation tables (shape (len(TURNS_DEG), len(SPEEDS_MM_S)), mm) of
    ``profile``'s controller."""
    exits = np.zeros((len(TURNS_DEG), len(SPEEDS_MM_S)))
    devs = np.zeros_like(exits)
    for i, turn in enumerate(TURNS_DEG[1:], start=1):
        for j, v in enumerate(SPEEDS_MM_S):
            exits[i, j], devs[i, j] = best_exit(profile, turn, v)
    exits[0] = exits[1]
    return exits, devs


def main() -> None:  # pragma: no cover - the table's generator, run by hand
    import sys

    from robot.profile import load_profile

    profile = load_profile(sys.argv[1] if len(sys.argv) > 1 else "ideal")
    exits, devs = measure_table(profile)
    print("EXIT_MM = np.array([")
    for row in exits:
        print("    [" + ", ".join(f"{v:.0f}" for v in row) + "],")
    print("], dtype=float)")
    print("DEVIATION_MM = np.array([")
    for row in devs:
        print("    [" + ", ".join(f"{v:.1f}" for v in row) + "],")
    print("])")


if __name__ == "__main__":  # pragma: no cover
    main()
