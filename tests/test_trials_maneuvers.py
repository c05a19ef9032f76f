"""The four maneuvers: files load, programs agree with their poses, an ideal robot ends on
the target."""

from __future__ import annotations

import math

import pytest

from robot.commands import GSetPose, Logon
from robot.profile import load_profile
from trials.errors import ManeuverError
from trials.maneuvers import MANEUVER_NAMES, load_maneuver, resolve_names
from trials.simrun import run_sim


@pytest.mark.parametrize("name", MANEUVER_NAMES)
def test_each_maneuver_program_starts_with_logon_and_gset_to_its_start_pose(name):
    m = load_maneuver(name)
    kinds = [type(c) for _, c in m.commands]
    assert kinds[0] is Logon
    gset = next(c for _, c in m.commands if isinstance(c, GSetPose))
    assert (gset.x_mm, gset.y_mm, gset.theta_rad) == pytest.approx(m.start_pose)
    assert m.geometry and m.path_cm and m.title and m.figure.startswith("10 (")


@pytest.mark.parametrize("name", MANEUVER_NAMES)
def test_an_ideal_robot_ends_within_a_few_millimetres_and_a_degree_of_the_target(name):
    r = run_sim(load_profile("ideal"), load_maneuver(name), seed=0, run_index=0)
    assert abs(r.x_e_cm) < 0.3 and abs(r.y_e_cm) < 0.3 and abs(r.theta_e_deg) < 1.0


def test_the_robot_believes_it_ends_on_the_target_while_the_paper_robot_truly_misses_it():
    m = load_maneuver("lane-change")
    r = run_sim(load_profile("paper"), m, seed=0, run_index=3)
    est_err = math.dist(r.estimated_end[:2], m.target_pose[:2])
    true_err = math.dist(r.true_end[:2], m.target_pose[:2])
    assert est_err < 3.0 < true_err


def test_all_names_the_four_in_table_2_order_and_a_bad_name_is_refused_with_the_choices():
    assert resolve_names("all") == ("straight", "left-turn", "u-turn", "lane-change")
    assert resolve_names("u-turn") == ("u-turn",)
    with pytest.raises(ManeuverError, match="one of straight, left-turn"):
        resolve_names("zigzag")
