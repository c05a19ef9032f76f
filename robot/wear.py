"""Wheel wear: how much of its mm per pulse each wheel has lost before a run, by the distance
the wheels rolled before it, and what that predicts for a trial. The plant (``robot.plant``,
``robot.lockstep.plant``) and the trials' warning both use these functions, so that a change
of the wear model changes both.

The model: the rubber rings wear by ``wear_per_m`` of the mm per pulse for every metre the
wheels rolled before (Archard's law: worn volume in proportion to load times sliding
distance, the load and the sliding per metre being the same on every run), down to the
aluminium (:data:`WEAR_LIMIT`). Wear goes on across runs and across maneuvers: one robot
drives a whole trial (``trials`` tells the plant how far it rolled before each run).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from robot.profile import ErrorModel

WEAR_LIMIT = 0.047
"""Most a wheel's mm per pulse can shrink by wear: paper 2.2.3's rubber ring stands 1.5 mm
above the groove of a wheel that moves 1 mm per pulse (200 pulses a turn: 63.7 mm across),
so worn down to the aluminium the radius is 1.5 / 31.8 = 4.7 % smaller."""

STEADY_WEAR = 0.005
"""Most a trial's wheels may lose of their mm per pulse between its first and its last run
for the trial to measure one robot: 0.5 %, which over the 4 m lane change is 2 cm of travel,
more than three times the paper's spread of x_e there (σ 0.58 cm). Beyond it the last runs
measure a visibly different robot than the first (docs/trials.md, "How many runs")."""


def worn_fraction(errors: ErrorModel, driven_m: float) -> float:
    """The fraction of mm per pulse the wheels have lost after rolling ``driven_m`` metres
    (0 for new rings), at most :data:`WEAR_LIMIT`."""
    return min(errors.wear_per_m * driven_m, WEAR_LIMIT)


def driven_before(run_m: Sequence[float], runs: int) -> list[list[float]]:
    """Metres one robot has rolled before each run of a trial that drives ``runs`` runs of
    each maneuver in turn, the maneuvers' runs rolling ``run_m`` metres each (in trial
    order): ``out[k][i]`` before run i of maneuver k."""
    out, before = [], 0.0
    for metres in run_m:
        out.append([before + i * metres for i in range(runs)])
        before += runs * metres
    return out


@dataclass(frozen=True)
class WearForecast:
    """What the wear model predicts for a trial of ``runs`` runs of each maneuver.

    ``change``: the fraction of mm per pulse lost between the first run and the last;
    ``steady_runs``: the most runs per maneuver whose change stays within
    :data:`STEADY_WEAR` (None: any number, the wear model does not change the robot enough);
    ``capped``: the wheels reach :data:`WEAR_LIMIT` within the trial."""

    runs: int
    change: float
    steady_runs: int | None
    capped: bool

    @property
    def steady(self) -> bool:
        """The trial measures one robot: the change stays within :data:`STEADY_WEAR`."""
        return self.change <= STEADY_WEAR


def forecast(errors: ErrorModel, runs: int, run_m: Sequence[float]) -> WearForecast:
    """The wear forecast of a trial of ``runs`` runs of each maneuver in turn, a run of each
    rolling ``run_m`` metres (:func:`driven_before`)."""
    if not run_m or runs < 1:
        return WearForecast(runs, 0.0, None, False)
    last = driven_before(run_m, runs)[-1][-1]
    change = worn_fraction(errors, last) - worn_fraction(errors, 0.0)
    steady: int | None = None
    per_set = sum(run_m)
    if errors.wear_per_m > 0 and per_set > 0:
        # the last run starts after (k - 1) sets and all but the last maneuver's run
        steady = max(1, math.floor((STEADY_WEAR / errors.wear_per_m + run_m[-1]) / per_set
                                   + 1e-9))
    return WearForecast(runs, change, steady, errors.wear_per_m * last >= WEAR_LIMIT)
