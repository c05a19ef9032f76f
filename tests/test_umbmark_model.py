"""The UMBmark formulas in this project's conventions: the square's model, its inversion, and
E_d, E_b and the corrections from the wheels and wheelbase that caused the errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.profile import load_profile
from trials.errors import CalibrationError
from trials.umbmark.calibration import calibrated_profile
from trials.umbmark.model import (
    centre_of_gravity,
    corrected_geometry,
    derive,
    e_max_syst,
    first_order,
    solve,
    spread_mm,
    square_return,
)

L = 4000.0


def test_a_robot_without_systematic_errors_comes_back_to_the_start_both_ways():
    for sign in (-1, 1):
        assert square_return(0.0, 0.0, L, sign) == pytest.approx((0.0, 0.0), abs=1e-9)


@pytest.mark.parametrize(("alpha", "beta"), [(1e-5, 0.0), (0.0, 1e-5), (-2e-5, 3e-5)])
def test_small_errors_return_where_the_first_order_formulas_say(alpha, beta):
    ccw, cw = square_return(alpha, beta, L, 1), square_return(alpha, beta, L, -1)
    expect_ccw = (2 * L * (alpha + beta), -2 * L * (alpha + beta))
    expect_cw = (2 * L * (alpha - beta), 2 * L * (alpha - beta))
    assert ccw == pytest.approx(expect_ccw, rel=1e-3, abs=1e-6)
    assert cw == pytest.approx(expect_cw, rel=1e-3, abs=1e-6)
    assert first_order(cw, ccw, L) == pytest.approx((alpha, beta), rel=1e-3, abs=1e-9)


def test_a_left_curving_robot_that_turns_too_far_misses_as_the_derivation_says():
    """Signs, in the project's frame: the right wheel larger (beta > 0) curves every leg to
    the left; turning too far (alpha > 0) comes back to +x in both directions."""
    x_ccw, y_ccw = square_return(0.0, 0.02, L, 1)
    x_cw, y_cw = square_return(0.0, 0.02, L, -1)
    assert x_ccw > 0 > y_ccw and x_cw < 0 and y_cw < 0
    assert square_return(0.02, 0.0, L, 1)[0] > 0 and square_return(0.02, 0.0, L, -1)[0] > 0


@settings(max_examples=60, deadline=None)
@given(alpha=st.floats(-0.15, 0.15), beta=st.floats(-0.15, 0.15),
       side=st.floats(200.0, 30000.0))
def test_the_exact_square_is_inverted_where_the_first_order_formulas_are_off(alpha, beta,
                                                                              side):
    cw, ccw = square_return(alpha, beta, side, -1), square_return(alpha, beta, side, 1)
    a, b, residual = solve(cw, ccw, side)
    assert (a, b) == pytest.approx((alpha, beta), abs=1e-8)
    assert residual < 1e-6 * side


def wheels_to_errors(right_over_left: float, true_over_believed_t: float, side: float,
                     wheelbase: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The centres of gravity of a robot believing equal wheels of mean size 1 and wheelbase
    ``wheelbase``, whose true wheels are in ratio ``right_over_left`` (same mean) and whose
    true wheelbase is ``true_over_believed_t`` times the believed one."""
    left = 2.0 / (1.0 + right_over_left)
    right = right_over_left * left
    true_t = wheelbase * true_over_believed_t
    beta = side * (right - left) / true_t
    alpha = (math.pi / 2) / true_over_believed_t - math.pi / 2
    return square_return(alpha, beta, side, -1), square_return(alpha, beta, side, 1)


@pytest.mark.parametrize(("e_d", "e_b"), [(1.0016, 0.9914), (0.997, 1.02), (1.0, 1.0),
                                          (1.01, 1.0), (1.0, 0.98)])
def test_e_d_and_e_b_are_the_wheels_and_the_wheelbase_that_made_the_errors(e_d, e_b):
    cw, ccw = wheels_to_errors(e_d, e_b, L, 200.0)
    d = derive(cw, ccw, L, 200.0)
    assert d.e_d == pytest.approx(e_d, abs=1e-9) and d.e_b == pytest.approx(e_b, abs=1e-9)
    assert d.c_left + d.c_right == pytest.approx(2.0)  # the mean wheel size is kept
    assert d.c_right / d.c_left == pytest.approx(e_d)
    g = corrected_geometry(load_profile("paper").geometry, d)
    assert g.mm_per_pulse_right / g.mm_per_pulse_left == pytest.approx(e_d)
    assert g.wheelbase_mm == pytest.approx(200.0 * e_b)
    if e_d == 1.0:  # straight legs: no curve to speak of
        assert abs(d.radius_mm) > 1e9
    else:  # the legs' radius, positive for a robot curving left (the right wheel larger)
        assert d.radius_mm * d.beta_rad == pytest.approx(L) and (d.radius_mm > 0) == (e_d > 1)


def test_the_calibrated_profile_believes_the_corrected_constants_and_keeps_the_body():
    paper = load_profile("paper")
    d = derive(*wheels_to_errors(1.0016, 0.9914, L, 200.0), L, 200.0)
    cal = calibrated_profile(paper, d)
    assert cal.geometry.wheelbase_mm == pytest.approx(198.28)
    assert cal.true_geometry == paper.true_geometry  # the body is what it was
    assert cal.errors == paper.errors and cal.measurement == paper.measurement
    assert cal.fit is None and cal.name == "paper-umbmark"
    again = calibrated_profile(cal, derive((0.0, 0.0), (0.0, 0.0), L, cal.geometry.wheelbase_mm))
    assert again.true_geometry == paper.true_geometry  # a second calibration: still that body


@pytest.mark.parametrize(("cw", "ccw"), [((1e7, 1e7), (-1e7, 3e7)),
                                         ((math.nan, 0.0), (0.0, 0.0))])
def test_return_errors_no_square_can_make_are_refused(cw, ccw):
    with pytest.raises(CalibrationError):
        derive(cw, ccw, L, 200.0)


def test_the_centre_of_gravity_spread_and_e_max_syst_of_return_points():
    pts = np.array([[10.0, 0.0], [14.0, 3.0], [12.0, -3.0]])
    assert centre_of_gravity(pts) == pytest.approx((12.0, 0.0))
    assert spread_mm(pts) == pytest.approx(math.sqrt((4 + 9 + 4 + 9 + 0) / 2))
    assert math.isnan(spread_mm(pts[:1]))
    assert e_max_syst((3.0, 4.0), (-1.0, 1.0)) == 5.0
