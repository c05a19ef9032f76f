"""Table 2 before and after an odometry calibration: the paper's four maneuvers on the robot
as it was and on the calibrated robot (the same seeds, so the same random draws: the change
of a cell is the calibration's, not the sampling's), cell by cell."""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.profile import RobotProfile
from trials.batch import Job, run_jobs
from trials.maneuvers import MANEUVER_NAMES
from trials.paper import cells
from trials.trial import summarize_runs
from trials.wearplan import trial_driven

SAME_WITHIN = 0.05
"""A cell whose after / before lies within this of 1 neither shrinks nor grows: the change is
about what a cell of 30 runs moves between two sets of draws."""


@dataclass(frozen=True)
class CellChange:
    """One cell of Table 2 (``stat`` "mean": the mean absolute error, "std": the standard
    deviation; cm or degrees): the paper's value, ours before and after the calibration."""

    maneuver: str
    error: str
    stat: str
    paper: float
    before: float
    after: float

    @property
    def factor(self) -> float:
        """after / before (below 1: the cell shrinks)."""
        return self.after / self.before if self.before else math.nan

    @property
    def change(self) -> str:
        """``shrinks``, ``grows`` or ``same`` (within :data:`SAME_WITHIN`)."""
        if not math.isfinite(self.factor) or abs(self.factor - 1.0) <= SAME_WITHIN:
            return "same"
        return "shrinks" if self.factor < 1.0 else "grows"

    @property
    def shrinks(self) -> bool:
        return self.change == "shrinks"


def change_summary(cells: list[CellChange]) -> str:
    """How many of the cells shrink (and to what), grow, or stay within :data:`SAME_WITHIN`."""
    parts = []
    for kind, words in (("shrinks", "shrink"), ("grows", "grow")):
        chosen = sorted(c.factor for c in cells if c.change == kind)
        if chosen:
            parts.append(f"{len(chosen)} {words} (to {chosen[0]:.2f}..{chosen[-1]:.2f} of "
                         "before)" if len(chosen) > 1 else
                         f"1 {'shrinks' if kind == 'shrinks' else 'grows'} (to "
                         f"{chosen[0]:.2f} of before)")
    same = sum(c.change == "same" for c in cells)
    parts.append(f"{same} change by less than {100 * SAME_WITHIN:g}%")
    return f"of {len(cells)} cells, " + ", ".join(parts)


def table2_change(before: RobotProfile, after: RobotProfile, n: int, seed: int,
                  engine: str = "auto") -> list[CellChange]:
    """The 24 cells of Table 2 with ``n`` runs of each maneuver seeded ``seed`` on both
    profiles (one batch of runs on ``engine``, no ablation), in the paper's order: the runs
    of ``workbench trial all --n N --seed S --profile P`` (one robot drives the maneuvers in
    turn, its wheels wearing on: ``trials.wearplan.trial_driven``)."""
    jobs = []
    for phase, profile in (("before", before), ("after", after)):
        driven = trial_driven(profile, MANEUVER_NAMES, n)
        jobs += [Job(f"{phase}:{name}", profile, name, n, seed, driven_m=driven[name][0],
                     run_m=driven[name][1]) for name in MANEUVER_NAMES]
    results = run_jobs(jobs, engine=engine)
    rows = {}
    for phase in ("before", "after"):
        runs = [r for name in MANEUVER_NAMES for r in results[f"{phase}:{name}"]]
        rows[phase] = cells(summarize_runs(runs, MANEUVER_NAMES)[1])
    return [CellChange(b["maneuver"], b["error"], b["stat"], b["paper"], b["ours"], a["ours"])
            for b, a in zip(rows["before"], rows["after"], strict=True)]
