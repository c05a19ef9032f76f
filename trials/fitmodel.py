"""The fit's parameters, its objective and the linear model it searches (``trials.calibrate``
runs the fit): the objective of per-run errors against Table 2 (:func:`cell_objective`, and
:func:`cell_objectives` of many sets at once, bit for bit the same), the model of every run's
errors as a sum of per-parameter sensitivities (:class:`LinearModel`), and the multi-start
Nelder-Mead searches over it (:func:`search_many`, all starts at once; :func:`search_one`,
one start at a time as the scalar engine searches)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from trials.maneuvers import MANEUVER_NAMES
from trials.neldermead import nelder_mead, nelder_mead_many
from trials.paper import PAPER_TABLE2
from trials.stats import ERRORS

MEASUREMENT_PARAMS = ("position_sigma_mm", "heading_sigma_deg", "off_line_heading_sigma_deg",
                      "off_line_position_per_m_mm", "off_line_heading_per_m_deg")
"""The parameters of :data:`PARAMS` that live in ``[measurement]`` (the others in ``[errors]``):
the reading on the start line, and off it (``trials.measure.reading_sigmas``)."""
PARAMS: tuple[str, ...] = ("slip_per_accel_s2", "slip_accel_sigma_s2", "slip_sigma",
                           "wear_per_m", "scale_error", "scale_sigma", "diameter_mismatch",
                           "diameter_mismatch_sigma", "wheelbase_error_mm", *MEASUREMENT_PARAMS)
SIGNED = ("scale_error", "diameter_mismatch", "wheelbase_error_mm")

STEP: dict[str, float] = {
    "slip_per_accel_s2": 2e-6, "slip_accel_sigma_s2": 2e-6, "slip_sigma": 1e-3,
    "wear_per_m": 2e-7, "scale_error": 1e-3, "scale_sigma": 5e-4,
    "diameter_mismatch": 1e-3, "diameter_mismatch_sigma": 1e-4, "wheelbase_error_mm": 1.0,
    "position_sigma_mm": 0.2, "heading_sigma_deg": 0.1, "off_line_heading_sigma_deg": 0.1,
    "off_line_position_per_m_mm": 0.5, "off_line_heading_per_m_deg": 0.05,
}
"""The value of each parameter at which its sensitivity is measured."""


_PAPER = np.array([[[PAPER_TABLE2[m][e][k] for e in ERRORS] for m in MANEUVER_NAMES]
                   for k in (0, 1)])  # (mean/std, maneuver, error)


OUT_WEIGHT = 100.0
"""Weight of the squared excess of |log(ours / paper)| over log(:data:`OUT_MARGIN`) per cell:
a cell near or beyond the factor 2 of the requirement costs far more than the same log
error shared out among cells that are well within it."""
OUT_MARGIN = 1.8
"""Cells count as safe within this factor (inside the required 2, so that the last digits
cannot flip a cell out)."""
OUT_CAP = 0.3
"""The excess stops counting beyond this (a cell 2.4x off): a cell the error model cannot
reach does not drag the others out with it."""


def log_score(logs: np.ndarray) -> float:
    """sum of log(ours/paper)^2 plus OUT_WEIGHT times the squared excess over the margin."""
    excess = np.clip(np.abs(logs) - math.log(OUT_MARGIN), 0.0, OUT_CAP)
    return float((logs ** 2).sum() + OUT_WEIGHT * (excess ** 2).sum())


def cell_objective(errors: np.ndarray) -> float:
    """The fit's objective for per-run errors of shape (4, n, 3): sum of log(ours/paper)^2
    over the 24 cells plus the penalty of cells near the factor 2 (module docstring; the
    paper's order of the maneuvers is not in it)."""
    mae = np.abs(errors).mean(axis=1)
    std = errors.std(axis=1, ddof=1)
    ours = np.stack((mae, std))
    return log_score(np.log(np.maximum(ours, 1e-12) / _PAPER))


def cell_objectives(errors: np.ndarray) -> np.ndarray:
    """:func:`cell_objective` of each of B sets of per-run errors, shape (B, 4, n, 3), bit
    for bit what each set alone gives."""
    return _objectives_by_run(np.ascontiguousarray(errors.transpose(2, 0, 1, 3)))


_LOG_MARGIN = math.log(OUT_MARGIN)


def _objectives_by_run(errors: np.ndarray) -> np.ndarray:
    """:func:`cell_objectives` of errors laid out run first, (n, B, 4, 3): numpy's mean and
    sample std written out (sums over the runs in run order, then a division, as numpy sums
    along an outer axis), so that each value is what one set alone gives, bit for bit."""
    n, count = errors.shape[0], errors.shape[1]
    ours = np.empty((count, 2, *errors.shape[2:]))  # (B, mean |e| and std, 4, 3)
    np.divide(np.add.reduce(np.abs(errors), axis=0), n, out=ours[:, 0])
    dev = errors - np.add.reduce(errors, axis=0) / n
    np.multiply(dev, dev, out=dev)
    np.sqrt(np.add.reduce(dev, axis=0) / (n - 1), out=ours[:, 1])
    logs = np.log(np.maximum(ours, 1e-12) / _PAPER).reshape(count, -1)
    excess = np.minimum(np.maximum(np.abs(logs) - _LOG_MARGIN, 0.0), OUT_CAP)  # clip
    np.multiply(logs, logs, out=logs)
    np.multiply(excess, excess, out=excess)
    return logs.sum(axis=1) + OUT_WEIGHT * excess.sum(axis=1)


class LinearModel:
    """The objective of the linear model of every run's errors, for many search points z
    at once (:func:`fit`): errors = base + correction + sum_p value_p(z) * gradient_p.
    Each point's value is what the model gives it alone (one BLAS product per point, the
    one ``np.tensordot`` makes; with the gradients' columns in run-first order, which gives
    every product the same bits), so a many-start search is the one-start search repeated."""

    def __init__(self, base: np.ndarray, grads: np.ndarray, correction: np.ndarray,
                 bounds: dict[str, tuple[float, float]], params: Sequence[str]) -> None:
        self.base, self.grads, self.bounds, self.params = (base + correction, grads, bounds,
                                                           params)
        self._fixed = np.ascontiguousarray(self.base.transpose(1, 0, 2))[:, None]
        n = base.shape[1]
        self._grads = np.ascontiguousarray(grads.transpose(0, 2, 1, 3)).reshape(len(params),
                                                                               -1)
        self._shape = (n, base.shape[0], base.shape[2])
        self._steps = np.array([STEP[p] for p in params])
        self._signed = np.array([p in SIGNED for p in params])
        self._low = np.array([bounds[p][0] for p in params])
        self._high = np.array([bounds[p][1] for p in params])

    def values(self, z: np.ndarray) -> np.ndarray:
        """:func:`_values` of each row of ``z`` (k, P)."""
        v = self._steps * z
        v = np.where(self._signed, v, np.abs(v))
        return np.minimum(np.maximum(v, self._low), self._high)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """Objective of each row of ``z`` (k, P); (k,)."""
        v = self.values(z)
        terms = np.empty((len(v), 1, self._grads.shape[1]))
        dot, grads = np.dot, self._grads
        for i in range(len(v)):
            dot(v[i:i + 1], grads, terms[i])
        by_run = terms.reshape(len(v), *self._shape).transpose(1, 0, 2, 3)
        return _objectives_by_run(np.add(self._fixed, by_run, order="C"))


def search_many(model: LinearModel, candidates: list[np.ndarray],
                 pool: ProcessPoolExecutor | None = None) -> tuple[np.ndarray, float]:
    """Nelder-Mead from every candidate at once (their halves on the pool's workers), then
    from the best one again with a smaller step (``trials.neldermead``: each start's search
    exactly as :func:`search_one` makes it)."""
    starts = np.array(candidates)
    halves = [part for part in np.array_split(starts, 2) if len(part)]
    if pool is not None and len(halves) > 1:
        other = pool.submit(nelder_mead_many, model, halves[1], 0.5, 300)
        mine = nelder_mead_many(model, halves[0], 0.5, 300)  # while a worker does the rest
        theirs = other.result()
        found = np.concatenate([mine[0], theirs[0]])
        values = np.concatenate([mine[1], theirs[1]])
    else:
        found, values = nelder_mead_many(model, starts, 0.5, 300)
    z = found[int(np.argmin(values))]  # the first best, as min() picks it
    polished, value = nelder_mead_many(model, z[None], 0.1, 400)
    return polished[0], float(value[0])


def search_one(model: LinearModel, candidates: list[np.ndarray],
                pool: ProcessPoolExecutor | None = None) -> tuple[np.ndarray, float]:
    """:func:`search_many` one start at a time, with the one-point objective (the scalar
    engine's way, as the fit was first written)."""
    base, grads, bounds, params = model.base, model.grads, model.bounds, model.params

    def one(z: np.ndarray) -> float:
        return cell_objective(base + np.tensordot(_values(z, bounds, params), grads, axes=1))

    found = [nelder_mead(one, z, 0.5, 300, lambda _s: None) for z in candidates]
    z, _ = min(found, key=lambda t: t[1])
    return nelder_mead(one, z, 0.1, 400, lambda _s: None)


def _values(z: np.ndarray, bounds: dict[str, tuple[float, float]],
            params: Sequence[str] = PARAMS) -> np.ndarray:
    """Parameter values from the search vector (in units of STEP; magnitudes made >= 0; each
    value held within its bounds, :data:`trials.plausible.BOUNDS`)."""
    v = np.array([STEP[p] for p in params]) * z
    return np.array([min(max(x if p in SIGNED else abs(x), bounds[p][0]), bounds[p][1])
                     for p, x in zip(params, v, strict=True)])
