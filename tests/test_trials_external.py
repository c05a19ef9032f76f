"""Trials on robots the trial does not simulate: typed end poses, or the true pose the robot
reports (the emulator's diagnostic query), here with a real SimRobot behind the handle."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from protocol.handle import RobotState
from protocol.in_process import SimHandle
from robot.profile import load_profile
from robot.sim import SimRobot
from trials.errors import MeasurementError
from trials.external import parse_measured_pose, run_external
from trials.maneuvers import load_maneuver


class BlindSimHandle(SimHandle):
    """A simulated robot whose master is not told the true pose (as a real robot's is not)."""

    def latest(self) -> RobotState:
        return dataclasses.replace(super().latest(), true=None)


def staying_robot(profile: str, *, tells_truth: bool) -> SimHandle:
    """One SimRobot that stays where each run leaves it, like a robot behind a port."""
    robot = SimRobot(load_profile(profile), np.random.default_rng(1), (300.0, -200.0, 0.5))
    return SimHandle(1, robot) if tells_truth else BlindSimHandle(1, robot)


def test_a_robot_that_tells_its_true_pose_is_measured_from_where_it_really_started():
    m = load_maneuver("left-turn")
    runs = run_external(staying_robot("ideal", tells_truth=True), m, 2,
                        measure=lambda *_: pytest.fail("must not ask"))
    assert [r.run for r in runs] == [0, 1]
    for r in runs:  # the body started off the start pose; the replayed run still ends on target
        assert abs(r.x_e_cm) < 0.3 and abs(r.y_e_cm) < 0.3 and abs(r.theta_e_deg) < 1.0


def test_without_a_true_pose_each_run_asks_for_the_measured_end_pose():
    m = load_maneuver("straight")
    asked = []

    def measure(maneuver, i):
        asked.append((maneuver.name, i))
        return parse_measured_pose("45.5, 0.2 1.5")

    prepared = []
    runs = run_external(staying_robot("ideal", tells_truth=False), m, 3, measure=measure,
                        prepare=lambda mm, i: prepared.append(i))
    assert asked == [("straight", 0), ("straight", 1), ("straight", 2)] and prepared == [0, 1, 2]
    assert (runs[0].x_e_cm, runs[0].y_e_cm, runs[0].theta_e_deg) == pytest.approx(
        (0.5, 0.2, 1.5))
    assert runs[0].seed is None and math.isnan(runs[0].time_s)


@pytest.mark.parametrize("text", ["1 2", "a b c", "1 2 nan", ""])
def test_a_malformed_measurement_is_refused_with_what_was_typed(text):
    with pytest.raises(MeasurementError):
        parse_measured_pose(text)


def test_a_run_the_robot_cannot_finish_is_recorded_as_failed_and_the_next_run_goes_on():
    from robot.sonar import Obstacles

    robot = SimRobot(load_profile("ideal"), np.random.default_rng(1), (0.0, 0.0, 0.0),
                     obstacles=Obstacles.from_shapes(segments=[(300.0, -500.0, 300.0, 500.0)]))
    handle = SimHandle(1, robot)
    runs = run_external(handle, load_maneuver("straight"), 2,
                        measure=lambda *_: pytest.fail("must not ask"), max_s=5.0)
    assert [r.run for r in runs] == [0, 1] and not any(r.finished for r in runs)
    assert all("did not come to rest within 5 s" in (r.failure or "") for r in runs)
    assert all(r.seed is None and math.isnan(r.x_e_cm) for r in runs)
    assert handle.is_idle() and handle.pending() == 0  # CANCEL emptied what was queued



def test_a_run_whose_robot_ends_in_error_is_failed_and_stop_at_failure_ends_the_runs_there():
    from robot.commands import Logoff, Logon, Stop
    from trials.external import run_sequence

    fine = load_maneuver("straight")
    refused = dataclasses.replace(fine, name="refused", commands=(
        (1, Logon()), (1, Logoff()), (1, Stop(100.0, 0.0, 0.0))))  # logged off: STOP refused
    handle = staying_robot("ideal", tells_truth=True)
    runs = run_sequence(handle, [(fine, 0), (refused, 1), (fine, 2)],
                        measure=lambda *_: pytest.fail("must not ask"), stop_at_failure=True)
    assert [r.run for r in runs] == [0, 1]  # the third run was not made
    assert runs[0].finished and not runs[1].finished
    assert (runs[1].failure or "").startswith("the robot reported an error: ")
    assert math.isnan(runs[1].x_e_cm)
    again = run_sequence(handle, [(refused, 0), (fine, 1)],
                         measure=lambda *_: pytest.fail("must not ask"))
    assert [r.finished for r in again] == [False, True]  # without it, the next run goes on
