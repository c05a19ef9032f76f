"""The trial package's domain errors; the CLI turns them into messages and exit codes."""

from __future__ import annotations

from robot.errors import LocomotionError


class TrialError(LocomotionError):
    """Base of every trial error."""


class ManeuverError(TrialError):
    """A maneuver is unknown or its files are broken (the message names file and key)."""


class MeasurementError(TrialError):
    """An end pose could not be measured (a typed measurement is malformed, no true pose)."""


class CalibrationError(TrialError):
    """An odometry calibration cannot go on (a run did not come back, the return errors make
    no square of the model); nothing is written."""
