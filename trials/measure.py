"""End-point errors as in paper Table 2: the measured end pose against the target, in the
target's path frame (x_e along the target heading, y_e to its left), cm and degrees; and the
measurement itself (the paper's authors measured the end pose by hand)."""

from __future__ import annotations

import math

import numpy as np

from robot.frames import Pose, to_frame, wrap_angle
from robot.profile import Measurement
from robot.units import deg_to_rad, mm_to_cm, rad_to_deg


def end_errors(target_pose: Pose, end_pose: Pose) -> tuple[float, float, float]:
    """(x_e_cm, y_e_cm, theta_e_deg) of ``end_pose`` in the frame of ``target_pose`` (both
    (x_mm, y_mm, theta_rad) in the reference frame); theta_e wrapped to [-180, 180)."""
    x, y, theta = to_frame(target_pose, end_pose)
    return mm_to_cm(x), mm_to_cm(y), rad_to_deg(wrap_angle(theta))


def relative_end_pose(start_pose: Pose, true_start: Pose, true_end: Pose) -> Pose:
    """Where the run would have ended had the body stood exactly at ``start_pose``: the true
    motion from ``true_start`` to ``true_end`` replayed from ``start_pose``. This is the
    measurement protocol of every trial (docs/trials.md, "The measurement protocol"): the
    person marks where the robot was truly put down and measures the end pose from those
    marks, so the placement error does not enter the measured errors. Also used for robots
    that cannot be put down again (the emulator)."""
    from robot.frames import compose

    return compose(start_pose, to_frame(true_start, true_end))


def relative_end_poses(start_pose: Pose, true_starts: np.ndarray, true_ends: np.ndarray
                       ) -> np.ndarray:
    """:func:`relative_end_pose` of many runs, the same arithmetic: ``true_starts`` and
    ``true_ends`` (N, 3); returns (N, 3)."""
    ft = true_starts[:, 2]
    dx = true_ends[:, 0] - true_starts[:, 0]
    dy = true_ends[:, 1] - true_starts[:, 1]
    c, s = np.cos(ft), np.sin(ft)
    lx, ly, lt = c * dx + s * dy, -s * dx + c * dy, true_ends[:, 2] - ft
    sx, sy, st = start_pose
    c0, s0 = math.cos(st), math.sin(st)
    return np.stack([sx + c0 * lx - s0 * ly, sy + s0 * lx + c0 * ly, st + lt], axis=1)


ON_LINE_MM = 1.0
"""A target within this distance of the start's heading line, ahead and at the start's
heading, ends on the start line (:func:`ends_on_start_line`)."""


def ends_on_start_line(start_pose: Pose, target_pose: Pose) -> bool:
    """Whether a maneuver's target lies on the line through the start marks, ahead or on the
    marks themselves, at the start heading (the straight; UMBmark's squares, which end where
    they started). Poses (x_mm, y_mm, theta_rad)."""
    x, y, theta = to_frame(start_pose, target_pose)
    return x >= -ON_LINE_MM and abs(y) <= ON_LINE_MM and abs(wrap_angle(theta)) <= 1e-9


def reading_sigmas(measurement: Measurement, start_pose: Pose | None = None,
                   target_pose: Pose | None = None) -> tuple[float, float]:
    """(position sigma mm, heading sigma rad) of the reading of a maneuver's end pose
    (docs/trials.md, "The measurement protocol"). An end on the start line
    (:func:`ends_on_start_line`; also when the poses are not given) is read with a rule along
    a straightedge laid on the start marks: ``position_sigma_mm``, ``heading_sigma_deg``. An
    end off it is located from the start marks with a tape, the start direction carried over
    to it: the position's sigma grows by ``off_line_position_per_m_mm`` per metre of reach
    (the straight distance from the start to the target), the heading's is
    ``off_line_heading_sigma_deg`` plus ``off_line_heading_per_m_deg`` per metre."""
    m = measurement
    if start_pose is None or target_pose is None or ends_on_start_line(start_pose,
                                                                       target_pose):
        return m.position_sigma_mm, deg_to_rad(m.heading_sigma_deg)
    reach_m = math.hypot(target_pose[0] - start_pose[0], target_pose[1] - start_pose[1]) / 1000.0
    return (m.position_sigma_mm + m.off_line_position_per_m_mm * reach_m,
            deg_to_rad(m.off_line_heading_sigma_deg + m.off_line_heading_per_m_deg * reach_m))


def measured_end_pose(true_end: Pose, measurement: Measurement, rng: np.random.Generator,
                      start_pose: Pose | None = None, target_pose: Pose | None = None
                      ) -> Pose:
    """The end pose as measured: ``true_end`` (x_mm, y_mm, theta_rad, reference frame) plus
    Gaussian reading errors of ``measurement``'s sigmas for the maneuver from ``start_pose``
    to ``target_pose`` (:func:`reading_sigmas`; x and y each the position sigma). Called
    after the run: the three normals come from a child of
    the run's Generator (``rng.spawn``, which leaves the run's own stream where it is), so the
    reading errors never shift the robot's draws and are the same for a given (seed,
    maneuver, run) whatever the robot's error sources drew. Zero sigmas return ``true_end``."""
    dx, dy, dt = rng.spawn(1)[0].standard_normal(3)
    s, h = reading_sigmas(measurement, start_pose, target_pose)
    return (true_end[0] + s * float(dx), true_end[1] + s * float(dy),
            true_end[2] + h * float(dt))


def end_errors_of(target_pose: Pose, end_poses: np.ndarray) -> np.ndarray:
    """:func:`end_errors` of many end poses at once, the same arithmetic: ``end_poses``
    (N, 3) in mm and radians; returns (N, 3) of x_e_cm, y_e_cm, theta_e_deg."""
    from robot.lockstep.arith import wrap_angle

    fx, fy, ft = target_pose
    c, s = math.cos(ft), math.sin(ft)
    dx = end_poses[:, 0] - fx
    dy = end_poses[:, 1] - fy
    x = c * dx + s * dy
    y = -s * dx + c * dy
    theta = wrap_angle(end_poses[:, 2] - ft)
    return np.stack([mm_to_cm(x), mm_to_cm(y), rad_to_deg(theta)], axis=1)


def measured_end_poses(true_ends: np.ndarray, measurement: Measurement,
                       normals: np.ndarray, start_pose: Pose | None = None,
                       target_pose: Pose | None = None) -> np.ndarray:
    """:func:`measured_end_pose` of many runs: ``true_ends`` (N, 3), ``normals`` (N, 3) the
    three normals of each run's child stream (``trials.seeds.run_rngs`` with spawn key
    (0,)); the maneuver's poses as for :func:`measured_end_pose`. Returns (N, 3)."""
    s, h = reading_sigmas(measurement, start_pose, target_pose)
    return np.stack([true_ends[:, 0] + s * normals[:, 0], true_ends[:, 1] + s * normals[:, 1],
                     true_ends[:, 2] + h * normals[:, 2]], axis=1)
