"""Trial runs carried out by the lockstep kernel (``robot.lockstep``): every run of the jobs
of one maneuver advanced together in the calling process, one numpy row per run.

A run here is the run ``trials.simrun.run_sim`` makes, number for number: the same per-run
Generator (``trials.seeds.run_rngs``: run_rng's, made in a batch), read in the same order;
the same program order; the same measurement (the run's child stream) and the same errors.
The kernel covers a job when its maneuver's commands do not depend on the robot's answers
(all four paper maneuvers) and no sonar sees a layout; :func:`split_jobs` picks the engine.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from protocol.dispatch import OUTBOX_HIGH_WATER
from robot.errors import NotCovered
from robot.lockstep import Lockstep, Outcome, Program, compile_program
from robot.telemetry import INDEX
from trials.errors import TrialError
from trials.maneuvers import load_maneuver
from trials.measure import end_errors_of, measured_end_poses, relative_end_poses
from trials.seeds import run_rng, run_rngs
from trials.simrun import TRACE_COLUMNS, RunResult, failed_run, not_at_rest_message

if TYPE_CHECKING:
    from robot.frames import Pose
    from robot.profile import Measurement, RobotProfile
    from trials.batch import Job
    from trials.maneuvers import Maneuver

ENGINES: tuple[str, ...] = ("auto", "scalar", "batch")
"""``auto``: the kernel for the maneuvers it covers with at least :data:`LOCKSTEP_FROM`
runs, the scalar robots (a process pool) for the rest; ``scalar``, ``batch``: that engine for
every run (``batch`` on a job it cannot cover is an error)."""

LOCKSTEP_FROM = 24
"""Runs of one maneuver from which the kernel is faster than scalar robots on a process pool
of two workers (below this, numpy's per-call cost outweighs the rows; docs/robot.md)."""

@functools.cache
def maneuver_program(name: str) -> Program:
    """The compiled command stream of maneuver ``name`` (raises NotCovered)."""
    return compile_program(command for _, command in load_maneuver(name).commands)


def not_covered(job: Job) -> str | None:
    """Why the kernel cannot carry out ``job``, or None."""
    if job.obstacles is not None:
        return ("a layout's obstacles are in view and the kernel has no sonar and no "
                "contact")
    try:
        maneuver_program(job.maneuver)
    except NotCovered as exc:
        return str(exc)
    return None


def split_jobs(jobs: Sequence[Job], engine: str) -> tuple[list[Job], list[Job]]:
    """(jobs for the kernel, jobs for the scalar robots) under ``engine`` (:data:`ENGINES`).
    Raises TrialError for ``batch`` when a job is not covered, ValueError for an engine
    that is not one of :data:`ENGINES`."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "scalar":
        return [], list(jobs)
    reasons = {id(j): not_covered(j) for j in jobs}
    if engine == "batch":
        for j in jobs:
            if reasons[id(j)] is not None:
                raise TrialError(f"the batch engine cannot run {j.label}: {reasons[id(j)]}; "
                                 "use the scalar engine")
        return list(jobs), []
    runs: dict[str, int] = {}
    for j in jobs:
        if reasons[id(j)] is None:
            runs[j.maneuver] = runs.get(j.maneuver, 0) + j.n
    kernel = [j for j in jobs if reasons[id(j)] is None
              and runs[j.maneuver] >= LOCKSTEP_FROM]
    chosen = {id(j) for j in kernel}
    return kernel, [j for j in jobs if id(j) not in chosen]


Piece = list[tuple["Job", int, int]]
"""Runs start..stop-1 of some jobs: one lockstep fleet."""

PIECE_FROM = 400
"""A maneuver's runs get fleets of their own, split over the workers, only from this many
runs per worker; fewer share fleets with the other maneuvers' (a fleet costs about as much
per period for 30 robots as for 400: numpy's per-call cost; docs/robot.md)."""


def _split(runs: list[tuple[Job, int]], parts: int) -> list[Piece]:
    """``runs`` cut into ``parts`` consecutive pieces of (job, start, stop)."""
    bounds = np.linspace(0, len(runs), parts + 1).round().astype(int).tolist()
    out = []
    for lo, hi in itertools.pairwise(bounds):
        piece: Piece = []
        for j, i in runs[lo:hi]:
            if piece and piece[-1][0] is j and piece[-1][2] == i:
                piece[-1] = (j, piece[-1][1], i + 1)
            else:
                piece.append((j, i, i + 1))
        out.append(piece)
    return out


def pieces(jobs: Sequence[Job], workers: int) -> list[Piece]:
    """The fleets that carry out ``jobs``: a maneuver with at least ``workers`` x
    :data:`PIECE_FROM` runs gets ``workers`` fleets of its own; the runs of the others are
    dealt into shared fleets, one per :data:`PIECE_FROM` runs up to ``workers`` (each with
    its share of every such maneuver, so that the fleets end together). Runs depend only on
    (seed, maneuver, run index), not on how they are split."""
    out: list[Piece] = []
    for wait in dict.fromkeys(j.max_s for j in jobs):  # one fleet waits one max_s
        by_maneuver: dict[str, list[tuple[Job, int]]] = {}
        for j in jobs:
            if j.max_s == wait:
                by_maneuver.setdefault(j.maneuver, []).extend((j, i) for i in range(j.n))
        small = []
        for runs in by_maneuver.values():
            if len(runs) >= workers * PIECE_FROM:
                out += _split(runs, workers)
            else:
                small.append(runs)
        fleets = min(workers, max(1, sum(len(r) for r in small) // PIECE_FROM))
        shared = [_split(runs, min(fleets, len(runs))) for runs in small]
        if shared:
            out += [[part for parts in shared if f < len(parts) for part in parts[f]]
                    for f in range(fleets)]
    return out


SIMULATED_FIELDS: tuple[str, ...] = ("geometry", "timing", "motion", "controller", "sonar",
                                     "errors", "plant")
"""The fields of a ``RobotProfile`` that a run's simulation reads."""
UNSIMULATED_FIELDS: tuple[str, ...] = ("name", "description", "measurement", "fit")
"""The others: what only the measurement of a run's end reads (:func:`_measured`), or
nothing does. Every field is in one of the two (tests/test_lockstep_twins.py), so that a
field added to the profile cannot make two different simulations twins unnoticed."""


def _simulation(job: Job) -> tuple[object, ...]:
    """What a job's runs are simulated from: the robot's :data:`SIMULATED_FIELDS`, the
    maneuver, the runs, the seed, the wear, the wait and the traces kept."""
    p = job.profile
    return (*(getattr(p, name) for name in SIMULATED_FIELDS), job.maneuver, job.n, job.seed,
            job.record_first, job.obstacles, job.max_s, job.driven_m, job.run_m)


def twin_jobs(jobs: Sequence[Job]) -> tuple[list[Job], dict[str, list[Job]]]:
    """(the jobs to simulate, and by the label of each the other jobs whose runs are the same
    simulation, :func:`_simulation`): the fit's sensitivities include five profiles that
    differ from the all-off one only in their measurement. A twin's runs are measured from
    the simulated ones with its own measurement model and its own child streams, which is
    what running it gives."""
    first: dict[tuple[object, ...], Job] = {}
    twins: dict[str, list[Job]] = {}
    simulated: list[Job] = []
    for j in jobs:
        key = _simulation(j)
        if key in first:
            twins.setdefault(first[key].label, []).append(j)
        else:
            first[key] = j
            simulated.append(j)
    return simulated, twins


def run_piece(piece: Piece, twins: dict[str, list[Job]] | None = None
              ) -> list[tuple[str, list[RunResult]]]:
    """Carry out one fleet (see :func:`pieces`): (job label, its runs in run order) per job
    part, and per part of a job in ``twins`` (:func:`twin_jobs`), the same runs of each of
    its twins. A run that does not come to rest is returned as failed, as ``run_sim``
    does."""
    waits = {j.max_s for j, _, _ in piece}
    if len(waits) != 1:
        raise ValueError("the jobs of one fleet wait the same max_s for rest")
    max_s = waits.pop()
    profiles: list[RobotProfile] = []
    programs: list[Program] = []
    rngs: list[np.random.Generator] = []
    starts: list[Pose] = []
    driven: list[float] = []
    traced: list[int] = []
    for (j, lo, hi), part_rngs in zip(piece, _piece_rngs(piece), strict=True):
        first = len(driven)
        profiles += [j.profile] * (hi - lo)
        programs += [maneuver_program(j.maneuver)] * (hi - lo)
        starts += [load_maneuver(j.maneuver).start_pose] * (hi - lo)
        rngs += part_rngs
        driven += [j.driven_before(i) for i in range(lo, hi)]
        traced += range(first, first + max(0, min(j.record_first, hi) - lo))
    fleet = Lockstep(profiles, programs, rngs, np.array(starts), np.array(driven, np.float64),
                     max_s=max_s, issue_ahead=OUTBOX_HIGH_WATER, telemetry=traced)
    out = fleet.run()
    measured: list[tuple[Job, int, int, int]] = []  # job, runs lo..hi-1, first fleet row
    first = 0
    for j, lo, hi in piece:
        measured += [(m, lo, hi, first) for m in [j, *(twins or {}).get(j.label, ())]]
        first += hi - lo
    streams = _piece_rngs([(j, lo, hi) for j, lo, hi, _ in measured], (0,))
    return [(j.label, _results(j, lo, hi, out, row, max_s, children))
            for (j, lo, hi, row), children in zip(measured, streams, strict=True)]


def _piece_rngs(piece: Piece, spawn_key: tuple[int, ...] = ()
                ) -> list[list[np.random.Generator]]:
    """``run_rngs(seed, maneuver, range(start, stop), spawn_key)`` of each part of ``piece``,
    made in one batch per (seed, maneuver): the fit's sensitivities run the same runs of
    fifteen profiles in one fleet, and a batch's cost is mostly fixed."""
    groups: dict[tuple[int, str], list[int]] = {}
    for k, (j, _, _) in enumerate(piece):
        groups.setdefault((j.seed, j.maneuver), []).append(k)
    out: list[list[np.random.Generator]] = [[] for _ in piece]
    for (seed, maneuver), parts in groups.items():
        indexes = np.concatenate([np.arange(piece[k][1], piece[k][2]) for k in parts])
        made = run_rngs(seed, maneuver, indexes, spawn_key)
        at = 0
        for k in parts:
            count = piece[k][2] - piece[k][1]
            out[k], at = made[at:at + count], at + count
    return out


def _results(job: Job, lo: int, hi: int, out: Outcome, first: int, max_s: float,
             children: Sequence[np.random.Generator]) -> list[RunResult]:
    """The RunResults of runs lo..hi-1 of ``job``, rows ``first``.. of the fleet's outcome:
    measured as ``run_sim`` measures (``children``: each run's child stream), or failed as
    it fails."""
    part = slice(first, first + hi - lo)
    return _measured(out, part, [job.maneuver] * (hi - lo), list(range(lo, hi)),
                     [job.seed] * (hi - lo), children, job.profile.measurement,
                     load_maneuver(job.maneuver), max_s)


def _measured(out: Outcome, part: slice, names: list[str], runs: list[int], seeds: list[int],
              children: Sequence[np.random.Generator], measurement: Measurement,
              maneuver: Maneuver, max_s: float) -> list[RunResult]:
    """RunResults of the fleet rows ``part`` (one name, run number, seed and child stream
    each; one measurement model, and one maneuver's start and target, for all of them):
    measured from where each body was truly put down, as ``run_sim`` measures."""
    first = part.start
    failed = out.failed[part]
    normals = np.array([np.full(3, np.nan) if f else c.standard_normal(3)
                        for c, f in zip(children, failed.tolist(), strict=True)]).reshape(-1, 3)
    assert out.true_start is not None
    relative = relative_end_poses(maneuver.start_pose, out.true_start[part],
                                  out.true_end[part])
    measured = measured_end_poses(relative, measurement, normals, maneuver.start_pose,
                                  maneuver.target_pose)
    errors = end_errors_of(maneuver.target_pose, measured)
    results = []
    for k, (e, t, est, time_s, m, fail) in enumerate(zip(
            errors.tolist(), out.true_end[part].tolist(), out.estimated_end[part].tolist(),
            out.time_s[part].tolist(), measured.tolist(), failed.tolist(), strict=True)):
        trace = _trace(out.telemetry.get(first + k))
        if fail:
            reason = not_at_rest_message(tuple(t), int(out.failed_flags[first + k]), max_s)
            results.append(failed_run(names[k], runs[k], seeds[k], reason, tuple(t),
                                      tuple(est), time_s, trace))
        else:
            results.append(RunResult(names[k], runs[k], seeds[k], e[0], e[1], e[2], tuple(t),
                                     tuple(est), time_s, trace, tuple(m)))
    return results


@dataclass(frozen=True)
class FleetRun:
    """One run of :func:`run_fleet`: what ``run_sim(profile, maneuver, seed, run_index,
    driven_m=driven_m, stream=stream)`` would run (``stream``: the index of its random
    stream; ``driven_m``: metres its wheels rolled before, for the wear)."""

    profile: RobotProfile
    maneuver: Maneuver
    seed: int
    run_index: int
    stream: int
    driven_m: float = 0.0


def run_fleet(runs: Sequence[FleetRun], max_s: float) -> list[RunResult]:
    """Carry out ``runs`` in one lockstep fleet, each returned as ``run_sim`` returns it
    (without telemetry), in order; for maneuvers that are not the trials' own (any command
    stream the kernel covers; raises NotCovered for one it does not)."""
    programs: dict[int, Program] = {}
    for r in runs:
        if id(r.maneuver) not in programs:
            programs[id(r.maneuver)] = compile_program(cmd for _, cmd in r.maneuver.commands)
    fleet = Lockstep([r.profile for r in runs], [programs[id(r.maneuver)] for r in runs],
                     [run_rng(r.seed, r.maneuver.name, r.stream) for r in runs],
                     np.array([r.maneuver.start_pose for r in runs]).reshape(-1, 3),
                     np.array([r.driven_m for r in runs], np.float64), max_s=max_s,
                     issue_ahead=OUTBOX_HIGH_WATER)
    out = fleet.run()
    results: list[RunResult] = []
    for k, r in enumerate(runs):  # each run's own measurement model and target
        results += _measured(out, slice(k, k + 1), [r.maneuver.name], [r.run_index],
                             [r.seed], [run_rng(r.seed, r.maneuver.name, r.stream).spawn(1)[0]],
                             r.profile.measurement, r.maneuver, max_s)
    return results


def _trace(table: np.ndarray | None) -> dict[str, np.ndarray] | None:
    if table is None:
        return None
    return {k: table[:, INDEX[k]].copy() for k in TRACE_COLUMNS}
