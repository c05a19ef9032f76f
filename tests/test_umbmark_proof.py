"""The proof of the calibration (issue 17, item 4): on simulated robots with only a known
diameter mismatch and wheelbase error it recovers E_d and E_b; on the paper profile it removes
at least nine tenths of the systematic error."""

from __future__ import annotations

import dataclasses

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robot.profile import load_profile
from trials.umbmark.calibration import calibrate_simulated, derive_from
from trials.umbmark.model import true_factors
from trials.umbmark.runs import run_simulated_tests

IDEAL = load_profile("ideal")

_sign = st.sampled_from([-1.0, 1.0])
_mismatch = st.tuples(_sign, st.floats(3e-4, 8e-3)).map(lambda t: t[0] * t[1])
_wheelbase_mm = st.tuples(_sign, st.floats(0.5, 6.0)).map(lambda t: t[0] * t[1])


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(errors=st.lists(st.tuples(_mismatch, _wheelbase_mm), min_size=5, max_size=6),
       side_cm=st.sampled_from([200.0, 400.0]))
def test_known_wheel_sizes_and_wheelbase_are_recovered_within_5_percent(errors, side_cm):
    """Whole pulses on, no random error: the found E_d - 1 and E_b - 1 lie within 5% of the
    true ones (measured: within 0.6% over mismatches of 3e-4..8e-3 and wheelbase errors of
    0.5..6 mm, both signs, on a 4 m square)."""
    robots = [IDEAL.with_errors(dataclasses.replace(IDEAL.errors, diameter_mismatch=m,
                                                    wheelbase_error_mm=w))
              for m, w in errors]
    tests = run_simulated_tests([(p, 0) for p in robots], side_cm, 2, 0, engine="batch")
    for robot, test in zip(robots, tests, strict=True):
        d = derive_from(test, robot)
        e_d, e_b = true_factors(robot)
        assert abs(d.e_d - e_d) <= 0.05 * abs(e_d - 1.0), (robot.errors, d)
        assert abs(d.e_b - e_b) <= 0.05 * abs(e_b - 1.0), (robot.errors, d)


def test_the_paper_robot_loses_at_least_nine_tenths_of_its_systematic_error():
    """The paper profile, a 4 m square, 60 runs each way (its wheels' run-to-run variation,
    of their ratio and of their common scale, needs them: with 5 or even 30 the centres of
    gravity carry centimetres of noise; docs/calibration.md). E_max,syst falls by at least
    10x, both the after test's own and that of the systematic errors alone (the same robots
    with their random parts off and their random slips' means kept). Measured on seed 0 with
    the refitted paper profile (issue 15): systematic 41.77 -> 1.44 cm, 29.1x; the after
    test's own 13.1x (docs/calibration.md, "What it achieves")."""
    cal = calibrate_simulated(load_profile("paper"), 400.0, 60, 0, table2_runs=0,
                              engine="batch")
    assert cal.systematic is not None and cal.after is not None
    twin_before, twin_after = (t.e_max_syst for t in cal.systematic)
    factor = twin_before / twin_after
    measured = cal.before.e_max_syst / cal.after.e_max_syst
    print(f"paper profile, n = 60: systematic E_max,syst {twin_before / 10:.2f} -> "
          f"{twin_after / 10:.2f} cm ({factor:.1f}x); measured {cal.before.e_max_syst / 10:.2f}"
          f" -> {cal.after.e_max_syst / 10:.2f} cm ({measured:.1f}x)")
    assert factor >= 10.0, f"the systematic error fell only {factor:.1f}x"
    assert measured >= 10.0, f"the after test's E_max,syst fell only {measured:.1f}x"
