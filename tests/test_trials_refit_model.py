"""The error model of the refit (issue 15): slip with the sign of the traction, the scale of
the rolling radius and its run-to-run part, wear by the distance rolled across the maneuvers
of a trial, and the measurement from the start marks that leaves placement out."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from robot.plant import Plant
from robot.profile import load_profile
from trials.batch import Job, run_jobs
from trials.maneuvers import MANEUVER_NAMES, load_maneuver
from trials.simrun import run_sim
from trials.wearplan import run_metres, trial_driven

IDEAL = load_profile("ideal")


def _with(profile, **errors):
    return profile.with_errors(dataclasses.replace(profile.errors, **errors))


def test_a_wheel_loses_travel_speeding_up_and_gains_it_braking():
    plant = Plant(_with(IDEAL, slip_per_accel_s2=1e-5), np.random.default_rng(0), (0, 0, 0))
    plant.step(5, 5, 500.0, 500.0)  # 0 -> 500 mm/s: 5e4 mm/s^2, slip 0.5
    assert plant.speed_left_mm_s == pytest.approx(250.0)
    plant.step(5, 5, 500.0, 500.0)  # cruising: no slip
    assert plant.speed_left_mm_s == pytest.approx(500.0)
    plant.step(4, 4, 400.0, 400.0)  # braking 1e4 mm/s^2: the body slides 10% farther
    assert plant.speed_left_mm_s == pytest.approx(440.0)
    assert plant.pose[0] == pytest.approx(2.5 + 5.0 + 4.4)


def test_braking_slip_makes_the_straight_end_farther_than_slip_that_only_loses():
    m = load_maneuver("straight")
    both = run_sim(_with(IDEAL, slip_per_accel_s2=5e-6), m, 0, 0)
    assert both.true_end[0] > run_sim(_with(IDEAL, slip_per_accel_s2=5e-6, slip_sigma=0.0),
                                      m, 0, 0).true_end[0] - 1e-9
    # speeding up and braking at the same rate nearly cancel: the straight ends within 0.3 mm
    assert abs(both.true_end[0] - run_sim(IDEAL, m, 0, 0).true_end[0]) < 0.3


def test_the_scale_error_and_its_run_to_run_part_scale_both_wheels_alike():
    scaled = _with(IDEAL, scale_error=-0.004, scale_sigma=1e-3)
    body = Plant(scaled, np.random.default_rng(5), (0, 0, 0))
    draws = np.random.default_rng(5).standard_normal(2)  # mismatch normal, then scale
    assert body.mm_per_pulse_left == pytest.approx(1.0 - 0.004 + 1e-3 * draws[1])
    assert body.mm_per_pulse_left == body.mm_per_pulse_right


def test_wear_goes_on_across_the_maneuvers_of_a_trial_as_on_one_robot():
    paper = load_profile("paper")
    driven = trial_driven(paper, MANEUVER_NAMES, 30)
    per_run = [run_metres(name, paper) for name in MANEUVER_NAMES]
    assert per_run[0] == pytest.approx(0.45, abs=0.01)  # the 45 cm straight
    assert driven["straight"] == (0.0, per_run[0])
    assert driven["left-turn"][0] == pytest.approx(30 * per_run[0])
    assert driven["lane-change"][0] == pytest.approx(30 * sum(per_run[:3]))
    worn = _with(IDEAL, wear_per_m=1e-4)  # 1.1% worn by the lane change, not capped
    job = Job("lc", worn, "lane-change", 2, 0, driven_m=driven["lane-change"][0],
              run_m=per_run[3])
    late = run_jobs([job], engine="scalar")["lc"]
    fresh = run_jobs([dataclasses.replace(job, driven_m=0.0)], engine="scalar")["lc"]
    assert late[0].x_e_cm < fresh[0].x_e_cm - 1.0  # worn wheels stop short of the target
    assert late[1].x_e_cm < late[0].x_e_cm  # and wear on during the maneuver


@pytest.mark.parametrize("engine", ["scalar", "batch"])
def test_the_end_pose_is_measured_from_where_the_robot_was_truly_put_down(engine):
    placed = _with(IDEAL, placement_sigma_mm=5.0, placement_sigma_deg=2.0)
    runs = run_jobs([Job("p", placed, "left-turn", 3, 7)], engine=engine)["p"]
    exact = run_jobs([Job("e", IDEAL, "left-turn", 3, 7)], engine=engine)["e"]
    target = load_maneuver("left-turn").target_pose
    for r, e in zip(runs, exact, strict=True):
        assert (r.x_e_cm, r.y_e_cm, r.theta_e_deg) == pytest.approx(
            (e.x_e_cm, e.y_e_cm, e.theta_e_deg), abs=1e-6)
        assert abs(r.true_end[0] - target[0]) > 0.5 or abs(r.true_end[1] - target[1]) > 0.5
