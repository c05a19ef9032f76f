"""Fit the paper profile's error sources to Table 2 (``workbench profile fit``).

Parameters (:data:`PARAMS`): the robot's error sources of ``[errors]`` that act on the
measured errors (slip per acceleration, its random part, random slip per period, wear per
metre, the rolling-radius scale error, the diameter mismatch and its run-to-run part, the
wheelbase error) and the five reading terms of ``[measurement]`` (not robot errors); pulse
quantization stays on, and placement is not fitted: under the measurement protocol (the end
pose measured from marks at where the robot was truly put down, ``trials.measure``) it does
not enter the measured errors. Every parameter is bounded to the range a robot like the
paper's could have (:data:`BOUNDS`, argued in ``trials.plausible``).

Objective, over the runs of the data seeds (:data:`DATA_SEEDS`, ``runs`` of each maneuver on
each, pooled; the held-out seeds :data:`HELD_OUT_SEEDS` are never run by the fit): the sum
over the 24 cells of Table 2 of log(ours / paper)^2, ours being the mean absolute error beside
the paper's mean and the sample standard deviation beside its sigma (trials/paper.py), plus
OUT_WEIGHT times the squared excess of each cell's |log ratio| over log 1.8 (capped,
``trials.fitmodel``). The paper's order of the maneuvers is not in it: the order is evidence.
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
from trials.fitmodel import (
    MEASUREMENT_PARAMS,
    PARAMS,
    STEP,
    LinearModel,
    _values,
    cell_objective,
    log_score,
    search_many,
    search_one,
)
from trials.maneuvers import MANEUVER_NAMES
from trials.paper import PAPER_ORDER, cells
from trials.plausible import BOUNDS
from trials.stats import ERRORS, summarize_results
from trials.wearplan import trial_driven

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
    summary = summarize_results([r for name in MANEUVER_NAMES for r in results[name]],
                                MANEUVER_NAMES)
    logs = np.array([math.log(max(c["ours"], 1e-12) / c["paper"]) for c in cells(summary)])
    return log_score(logs), summary


def score(summary: dict[str, Any]) -> dict[str, int]:
    """What a trial reaches: cells within x2 (``x2``) and x1.25 (``x1.25``) of 24, and the
    columns (of 6) in which the four maneuvers are in the paper's order (``order``)."""
    from trials.paper import order_agrees, within

    rows = cells(summary)
    ratios = np.array([c["ratio"] for c in rows])
    return {"x2": int(within(ratios, 2.0).sum()), "x1.25": int(within(ratios, 1.25).sum()),
            "order": sum(order_agrees(summary).values())}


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
    results = trial_runs(profiles, n, seeds, pool, engine)
    return [errors_of(results, k, seeds) for k in range(len(profiles))]


Runs = dict[str, list[Any]]
"""RunResults by job label, as :func:`trial_runs` labels them."""


def trial_runs(profiles: Sequence[RobotProfile], n: int, seeds: Sequence[int],
               pool: ProcessPoolExecutor | None, engine: str = "auto") -> Runs:
    """The runs of the trials of ``seeds`` on each of ``profiles`` (:func:`trial_jobs`), by
    the label ``"k:seed:maneuver"`` (k: the profile's index)."""
    jobs = [job for k, profile in enumerate(profiles) for s in seeds
            for job in trial_jobs(profile, n, s, f"{k}:{s}:")]
    return run_jobs(jobs, pool=pool, engine=engine)


def errors_of(results: Runs, k: int, seeds: Sequence[int]) -> np.ndarray:
    """Profile ``k``'s per-run errors in ``results`` (the shape :func:`run_errors` gives)."""
    return np.array([[(r.x_e_cm, r.y_e_cm, r.theta_e_deg) for s in seeds
                      for r in results[f"{k}:{s}:{name}"]] for name in MANEUVER_NAMES])


def summary_of(results: Runs, k: int, seeds: Seeds) -> dict[str, Any]:
    """The summary :func:`evaluate` gives of profile ``k``'s trial of a seed in ``results``
    (the same runs, so the same numbers); of several seeds, the summary of all their runs
    pooled (each maneuver's runs of every seed as one sample)."""
    seeds = (seeds,) if isinstance(seeds, int) else tuple(seeds)
    return summarize_results([r for name in MANEUVER_NAMES for s in seeds
                              for r in results[f"{k}:{s}:{name}"]], MANEUVER_NAMES)


def sensitivities(profile: RobotProfile, n: int, seed: Seeds, pool: ProcessPoolExecutor | None,
                  params: Sequence[str] = PARAMS, engine: str = "auto",
                  memo: dict[Any, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(baseline, gradients): the per-run errors with every source off (whole pulses on), and
    for each parameter of ``params`` the change of every run's errors per unit of it,
    measured with that parameter alone at :data:`STEP` on the same seeds (common random
    numbers; the random slips see the draws they get together, :data:`SHARED_DRAWS`). Shapes
    (4, n, 3) and (len(params), 4, n, 3). ``memo`` (batch engine): per-run errors of trial
    sets run before, by (profile, n, seeds); the sets not in it are run and added (a run
    depends on nothing else, so they are the numbers running them again gives)."""
    off = all_off(profile)
    alone = []
    for p in params:
        partners = ({q: TINY for q in SHARED_DRAWS if q != p and q in params}
                    if p in SHARED_DRAWS else {})
        alone.append(with_values(off, {p: STEP[p], **partners}))
    if engine == "scalar":  # one trial set at a time, as the fit first ran
        base, *errors = [run_errors(p, n, seed, pool, engine) for p in [off, *alone]]
    else:  # every trial set not in ``memo`` in one batch
        memo = {} if memo is None else memo
        seed_key = (seed,) if isinstance(seed, int) else tuple(seed)
        keys = [(p, n, seed_key) for p in [off, *alone]]
        todo = list(dict.fromkeys(key for key in keys if key not in memo))
        memo.update(zip(todo, run_errors_of([key[0] for key in todo], n, seed, pool, engine),
                        strict=True))
        base, *errors = [memo[key] for key in keys]
    return base, np.array([(e - base) / STEP[p] for p, e in zip(params, errors, strict=True)])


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
    kw.setdefault("memo", {})  # the sensitivities one pass shares with the next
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
        engine: str = "auto", step: Callable[[], None] | None = None,
        memo: dict[Any, np.ndarray] | None = None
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
    trial sets in one batch, those in ``memo`` not again: :func:`sensitivities`), run the
    Nelder-Mead searches of all starts at once, and summarise the best round's runs rather
    than running them again; ``scalar`` runs the fit as it first ran: scalar robots on the
    pool, one trial set at a time, one start at a time, the best point's trials run again
    for the summaries. All three give the same fit (tests/test_trials_calibrate.py).
    """
    bounds = BOUNDS if bounds is None else bounds
    seeds = tuple(seeds)
    pool = make_pool()
    try:
        base, grads = sensitivities(profile, n, seeds, pool, params, engine, memo)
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
        best_runs: Runs | None = None
        search = search_one if engine == "scalar" else search_many
        for rnd in range(rounds):
            candidates = ([] if best_z is None else [best_z]) + [
                rng.uniform(-3.0, 3.0, len(params)) for _ in range(starts)]
            z, value = search(LinearModel(base, grads, correction, bounds, params),
                              candidates, pool)
            v = _values(z, bounds, params)
            point = with_values(start, {p: float(x) for p, x in zip(params, v, strict=True)})
            runs = None if engine == "scalar" else trial_runs([point], n, seeds, pool, engine)
            simulated = (run_errors(point, n, seeds, pool, engine) if runs is None
                         else errors_of(runs, 0, seeds))
            sim_value = cell_objective(simulated)
            log(f"round {rnd}: model {value:.4f}, simulated {sim_value:.4f}")
            if step:
                step()
            if sim_value < best_sim:
                best_sim, best, best_z, best_runs = sim_value, point, z, runs
            correction = simulated - (base + np.tensordot(v, grads, axes=1))
        summaries = {s: evaluate(best, n, s, pool, engine)[1] if best_runs is None
                     else summary_of(best_runs, 0, s) for s in seeds}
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
