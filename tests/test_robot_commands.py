"""Fast commands (HOLD, START, CANCEL, MANUAL/AUTO, SET/GSET, GET/GGET), the FIFO, status."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot import commands as c
from robot.errors import FifoFull, OutOfRange, WrongMode
from robot.motions import braking_distance_mm
from robot.profile import load_profile
from robot.sim import SimRobot
from robot.status import Status, unpack_status_word
from tests.robot_helpers import D, robot


def moving_robot():
    r = robot()
    r.submit(c.Go(0, 0, 0, 1500))
    r.submit(c.Stop(3000, 0, 0))
    r.run(2.5)  # cruising at 500 mm/s
    return r


def test_hold_stops_within_braking_distance_and_start_resumes_to_the_stop_target():
    r = moving_robot()
    x_at_hold = r.true_pose[0]
    speed = r.executive.speed_mm_s
    assert speed == pytest.approx(500.0)
    r.submit(c.Hold())
    r.run(2.0)
    x_held = r.true_pose[0]
    assert 0 < x_held - x_at_hold <= braking_distance_mm(r.profile, speed) + 1.0
    assert r.executive.cmd_left_mm_s == 0.0 and r.executive.cmd_right_mm_s == 0.0
    flags, _ = unpack_status_word(r.executive.status_word)
    assert flags & Status.HOLD and not flags & Status.IDLE
    r.run(1.0)
    assert r.true_pose[0] == x_held  # it stays held
    r.submit(c.Start())
    assert r.run_until_idle(30)
    assert r.true_pose[0] == pytest.approx(3000.0, abs=2.0)
    assert abs(r.true_pose[1]) < 2.0


def test_cancel_empties_the_fifo_stops_and_leaves_the_robot_idle():
    r = moving_robot()
    r.submit(c.Cancel())
    assert len(r.executive.fifo) == 0
    assert r.run_until_idle(5)
    flags, _ = unpack_status_word(r.executive.status_word)
    assert flags & Status.IDLE
    x = r.true_pose[0]
    assert x < 2000.0
    r.run(1.0)
    assert r.true_pose[0] == x


def test_a_slow_command_to_a_full_fifo_is_refused_not_dropped():
    r = robot()
    capacity = r.profile.motion.fifo_capacity
    for i in range(capacity):
        r.submit(c.Go(0, 0, 0, 100 * (i + 1)))
    accepted = r.executive.fifo.accepted
    with pytest.raises(FifoFull, match="FIFO full"):
        r.submit(c.Go(0, 0, 0, 99999 % 30000))
    assert r.executive.fifo.accepted == accepted
    assert len(r.executive.fifo) == capacity
    r.tick()  # the robot takes the first command; room for one more
    r.submit(c.Stop(5000, 0, 0))
    assert list(r.executive.fifo)[-1][1] == c.Stop(5000, 0, 0)


def test_status_word_counts_accepted_slow_commands_mod_256():
    r = robot()
    for _ in range(300):
        r.submit(c.Velocity(400))
        r.tick()
    _, count = unpack_status_word(r.executive.status_word)
    assert count == 300 % 256


def test_velocity_out_of_range_is_refused_with_its_limits():
    with pytest.raises(OutOfRange, match=r"outside 200\.\.1000 mm/s"):
        c.Velocity(1200)
    with pytest.raises(OutOfRange):
        c.Velocity(199.9)


def test_commands_before_logon_are_refused():
    r = SimRobot(load_profile("ideal"), np.random.default_rng(0))
    with pytest.raises(WrongMode, match="not logged on"):
        r.submit(c.Go(0, 0, 0, 100))


def test_manual_pauses_auto_motion_moves_by_arrow_and_auto_resumes():
    r = moving_robot()
    r.submit(c.Manual())
    r.run(1.5)
    x_paused = r.true_pose[0]
    assert r.executive.cmd_left_mm_s == 0.0
    r.submit(c.ManualMove(3))  # spin left
    r.run(0.5)
    assert r.true_pose[2] > D(5)
    r.submit(c.Auto())
    assert r.run_until_idle(30)
    assert x_paused < r.true_pose[0]
    assert math.hypot(r.true_pose[0] - 3000, r.true_pose[1]) < 3.0


def test_manual_move_is_refused_in_auto():
    r = robot()
    with pytest.raises(WrongMode, match="AUTO"):
        r.submit(c.ManualMove(1))


def test_set_and_gset_and_get_and_gget():
    r = robot()
    r.submit(c.GSetPose(100.0, 200.0, D(30)))
    report = r.submit(c.GGet())
    assert (report.x_mm, report.y_mm) == (100.0, 200.0)
    assert report.theta_rad == pytest.approx(D(30))
    r.submit(c.Go(0, 1000, D(90), 5000))  # path frame: origin (0, 100 cm), heading 90
    r.tick()
    r.submit(c.SetPose(-500.0, 0.0, 0.0))  # on the line, 50 cm before the origin
    g = r.submit(c.GGet())
    assert (g.x_mm, g.y_mm) == pytest.approx((0.0, 500.0), abs=1e-9)
    assert g.theta_rad == pytest.approx(D(90))
    p = r.submit(c.Get())
    assert (p.x_mm, p.y_mm, p.theta_rad) == pytest.approx((-500.0, 0.0, 0.0), abs=1e-9)


def test_same_seed_same_profile_gives_identical_telemetry():
    def run(seed):
        r = SimRobot(load_profile("paper"), np.random.default_rng(seed))
        r.submit(c.Logon())
        r.submit(c.Go(1000, 0, 0, -200))
        r.submit(c.GoRel(0, 1000, D(90), -200))
        r.submit(c.Stop(1000, 1000, D(90)))
        r.run_until_idle(60)
        return r.telemetry.table()
    a, b, other = run(7), run(7), run(8)
    assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    n = min(len(a), len(other))
    assert not np.array_equal(a[:n, 1:4], other[:n, 1:4])  # the seed matters
