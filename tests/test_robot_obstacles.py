"""The sonar stops the robot before obstacles and lets it go on when the way is clear."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot import commands as c
from robot.sonar import Obstacles
from robot.status import Status
from tests.robot_helpers import robot

WALL_X_MM = 2500.0


def wall() -> Obstacles:
    return Obstacles.from_shapes(segments=[(WALL_X_MM, -1500.0, WALL_X_MM, 1500.0)])


def front_x(r) -> np.ndarray:
    cols = r.telemetry.columns()
    half = r.profile.geometry.body_length_mm / 2
    return cols["true_x_mm"] + half * np.cos(cols["true_theta_rad"])


@pytest.mark.parametrize("speed", range(200, 1001, 100))
def test_a_robot_driven_at_a_wall_stops_before_touching_it(speed):
    r = robot(obstacles=wall())
    r.submit(c.Velocity(speed))
    r.submit(c.Go(0, 0, 0, 10000))
    r.run(WALL_X_MM / speed + 4.0)
    assert front_x(r).max() < WALL_X_MM
    assert r.executive.obstacle
    assert r.executive.status_word & Status.OBSTACLE
    assert r.executive.cmd_left_mm_s == 0.0 and r.executive.cmd_right_mm_s == 0.0
    # it stopped close to the wall, not far back
    assert WALL_X_MM - front_x(r)[-1] < r.profile.sonar.stop_margin_mm + 150.0


def test_a_pillar_beside_the_path_does_not_stop_the_robot():
    pillar = Obstacles.from_shapes(circles=[(1500.0, 250.0, 50.0)])
    r = robot(obstacles=pillar)
    r.submit(c.Stop(3000, 0, 0))
    assert r.run_until_idle(20)
    cols = r.telemetry.columns()
    assert not (cols["status"].astype(int) & int(Status.OBSTACLE)).any()
    assert r.true_pose[0] == pytest.approx(3000.0, abs=2.0)
    # the pillar was seen by the cone on the way, it just wasn't in the way
    assert np.isfinite(cols["sonar_range_mm"]).any()


def test_an_obstacle_removed_while_waiting_lets_it_reach_its_stop_target():
    r = robot(obstacles=wall())
    r.submit(c.Stop(3000, 0, 0))
    r.run(8.0)
    assert r.executive.obstacle and not r.executive.is_idle
    waited_at = r.true_pose[0]
    r.obstacles = Obstacles.empty()
    assert r.run_until_idle(20)
    assert not r.executive.obstacle
    assert waited_at < r.true_pose[0]
    assert math.hypot(r.true_pose[0] - 3000.0, r.true_pose[1]) < 3.0


def test_hold_start_and_cancel_keep_their_meaning_while_waiting():
    r = robot(obstacles=wall())
    r.submit(c.Stop(3000, 0, 0))
    r.run(8.0)
    r.submit(c.Hold())
    r.obstacles = Obstacles.empty()
    r.run(2.0)
    assert r.executive.hold and r.executive.cmd_left_mm_s == 0.0  # held, though clear
    r.submit(c.Start())
    r.run(0.5)
    assert r.executive.cmd_left_mm_s > 0.0
    r.submit(c.Cancel())
    assert r.run_until_idle(5)
    assert len(r.executive.fifo) == 0


def test_every_sonar_reading_and_pause_is_in_the_telemetry():
    r = robot(obstacles=wall())
    r.submit(c.Go(0, 0, 0, 10000))
    r.run(7.0)
    cols = r.telemetry.columns()
    rng, early = cols["sonar_range_mm"], cols["sonar_early_mm"]
    seen = np.isfinite(rng)
    assert seen.any() and np.isfinite(early).any()
    # the echo point lies on the wall, at the reported range from the sensor
    assert np.allclose(cols["echo_x_mm"][seen], WALL_X_MM, atol=1e-6)
    paused = (cols["status"].astype(int) & int(Status.OBSTACLE)) != 0
    assert paused.any() and paused[-1]


def test_obstacles_in_a_frame_give_the_same_ranges_as_the_pose_in_that_frame():
    from robot.frames import to_frame
    from robot.sonar import cast_beam

    room = Obstacles.from_shapes(segments=[(0, 0, 5000, 0), (5000, 0, 5000, 4000)],
                                 circles=[(1500, 2500, 150)])
    frame = (1000.0, 1000.0, math.radians(30))
    moved = room.in_frame(*frame)
    seen = 0
    for pose in [(2000.0, 1500.0, 0.3), (4000.0, 500.0, -0.4), (4000.0, 1000.0, 0.0),
                 (1500.0, 1500.0, math.pi / 2)]:
        local = to_frame(frame, pose)
        a = cast_beam(room, *pose, math.radians(12), 3000.0, 7)
        b = cast_beam(moved, *local, math.radians(12), 3000.0, 7)
        assert a[0] == pytest.approx(b[0], abs=1e-6)
        seen += math.isfinite(a[0])
    assert seen == 3


def _closest_approach_mm(r, pillar_x_mm: float, pillar_y_mm: float, radius_mm: float) -> float:
    """Least distance between the pillar's rim and the body's rectangle over the run."""
    cols = r.telemetry.columns()
    g = r.profile.geometry
    dx, dy = pillar_x_mm - cols["true_x_mm"], pillar_y_mm - cols["true_y_mm"]
    th = cols["true_theta_rad"]
    along = np.abs(np.cos(th) * dx + np.sin(th) * dy) - g.body_length_mm / 2
    across = np.abs(-np.sin(th) * dx + np.cos(th) * dy) - g.body_width_mm / 2
    return float((np.hypot(np.maximum(along, 0.0), np.maximum(across, 0.0)) - radius_mm).min())


@pytest.mark.parametrize("n_rays", [0, 7])
def test_a_thin_pillar_just_off_the_axis_at_top_speed_stops_the_exact_cone_not_the_fan(n_rays):
    import dataclasses

    from robot.profile import load_profile
    from robot.sim import SimRobot

    profile = load_profile("ideal")
    profile = dataclasses.replace(profile, sonar=dataclasses.replace(profile.sonar,
                                                                     n_rays=n_rays))
    pillar = (2500.0, 15.0, 10.0)  # 2 cm across, 1.5 cm off the line
    r = SimRobot(profile, np.random.default_rng(0), obstacles=Obstacles(circles=[pillar]))
    r.submit(c.Logon())
    r.submit(c.Velocity(1000.0))
    r.submit(c.Stop(3500.0, 0.0, 0.0))
    r.run(6.0)
    gap = _closest_approach_mm(r, *pillar)
    if n_rays == 0:  # the whole cone: the pillar is seen from afar and the robot stops
        assert gap > 0.0 and r.executive.obstacle and r.first_contact is None
    else:  # the fan's rays pass beside it until too late: the body hits the pillar
        assert r.first_contact is not None and gap < 0.01
        assert r.executive.error_message == r.first_contact.message
