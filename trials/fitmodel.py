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
    count, maneuvers, n, axes = errors.shape
    work = np.empty((2, n, maneuvers * axes, count))
    np.copyto(work[1], errors.transpose(2, 1, 3, 0).reshape(n, -1, count))
    return _objectives_of(work)


_LOG_MARGIN = math.log(OUT_MARGIN)


class LinearModel:
    """The objective of the linear model of every run's errors, for many search points z
    at once (:func:`fit`): errors = base + correction + sum_p value_p(z) * gradient_p.
    Each point's value is what the model gives it alone: one BLAS matrix-vector product per
    point, the one ``np.tensordot`` makes (with the gradients' columns in run-first order,
    which gives every product the same bits), made by one stacked ``np.matmul`` (a gemv per
    point, not a gemm, which would give other bits); so a many-start search is the one-start
    search repeated. The products go into a buffer kept from call to call, the fixed errors
    are added there, and one transposing copy lays them out (runs, 12 cells, k points), over
    which the sums over the runs are taken in run order as ``np.mean`` and ``np.std`` take
    them (:func:`_objectives_of`)."""

    def __init__(self, base: np.ndarray, grads: np.ndarray, correction: np.ndarray,
                 bounds: dict[str, tuple[float, float]], params: Sequence[str]) -> None:
        self.base, self.grads, self.bounds, self.params = (base + correction, grads, bounds,
                                                           params)
        self._fixed = np.ascontiguousarray(self.base.transpose(1, 0, 2)).reshape(1, -1)
        self._grads = np.ascontiguousarray(grads.transpose(0, 2, 1, 3)).reshape(len(params),
                                                                               -1)
        self._cells = base.shape[0] * base.shape[2]
        self._steps = np.array([STEP[p] for p in params])
        self._unsigned = np.array([p not in SIGNED for p in params])
        self._low = np.array([bounds[p][0] for p in params])
        self._high = np.array([bounds[p][1] for p in params])
        self._work = np.empty(0)  # made at the first call
        self._views: dict[int, tuple[np.ndarray, ...]] = {}

    def __getstate__(self) -> dict[str, object]:
        """Pickled (for a pool's worker) without the buffers."""
        return {**self.__dict__, "_work": np.empty(0), "_views": {}}

    def values(self, z: np.ndarray) -> np.ndarray:
        """:func:`_values` of each row of ``z`` (k, P)."""
        v = self._steps * z
        np.absolute(v, out=v, where=self._unsigned)
        np.maximum(v, self._low, out=v)
        return np.minimum(v, self._high, out=v)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """Objective of each row of ``z`` (k, P); (k,)."""
        if len(z) > CHUNK_POINTS:
            return np.concatenate([self(z[i:i + CHUNK_POINTS])
                                   for i in range(0, len(z), CHUNK_POINTS)])
        v = self.values(z)
        views = self._views.get(len(v)) or self._views_of(len(v))
        terms, products, work, errors, transposed = views
        np.matmul(v[:, None, :], self._grads, out=products)
        np.add(terms, self._fixed, out=terms)
        np.copyto(errors, transposed)
        return _objectives_of(work)

    def _views_of(self, k: int) -> tuple[np.ndarray, ...]:
        """The views of the buffer a call of ``k`` points works in (made once for each k):
        the products (k, m) and as matmul's ``out`` (k, 1, m), the work (2, n, 12, k), its
        errors ``work[1]``, the products seen in the errors' layout."""
        m = self._fixed.shape[1]
        if not self._work.size:
            self._work = np.empty(2 * CHUNK_POINTS * m)
        n = m // self._cells
        terms = self._work[:k * m].reshape(k, m)  # then the spare half of ``work``
        work = self._work[:2 * k * m].reshape(2, n, self._cells, k)
        views = (terms, terms[:, None, :], work, work[1], terms.T.reshape(n, self._cells, k))
        self._views[k] = views
        return views


CHUNK_POINTS = 64
"""A call of more points is made in parts of this many (the buffers stay in the cache)."""


def _objectives_of(work: np.ndarray) -> np.ndarray:
    """:func:`cell_objectives` of errors laid out (n runs, 12 cells, B sets) in ``work[1]``
    of ``work`` (2, n, 12, B), worked in ``work`` (both halves overwritten): (B,). numpy's
    mean and sample std written out, each a sum over the runs in run order (numpy sums
    along an outer axis so, as ``np.mean(axis=1)`` of one set's (4, n, 3) does), then a
    division; the 24 cells of each set summed as ``log_score`` sums them (numpy's pairwise
    sum of 24 contiguous values). So each value is what one set alone gives, bit for bit."""
    _, n, cells, count = work.shape
    spare, errors = work
    np.absolute(errors, out=spare)
    ours = np.add.reduce(work, axis=1)  # (sums of |e| and of e, 12, B), in run order
    np.divide(ours, n, out=ours)  # mean |e| and mean e
    deviations = np.subtract(errors, ours[1], out=errors)  # in place: faster
    np.multiply(deviations, deviations, out=deviations)
    np.divide(np.add.reduce(deviations, axis=0), n - 1, out=ours[1])
    np.sqrt(ours[1], out=ours[1])  # (mean |e| and std, 12, B)
    np.maximum(ours, 1e-12, out=ours)
    np.divide(ours, _PAPER_CELLS, out=ours)
    both = np.empty((count, 2, 2 * cells))  # (B, log ratios and their excess, 24 cells)
    logs, excess = both[:, 0], both[:, 1]
    np.log(ours.reshape(2 * cells, count).T, out=logs)
    np.absolute(logs, out=excess)
    np.subtract(excess, _LOG_MARGIN, out=excess)
    np.maximum(excess, 0.0, out=excess)
    np.minimum(excess, OUT_CAP, out=excess)  # the clip of log_score
    np.multiply(both, both, out=both)
    sums = np.add.reduce(both, axis=2)  # each over its 24 cells as log_score sums them
    return sums[:, 0] + OUT_WEIGHT * sums[:, 1]


_PAPER_CELLS = _PAPER.reshape(2, -1, 1)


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
