"""The simulated plant: how the true robot moves when its steppers take the commanded pulses,
under the error sources of paper section 5 (wheel slip, wear, unequal diameters, wheelbase
error). Initial placement error is applied where the robot is put down (``robot.sim``)."""

from __future__ import annotations

import numpy as np

from robot.frames import Pose
from robot.kinematics import arc_step
from robot.profile import RobotProfile

_NORMAL_BLOCK = 4096


class Plant:
    """The true body of one robot.

    ``run_index`` counts the runs this robot has driven before (wheel wear grows with it).
    All randomness comes from ``rng``; with no slip noise the plant draws nothing, and a body
    at rest draws nothing either, so how long a robot idles never shifts its random stream.
    """

    def __init__(self, profile: RobotProfile, rng: np.random.Generator, true_pose: Pose,
                 run_index: int = 0) -> None:
        g, e = profile.geometry, profile.errors
        worn = max(0.0, 1.0 - e.wear_per_run * run_index)
        self.mm_per_pulse_left = g.mm_per_pulse_left * worn * (1.0 - 0.5 * e.diameter_mismatch)
        self.mm_per_pulse_right = g.mm_per_pulse_right * worn * (1.0 + 0.5 * e.diameter_mismatch)
        self.wheelbase_mm = g.wheelbase_mm + e.wheelbase_error_mm
        self.period_s = profile.timing.control_period_s
        self._slip_per_accel = e.slip_per_accel_s2
        self._slip_sigma = e.slip_sigma
        self._rng = rng
        self._normals = np.empty(0)
        self._next_normal = 0
        self.pose: Pose = true_pose
        self.speed_left_mm_s = 0.0  # actual wheel speeds over the last period
        self.speed_right_mm_s = 0.0
        self._last_cmd_left = 0.0
        self._last_cmd_right = 0.0

    def _half_normal(self) -> float:
        if self._next_normal >= len(self._normals):
            self._normals = np.abs(self._rng.standard_normal(_NORMAL_BLOCK)).tolist()
            self._next_normal = 0
        value = self._normals[self._next_normal]
        self._next_normal += 1
        return value

    def step(self, pulses_left: float, pulses_right: float) -> Pose:
        """Move the body by one period of stepper pulses; return the new true pose."""
        period = self.period_s
        travel_left = pulses_left * self.mm_per_pulse_left
        travel_right = pulses_right * self.mm_per_pulse_right
        if (self._slip_per_accel or self._slip_sigma) and (pulses_left or pulses_right
                                                            or self._last_cmd_left
                                                            or self._last_cmd_right):
            cmd_left = travel_left / period
            cmd_right = travel_right / period
            accel_left = abs(cmd_left - self._last_cmd_left) / period
            accel_right = abs(cmd_right - self._last_cmd_right) / period
            self._last_cmd_left, self._last_cmd_right = cmd_left, cmd_right
            slip_left = self._slip_per_accel * accel_left
            slip_right = self._slip_per_accel * accel_right
            if self._slip_sigma:
                slip_left += self._slip_sigma * self._half_normal()
                slip_right += self._slip_sigma * self._half_normal()
            travel_left *= 1.0 - min(slip_left, 1.0)
            travel_right *= 1.0 - min(slip_right, 1.0)
        self.speed_left_mm_s = travel_left / period
        self.speed_right_mm_s = travel_right / period
        self.pose = arc_step(self.pose, travel_left, travel_right, self.wheelbase_mm)
        return self.pose
