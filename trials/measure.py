"""End-point errors as in paper Table 2: the true end pose against the target, in the
target's path frame (x_e along the target heading, y_e to its left), cm and degrees."""

from __future__ import annotations

import math

from robot.frames import Pose, to_frame, wrap_angle


def end_errors(target_pose: Pose, end_pose: Pose) -> tuple[float, float, float]:
    """(x_e_cm, y_e_cm, theta_e_deg) of ``end_pose`` in the frame of ``target_pose`` (both
    (x_mm, y_mm, theta_rad) in the reference frame); theta_e wrapped to [-180, 180)."""
    x, y, theta = to_frame(target_pose, end_pose)
    return x / 10.0, y / 10.0, math.degrees(wrap_angle(theta))


def relative_end_pose(start_pose: Pose, true_start: Pose, true_end: Pose) -> Pose:
    """Where the run would have ended had the body stood exactly at ``start_pose``: the true
    motion from ``true_start`` to ``true_end`` replayed from ``start_pose``. Used for robots
    that cannot be put down again (the emulator): it measures the run without placement error."""
    from robot.frames import compose

    return compose(start_pose, to_frame(true_start, true_end))
