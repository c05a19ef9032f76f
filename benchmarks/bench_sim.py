"""Simulation speed: one robot, and fleets of robots on the scalar and the batch engine.

    python benchmarks/bench_sim.py [--seconds 2] [--fleets 1,10,100,1000]

1. One SimRobot on Figure 9's square: times real time with telemetry on (as `workbench run`
   records it) and off, ideal and paper profiles (target, issue 2: 1,000x on one core).
2. Fleets: N robots (paper profile, each its own random stream and start) driving the
   square, as N SimRobots ticked in turn and as one lockstep fleet (robot.lockstep):
   simulated seconds per wall second of the whole fleet ("x real time") and robot-seconds
   per wall second; the same end poses on both (to 1e-6 mm). Target (issue 16): 1,000
   robots at 20x real time or better.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from robot import commands as c
from robot.lockstep import Lockstep, compile_program
from robot.profile import RobotProfile, load_profile
from robot.sim import SimRobot

D = math.radians
SQUARE = [c.Logon(), c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3,
          c.Stop(0, 0, D(-90))]


def square_robot(profile: RobotProfile, seed: int, record: bool,
                 start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> SimRobot:
    """A SimRobot given the square (all of it fits its FIFO)."""
    robot = SimRobot(profile, np.random.default_rng(seed), start, record=record)
    for command in SQUARE:
        robot.submit(command)
    return robot


def one_robot(profile: RobotProfile, record: bool, seconds: float) -> float:
    """Times real time of one robot on the square, repeated for ``seconds``."""
    sim = wall = 0.0
    while wall < seconds:
        robot = square_robot(profile, 0, record)
        ex = robot.executive
        t0 = time.perf_counter()
        while not ex.is_idle:
            robot.tick()
        wall += time.perf_counter() - t0
        sim += robot.time_s
    return sim / wall


def starts(n: int) -> list[tuple[float, float, float]]:
    """Where the robots of a fleet of n are put down: all at the square's corner (the
    simulation has no collisions; each stands off by its own placement error)."""
    return [(0.0, 0.0, 0.0)] * n


def scalar_fleet(profile: RobotProfile, n: int) -> tuple[float, float, float, np.ndarray]:
    """(simulated seconds, wall seconds, CPU seconds, true end poses) of n SimRobots ticked
    in turn."""
    robots = [square_robot(profile, i, False, p) for i, p in enumerate(starts(n))]
    busy = list(robots)
    t0, c0 = time.perf_counter(), time.process_time()
    while busy:
        for robot in busy:
            robot.tick()
        busy = [r for r in busy if not r.executive.is_idle]
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = max(r.time_s for r in robots)
    return sim, wall, cpu, np.array([r.true_pose for r in robots])


def batch_fleet(profile: RobotProfile, n: int) -> tuple[float, float, float, np.ndarray]:
    """(simulated seconds, wall seconds, CPU seconds, true end poses) of one lockstep fleet
    of n."""
    program = compile_program(SQUARE)
    fleet = Lockstep([profile] * n, [program] * n,
                     [np.random.default_rng(i) for i in range(n)], np.array(starts(n)),
                     np.zeros(n, np.int64))
    t0, c0 = time.perf_counter(), time.process_time()
    out = fleet.run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return fleet.time_s, wall, cpu, out.true_end


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--fleets", default="1,10,100,1000")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} at start")
    for name in ("ideal", "paper"):
        profile = load_profile(name)
        for record in (True, False):
            rate = one_robot(profile, record, args.seconds)
            print(f"{name:6s} telemetry={'on ' if record else 'off'}: {rate:7.0f} x real time "
                  f"({1e6 / (rate * 100):.1f} us per 10 ms tick)")
    profile = load_profile("paper")
    print("x real time: the fleet's simulated seconds per wall second, and per CPU second "
          "of this process (what a quiet core gives)")
    print("robots | scalar x real time: wall (CPU) | batch x real time: wall (CPU) | "
          "ratio (CPU)")
    for n in (int(v) for v in args.fleets.split(",")):
        s_sim, s_wall, s_cpu, s_end = scalar_fleet(profile, n)
        b_sim, b_wall, b_cpu, b_end = batch_fleet(profile, n)
        same = bool(np.abs(s_end[:, :2] - b_end[:, :2]).max() <= 1e-6
                    and np.abs(s_end[:, 2] - b_end[:, 2]).max() <= 1e-9)
        print(f"{n:6d} | {s_sim / s_wall:9.1f} ({s_sim / s_cpu:9.1f}) | "
              f"{b_sim / b_wall:9.1f} ({b_sim / b_cpu:9.1f}) | "
              f"x{s_wall / b_wall:5.2f} (x{s_cpu / b_cpu:5.2f})"
              f"{'' if same else '  END POSES DIFFER'}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
