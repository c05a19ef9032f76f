"""A profile's declared true body (``[plant]``): what the robot believes and what its body is
can differ, the body is the same floats whatever the robot believes, and profiles written as
TOML read back equal."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from robot import commands as c
from robot.errors import ProfileError
from robot.plant import Plant
from robot.profile import PROFILE_DIR, PlantGeometry, load_profile, profile_from_dict
from robot.profile_text import profile_toml
from robot.sim import SimRobot

PLANT = "\n[plant]\nwheelbase_mm = 201.5\nmm_per_pulse_left = 1.002\nmm_per_pulse_right = 0.999\n"


def believing(profile, **geometry):
    """``profile`` whose odometry believes ``geometry`` while its body stays as it was."""
    return dataclasses.replace(profile, geometry=dataclasses.replace(profile.geometry,
                                                                     **geometry),
                               plant=profile.true_geometry)


def test_a_plant_table_declares_the_true_body_and_without_one_the_body_is_the_belief(tmp_path):
    path = tmp_path / "body.toml"
    path.write_text((PROFILE_DIR / "paper.toml").read_text() + PLANT)
    declared = load_profile(path)
    assert declared.plant == PlantGeometry(201.5, 1.002, 0.999)
    assert declared.true_geometry == declared.plant
    assert declared.geometry == load_profile("paper").geometry  # what it believes: unchanged
    plain = load_profile("paper")
    assert plain.plant is None
    assert plain.true_geometry == PlantGeometry(200.0, 1.0, 1.0)
    body = Plant(declared, np.random.default_rng(3), (0.0, 0.0, 0.0))
    e = declared.errors
    assert body.wheelbase_mm == 201.5 + e.wheelbase_error_mm
    m = body.diameter_mismatch  # the body's own draw around the profile's mismatch
    # both wheels of the declared body under one scale (its own draw, and the wear)
    scale_left = body.mm_per_pulse_left / (1.002 * (1 - 0.5 * m))
    assert body.mm_per_pulse_right / (0.999 * (1 + 0.5 * m)) == pytest.approx(scale_left,
                                                                               rel=1e-14)
    assert abs(scale_left - (1 + e.scale_error)) < 6 * e.scale_sigma


@pytest.mark.parametrize(("old", "new", "message"), [
    ("wheelbase_mm = 201.5", "wheelbase_mm = 0", r"plant\.wheelbase_mm: must be > 0, got 0"),
    ("mm_per_pulse_left = 1.002\n", "", r"plant\.mm_per_pulse_left: missing"),
    ("mm_per_pulse_right = 0.999", "mm_per_pulse_right = 0.999\ntread = 3",
     r"plant\.tread: unknown key"),
    ("mm_per_pulse_right = 0.999", "mm_per_pulse_right = nan",
     r"plant\.mm_per_pulse_right: must be a finite number"),
])
def test_a_bad_plant_table_names_the_file_and_key(tmp_path, old, new, message):
    path = tmp_path / "bad.toml"
    path.write_text((PROFILE_DIR / "paper.toml").read_text() + PLANT.replace(old, new))
    with pytest.raises(ProfileError, match=f"bad\\.toml: {message}"):
        load_profile(path)


def test_what_the_robot_believes_does_not_move_its_true_body():
    paper = load_profile("paper")
    other = believing(paper, mm_per_pulse_left=0.9991, mm_per_pulse_right=1.0009,
                      wheelbase_mm=198.3)
    a, b = (Plant(p, np.random.default_rng(11), (0.0, 0.0, 0.0), driven_m=7000.0)
            for p in (paper, other))
    assert (a.mm_per_pulse_left, a.mm_per_pulse_right, a.wheelbase_mm) == (
        b.mm_per_pulse_left, b.mm_per_pulse_right, b.wheelbase_mm)
    for _ in range(50):  # the same pulses move both bodies the same, bit for bit
        a.step(3.0, 4.0, 300.0, 400.0)
        b.step(3.0, 4.0, 300.0, 400.0)
    assert a.pose == b.pose


def test_a_robot_that_believes_its_true_wheels_drives_straight_where_the_other_curves():
    paper = load_profile("paper").with_errors(dataclasses.replace(
        load_profile("ideal").errors, diameter_mismatch=0.004))
    mismatch = 0.004
    knows = believing(paper, mm_per_pulse_left=1.0 - mismatch / 2,
                      mm_per_pulse_right=1.0 + mismatch / 2)
    ends = {}
    for name, profile in (("believes equal wheels", paper), ("knows its wheels", knows)):
        robot = SimRobot(profile, np.random.default_rng(0), (0.0, 0.0, 0.0), record=False)
        for command in (c.Logon(), c.Stop(3000.0, 0.0, 0.0)):
            robot.submit(command)
        robot.run_until_idle(60.0)
        ends[name] = robot.true_pose
    assert ends["believes equal wheels"][1] > 50.0  # 3 m drift left: the right wheel is larger
    assert abs(ends["knows its wheels"][1]) < 1.5 and abs(ends["knows its wheels"][2]) < 1e-3


def test_one_source_alone_keeps_the_part_of_the_declared_body_that_is_that_source():
    paper = load_profile("paper")
    other = believing(paper, mm_per_pulse_left=0.999, mm_per_pulse_right=1.001,
                      wheelbase_mm=198.0)
    diameter, wheelbase, wear = (other.only(s) for s in ("diameter", "wheelbase", "wear"))
    assert diameter.plant == PlantGeometry(198.0, 1.0, 1.0)  # the true wheels, believed T
    assert wheelbase.plant == PlantGeometry(200.0, 0.999, 1.001)  # believed wheels, true T
    assert wear.plant is None and wear.true_geometry == PlantGeometry.of(other.geometry)
    assert diameter.errors.diameter_mismatch == paper.errors.diameter_mismatch
    assert wheelbase.errors.diameter_mismatch == 0.0
    ideal = other.error_free()
    assert ideal.plant is None and ideal.errors == ideal.errors.none()
    assert ideal.measurement == other.measurement


@pytest.mark.parametrize("name", ["ideal", "paper", "ring3"])
def test_a_profile_written_as_toml_reads_back_equal(name):
    profile = load_profile(name)
    declared = believing(profile, mm_per_pulse_left=1.0 / 3.0, wheelbase_mm=math.pi * 60)
    for p in (profile, dataclasses.replace(declared, name="odd \"name\" \\ é",
                                           description="line\none")):
        text = profile_toml(p, ["a comment", "another"])
        assert text.startswith("# a comment\n# another\n")
        assert profile_from_dict(tomllib.loads(text), "x.toml") == p
