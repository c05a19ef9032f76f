"""The UMBmark formulas in this project's conventions (docs/calibration.md derives them):
x forward, y to the left, theta counter-clockwise positive; mm and radians.

The return position error of a run is where the robot truly came back to minus where its
odometry believes it came back to, ``eps = (x_measured - x_odometry, y_measured -
y_odometry)``, in the reference frame of the start (origin, heading +x). Two systematic errors
explain the return errors of the bidirectional square of side L:

- ``alpha`` (type A, the wheelbase): every 90-degree turn on the spot turns by 90 degrees +
  alpha in the direction of the turn (alpha > 0: the robot turns too far);
- ``beta`` (type B, unequal wheels): along every leg the robot believes straight its true
  heading turns by beta, counter-clockwise positive (beta > 0: the right wheel is the larger).

To first order the counter-clockwise square returns at 2 L (alpha + beta) (1, -1) and the
clockwise one at 2 L (alpha - beta) (1, 1). :func:`solve` fits the exact square of arcs and
turns (:func:`square_return`) to the two centres of gravity, starting from those formulas.
Then E_b = (pi/2) / (pi/2 + alpha) is the true wheelbase over the believed one, and
E_d = (R + b/2) / (R - b/2) with R = L / beta and b = E_b T the true over the believed ratio of
the right wheel's size to the left's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.profile import Geometry, RobotProfile
from robot.units import mm_to_cm, rad_to_deg
from trials.errors import CalibrationError

QUARTER = math.pi / 2
GAUSS_NEWTON_STEPS = 30
CONVERGED_RAD = 1e-9
"""The fit of the square stops when a step changes alpha and beta by less than this (on a
4 m side, 4 um; a step rounds at about 1e-12); it takes 3 to 6 steps."""


# ------------------------------------------------------------------ the return errors

def centre_of_gravity(eps_mm: np.ndarray) -> tuple[float, float]:
    """The mean (x_mm, y_mm) of return errors ``eps_mm`` (k, 2)."""
    if len(eps_mm) == 0:
        return (math.nan, math.nan)
    x, y = np.mean(np.asarray(eps_mm, dtype=np.float64), axis=0)
    return (float(x), float(y))


def spread_mm(eps_mm: np.ndarray) -> float:
    """The non-systematic spread of return errors ``eps_mm`` (k, 2): the root mean square
    distance of the points from their centre of gravity, ddof 1 (NaN for fewer than 2)."""
    eps = np.asarray(eps_mm, dtype=np.float64)
    if len(eps) < 2:
        return math.nan
    d2 = np.sum((eps - eps.mean(axis=0)) ** 2, axis=1)
    return float(math.sqrt(float(np.sum(d2)) / (len(eps) - 1)))


def e_max_syst(cg_cw: tuple[float, float], cg_ccw: tuple[float, float]) -> float:
    """Borenstein and Feng's measure of the systematic error: max(r_cg,cw, r_cg,ccw), mm."""
    return max(math.hypot(*cg_cw), math.hypot(*cg_ccw))


# ------------------------------------------------------------------ the square's model

def square_return(alpha_rad: float, beta_rad: float, side_mm: float, sign: int
                  ) -> tuple[float, float]:
    """Where the square of the model ends (x_mm, y_mm): four legs of length ``side_mm``, each
    an arc turning the heading by ``beta_rad``, each followed by a turn of ``sign`` (pi/2 +
    ``alpha_rad``); ``sign`` +1 counter-clockwise, -1 clockwise. The odometry believes the
    robot back on the origin, so this is the return position error."""
    half = 0.5 * beta_rad
    chord = side_mm if abs(half) < 1e-12 else side_mm * math.sin(half) / half
    x = y = heading = 0.0
    for _ in range(4):
        x += chord * math.cos(heading + half)
        y += chord * math.sin(heading + half)
        heading += beta_rad + sign * (QUARTER + alpha_rad)
    return (x, y)


def first_order(cg_cw: tuple[float, float], cg_ccw: tuple[float, float], side_mm: float
                ) -> tuple[float, float]:
    """(alpha, beta) in radians from the linearised square, each the mean of its x and its y
    estimate: alpha = (x_cw + x_ccw + y_cw - y_ccw) / 8L, beta = (x_ccw - x_cw - y_cw -
    y_ccw) / 8L."""
    (xw, yw), (xc, yc) = cg_cw, cg_ccw
    return ((xw + xc + yw - yc) / (8 * side_mm), (xc - xw - yw - yc) / (8 * side_mm))


def _model(params: np.ndarray, side_mm: float) -> np.ndarray:
    a, b = float(params[0]), float(params[1])
    return np.array([*square_return(a, b, side_mm, -1), *square_return(a, b, side_mm, 1)])


def solve(cg_cw: tuple[float, float], cg_ccw: tuple[float, float], side_mm: float
          ) -> tuple[float, float, float]:
    """(alpha_rad, beta_rad, residual_mm): the systematic errors whose exact square
    (:func:`square_return`) comes closest to both centres of gravity (least squares over
    the four coordinates, Gauss-Newton from :func:`first_order`); the residual is the RMS of
    the four differences (what the two errors cannot explain). Raises CalibrationError when
    the fit does not converge (return errors no square of the model makes)."""
    target = np.array([*cg_cw, *cg_ccw], dtype=np.float64)
    if not np.all(np.isfinite(target)):
        raise CalibrationError("a centre of gravity is not a finite number")
    params = np.array(first_order(cg_cw, cg_ccw, side_mm))
    step_rad = 1e-7
    delta = np.full(2, np.inf)
    for _ in range(GAUSS_NEWTON_STEPS):
        residual = _model(params, side_mm) - target
        jac = np.column_stack([
            (_model(params + d, side_mm) - _model(params - d, side_mm)) / (2 * step_rad)
            for d in (np.array([step_rad, 0.0]), np.array([0.0, step_rad]))])
        delta = np.linalg.lstsq(jac, -residual, rcond=None)[0]
        params = params + delta
        if not np.all(np.isfinite(params)) or np.max(np.abs(params)) > 1.0:
            break
        if np.max(np.abs(delta)) < CONVERGED_RAD:
            break
    if np.all(np.isfinite(params)) and np.max(np.abs(params)) <= 1.0 and np.max(
            np.abs(delta)) < CONVERGED_RAD:
        rms = float(np.sqrt(np.mean((_model(params, side_mm) - target) ** 2)))
        return (float(params[0]), float(params[1]), rms)
    raise CalibrationError(
        f"the return errors ({_pair(cg_cw)} clockwise, {_pair(cg_ccw)} counter-clockwise) "
        f"are no square of {mm_to_cm(side_mm):g} cm with turn and curvature errors under a radian")


def _pair(cg: tuple[float, float]) -> str:
    return f"({mm_to_cm(cg[0]):.1f}, {mm_to_cm(cg[1]):.1f}) cm"


# ------------------------------------------------------------------ E_d, E_b, corrections

@dataclass(frozen=True)
class Derivation:
    """What the test found: ``alpha_rad``, ``beta_rad`` (see the module), their first-order
    values, ``residual_mm`` (what they leave unexplained), ``radius_mm`` R = L / beta (signed:
    > 0 curving left; inf for beta = 0), ``e_d`` and ``e_b``, and the correction factors of
    the believed mm per pulse ``c_left``, ``c_right`` (their mean is 1) and of the wheelbase
    (``e_b``)."""

    side_mm: float
    alpha_rad: float
    beta_rad: float
    alpha_first_rad: float
    beta_first_rad: float
    residual_mm: float
    radius_mm: float
    e_d: float
    e_b: float
    c_left: float
    c_right: float


def derive(cg_cw: tuple[float, float], cg_ccw: tuple[float, float], side_mm: float,
           believed_wheelbase_mm: float) -> Derivation:
    """alpha, beta, R, E_d, E_b and the corrections from the centres of gravity (mm) of a
    square of ``side_mm`` on a robot that believes its wheelbase ``believed_wheelbase_mm``."""
    alpha, beta, residual = solve(cg_cw, cg_ccw, side_mm)
    alpha1, beta1 = first_order(cg_cw, cg_ccw, side_mm)
    if QUARTER + alpha <= 0:
        raise CalibrationError(f"alpha {rad_to_deg(alpha):.1f} deg: the turns would not turn")
    e_b = QUARTER / (QUARTER + alpha)
    b = e_b * believed_wheelbase_mm
    if abs(b * beta) >= 2 * side_mm:
        raise CalibrationError(
            f"beta {rad_to_deg(beta):.1f} deg per leg: a curve tighter than half the "
            "wheelbase (one wheel would turn backwards), no unequal wheel sizes do that")
    e_d = (2 * side_mm + b * beta) / (2 * side_mm - b * beta)
    radius = math.inf if beta == 0 else side_mm / beta
    return Derivation(side_mm, alpha, beta, alpha1, beta1, residual, radius, e_d, e_b,
                      2.0 / (e_d + 1.0), 2.0 / (1.0 / e_d + 1.0))


def corrected_geometry(geometry: Geometry, d: Derivation) -> Geometry:
    """The odometry constants corrected by ``d``: H_L c_left, H_R c_right, T E_b (the body's
    size and sonar unchanged)."""
    from dataclasses import replace

    return replace(geometry, mm_per_pulse_left=geometry.mm_per_pulse_left * d.c_left,
                   mm_per_pulse_right=geometry.mm_per_pulse_right * d.c_right,
                   wheelbase_mm=geometry.wheelbase_mm * d.e_b)


def true_factors(profile: RobotProfile) -> tuple[float, float]:
    """(E_d, E_b) of a simulated robot's own body against what it believes, from its profile:
    the fixed diameter mismatch (the run-to-run part averages out, wear shrinks both wheels
    alike) and the wheelbase error, on the true geometry (``[plant]``, if declared)."""
    g, t, e = profile.geometry, profile.true_geometry, profile.errors
    right = t.mm_per_pulse_right * (1.0 + 0.5 * e.diameter_mismatch)
    left = t.mm_per_pulse_left * (1.0 - 0.5 * e.diameter_mismatch)
    e_d = (right / left) / (g.mm_per_pulse_right / g.mm_per_pulse_left)
    return e_d, (t.wheelbase_mm + e.wheelbase_error_mm) / g.wheelbase_mm


def turns_factor(profile: RobotProfile) -> float:
    """The E_b that makes a simulated robot's turns on the spot right as far as its body's
    geometry goes: its wheelbase factor (:func:`true_factors`) over its wheels' common scale
    (``scale_error``: wheels that roll small turn the body short, as a wider wheelbase
    would). UMBmark cannot tell the two apart; slip and wear in the turns add to it."""
    return true_factors(profile)[1] / (1.0 + profile.errors.scale_error)
