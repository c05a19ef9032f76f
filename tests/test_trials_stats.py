"""Statistics as in Table 2 and the extra measures; seeds and measurements."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.profile import load_profile
from trials.batch import Job, run_jobs
from trials.measure import end_errors, relative_end_pose
from trials.paper import PAPER_ORDER, cells, order_agrees
from trials.seeds import run_rng
from trials.simrun import RunResult
from trials.stats import describe, rounded, runs_frame, summarize, summarize_results, t_975


def test_describe_gives_signed_mean_sample_std_abs_mean_rms_max_and_t_interval():
    d = describe([1.0, -1.0, 2.0, 2.0])
    assert d["mean"] == pytest.approx(1.0)
    assert d["std"] == pytest.approx(np.std([1, -1, 2, 2], ddof=1))
    assert d["mae"] == pytest.approx(1.5)
    assert d["rms"] == pytest.approx(math.sqrt(10 / 4))
    assert d["max"] == pytest.approx(2.0)
    half = 3.1824 * d["std"] / 2.0
    assert d["ci95"] == pytest.approx([1.0 - half, 1.0 + half])


def test_describe_gives_pandas_numbers_bit_for_bit_without_pandas():
    import pandas as pd

    rng = np.random.default_rng(7)
    for size in (1, 2, 3, 30, 120, 1001):
        values = rng.normal(0.3, 2.0, size) * rng.choice([1e-3, 1.0, 1e3])
        values[rng.random(size) < 0.1] = np.nan  # left out, as pandas' dropna leaves them
        s = pd.Series(values).dropna()
        got = describe(values)
        if not s.size:
            assert math.isnan(got["mean"])
            continue
        want = {"mean": float(s.mean()), "std": float(s.std(ddof=1)),
                "mae": float(s.abs().mean()), "rms": math.sqrt((s * s).mean()),
                "max": float(s.abs().max())}
        for key, value in want.items():
            assert got[key] == value or (math.isnan(got[key]) and math.isnan(value)), (
                size, key)
    assert describe(pd.Series([1.0, np.nan, 3.0])) == describe([1.0, 3.0])


def _same(a, b):
    """Equal, NaN equal to NaN (summaries of failed maneuvers hold NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def test_a_summary_of_runs_is_the_summary_of_their_frame():
    prof = load_profile("paper")
    runs = [r for rs in run_jobs([Job("s", prof, "straight", 4, 3),
                                  Job("u", prof, "u-turn", 3, 3)]).values() for r in rs]
    pose = (0.0, 0.0, 0.0)
    nan = math.nan
    runs += [  # a run given up, one that hit an obstacle, a maneuver with no finished run
        RunResult("straight", 4, 3, nan, nan, nan, pose, pose, 9.0, failure="never rested"),
        RunResult("u-turn", 3, 3, nan, nan, nan, pose, pose, 2.0, failure="ERROR: contact",
                  contact=(10.0, 20.0)),
        RunResult("lane-change", 0, 3, nan, nan, nan, pose, pose, 1.0, failure="no rest")]
    for order in (None, ["u-turn", "lane-change", "straight", "left-turn"]):
        got = summarize_results(runs, order)
        assert _same(got, summarize(runs_frame(runs), order))
    assert got["u-turn"]["collisions"] == 1 and got["u-turn"]["n"] == 3
    assert got["straight"]["failed"] == [{"run": 4, "reason": "never rested"}]
    assert got["lane-change"]["n"] == 0 and math.isnan(got["lane-change"]["x_e_cm"]["mean"])
    assert got["left-turn"]["n"] == 0


def test_t_quantiles_match_the_table_and_approach_the_normal():
    assert t_975(29) == pytest.approx(2.0452)
    assert t_975(40) == pytest.approx(2.0211, abs=2e-4)
    assert t_975(1000) == pytest.approx(1.9623, abs=2e-4)


def test_one_value_has_no_spread_and_rounding_turns_nan_into_null():
    d = describe([0.5])
    assert math.isnan(d["std"]) and d["mean"] == 0.5
    assert rounded({"a": d})["a"]["std"] is None


def test_errors_are_measured_in_the_target_frame():
    target = (1000.0, 1000.0, math.pi / 2)  # heading +Y
    x_e, y_e, t_e = end_errors(target, (990.0, 1020.0, math.pi / 2 + math.radians(1)))
    assert (x_e, y_e, t_e) == pytest.approx((2.0, 1.0, 1.0))


def test_a_run_replayed_from_the_start_pose_removes_where_the_body_really_stood():
    true_start = (500.0, 200.0, 0.3)
    from robot.frames import compose

    true_end = compose(true_start, (1000.0, 5.0, 0.01))
    assert relative_end_pose((0.0, 0.0, 0.0), true_start, true_end) == pytest.approx(
        (1000.0, 5.0, 0.01))


def test_run_streams_depend_on_seed_maneuver_and_run_only():
    a = run_rng(3, "straight", 4).standard_normal(3)
    assert np.array_equal(a, run_rng(3, "straight", 4).standard_normal(3))
    assert not np.array_equal(a, run_rng(3, "straight", 5).standard_normal(3))
    assert not np.array_equal(a, run_rng(3, "u-turn", 4).standard_normal(3))
    assert not np.array_equal(a, run_rng(4, "straight", 4).standard_normal(3))


def test_results_do_not_depend_on_the_number_of_workers():
    prof = load_profile("paper")
    jobs = [Job("s", prof, "straight", 6, 11), Job("l", prof, "left-turn", 6, 11)]
    one = run_jobs(jobs, workers=1)
    two = run_jobs(jobs * 1 + [Job("u", prof, "u-turn", 10, 11)], workers=2)
    for label in ("s", "l"):
        assert [(r.run, r.x_e_cm, r.y_e_cm, r.theta_e_deg) for r in one[label]] == [
            (r.run, r.x_e_cm, r.y_e_cm, r.theta_e_deg) for r in two[label]]
        assert [r.seed for r in one[label]] == [11] * 6


def test_the_comparison_marks_cells_within_a_factor_of_two_and_checks_the_order():
    def entry(v):
        return {e: {"mae": v, "std": v / 4} for e in ("x_e_cm", "y_e_cm", "theta_e_deg")}

    summary = {n: entry(v) for n, v in zip(PAPER_ORDER, (0.2, 0.5, 0.9, 3.0), strict=True)}
    rows = cells(summary)
    assert len(rows) == 24
    straight_x = next(r for r in rows if r["maneuver"] == "straight" and r["error"] == "x_e_cm"
                      and r["stat"] == "mean")
    assert straight_x["paper"] == 0.22 and straight_x["ok"]
    assert all(order_agrees(summary).values())
    summary["straight"]["y_e_cm"]["mae"] = 10.0
    assert not order_agrees(summary)["y_e_cm.mean"]
