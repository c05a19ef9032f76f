"""Simulated seconds per wall second for one robot on Figure 9's square (ideal profile).

    python benchmarks/bench_sim.py [--seconds 3]

Target (issue 2): at least 1,000 times real time on one core. Prints one line per profile,
with telemetry on (as `workbench run` records it) and off.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot


def square_run(profile, record: bool) -> float:
    """Run the square once; return the simulated seconds it took."""
    robot = SimRobot(profile, np.random.default_rng(0), record=record)
    robot.submit(c.Logon())
    robot.submit(c.Go(1000, 0, 0, -200))
    for _ in range(3):
        robot.submit(c.GoRel(0, 1000, math.radians(90), -200))
    robot.submit(c.Stop(0, 0, math.radians(-90)))
    robot.run_until_idle(60)
    return robot.time_s


def measure(profile, record: bool, seconds: float) -> tuple[float, int]:
    square_run(profile, record)  # warm-up
    sim = 0.0
    runs = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        sim += square_run(profile, record)
        runs += 1
    return sim / (time.perf_counter() - start), runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    for name in ("ideal", "paper"):
        profile = load_profile(name)
        for record in (True, False):
            rate, runs = measure(profile, record, args.seconds)
            print(f"{name:6s} telemetry={'on ' if record else 'off'}: {rate:7.0f} x real time "
                  f"({runs} squares, {1e6 / (rate * 100):.1f} us per 10 ms tick)")


if __name__ == "__main__":
    main()
