"""The controller's step response: a robot on a line 50 cm to the side of the path, heading
along it, at 100..1000 mm/s. Prints overshoot and the distance to settle within 2 mm.

    python benchmarks/step_response.py [--profile ideal]
"""

from __future__ import annotations

import argparse

import numpy as np

from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot


def step_response(profile, speed_mm_s: float, offset_mm: float = 500.0,
                  band_mm: float = 2.0) -> tuple[float, float, float]:
    """(overshoot mm, distance to settle within ``band_mm`` in mm, peak |curvature| 1/m)."""
    robot = SimRobot(profile, np.random.default_rng(0), start_pose=(0.0, offset_mm, 0.0))
    robot.submit(c.Logon())
    robot.submit(c.Velocity(speed_mm_s))
    robot.submit(c.Go(0, 0, 0, 30000))
    robot.run(8000.0 / speed_mm_s + 4.0)
    cols = robot.telemetry.columns()
    y, x = cols["true_y_mm"], cols["true_x_mm"]
    overshoot = max(0.0, float(-y.min()))
    outside = np.nonzero(np.abs(y) > band_mm)[0]
    settle = float(x[outside[-1] + 1]) if len(outside) else 0.0
    left, right = cols["cmd_left_mm_s"], cols["cmd_right_mm_s"]
    mean = np.maximum(0.5 * (left + right), 1e-9)
    kappa = np.abs(right - left) / (profile.geometry.wheelbase_mm * mean)
    return overshoot, settle, float(kappa.max() * 1000.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="ideal")
    args = parser.parse_args()
    profile = load_profile(args.profile)
    g = profile.controller
    print(f"profile {profile.name}: k1={g.k1} k2={g.k2_mm_per_rad} mm/rad k3={g.k3_s} s "
          f"k4={g.k4_mm} mm, wheel accel {profile.motion.wheel_accel_mm_s2:g} mm/s^2")
    print("speed mm/s | overshoot mm | settle within 2 mm after (mm travelled) | "
          "peak curvature 1/m")
    for speed in (200, 500, 800, 1000):
        over, settle, kappa = step_response(profile, speed)
        print(f"{speed:10d} | {over:12.2f} | {settle:39.0f} | {kappa:6.2f}")


if __name__ == "__main__":
    main()
