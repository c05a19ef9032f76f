"""Judging a profile on several trial seeds in one batch: each seed scores as its own trial
would, and the pooled summary treats every seed's runs of a maneuver as one sample."""

from __future__ import annotations

import pytest

from robot.profile import load_profile
from trials.calibrate import evaluate, score, summary_of, trial_runs
from trials.judge import judge
from trials.paper import PAPER_TABLE2
from trials.stats import ERRORS

SEEDS = (3, 8)


def test_judging_seeds_in_one_batch_scores_each_as_its_own_trial():
    paper = load_profile("paper")
    judged = judge(paper, 4, SEEDS)
    assert judged.per_seed == {s: score(evaluate(paper, 4, s)[1]) for s in SEEDS}
    assert judged.runs_per_maneuver == 8


def test_the_pooled_summary_is_every_seeds_runs_as_one_sample():
    results = trial_runs([load_profile("paper")], 4, SEEDS, None)
    one = [summary_of(results, 0, s) for s in SEEDS]
    pooled = summary_of(results, 0, SEEDS)
    for name in PAPER_TABLE2:
        assert pooled[name]["n"] == sum(part[name]["n"] for part in one) == 8
        for err in ERRORS:  # equal sample sizes: the pooled mean is the means' mean
            assert pooled[name][err]["mae"] == pytest.approx(
                sum(part[name][err]["mae"] for part in one) / 2, rel=1e-12)
            spread = [part[name][err]["std"] for part in one]
            assert pooled[name][err]["std"] >= 0.9 * min(spread)
