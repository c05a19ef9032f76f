"""How far each run strays from the path the robot should drive: the reference path, the
deviation of a trajectory from it against the distance along it, and the runs' mean and
spread on one grid of distances.

The reference path of a maneuver is the *nominal path*: the true path of the same robot
(same profile, controller and geometry) with every error source off (whole pulses stay on),
put down exactly on the start pose. The program's reference lines are not a path the robot
is meant to follow point by point: it leaves a line at its exit point and cuts the corner
by design (paper 4.1), the same way in every run; measured against the nominal path, the
deviation is what the error sources add, run by run (docs/trials.md).

Pure numpy on (N, 2) arrays of points in cm, except :func:`nominal_path_cm`, which runs
the simulation once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from robot.units import mm_to_cm

if TYPE_CHECKING:
    from robot.profile import RobotProfile
    from trials.maneuvers import Maneuver

_CHUNK = 1 << 18
"""Point-segment pairs handled at once by :func:`project_onto_path` (bounds its memory)."""


def arc_length(path: np.ndarray) -> np.ndarray:
    """Distance along a polyline at each of its points: (N, 2) points -> (N,), from 0."""
    steps = np.hypot(*np.diff(path, axis=0).T)
    return np.concatenate(([0.0], np.cumsum(steps)))


def dedupe(path: np.ndarray) -> np.ndarray:
    """The polyline without repeated consecutive points (a robot at rest repeats its pose);
    (N, 2) -> (M, 2), M >= 1."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.diff(path, axis=0) != 0.0, axis=1)
    return path[keep]


def resample(path: np.ndarray, step: float) -> np.ndarray:
    """The polyline through ``path`` (N, 2) with points every ``step`` along it (the same
    unit), its two ends kept: (M, 2). Evens out the spacing of a trajectory sampled in time
    (dense where the robot is slow, nothing where it rests)."""
    path = dedupe(np.asarray(path, dtype=np.float64))
    s = arc_length(path)
    if len(path) < 2:
        return path
    grid = np.append(np.arange(0.0, s[-1], step), s[-1])
    if len(grid) > 2 and grid[-1] - grid[-2] < 0.5 * step:
        grid = np.delete(grid, -2)
    return np.column_stack((np.interp(grid, s, path[:, 0]), np.interp(grid, s, path[:, 1])))


def project_onto_path(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's foot on the polyline ``path`` (the nearest point of its nearest segment):
    (distance along the path to the foot, signed distance from it, positive to the left of
    the path's direction). ``points`` (M, 2) and ``path`` (N, 2), N >= 2, in the same unit;
    returns two (M,) arrays in that unit. Beyond the path's ends a point is measured from
    the end segment's line, so a run that overshoots gets an along-distance past the end."""
    path = dedupe(np.asarray(path, dtype=np.float64))
    if len(path) < 2:
        raise ValueError("the reference path needs two distinct points")
    origin = path[0]  # near the origin the squared distances below keep their digits
    path = path - origin
    pts = np.asarray(points, dtype=np.float64) - origin
    a = path[:-1]
    seg = path[1:] - a
    length = np.hypot(seg[:, 0], seg[:, 1])
    unit = seg / length[:, None]
    normal = np.column_stack((-unit[:, 1], unit[:, 0]))
    s0 = arc_length(path)[:-1]
    a_u = np.einsum("kj,kj->k", a, unit)
    a_n = np.einsum("kj,kj->k", a, normal)
    a2 = np.einsum("kj,kj->k", a, a)
    lo_t = np.zeros(len(a))
    hi_t = length.copy()
    lo_t[0] = -np.inf  # the first and last segments extend beyond the path's ends
    hi_t[-1] = np.inf
    along = np.empty(len(pts))
    side = np.empty(len(pts))
    rows = max(1, _CHUNK // len(a))
    for lo in range(0, len(pts), rows):
        p = pts[lo:lo + rows]
        t = p @ unit.T - a_u  # along each segment from its start, (m, k)
        rel2 = np.einsum("mj,mj->m", p, p)[:, None] - 2.0 * (p @ a.T) + a2
        tc = np.clip(t, lo_t, hi_t)
        dist2 = rel2 - 2.0 * tc * t + tc * tc  # |p - (a + tc u)|^2
        k = np.argmin(dist2, axis=1)
        m = np.arange(len(p))
        along[lo:lo + rows] = s0[k] + tc[m, k]
        cross = np.einsum("mj,mj->m", p, normal[k]) - a_n[k]
        side[lo:lo + rows] = np.sign(cross) * np.sqrt(np.maximum(dist2[m, k], 0.0))
    return along, side


def deviation_on_grid(runs: list[tuple[np.ndarray, np.ndarray]], grid: np.ndarray
                      ) -> np.ndarray:
    """Each run's deviation at the distances of ``grid``: ``runs`` a list of (along, side)
    pairs from :func:`project_onto_path`; returns (R, G), NaN where a run did not reach that
    distance (or started past it). A run's along-distances are made non-decreasing first (a
    robot settling at rest can step back by a fraction of a millimetre)."""
    out = np.full((len(runs), len(grid)), np.nan)
    for i, (along, side) in enumerate(runs):
        s = np.maximum.accumulate(along)
        out[i] = np.interp(grid, s, side, left=np.nan, right=np.nan)
    return out


def mean_and_std(values: np.ndarray, min_runs: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Per column of (R, G) ``values``: the mean and the sample standard deviation (ddof 1)
    over the runs that are not NaN there; NaN where fewer than ``min_runs`` are."""
    count = np.sum(~np.isnan(values), axis=0)
    ok = count >= min_runs
    mean = np.full(values.shape[1], np.nan)
    std = np.full(values.shape[1], np.nan)
    if np.any(ok):
        v = values[:, ok]
        mean[ok] = np.nanmean(v, axis=0)
        std[ok] = np.nanstd(v, axis=0, ddof=1)
    return mean, std


def to_target_frame(points: np.ndarray, target_cm: tuple[float, float, float]) -> np.ndarray:
    """(N, 2) points (cm, reference frame) in the target's frame: x along the target heading,
    y to its left, cm. ``target_cm``: (x_cm, y_cm, theta_rad)."""
    tx, ty, theta = target_cm
    c, s = np.cos(theta), np.sin(theta)
    d = np.asarray(points, dtype=np.float64) - (tx, ty)
    return np.column_stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]))


def nominal_path_cm(profile: RobotProfile, maneuver: Maneuver) -> np.ndarray:
    """The true path (cm, (N, 2), one point per 10 ms tick) of ``profile``'s robot with every
    error source off (whole pulses on, no placement error, no reading error) on ``maneuver``:
    the reference the runs' deviations are measured from."""
    import dataclasses

    from robot.profile import Measurement
    from trials.simrun import run_sim

    ideal = dataclasses.replace(profile.error_free(), measurement=Measurement(0.0, 0.0))
    run = run_sim(ideal, maneuver, 0, 0, record=True)
    assert run.trace is not None
    return mm_to_cm(np.column_stack((run.trace["true_x_mm"], run.trace["true_y_mm"])))


NOMINAL_STEP_CM = 0.5
"""Spacing of the reference polyline's points (cm): :func:`reference_path_cm`."""


def reference_path_cm(profile: RobotProfile, maneuver: Maneuver) -> np.ndarray:
    """The nominal path (:func:`nominal_path_cm`) with a point every 0.5 cm: the reference
    polyline the deviations are measured from ((M, 2), cm)."""
    return resample(nominal_path_cm(profile, maneuver), NOMINAL_STEP_CM)
