"""Profiles: the shipped ones load; bad values are named by file and key."""

from __future__ import annotations

import pytest

from robot.errors import ProfileError
from robot.profile import PROFILE_DIR, load_profile


def write_variant(tmp_path, old, new):
    text = (PROFILE_DIR / "ideal.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    return path


def test_shipped_profiles_load_and_ideal_has_no_error_source():
    ideal, paper = load_profile("ideal"), load_profile("paper")
    assert ideal.errors.placement_sigma_mm == 0.0 and ideal.errors.slip_sigma == 0.0
    assert ideal.errors.pulse_quantization
    assert paper.errors.wear_per_m > 0.0 and paper.errors.diameter_mismatch_sigma > 0.0
    assert paper.errors.scale_error != 0.0 and paper.errors.scale_sigma > 0.0
    assert paper.measurement.off_line_heading_sigma_deg > paper.measurement.heading_sigma_deg
    assert ideal.timing.control_period_s == 0.01 and ideal.timing.sonar_period_s == 0.005
    assert (ideal.motion.speed_min_mm_s, ideal.motion.speed_max_mm_s) == (200.0, 1000.0)


@pytest.mark.parametrize(("old", "new", "message"), [
    ("k1 = 0.5 ", "k1 = 1.2 ", r"bad\.toml: controller\.k1: must be in \[0, 1\), got 1\.2"),
    ("wheelbase_mm = 200.0", "wheelbase_mm = -1", r"geometry\.wheelbase_mm: must be > 0"),
    ("fifo_capacity = 32", "fifo_capacity = 2.5", r"motion\.fifo_capacity: must be a whole"),
    ("pulse_quantization = true", "pulse_quantization = 1", r"errors\.pulse_quantization"),
    ("k3_s = 0.15", "k3_s = \"fast\"", r"controller\.k3_s: must be a finite number"),
    ("n_rays = 0 ", "colour = 3\nn_rays = 0 ", r"sonar\.colour: unknown key"),
    ("n_rays = 0 ", "n_rays = -1 ", r"sonar\.n_rays: must be a whole number >= 0, got -1"),
    ("cone_half_angle_deg = 12.0", "cone_half_angle_deg = 95.0",
     r"sonar\.cone_half_angle_deg: must be in \[0, 90\), got 95"),
    ("k4_mm = 50.0", "", r"controller\.k4_mm: missing"),
    ("[timing]", "[timing", r"bad\.toml: "),
    ("heading_sigma_deg = 0.0", "heading_sigma_deg = -0.1",
     r"bad\.toml: measurement\.heading_sigma_deg: must be >= 0, got -0\.1"),
    ("position_sigma_mm = 0.0", "", r"measurement\.position_sigma_mm: missing"),
])
def test_bad_profile_values_name_the_file_and_key(tmp_path, old, new, message):
    with pytest.raises(ProfileError, match=message):
        load_profile(write_variant(tmp_path, old, new))


def test_unknown_profile_name_lists_the_known_ones():
    with pytest.raises(ProfileError, match="known profiles: ideal, paper"):
        load_profile("fast")


def test_error_model_only_keeps_one_source():
    import dataclasses

    paper = dataclasses.replace(load_profile("paper").errors, slip_accel_sigma_s2=2e-7)
    slip = paper.only("slip")
    assert slip.slip_accel_sigma_s2 == paper.slip_accel_sigma_s2 > 0.0
    assert slip.placement_sigma_mm == 0.0 and slip.diameter_mismatch_sigma == 0.0
    assert slip.wear_per_m == 0.0 and slip.diameter_mismatch == 0.0
    assert slip.scale_error == 0.0 and slip.scale_sigma == 0.0
    diameter = paper.only("diameter")
    assert diameter.diameter_mismatch == paper.diameter_mismatch
    assert diameter.diameter_mismatch_sigma == paper.diameter_mismatch_sigma > 0.0
    assert diameter.slip_per_accel_s2 == 0.0 and diameter.wheelbase_error_mm == 0.0
    with pytest.raises(ProfileError, match="unknown error source"):
        paper.only("gravity")


def test_wear_shrinks_the_wheels_with_the_distance_rolled_down_to_the_worn_ring():
    import dataclasses

    import numpy as np

    from robot.plant import WEAR_LIMIT, Plant

    profile = load_profile("ideal")
    worn = profile.with_errors(dataclasses.replace(profile.errors, wear_per_m=1e-4))
    rng = np.random.default_rng(0)
    assert Plant(worn, rng, (0, 0, 0), driven_m=0.0).mm_per_pulse_left == 1.0
    assert Plant(worn, rng, (0, 0, 0), driven_m=100.0).mm_per_pulse_left == pytest.approx(0.99)
    assert Plant(worn, rng, (0, 0, 0), driven_m=1e6).mm_per_pulse_left == pytest.approx(
        1.0 - WEAR_LIMIT)


def test_accel_driven_slip_scatters_only_where_the_wheels_change_speed():
    import dataclasses

    import numpy as np

    from robot.plant import Plant

    profile = load_profile("ideal")
    slippy = profile.with_errors(dataclasses.replace(profile.errors, slip_accel_sigma_s2=1e-6))
    plant = Plant(slippy, np.random.default_rng(1), (0, 0, 0))
    plant.step(5, 5, 500.0, 500.0)  # from rest to 500 mm/s in one period (5e4 mm/s^2)
    assert plant.speed_left_mm_s < 500.0 and plant.speed_left_mm_s != plant.speed_right_mm_s
    plant.step(5, 5, 500.0, 500.0)  # cruising: no acceleration, no slip
    assert plant.speed_left_mm_s == plant.speed_right_mm_s == 500.0


def test_each_body_draws_its_own_diameter_mismatch_once_even_with_a_zero_sigma():
    import dataclasses

    import numpy as np

    from robot.plant import Plant

    profile = load_profile("ideal")
    fixed = profile.with_errors(dataclasses.replace(profile.errors, diameter_mismatch=0.002))
    varying = fixed.with_errors(dataclasses.replace(fixed.errors, diameter_mismatch_sigma=1e-3))
    rng_fixed, rng_varying = np.random.default_rng(5), np.random.default_rng(5)
    assert Plant(fixed, rng_fixed, (0, 0, 0)).diameter_mismatch == 0.002
    body = Plant(varying, rng_varying, (0, 0, 0))
    expected = 0.002 + 1e-3 * np.random.default_rng(5).standard_normal()
    assert body.diameter_mismatch == pytest.approx(expected) and body.diameter_mismatch != 0.002
    assert body.mm_per_pulse_right / body.mm_per_pulse_left == pytest.approx(
        (1 + 0.5 * expected) / (1 - 0.5 * expected))
    # one normal drawn either way: what comes after (slip noise) sees the same stream
    assert rng_fixed.standard_normal() == rng_varying.standard_normal()
    others = {Plant(varying, np.random.default_rng(s), (0, 0, 0)).diameter_mismatch
              for s in range(5)}
    assert len(others) == 5


def test_a_run_to_run_diameter_mismatch_turns_the_heading_in_proportion_to_the_distance():
    import dataclasses
    import math

    import numpy as np

    from robot import commands as c
    from robot.sim import SimRobot

    profile = load_profile("ideal")
    varying = profile.with_errors(dataclasses.replace(profile.errors,
                                                      diameter_mismatch_sigma=1e-3))

    def end_after(length_mm: float) -> tuple[float, float]:
        robot = SimRobot(varying, np.random.default_rng(3))
        robot.submit(c.Logon())
        robot.submit(c.Stop(length_mm, 0.0, 0.0))
        assert robot.run_until_idle(60.0)
        _x, y, theta = robot.plant.pose
        return y, math.degrees(theta)

    (y1, th1), (y2, th2) = end_after(1000.0), end_after(2000.0)
    assert abs(th1) > 0.02  # the draw (same seed, same draw) turns the robot measurably
    assert th2 / th1 == pytest.approx(2.0, rel=0.05)  # heading grows as the distance
    assert y2 / y1 == pytest.approx(4.0, rel=0.1)  # sideways error as its square
