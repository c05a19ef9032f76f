"""Jobs whose runs are the same simulation (the same robot but for its measurement, the same
maneuver, runs, seed and wear) are simulated once on the kernel and measured each with its
own reading errors: every run is what running the job alone gives, to the bit."""

from __future__ import annotations

import dataclasses
import math

from robot.profile import RobotProfile, load_profile
from trials.batch import Job, run_jobs
from trials.lockstep_runs import SIMULATED_FIELDS, UNSIMULATED_FIELDS, twin_jobs

PAPER = load_profile("paper")


def _measured(**reading) -> object:
    return dataclasses.replace(PAPER, name="reads differently", measurement=dataclasses.replace(
        PAPER.measurement, **reading))


def _fields(run) -> tuple:
    values = dataclasses.astuple(run)
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in values)


def test_jobs_that_differ_only_in_their_measurement_are_simulated_once_and_measured_apart():
    wobbly = dataclasses.replace(PAPER, errors=dataclasses.replace(PAPER.errors,
                                                                   slip_sigma=1e-3))
    profiles = [PAPER, _measured(position_sigma_mm=4.0), _measured(heading_sigma_deg=0.9),
                wobbly, dataclasses.replace(wobbly, measurement=_measured(
                    position_sigma_mm=0.1).measurement)]
    jobs = [Job(f"{k}:{name}", p, name, 30, 7, driven_m=12.5, run_m=1.5)
            for k, p in enumerate(profiles) for name in ("straight", "u-turn")]
    jobs.append(Job("worn:straight", PAPER, "straight", 30, 7, driven_m=99.0, run_m=1.5))
    simulated, twins = twin_jobs(jobs)
    assert [j.label for j in simulated] == ["0:straight", "0:u-turn", "3:straight",
                                            "3:u-turn", "worn:straight"]
    assert {k: [t.label for t in v] for k, v in twins.items()} == {
        "0:straight": ["1:straight", "2:straight"], "0:u-turn": ["1:u-turn", "2:u-turn"],
        "3:straight": ["4:straight"], "3:u-turn": ["4:u-turn"]}
    together = run_jobs(jobs, workers=1, engine="batch")
    for job in jobs:
        alone = run_jobs([job], workers=1, engine="batch")[job.label]
        assert [_fields(r) for r in together[job.label]] == [_fields(r) for r in alone]
    # the twins' reading errors are their own: the same true ends, other measured errors
    a, b = together["0:straight"], together["1:straight"]
    assert [r.true_end for r in a] == [r.true_end for r in b]
    assert [r.x_e_cm for r in a] != [r.x_e_cm for r in b]


def test_every_field_of_a_profile_is_declared_simulated_or_not():
    names = [f.name for f in dataclasses.fields(RobotProfile)]
    assert sorted(SIMULATED_FIELDS + UNSIMULATED_FIELDS) == sorted(names)
    assert not set(SIMULATED_FIELDS) & set(UNSIMULATED_FIELDS)
