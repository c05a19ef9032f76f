"""What each fitted parameter is on the paper's robot, and the range a robot like it could
have: the bounds of the fit (``trials.calibrate``). docs/trials.md ("Every error source
physically argued") gives the same arguments in prose.

The robot (paper 2.2): two stepper-driven wheels (Oriental PH264-01A, 200 steps a turn), one
pulse moving a wheel 1 mm (a 63.7 mm wheel), aluminium wheels with a groove about 1.5 mm deep
holding a 3 mm rubber ring, ball-bearing auxiliary wheels, a body of about 24 x 22 cm and
(we take) 1.5 kg, half of it on the two drive wheels. It is put down by hand and its end pose
measured by hand.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """A parameter's plausible range, ``low`` to ``high`` (signed parameters: a negative
    low), and why."""

    low: float
    high: float
    why: str


RANGES: dict[str, Range] = {
    "slip_per_accel_s2": Range(0.0, 1e-5, (
        "creep of the rubber ring under traction: at the 1500 mm/s^2 ramp limit the 1.5 kg "
        "robot pulls 2.3 N, 1.1 N per wheel on about 3.7 N of load (a used friction of "
        "0.3); a small rubber tyre's longitudinal creep stiffness is 20 to 50 times its load "
        "per unit slip, so the creep is 0.6 to 1.5 %: at most 1e-5 per mm/s^2")),
    "slip_accel_sigma_s2": Range(0.0, 5e-6, (
        "the scatter of that creep from period to period (dust, the floor's texture): at "
        "most half of the creep itself")),
    "slip_sigma": Range(0.0, 2e-3, (
        "random slip while rolling at steady speed (no traction to speak of): a rubber ring "
        "on a lab floor loses at most 0.2 % of a period's travel to bumps and dust")),
    "wear_per_m": Range(0.0, 4e-7, (
        "Archard wear of the ring: worn volume k F s with k at most 1e-3 mm^3/(N m) "
        "(rubber on an abrasive floor; 1e-5 to 1e-4 on a smooth one), F 3.7 N, spread "
        "over the ring's 200 mm x 2 mm running surface: at most 1.3e-5 mm of radius per "
        "metre, 4e-7 of the 31.8 mm radius. A trial of 30 runs of the four maneuvers rolls "
        "about 240 m: wear changes the wheels by at most 0.01 % within a trial; it matters "
        "over many sessions (the paper's \"as the experiments are repeated\")")),
    "scale_error": Range(-0.006, 0.006, (
        "both wheels' true mm per pulse over the nominal 1 mm: the 3 mm ring's cross-section "
        "tolerance (about +-0.08 mm) moves the rolling diameter by +-0.16 mm of 63.7 "
        "(+-0.25 %), and the ring flattened under the load rolls on a radius 0 to 0.1 mm "
        "(0 to 0.3 %) smaller than its free one")),
    "scale_sigma": Range(0.0, 2e-3, (
        "the run-to-run part of it: each time the robot is put down the rings roll on a "
        "slightly different radius (how the warm rubber flattens, dust on the ring, the "
        "floor patch), up to 0.06 mm of 31.8 (0.2 %)")),
    "diameter_mismatch": Range(-0.003, 0.003, (
        "the right wheel's mm per pulse over the left's: two rings of one batch differ in "
        "cross-section by up to 0.1 mm, the grooves by a few hundredths: up to 0.3 %")),
    "diameter_mismatch_sigma": Range(0.0, 5e-4, (
        "the run-to-run part of it: how each ring sits in its groove and is pressed under "
        "the load, up to 0.016 mm of radius (0.05 %)")),
    "wheelbase_error_mm": Range(-2.0, 2.0, (
        "the true distance between the wheels' contact points minus the nominal 200 mm: each "
        "contact lies somewhere across its 3 mm ring, and T was measured by hand")),
    "position_sigma_mm": Range(0.1, 0.5, (
        "reading the end marks from the start marks with a steel rule: 0.5 mm graduations "
        "read with a magnifier give about 0.1 mm, by eye 0.3 to 0.5 mm")),
    "heading_sigma_deg": Range(0.03, 0.3, (
        "the heading from two marks under the axle ends, 200 mm apart, each read to 0.1 to "
        "0.5 mm: sqrt(2) x 0.1 to 0.5 / 200 rad, 0.04 to 0.2 degree; a protractor, 0.3")),
    "off_line_heading_sigma_deg": Range(0.03, 0.6, (
        "the heading of an end off the line through the start marks (every maneuver but the "
        "straight): the start direction is carried over to the end by hand, a line squared "
        "off the start marks or two offsets measured from them with a tape (40 cm to 4 m), "
        "each of the two construction points 200 mm apart placed to 0.5 to 1.5 mm: "
        "sqrt(2) x 0.5 to 1.5 / 200 rad, 0.2 to 0.6 degree on top of the reading itself; "
        "at best (a good square) as the straight's reading")),
    "off_line_position_per_m_mm": Range(0.0, 1.5, (
        "an end off the start line is located from the start marks with a steel tape (along "
        "the carried-over line, then the offset across it): a class II tape reads within "
        "+-(0.3 + 0.2 L) mm over L metres, and a tape laid by hand on the floor bows and "
        "runs off the straight by a few tenths of a mm per metre: 0 to 1.5 mm more per metre "
        "of reach (the straight distance from the start to the target)")),
    "off_line_heading_per_m_deg": Range(0.0, 0.3, (
        "the carried-over start direction is read near the end against points of a line laid "
        "out over the reach: their sideways errors (the tape's, up to 1.5 mm a metre) differ "
        "over the 200 mm between the end marks by a part of that: 0 to 0.3 degree more per "
        "metre of reach")),
    "placement_sigma_mm": Range(0.5, 2.0, (
        "putting the robot down by hand on floor marks: 0.5 to 2 mm (not fitted: the end pose "
        "is measured from marks at where it was truly put down, so it does not enter the "
        "measured errors)")),
    "placement_sigma_deg": Range(0.1, 0.5, (
        "its heading by hand against a line: 0.1 to 0.5 degree (not fitted, as above)")),
}
"""Every error parameter's plausible range and its reason."""

BOUNDS: dict[str, tuple[float, float]] = {k: (r.low, r.high) for k, r in RANGES.items()}
"""(low, high) of each parameter, the fit's bounds."""


def outside(values: dict[str, float]) -> list[str]:
    """The parameters of ``values`` outside their plausible range (one line each)."""
    return [f"{k} = {v:g} is outside {RANGES[k].low:g} .. {RANGES[k].high:g}"
            for k, v in values.items() if k in RANGES
            and not RANGES[k].low <= v <= RANGES[k].high]
