"""The hand measurement of the end pose ([measurement]): reading errors on top of the true end
pose, which they never change, reproducible with the seed; the ideal profile has none."""

from __future__ import annotations

import dataclasses
import math

import pytest

from robot.profile import Measurement, load_profile
from trials.ablation import ablation_jobs
from trials.maneuvers import load_maneuver
from trials.measure import end_errors
from trials.simrun import run_sim
from trials.stats import runs_frame


def _with_measurement(profile, position_sigma_mm, heading_sigma_deg):
    """``profile`` with these reading errors and no placement error (the end pose is
    measured from where the body was truly put down: with no placement, from the start)."""
    unplaced = dataclasses.replace(profile.errors, placement_sigma_mm=0.0,
                                   placement_sigma_deg=0.0)
    return dataclasses.replace(profile, errors=unplaced,
                               measurement=Measurement(position_sigma_mm, heading_sigma_deg))


def test_the_measurement_changes_the_errors_but_not_where_the_robot_truly_stopped():
    paper = load_profile("paper")
    straight = load_maneuver("straight")
    exact = run_sim(_with_measurement(paper, 0.0, 0.0), straight, 7, 3)
    noisy = run_sim(_with_measurement(paper, 2.0, 0.5), straight, 7, 3)
    assert noisy.true_end == exact.true_end
    assert noisy.estimated_end == exact.estimated_end
    assert exact.measured_end == exact.true_end
    assert noisy.measured_end != noisy.true_end
    assert (noisy.x_e_cm, noisy.y_e_cm, noisy.theta_e_deg) == end_errors(
        straight.target_pose, noisy.measured_end)
    assert (exact.x_e_cm, exact.y_e_cm, exact.theta_e_deg) == end_errors(
        straight.target_pose, exact.true_end)
    dx, dy, dt = (m - t for m, t in zip(noisy.measured_end, noisy.true_end, strict=True))
    assert 0 < math.hypot(dx, dy) < 2.0 * 6  # mm: within 6 sigma
    assert 0 < abs(math.degrees(dt)) < 0.5 * 6


def test_the_reading_errors_are_reproducible_with_the_seed_and_differ_between_runs():
    profile = _with_measurement(load_profile("paper"), 1.0, 0.2)
    straight = load_maneuver("straight")
    a, b = run_sim(profile, straight, 5, 0), run_sim(profile, straight, 5, 0)
    assert a.measured_end == b.measured_end and a.x_e_cm == b.x_e_cm
    c = run_sim(profile, straight, 5, 1)
    other_seed = run_sim(profile, straight, 6, 0)
    offset = [m - t for m, t in zip(a.measured_end, a.true_end, strict=True)]
    for r in (c, other_seed):
        assert [m - t for m, t in zip(r.measured_end, r.true_end, strict=True)] != offset


def test_the_reading_errors_are_the_same_draws_whatever_the_robot_drew():
    straight = load_maneuver("straight")
    paper = _with_measurement(load_profile("paper"), 1.0, 0.2)
    ideal = _with_measurement(load_profile("ideal"), 1.0, 0.2)
    offsets = []
    for profile in (paper, ideal):
        r = run_sim(profile, straight, 0, 4)
        offsets.append([m - t for m, t in zip(r.measured_end, r.true_end, strict=True)])
    assert offsets[0] == pytest.approx(offsets[1], abs=1e-9)


def test_the_ideal_profile_measures_the_true_end_pose():
    ideal = load_profile("ideal")
    assert ideal.measurement == Measurement(0.0, 0.0)
    r = run_sim(ideal, load_maneuver("left-turn"), 0, 0)
    assert r.measured_end == r.true_end
    row = runs_frame([r]).iloc[0]
    assert (row.meas_x_cm, row.meas_y_cm, row.meas_theta_deg) == (
        row.true_x_cm, row.true_y_cm, row.true_theta_deg)


def test_the_ablation_measures_robot_sources_exactly_and_the_measurement_alone():
    paper = _with_measurement(load_profile("paper"), 1.0, 0.2)
    jobs = {j.label: j for j in ablation_jobs(paper, ["straight"], 5, 0)}
    assert jobs["only:slip:straight"].profile.measurement == Measurement(0.0, 0.0)
    alone = jobs["only:measurement:straight"]
    assert alone.profile.measurement == paper.measurement and alone.n == 5
    assert alone.profile.errors.slip_sigma == 0.0 and alone.profile.errors.pulse_quantization


def test_the_ablation_runs_every_run_of_a_source_that_draws_and_one_of_a_fixed_one():
    paper = load_profile("paper")
    assert paper.errors.diameter_mismatch_sigma > 0.0
    jobs = {j.label: j for j in ablation_jobs(paper, ["straight"], 5, 0)}
    assert jobs["only:diameter:straight"].n == 5
    assert jobs["only:wheelbase:straight"].n == 1
    fixed = paper.with_errors(dataclasses.replace(paper.errors, diameter_mismatch_sigma=0.0))
    assert {j.label: j for j in ablation_jobs(fixed, ["straight"], 5, 0)}[
        "only:diameter:straight"].n == 1


def test_only_the_straight_ends_on_the_start_line_and_an_end_off_it_reads_worse_with_reach():
    from trials.measure import ends_on_start_line, reading_sigmas

    on_line = {n: ends_on_start_line(load_maneuver(n).start_pose, load_maneuver(n).target_pose)
               for n in ("straight", "left-turn", "u-turn", "lane-change")}
    assert on_line == {"straight": True, "left-turn": False, "u-turn": False,
                       "lane-change": False}
    from trials.umbmark.square import square_maneuver

    square = square_maneuver(100.0, "cw")  # back on its start marks: read as on the line
    assert ends_on_start_line(square.start_pose, square.target_pose)
    m = Measurement(0.1, 0.07, 0.4, 1.0, 0.05)
    lane = load_maneuver("lane-change")  # the target 4.02 m from the start
    assert reading_sigmas(m, lane.start_pose, lane.target_pose) == pytest.approx(
        (0.1 + 1.0 * 4.0200, math.radians(0.4 + 0.05 * 4.0200)), rel=1e-4)
    straight = load_maneuver("straight")
    assert reading_sigmas(m, straight.start_pose, straight.target_pose) == (
        0.1, math.radians(0.07)) == reading_sigmas(m)


def test_a_run_off_the_start_line_is_read_with_the_off_line_sigmas_on_the_same_draws():
    ideal = load_profile("ideal")
    on = dataclasses.replace(ideal, measurement=Measurement(0.5, 0.1, 0.1))
    off = dataclasses.replace(ideal, measurement=Measurement(0.5, 0.1, 0.4, 1.0, 0.05))
    u_turn = load_maneuver("u-turn")  # 0.4 m from start to target
    a, b = run_sim(on, u_turn, 3, 2), run_sim(off, u_turn, 3, 2)
    assert a.true_end == b.true_end
    da, db = ([m - t for m, t in zip(r.measured_end, r.true_end, strict=True)] for r in (a, b))
    assert db[0] == pytest.approx(da[0] * (0.5 + 0.4) / 0.5)
    assert db[1] == pytest.approx(da[1] * (0.5 + 0.4) / 0.5)
    assert db[2] == pytest.approx(da[2] * (0.4 + 0.05 * 0.4) / 0.1)
    straight = load_maneuver("straight")  # on the start line: the off-line terms do not act
    assert run_sim(on, straight, 3, 2).measured_end == run_sim(off, straight, 3, 2).measured_end
