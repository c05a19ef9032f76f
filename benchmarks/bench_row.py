"""What a simulated robot's telemetry row costs a tick: one SimRobot (ideal profile) drives
the square ``--laps`` times with its telemetry kept and without, interleaved, best of
``--repeats`` (the session's thread CPU time), on open floor and in a walled room whose sonar
echoes every tick. In the room the sonar's readings are those of a first run, replayed, so
that the runs compare the row, not the ray casting (about 60 us a tick).

    python benchmarks/bench_row.py [--laps 20] [--repeats 15]

Prints microseconds a tick alone and with the row, and their ratio, with the load. The
library is the one importable here: ``PYTHONPATH=CHECKOUT python benchmarks/bench_row.py``
measures another checkout's robot package the same way.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import Any

import numpy as np

from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot
from robot.sonar import Obstacles

SQUARE = [c.Go(1000.0, 0.0, 0.0, -200.0), *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
          c.Stop(0.0, 0.0, -math.pi / 2)]
ROOM = Obstacles(segments=[[-1500.0, -1500.0, 2500.0, -1500.0],
                           [2500.0, -1500.0, 2500.0, 2500.0],
                           [2500.0, 2500.0, -1500.0, 2500.0],
                           [-1500.0, 2500.0, -1500.0, -1500.0]])
"""Walls 1.5 m around the square: the sonar always sees one."""


def drive(robot: SimRobot, laps: int) -> tuple[float, int]:
    """The square ``laps`` times, the FIFO kept full; (thread CPU seconds, ticks)."""
    robot.submit(c.Logon())
    ex = robot.executive
    ticks = 0
    t0 = time.thread_time()
    for _ in range(laps):
        for command in SQUARE:
            while len(ex.fifo) >= ex.fifo.capacity:
                robot.tick()
                ticks += 1
            robot.submit(command)
    while not ex.is_idle:
        robot.tick()
        ticks += 1
    return time.thread_time() - t0, ticks


def replaying(robot: SimRobot, readings: list[tuple[Any, ...]]) -> SimRobot:
    """``robot`` with its sonar's readings taken from ``readings`` in turn (what ``_sense``
    sets, and, in a checkout whose telemetry notes the sonar when it changes, the marks it
    sets then)."""
    it = iter(readings)
    marks = hasattr(robot, "_sonar_new")
    r: Any = robot

    def sense() -> None:
        before = (r._sonar_early, r._sonar_range, r._echo, r._sensor)
        now = next(it)
        r._sonar_early, r._sonar_range, r._echo, r._sensor = now
        if marks and now != before:
            r._sonar_new = True
            r._seen = r._moving_seen = None

    r._sense = sense
    return robot


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--laps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    profile = load_profile("ideal")
    first: Any = SimRobot(profile, np.random.default_rng(0), record=False, obstacles=ROOM)
    readings: list[tuple[Any, ...]] = []
    real = first._sense

    def grab() -> None:
        real()
        readings.append((first._sonar_early, first._sonar_range, first._echo, first._sensor))

    first._sense = grab
    sensed_s, sensed_ticks = drive(first, args.laps)
    print(f"bench_row: the square x{args.laps}, best of {args.repeats}, load average "
          f"{os.getloadavg()[0]:.2f} at start; in the room, sensing for real, the session "
          f"alone costs {sensed_s / sensed_ticks * 1e6:.1f} us a tick")
    for name, make in (
            ("open floor", lambda record: SimRobot(profile, np.random.default_rng(0),
                                                    record=record)),
            ("room, echo every tick", lambda record: replaying(SimRobot(
                profile, np.random.default_rng(0), record=record, obstacles=ROOM), readings))):
        best = {False: math.inf, True: math.inf}
        for _ in range(args.repeats):  # alternate, so that both see the same load
            for record in (False, True):
                seconds, ticks = drive(make(record), args.laps)
                best[record] = min(best[record], seconds)
        alone, kept = best[False] / ticks * 1e6, best[True] / ticks * 1e6
        print(f"  {name:22s}: {ticks} ticks, alone {alone:.3f} us a tick, with the row "
              f"{kept:.3f} us: the row {kept - alone:.3f} us a tick ({kept / alone:.2f}x)")
    print(f"load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
