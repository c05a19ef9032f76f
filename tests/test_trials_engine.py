"""Trials on either engine: the lockstep kernel (batch) gives the scalar robots' runs, Table 2
to four decimals, the ablation and the plotted traces; the automatic choice; and a forced
batch engine on runs it cannot cover is one clear message."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import workbench.cli_trial  # noqa: F401  (registers `trial` on the app)
from robot.profile import load_profile
from trials.batch import Job
from trials.errors import TrialError
from trials.lockstep_runs import LOCKSTEP_FROM, split_jobs
from trials.maneuvers import MANEUVER_NAMES
from trials.simrun import TRACE_COLUMNS
from trials.stats import rounded
from trials.trial import run_trial_set
from workbench.cli import app

PAPER = load_profile("paper")
ROOT = Path(__file__).resolve().parent.parent
CORRIDOR = ROOT / "examples" / "layouts" / "corridor.json"


def _trials(engine: str, names=MANEUVER_NAMES, n: int = 30, ablation: bool = False,
            record_first: int = 0):
    return run_trial_set(PAPER, names, n, 0, ablation=ablation, record_first=record_first,
                         workers=1, engine=engine)


def test_table_2_of_the_reference_trial_is_the_same_to_four_decimals_on_both_engines():
    scalar, batch = _trials("scalar"), _trials("batch")
    assert rounded(batch.summary, 4) == rounded(scalar.summary, 4)
    for a, b in zip(scalar.runs, batch.runs, strict=True):
        assert (a.maneuver, a.run, a.time_s) == (b.maneuver, b.run, b.time_s)
        assert np.allclose([a.x_e_cm, a.y_e_cm], [b.x_e_cm, b.y_e_cm], rtol=0, atol=1e-7)
        assert abs(a.theta_e_deg - b.theta_e_deg) <= np.degrees(1e-9)
        assert np.allclose(a.true_end[:2], b.true_end[:2], rtol=0, atol=1e-6)


def test_the_ablation_and_the_plotted_traces_are_the_same_on_both_engines():
    scalar = _trials("scalar", ("u-turn",), n=6, ablation=True, record_first=2)
    batch = _trials("batch", ("u-turn",), n=6, ablation=True, record_first=2)
    assert rounded(batch.ablation, 4) == rounded(scalar.ablation, 4)
    for a, b in zip(scalar.runs, batch.runs, strict=True):
        assert (a.trace is None) == (b.trace is None)
        if a.trace is not None:
            assert set(b.trace) == set(TRACE_COLUMNS)
            for k in TRACE_COLUMNS:
                assert np.allclose(a.trace[k], b.trace[k], rtol=0, atol=1e-6), k


def test_auto_takes_the_kernel_for_a_maneuver_with_enough_runs_and_the_scalar_robots_else():
    big = Job("big", PAPER, "lane-change", LOCKSTEP_FROM, 0)
    small = Job("small", PAPER, "straight", LOCKSTEP_FROM - 1, 0)
    seen = Job("seen", PAPER, "u-turn", 100, 0, obstacles=object())  # type: ignore[arg-type]
    kernel, scalar = split_jobs([big, small, seen], "auto")
    assert [j.label for j in kernel] == ["big"]
    assert [j.label for j in scalar] == ["small", "seen"]
    assert split_jobs([big, small], "scalar") == ([], [big, small])
    assert split_jobs([big, small], "batch") == ([big, small], [])


def test_the_batch_engine_refuses_a_job_with_a_sonar_in_one_line():
    seen = Job("seen", PAPER, "u-turn", 3, 0, obstacles=object())  # type: ignore[arg-type]
    with pytest.raises(TrialError, match=r"batch engine cannot run seen: .*sonar"):
        split_jobs([seen], "batch")


def _cli(*args: str):
    return CliRunner().invoke(app, ["trial", *args])


def test_the_cli_on_the_batch_engine_prints_the_scalar_robots_statistics(tmp_path):
    batch = _cli("straight", "--n", "5", "--json", "--no-ablation", "--no-figures", "--engine",
                 "batch", "--out", str(tmp_path))
    assert batch.exit_code == 0, batch.output
    scalar = run_trial_set(PAPER, ("straight",), 5, 0, ablation=False, workers=1,
                           engine="scalar")
    assert json.loads(batch.stdout) == json.loads(json.dumps(rounded(scalar.summary, 4)))


def test_the_cli_says_in_one_line_what_the_batch_engine_cannot_run(tmp_path):
    done = _cli("straight", "--n", "2", "--no-ablation", "--engine", "batch", "--layout",
                str(CORRIDOR), "--out", str(tmp_path))
    assert done.exit_code == 1
    assert "batch engine cannot run straight" in done.output and "sonar" in done.output
    assert "Traceback" not in done.output
    bad = _cli("straight", "--n", "2", "--engine", "warp", "--out", str(tmp_path))
    assert bad.exit_code == 2 and "--engine warp: must be one of auto, scalar, batch" in bad.output
    serial = _cli("straight", "--n", "2", "--engine", "batch", "--robot", "1=serial:loop://",
                  "--out", str(tmp_path))
    assert serial.exit_code == 2 and "not simulated" in serial.output


def test_a_run_that_cannot_rest_in_time_is_recorded_failed_alike_on_both_engines():
    from trials.batch import run_jobs

    jobs = [Job("short", PAPER, "lane-change", 3, 0, record_first=1, max_s=1.5),
            Job("long", PAPER, "straight", 2, 0)]
    scalar = run_jobs(jobs, engine="scalar", workers=1)
    batch = run_jobs(jobs, engine="batch", workers=1)
    for a, b in zip(scalar["short"], batch["short"], strict=True):
        assert not a.finished and not b.finished
        assert a.failure == b.failure and "did not come to rest within 1.5 s" in b.failure
        assert a.time_s == b.time_s and np.isnan(b.x_e_cm)
        assert np.allclose(a.true_end, b.true_end, rtol=0, atol=1e-6)
        assert (a.trace is None) == (b.trace is None)
    assert all(r.finished for r in batch["long"])
