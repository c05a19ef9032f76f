"""Fit the paper profile's error sources to Table 2 (``workbench profile fit``).

Parameters (:data:`PARAMS`): the robot's error sources of ``[errors]`` that act on the
measured errors (slip per acceleration, its random part, random slip per period, wear per
metre, the rolling-radius scale error, the diameter mismatch and its run-to-run part, the
wheelbase error) and the two reading errors of ``[measurement]`` (not robot errors); pulse
quantization stays on, and placement is not fitted: under the measurement protocol (the end
pose measured from marks at where the robot was truly put down, ``trials.measure``) it does
not enter the measured errors. Every parameter is bounded to the range a robot like the
paper's could have (:data:`BOUNDS`, argued in ``trials.plausible``).

Objective, over the runs of the data seeds (:data:`DATA_SEEDS`, ``runs`` of each maneuver on
each, pooled; the held-out seeds :data:`HELD_OUT_SEEDS` are never run by the fit): the sum
over the 24 cells of Table 2 of log(ours / paper)^2, ours being the mean absolute error beside
the paper's mean and the sample standard deviation beside its sigma (trials/paper.py), plus
OUT_WEIGHT times the squared excess of each cell's |log ratio| over log 1.8 (capped,
:data:`OUT_CAP`). The paper's order of the maneuvers is not in it: the order is evidence.
Method: see :func:`fit` (per-run sensitivities on common random numbers, a linear model of
every run's errors, multi-start Nelder-Mead on the model, then simulate-and-correct rounds).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from robot.profile import ErrorModel, Measurement, RobotProfile
from trials.batch import Job, make_pool, run_jobs
from trials.maneuvers import MANEUVER_NAMES
from trials.neldermead import nelder_mead_many
from trials.paper import PAPER_ORDER, PAPER_TABLE2, cells
from trials.plausible import BOUNDS
from trials.stats import ERRORS, runs_frame, summarize
from trials.wearplan import trial_driven

PARAMS: tuple[str, ...] = ("slip_per_accel_s2", "slip_accel_sigma_s2", "slip_sigma",
                           "wear_per_m", "scale_error", "scale_sigma", "diameter_mismatch",
                           "diameter_mismatch_sigma", "wheelbase_error_mm",
                           "position_sigma_mm", "heading_sigma_deg")
MEASUREMENT_PARAMS = ("position_sigma_mm", "heading_sigma_deg")
"""The parameters of :data:`PARAMS` that live in ``[measurement]`` (the others in ``[errors]``)."""
SIGNED = ("scale_error", "diameter_mismatch", "wheelbase_error_mm")

DATA_SEEDS: tuple[int, ...] = (100, 101, 102, 103)
"""The trial seeds whose simulated runs the fit compares with Table 2."""
HELD_OUT_SEEDS: tuple[int, ...] = tuple(range(12))
"""The trial seeds the fit never runs, on which the fitted profile is judged (seed 0 is the
reference trial's)."""


def order_penalty(summary: dict[str, Any], margin: float = 1.0) -> int:
    """Pairs of maneuvers out of the paper's order (the later not above ``margin`` times the
    earlier), summed over the six columns."""
    bad = 0
    for err in ERRORS:
        for key in ("mae", "std"):
            vals = [summary[n][err][key] for n in PAPER_ORDER]
            bad += sum(1 for i in range(4) for j in range(i + 1, 4)
                       if vals[i] * margin >= vals[j])
    return bad


def trial_jobs(profile: RobotProfile, n: int, seed: int, label: str = "") -> list[Job]:
    """The jobs of ``workbench trial all --n n --seed seed``: the four maneuvers in turn on
    one robot (its wheels wear on from one maneuver to the next, ``trials.wearplan``)."""
    driven = trial_driven(profile, MANEUVER_NAMES, n)
    return [Job(f"{label}{name}", profile, name, n, seed, driven_m=driven[name][0],
                run_m=driven[name][1]) for name in MANEUVER_NAMES]


def evaluate(profile: RobotProfile, n: int = 30, seed: int = 0,
             pool: ProcessPoolExecutor | None = None, engine: str = "auto"
             ) -> tuple[float, dict[str, Any]]:
    """(objective, summary) of the four maneuvers on ``profile``: the trial of ``seed``."""
    results = run_jobs(trial_jobs(profile, n, seed), pool=pool, engine=engine)
    frame = runs_frame([r for name in MANEUVER_NAMES for r in results[name]])
    summary = summarize(frame, MANEUVER_NAMES)
    logs = np.array([math.log(max(c["ours"], 1e-12) / c["paper"]) for c in cells(summary)])
    return _log_score(logs), summary


def score(summary: dict[str, Any]) -> dict[str, int]:
    """What a trial reaches: cells within x2 (``x2``) and x1.25 (``x1.25``) of 24, and the
    columns (of 6) in which the four maneuvers are in the paper's order (``order``)."""
    from trials.paper import order_agrees, within

    rows = cells(summary)
    ratios = np.array([c["ratio"] for c in rows])
    return {"x2": int(within(ratios, 2.0).sum()), "x1.25": int(within(ratios, 1.25).sum()),
            "order": sum(order_agrees(summary).values())}


def nelder_mead(f: Callable[[np.ndarray], float], x0: np.ndarray, step: float, iters: int,
                log: Callable[[str], None]) -> tuple[np.ndarray, float]:
    """A plain Nelder-Mead minimiser (no scipy in the project): returns (best x, f(best))."""
    dim = len(x0)
    simplex = [x0] + [x0 + step * np.eye(dim)[i] for i in range(dim)]
    values = [f(x) for x in simplex]
    for it in range(iters):
        order = np.argsort(values)
        simplex = [simplex[i] for i in order]
        values = [values[i] for i in order]
        if it % 10 == 0:
            log(f"  iter {it}: best {values[0]:.4f}")
        centroid = np.mean(simplex[:-1], axis=0)
        worst = simplex[-1]
        xr = centroid + (centroid - worst)
        fr = f(xr)
        if fr < values[0]:
            xe = centroid + 2.0 * (centroid - worst)
            fe = f(xe)
            simplex[-1], values[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = xr, fr
        else:
            xc = centroid + 0.5 * (worst - centroid)
            fc = f(xc)
            if fc < values[-1]:
                simplex[-1], values[-1] = xc, fc
            else:
                best = simplex[0]
                simplex = [best] + [best + 0.5 * (x - best) for x in simplex[1:]]
                values = [values[0]] + [f(x) for x in simplex[1:]]
    i = int(np.argmin(values))
    return simplex[i], values[i]


STEP: dict[str, float] = {
    "slip_per_accel_s2": 2e-6, "slip_accel_sigma_s2": 2e-6, "slip_sigma": 1e-3,
    "wear_per_m": 2e-7, "scale_error": 1e-3, "scale_sigma": 5e-4,
    "diameter_mismatch": 1e-3,
    "diameter_mismatch_sigma": 1e-4, "wheelbase_error_mm": 1.0, "position_sigma_mm": 0.2,
    "heading_sigma_deg": 0.1,
}
"""The value of each parameter at which its sensitivity is measured."""

SHARED_DRAWS = ("slip_accel_sigma_s2", "slip_sigma")
"""The two random slips draw from one stream, in turn, in every period (robot.plant): with
both on, each one's draws are not those it gets alone. So each one's sensitivity is measured
with the other at :data:`TINY` (on, drawing, but with no effect), and a profile with both on
is, run by run, close to the sum of the two."""
TINY = 1e-12


def with_values(profile: RobotProfile, values: dict[str, float]) -> RobotProfile:
    """``profile`` with the parameters of :data:`PARAMS` in ``values`` set (each in its table,
    ``[errors]`` or ``[measurement]``)."""
    err: dict[str, Any] = {p: v for p, v in values.items() if p not in MEASUREMENT_PARAMS}
    meas: dict[str, Any] = {p: v for p, v in values.items() if p in MEASUREMENT_PARAMS}
    return dataclasses.replace(profile, errors=dataclasses.replace(profile.errors, **err),
                               measurement=dataclasses.replace(profile.measurement, **meas))


def values_of(profile: RobotProfile, params: Sequence[str] = PARAMS) -> dict[str, float]:
    """The values of ``params`` in ``profile``."""
    return {p: float(getattr(profile.measurement if p in MEASUREMENT_PARAMS
                             else profile.errors, p)) for p in params}


def all_off(profile: RobotProfile) -> RobotProfile:
    """``profile`` with every error source off (whole pulses on) and no measurement error."""
    return dataclasses.replace(profile, errors=ErrorModel.none(),
                               measurement=Measurement(0.0, 0.0))


Seeds = int | Sequence[int]
"""One trial seed, or several whose runs are pooled (run after run, seed after seed)."""


def run_errors(profile: RobotProfile, n: int, seeds: Seeds, pool: ProcessPoolExecutor | None,
               engine: str = "auto") -> np.ndarray:
    """Per-run errors, shape (4 maneuvers in Table 2 order, n runs x seeds, 3: x_e, y_e,
    theta_e): the trials of ``seeds`` (:func:`trial_jobs`), their runs pooled."""
    return run_errors_of([profile], n, seeds, pool, engine)[0]


def run_errors_of(profiles: Sequence[RobotProfile], n: int, seeds: Seeds,
                  pool: ProcessPoolExecutor | None, engine: str = "auto") -> list[np.ndarray]:
    """:func:`run_errors` of several profiles, in one batch of runs (the lockstep kernel
    takes every profile's runs of a maneuver in one fleet)."""
    seeds = (seeds,) if isinstance(seeds, int) else tuple(seeds)
    jobs = [job for k, profile in enumerate(profiles) for s in seeds
            for job in trial_jobs(profile, n, s, f"{k}:{s}:")]
    results = run_jobs(jobs, pool=pool, engine=engine)
    return [np.array([[(r.x_e_cm, r.y_e_cm, r.theta_e_deg) for s in seeds
                       for r in results[f"{k}:{s}:{name}"]] for name in MANEUVER_NAMES])
            for k in range(len(profiles))]


def sensitivities(profile: RobotProfile, n: int, seed: Seeds, pool: ProcessPoolExecutor | None,
                  params: Sequence[str] = PARAMS, engine: str = "auto"
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(baseline, gradients): the per-run errors with every source off (whole pulses on), and
    for each parameter of ``params`` the change of every run's errors per unit of it,
    measured with that parameter alone at :data:`STEP` on the same seeds (common random
    numbers; the random slips see the draws they get together, :data:`SHARED_DRAWS`). Shapes
    (4, n, 3) and (len(params), 4, n, 3)."""
    off = all_off(profile)
    alone = []
    for p in params:
        partners = ({q: TINY for q in SHARED_DRAWS if q != p and q in params}
                    if p in SHARED_DRAWS else {})
        alone.append(with_values(off, {p: STEP[p], **partners}))
    if engine == "scalar":  # one trial set at a time, as the fit first ran
        base, *errors = [run_errors(p, n, seed, pool, engine) for p in [off, *alone]]
    else:
        base, *errors = run_errors_of([off, *alone], n, seed, pool, engine)
    return base, np.array([(e - base) / STEP[p] for p, e in zip(params, errors, strict=True)])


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


def _log_score(logs: np.ndarray) -> float:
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
    return _log_score(np.log(np.maximum(ours, 1e-12) / _PAPER))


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


def _search_many(model: LinearModel, candidates: list[np.ndarray],
                 pool: ProcessPoolExecutor | None = None) -> tuple[np.ndarray, float]:
    """Nelder-Mead from every candidate at once (their halves on the pool's workers), then
    from the best one again with a smaller step (``trials.neldermead``: each start's search
    exactly as :func:`_search_one` makes it)."""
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


def _search_one(model: LinearModel, candidates: list[np.ndarray],
                pool: ProcessPoolExecutor | None = None) -> tuple[np.ndarray, float]:
    """:func:`_search_many` one start at a time, with the one-point objective (the scalar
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


NEGLIGIBLE = 1e-3
"""A fitted value below this fraction of its :data:`STEP` counts as driven to zero (its effect
on any cell is then far below the printed digits); :func:`calibrate` fixes it at exactly 0."""


def negligible(profile: RobotProfile, params: Sequence[str] = PARAMS) -> tuple[str, ...]:
    """The parameters of ``params`` the fit drove to (nearly) zero (:data:`NEGLIGIBLE`)."""
    values = values_of(profile, params)
    return tuple(p for p in params if abs(values[p]) < NEGLIGIBLE * STEP[p]
                 and BOUNDS[p][0] <= 0.0)


def calibrate(profile: RobotProfile, *, log: Callable[[str], None] = print,
              params: Sequence[str] = PARAMS, **kw: Any
              ) -> tuple[RobotProfile, float, dict[int, dict[str, Any]]]:
    """Fit all of :data:`PARAMS`; while the fit drives some to (nearly) zero, fix those at
    exactly 0 and fit the others again. A source at zero is off: the plant draws nothing for
    it, so the other random slip gets other draws than with it on at 1e-16, and the last fit
    is tuned to the draws of the profile as it is written. Returns (fitted profile, objective,
    summaries) of the last fit; ``kw`` go to :func:`fit`."""
    while True:
        fitted, value, summary = fit(profile, params=params, log=log, **kw)
        dropped = negligible(fitted, params)
        if not dropped:
            return fitted, value, summary
        got = values_of(fitted)
        log("driven to zero: " + ", ".join(f"{p} = {got[p]:.3g}" for p in dropped)
            + "; fitting the others with them at 0")
        params = tuple(p for p in params if p not in dropped)


def fit(profile: RobotProfile, *, n: int = 30, seeds: Sequence[int] = DATA_SEEDS,
        starts: int = 60, rounds: int = 3, fit_seed: int = 1,
        bounds: dict[str, tuple[float, float]] | None = None,
        params: Sequence[str] = PARAMS, log: Callable[[str], None] = print,
        engine: str = "auto", step: Callable[[], None] | None = None
        ) -> tuple[RobotProfile, float, dict[int, dict[str, Any]]]:
    """Fit ``params`` of ``profile``'s error sources and measurement to the runs of the
    trials of ``seeds`` (``n`` runs of each maneuver on each, pooled), the other parameters
    of :data:`PARAMS` at 0; returns (fitted profile, objective, summaries by data seed).
    No other seed is run. ``step()`` is called after the sensitivities and after each round.

    1. Sensitivities: every run's errors are, to first order, the all-off baseline plus the
       sum of each parameter times its per-run gradient (:func:`sensitivities`); with
       common random numbers this is exact to first order for the placement sigmas, wear,
       random slip, the run-to-run diameter mismatch and the reading errors, and close for
       the rest.
    2. Minimise the objective of that linear model by Nelder-Mead from ``starts`` random
       points (drawn from ``fit_seed``), cheap because no robot is simulated.
    3. Simulate the best point, take the difference between simulation and model as a fixed
       correction of the model, and minimise again; ``rounds`` times.

    ``engine``: ``auto`` or ``batch`` simulate with the lockstep kernel (the sensitivities'
    trial sets in one batch) and run the Nelder-Mead searches of all starts at once;
    ``scalar`` runs the fit as it first ran: scalar robots on the pool, one trial set at a
    time, one start at a time. All three give the same fit (tests/test_trials_calibrate.py).
    """
    bounds = BOUNDS if bounds is None else bounds
    seeds = tuple(seeds)
    pool = make_pool()
    try:
        base, grads = sensitivities(profile, n, seeds, pool, params, engine)
        log(f"sensitivities measured ({len(params) + 1} trial sets of {len(seeds)} seeds)")
        if step:
            step()
        start = with_values(profile, {p: 0.0 for p in PARAMS})
        rng = np.random.default_rng(fit_seed)
        correction = np.zeros_like(base)
        best_z: np.ndarray | None = None  # not the profile's values: the fit must not
        # depend on where the last fit left the profile
        best_sim = math.inf
        best = start
        search = _search_one if engine == "scalar" else _search_many
        for rnd in range(rounds):
            candidates = ([] if best_z is None else [best_z]) + [
                rng.uniform(-3.0, 3.0, len(params)) for _ in range(starts)]
            z, value = search(LinearModel(base, grads, correction, bounds, params),
                              candidates, pool)
            v = _values(z, bounds, params)
            point = with_values(start, {p: float(x) for p, x in zip(params, v, strict=True)})
            simulated = run_errors(point, n, seeds, pool, engine)
            sim_value = cell_objective(simulated)
            log(f"round {rnd}: model {value:.4f}, simulated {sim_value:.4f}")
            if step:
                step()
            if sim_value < best_sim:
                best_sim, best, best_z = sim_value, point, z
            correction = simulated - (base + np.tensordot(v, grads, axes=1))
        summaries = {s: evaluate(best, n, s, pool, engine)[1] for s in seeds}
    finally:
        pool.shutdown()
    return best, best_sim, summaries


def format_values(profile: RobotProfile) -> str:
    """The fitted values as TOML lines for ``[errors]`` and ``[measurement]``."""
    values = values_of(profile)
    lines = ["[errors]"] + [f"{p} = {values[p]:.6g}" for p in PARAMS
                            if p not in MEASUREMENT_PARAMS]
    lines += ["[measurement]"] + [f"{p} = {values[p]:.6g}" for p in MEASUREMENT_PARAMS]
    return "\n".join(lines)


def with_fitted_values(text: str, profile: RobotProfile, fit_table: str) -> str:
    """A profile's TOML ``text`` with the values of :data:`PARAMS` replaced by
    ``profile``'s (each on its own ``key = value`` line, the comment after it kept) and its
    ``[fit]`` table replaced by ``fit_table`` (or added at the end)."""
    import re

    values = values_of(profile)
    for p in PARAMS:
        pattern = re.compile(rf"^{p}\s*=[^#\n]*(#.*)?$", re.M)
        line = f"{p} = {values[p]:.6g} ".ljust(COMMENT_COLUMN)

        def new_line(m: re.Match[str], line: str = line) -> str:
            return (line + (m.group(1) or "")).rstrip()

        text, count = pattern.subn(new_line, text, count=1)
        if not count:
            raise ValueError(f"the profile has no line for {p}")
    head = text.split("\n[fit]")[0].rstrip("\n")
    gap = "\n" if head.rsplit("\n", 1)[-1].startswith("#") else "\n\n"
    return f"{head}{gap}{fit_table}\n"


COMMENT_COLUMN = 36
"""Where the comment after a value starts in a profile's ``key = value  # ...`` line."""


def fit_table(seeds: Sequence[int], n: int, command: str,
              held_out: Sequence[int] = ()) -> str:
    """The ``[fit]`` table of the profile these values go into: what they were fitted to
    (and the held-out seeds it was judged on, if any)."""
    import json

    lines = ["[fit]", 'target = "paper Table 2"',
             f"data_seeds = [{', '.join(str(s) for s in seeds)}]",
             f"runs_per_maneuver = {n}", f"method = {json.dumps(command)}"]
    if held_out:
        lines.append(f"held_out_seeds = [{', '.join(str(s) for s in held_out)}]")
    return "\n".join(lines)


if __name__ == "__main__":  # the entry point of earlier releases says where it went
    raise SystemExit("`python -m trials.calibrate` is now `workbench profile fit` (see --help)")
