"""A trial set: n runs of each chosen maneuver on one profile, the statistics, and the
ablation. This is the library behind ``workbench trial``."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robot.profile import RobotProfile
from trials.ablation import SOURCES, ablation_jobs, ablation_label, expand
from trials.batch import Job, Progress, run_jobs
from trials.provenance import Invocation, RobotRecord, command_line, simulated_record
from trials.simrun import MAX_RUN_S, RunResult
from trials.stats import runs_frame, summarize
from trials.wearplan import trial_driven

if TYPE_CHECKING:
    import pandas as pd

    from robot.sonar import Obstacles

PLOTTED_RUNS = 100
"""Runs per maneuver whose telemetry is kept for the trajectory plot (the first ones)."""
ABLATION_MAX_N = 100
"""Runs per (source, maneuver) in the ablation: the trial's n, at most this."""


@dataclass
class TrialSet:
    """The outcome of one ``workbench trial``.

    ``runs``: every run, maneuver by maneuver in run order (telemetry in ``trace`` for the
    first ``record_first``); ``frame``: one row per run (trials.stats.runs_frame);
    ``summary``: maneuver -> statistics; ``ablation``: error source -> maneuver -> statistics
    (empty when not run); ``robot``: "sim" or the serial spec; ``profile``: the simulated
    robot's profile (None for a robot this process does not simulate); ``record``: what the
    trial knows of the robot it measured (trials.provenance); ``command``: the command line
    that repeats the experiment.
    """

    profile_name: str
    seed: int
    n: int
    maneuvers: tuple[str, ...]
    runs: list[RunResult]
    frame: pd.DataFrame
    summary: dict[str, Any]
    ablation: dict[str, dict[str, Any]] = field(default_factory=dict)
    ablation_n: int = 0
    robot: str = "sim"
    error_model: dict[str, float | bool] = field(default_factory=dict)
    profile: RobotProfile | None = None
    record: RobotRecord | None = None
    command: str = ""

    def runs_of(self, maneuver: str) -> list[RunResult]:
        """The runs of one maneuver, in run order."""
        return [r for r in self.runs if r.maneuver == maneuver]

    @property
    def failures(self) -> list[RunResult]:
        """The runs that could not finish, in order."""
        return [r for r in self.runs if not r.finished]


def summarize_runs(runs: Sequence[RunResult], maneuvers: Sequence[str]
                   ) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(frame, summary) of a list of runs."""
    frame = runs_frame(runs)
    return frame, summarize(frame, maneuvers)


def run_trial_set(profile: RobotProfile, maneuvers: Sequence[str], n: int, seed: int, *,
                  profile_name: str | None = None, ablation: bool = True,
                  record_first: int = PLOTTED_RUNS, pool: ProcessPoolExecutor | None = None,
                  workers: int | None = None, progress: Progress | None = None,
                  obstacles: Mapping[str, Obstacles] | None = None,
                  engine: str = "auto", max_s: float = MAX_RUN_S) -> TrialSet:
    """Run ``n`` simulated runs of each maneuver (and the ablation), all in one batch
    (``trials.batch.run_jobs``: the lockstep kernel where it covers them, ``engine``), and
    summarize them. ``obstacles`` (by maneuver, in its frame) is what the sonar sees in the
    main runs; the ablation runs on open floor. ``max_s``: simulated seconds a main run may
    wait for rest before it is recorded as failed (:data:`trials.simrun.MAX_RUN_S`)."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    names = tuple(maneuvers)
    seen = obstacles or {}
    driven = trial_driven(profile, names, n)  # one robot drives the maneuvers in turn
    jobs = [Job(name, profile, name, n, seed, record_first, seen.get(name), max_s=max_s,
                driven_m=driven[name][0], run_m=driven[name][1]) for name in names]
    abl_n = min(n, ABLATION_MAX_N) if ablation else 0
    if ablation:
        jobs += ablation_jobs(profile, names, abl_n, seed, driven)
    results = run_jobs(jobs, workers=workers, progress=progress, pool=pool, engine=engine)
    runs = [r for name in names for r in results[name]]
    frame, summary = summarize_runs(runs, names)
    abl: dict[str, dict[str, Any]] = {}
    if ablation:
        for src in SOURCES:
            part = [r for name in names
                    for r in expand(results[ablation_label(src, name)], abl_n)]
            abl[src] = summarize_runs(part, names)[1]
    errors = {f.name: getattr(profile.errors, f.name)
              for f in dataclasses.fields(profile.errors)}
    name = profile_name or profile.name
    spec = _spec(names)
    return TrialSet(name, seed, n, names, runs, frame, summary, abl, abl_n,
                    error_model=errors, profile=profile,
                    record=simulated_record(profile, name, seed, n, open_floor=not seen,
                                           maneuvers=names),
                    command=command_line(Invocation(spec, n, seed, name, ablation=ablation))
                    if spec else "")


def _spec(names: Sequence[str]) -> str:
    """The MANEUVER argument of ``workbench trial`` that names these maneuvers ("" when no
    single argument does)."""
    from trials.maneuvers import MANEUVER_NAMES

    if tuple(names) == MANEUVER_NAMES:
        return "all"
    return names[0] if len(names) == 1 else ""
