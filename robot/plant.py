"""The simulated plant: how the true robot moves when its steppers take the commanded pulses,
under the error sources of paper section 5 (wheel slip, wear, unequal diameters, wheelbase
error). Initial placement error is applied where the robot is put down (``robot.sim``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from robot.frames import Pose
from robot.profile import RobotProfile
from robot.wear import WEAR_LIMIT as WEAR_LIMIT  # the wear model lives in robot.wear
from robot.wear import worn_fraction

if TYPE_CHECKING:
    from robot.contact import Contact, ContactModel

_NORMAL_BLOCK = 4096
_sin, _cos = math.sin, math.cos


class Plant:
    """The true body of one robot: the profile's true geometry (``[plant]``, or what the
    robot believes when it declares none) under its ``[errors]``.

    ``driven_m``: metres the wheels rolled before this run (wheel wear grows with it,
    ``robot.wear``).
    All randomness comes from ``rng``: two normals when the body is made (the run's own
    diameter mismatch, then its own scale error, drawn whether or not their sigmas are zero,
    so that a sigma never shifts the draws after it), then the slip noise; with no slip noise
    the plant draws nothing more, and a body at rest draws nothing either, so how long a robot
    idles never shifts its random stream.

    ``contact_model`` (``robot.contact.ContactModel``, set by ``robot.sim.SimRobot`` for a
    robot in a layout) stops the body where it first touches an obstacle; ``contact`` is
    that touch in the last period (None when the body moved freely): the bumper's switch.
    """

    def __init__(self, profile: RobotProfile, rng: np.random.Generator, true_pose: Pose,
                 driven_m: float = 0.0) -> None:
        g, e = profile.true_geometry, profile.errors
        mismatch = e.diameter_mismatch + e.diameter_mismatch_sigma * float(rng.standard_normal())
        scale = e.scale_error + e.scale_sigma * float(rng.standard_normal())
        worn = (1.0 + scale) * (1.0 - worn_fraction(e, driven_m))
        self.diameter_mismatch = mismatch
        """This body's right wheel mm/pulse over the left's, minus one (before wear)."""
        self.mm_per_pulse_left = g.mm_per_pulse_left * worn * (1.0 - 0.5 * mismatch)
        self.mm_per_pulse_right = g.mm_per_pulse_right * worn * (1.0 + 0.5 * mismatch)
        self.wheelbase_mm = g.wheelbase_mm + e.wheelbase_error_mm
        self.period_s = profile.timing.control_period_s
        self._slip_per_accel = e.slip_per_accel_s2
        self._slip_accel_sigma = e.slip_accel_sigma_s2
        self._slip_sigma = e.slip_sigma
        self._slips = bool(self._slip_per_accel or self._slip_accel_sigma or self._slip_sigma)
        self._rng = rng
        self._normals = np.empty(0)
        self._next_normal = 0
        self.pose: Pose = true_pose
        self._trig_theta = math.nan  # the heading whose sine and cosine are kept
        self._sin = self._cos = math.nan
        self.speed_left_mm_s = 0.0  # actual wheel speeds over the last period
        self.speed_right_mm_s = 0.0
        self._last_cmd_left = 0.0
        self._last_cmd_right = 0.0
        self.contact_model: ContactModel | None = None
        self.contact: Contact | None = None

    def _half_normal(self) -> float:
        if self._next_normal >= len(self._normals):
            self._normals = np.abs(self._rng.standard_normal(_NORMAL_BLOCK)).tolist()
            self._next_normal = 0
        value = self._normals[self._next_normal]
        self._next_normal += 1
        return value

    def step(self, pulses_left: float, pulses_right: float, cmd_left_mm_s: float,
             cmd_right_mm_s: float) -> Pose:
        """Move the body by one period of stepper pulses; return the new true pose.

        ``cmd_*_mm_s`` are the ramped wheel speed commands the steppers ran at: their change
        over the period is each wheel's acceleration, which drives the slip. (The whole pulse
        counts jitter by a pulse from period to period; a stepper's rate does not.) The
        acceleration slip has the sign of the traction: a wheel speeding up loses travel, a
        wheel slowing down (its speed command falling in magnitude) gains it, the body
        sliding on farther than the wheel turns; the per-period random slip always loses.
        """
        period = self.period_s
        travel_left = pulses_left * self.mm_per_pulse_left
        travel_right = pulses_right * self.mm_per_pulse_right
        if self._slips and (pulses_left or pulses_right):
            accel_left = abs(cmd_left_mm_s - self._last_cmd_left) / period
            accel_right = abs(cmd_right_mm_s - self._last_cmd_right) / period
            if abs(cmd_left_mm_s) < abs(self._last_cmd_left):  # braking: the body slides on
                accel_left = -accel_left
            if abs(cmd_right_mm_s) < abs(self._last_cmd_right):
                accel_right = -accel_right
            slip_left = accel_left * self._slip_per_accel
            slip_right = accel_right * self._slip_per_accel
            if self._slip_accel_sigma:
                slip_left += accel_left * self._slip_accel_sigma * self._half_normal()
                slip_right += accel_right * self._slip_accel_sigma * self._half_normal()
            if self._slip_sigma:
                slip_left += self._slip_sigma * self._half_normal()
                slip_right += self._slip_sigma * self._half_normal()
            travel_left *= 1.0 - min(slip_left, 1.0)
            travel_right *= 1.0 - min(slip_right, 1.0)
        self._last_cmd_left, self._last_cmd_right = cmd_left_mm_s, cmd_right_mm_s
        # robot.kinematics.arc_step, with the heading's sine and cosine kept from the step
        # before (the same numbers as computing them again)
        start = self.pose
        x, y, theta = start
        if theta != self._trig_theta:  # the pose was set from outside (or a contact)
            self._trig_theta, self._sin, self._cos = theta, _sin(theta), _cos(theta)
        d_theta = (travel_right - travel_left) / self.wheelbase_mm
        ds = 0.5 * (travel_left + travel_right)
        if abs(d_theta) < 1e-9:
            end: Pose = (x + ds * self._cos, y + ds * self._sin, theta)
        else:
            radius = ds / d_theta
            theta = theta + d_theta
            sin1, cos1 = _sin(theta), _cos(theta)
            end = (x + radius * (sin1 - self._sin), y - radius * (cos1 - self._cos), theta)
            self._trig_theta, self._sin, self._cos = theta, sin1, cos1
        if self.contact_model is not None:
            end, moved, self.contact = self.contact_model.move(start, ds, d_theta, end)
            travel_left *= moved
            travel_right *= moved
        self.speed_left_mm_s = travel_left / period
        self.speed_right_mm_s = travel_right / period
        self.pose = end
        return end
