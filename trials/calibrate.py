"""Fit the paper profile's error sources to Table 2: ``python -m trials.calibrate``.

Parameters: the seven numeric error sources of ``[errors]`` (placement position and heading
sigmas, slip per acceleration, random slip, wear per run, diameter mismatch, wheelbase error);
pulse quantization stays on. The magnitudes are searched in log space, the two signed ones
(diameter mismatch, wheelbase error) with their sign free.

Objective, for 30 runs of each maneuver with seed 0 (the reference trial): the sum over the 24
cells of Table 2 of log(ours / paper)^2, ours being the mean absolute error beside the paper's
mean and the sample standard deviation beside its sigma (trials/paper.py), plus a penalty of 1
for every pair of maneuvers out of the paper's order in each of the six columns. Search:
Nelder-Mead from a start point, restarted from its best point, on the common random numbers of
the fixed seed (so the objective is a deterministic function of the parameters).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from robot.profile import ErrorModel, RobotProfile, load_profile
from trials.batch import Job, make_pool, run_jobs
from trials.maneuvers import MANEUVER_NAMES
from trials.paper import PAPER_ORDER, PAPER_TABLE2, cells
from trials.stats import ERRORS, runs_frame, summarize

PARAMS: tuple[str, ...] = ("placement_sigma_mm", "placement_sigma_deg", "slip_per_accel_s2",
                           "slip_sigma", "wear_per_run", "diameter_mismatch",
                           "wheelbase_error_mm")
SIGNED = ("diameter_mismatch", "wheelbase_error_mm")


def errors_from_vector(base: ErrorModel, z: np.ndarray, signs: dict[str, float]) -> ErrorModel:
    """The error model for search vector ``z`` (natural logs of the magnitudes)."""
    values = {p: float(np.exp(v)) * signs.get(p, 1.0) for p, v in zip(PARAMS, z, strict=True)}
    return dataclasses.replace(base, **values)


def vector_from_errors(errors: ErrorModel) -> tuple[np.ndarray, dict[str, float]]:
    """(log magnitudes, signs of the signed parameters) of ``errors``; zero becomes 1e-9."""
    z, signs = [], {}
    for p in PARAMS:
        v = float(getattr(errors, p))
        if p in SIGNED:
            signs[p] = -1.0 if v < 0 else 1.0
        z.append(math.log(max(abs(v), 1e-9)))
    return np.array(z), signs


def order_penalty(summary: dict[str, Any]) -> int:
    """Pairs of maneuvers out of the paper's order, summed over the six columns."""
    bad = 0
    for err in ERRORS:
        for key in ("mae", "std"):
            vals = [summary[n][err][key] for n in PAPER_ORDER]
            bad += sum(1 for i in range(4) for j in range(i + 1, 4) if vals[i] >= vals[j])
    return bad


def evaluate(profile: RobotProfile, n: int = 30, seed: int = 0,
             pool: ProcessPoolExecutor | None = None) -> tuple[float, dict[str, Any]]:
    """(objective, summary) of the four maneuvers on ``profile``."""
    jobs = [Job(name, profile, name, n, seed) for name in MANEUVER_NAMES]
    results = run_jobs(jobs, pool=pool)
    frame = runs_frame([r for name in MANEUVER_NAMES for r in results[name]])
    summary = summarize(frame, MANEUVER_NAMES)
    score = sum(math.log(max(c["ours"], 1e-12) / c["paper"]) ** 2 for c in cells(summary))
    return score + order_penalty(summary), summary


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


def fit(profile: RobotProfile, *, n: int = 30, seed: int = 0, iters: int = 120,
        restarts: int = 2, step: float = 0.7, log: Callable[[str], None] = print
        ) -> tuple[ErrorModel, float, dict[str, Any]]:
    """Fit ``profile``'s error sources; returns (errors, objective, summary)."""
    z, signs = vector_from_errors(profile.errors)
    cache: dict[bytes, float] = {}
    pool = make_pool()

    def objective(v: np.ndarray) -> float:
        key = np.round(v, 6).tobytes()
        if key not in cache:
            cache[key] = evaluate(profile.with_errors(errors_from_vector(profile.errors, v,
                                                                          signs)), n, seed,
                                  pool)[0]
        return cache[key]

    best, value = z, objective(z)
    log(f"start: objective {value:.4f}")
    for r in range(restarts):
        best, value = nelder_mead(objective, best, step / (r + 1), iters, log)
        log(f"restart {r}: objective {value:.4f}")
    errors = errors_from_vector(profile.errors, best, signs)
    final, summary = evaluate(profile.with_errors(errors), n, seed, pool)
    pool.shutdown()
    return errors, final, summary


def format_errors(errors: ErrorModel) -> str:
    """The fitted values as TOML lines for ``[errors]``."""
    return "\n".join(f"{p} = {float(getattr(errors, p)):.6g}" for p in PARAMS)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: fit and print the values (and the 24 cells); --write-json saves them."""
    ap = argparse.ArgumentParser(prog="python -m trials.calibrate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default="paper", help="start profile (name or TOML path)")
    ap.add_argument("--n", type=int, default=30, help="runs per maneuver (Table 2: 30)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--iters", type=int, default=120, help="Nelder-Mead iterations per restart")
    ap.add_argument("--restarts", type=int, default=2)
    ap.add_argument("--write-json", type=Path, help="write the fitted values and cells here")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    profile = load_profile(args.profile)
    errors, value, summary = fit(profile, n=args.n, seed=args.seed, iters=args.iters,
                                 restarts=args.restarts,
                                 log=lambda s: print(s, file=sys.stderr, flush=True))
    print(format_errors(errors))
    rows = cells(summary)
    ok = sum(c["ok"] for c in rows)
    print(f"# objective {value:.4f}; {ok}/{len(rows)} cells within x2; "
          f"order penalty {order_penalty(summary)}; {time.perf_counter() - t0:.0f} s")
    for c in rows:
        print(f"# {c['maneuver']:12s} {c['error']:12s} {c['stat']:4s} ours {c['ours']:8.4f} "
              f"paper {c['paper']:7.3f} ratio {c['ratio']:6.2f} {'ok' if c['ok'] else 'OUT'}")
    if args.write_json:
        args.write_json.write_text(json.dumps({
            "errors": {p: getattr(errors, p) for p in PARAMS}, "objective": value,
            "cells": rows}, indent=1))
    return 0


if __name__ == "__main__":
    assert set(PAPER_TABLE2) == set(MANEUVER_NAMES)
    sys.exit(main())
