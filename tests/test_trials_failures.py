"""A run that cannot finish is recorded as failed, with its number and why; the trial goes on,
the statistics leave it out and the report counts and lists it."""

from __future__ import annotations

import math
from pathlib import Path

from robot.profile import load_profile
from robot.sonar import Obstacles
from trials.maneuvers import load_maneuver
from trials.report import build_document, verdict_line, write_reports
from trials.report_figures import figure_captions
from trials.simrun import run_sim
from trials.trial import run_trial_set

WALL = Obstacles.from_shapes(segments=[(300.0, -500.0, 300.0, 500.0)])
"""A wall across the straight's line 30 cm from the start (mm): the sonar holds the robot."""


def test_a_run_held_by_an_obstacle_is_recorded_as_failed_not_raised():
    run = run_sim(load_profile("paper"), load_maneuver("straight"), 0, 4, record=True,
                  obstacles=WALL, max_s=8.0)
    assert not run.finished and run.run == 4
    assert "did not come to rest within 8 s" in (run.failure or "")
    assert "OBSTACLE" in (run.failure or "")
    assert all(math.isnan(v) for v in (run.x_e_cm, run.y_e_cm, run.theta_e_deg))
    assert run.true_end[0] < 300.0  # where it was given up: short of the wall
    assert run.trace is not None  # its path so far is kept


def test_the_trial_goes_on_and_the_report_counts_and_lists_the_failures(tmp_path: Path):
    ts = run_trial_set(load_profile("paper"), ["straight", "u-turn"], 3, 0, ablation=False,
                       workers=1, obstacles={"straight": WALL}, max_s=8.0)
    assert [r.run for r in ts.failures] == [0, 1, 2]
    assert {r.maneuver for r in ts.failures} == {"straight"}
    assert ts.summary["straight"]["n"] == 0 and ts.summary["u-turn"]["n"] == 3
    assert [f["run"] for f in ts.summary["straight"]["failed"]] == [0, 1, 2]
    assert all("did not come to rest within 8 s" in (r.failure or "") for r in ts.failures)
    assert ts.summary["u-turn"]["failed"] == []
    assert math.isnan(ts.summary["straight"]["x_e_cm"]["mean"])
    assert ts.summary["u-turn"]["x_e_cm"]["std"] > 0
    assert "6 not measured" in verdict_line(ts)
    assert "held out" in verdict_line(ts)  # a layout's runs are not the fit's data

    from trials.document import to_markdown

    md = to_markdown(build_document(ts, "all", "trial-x"))
    assert "3 of 6 failed (listed below)" in md
    assert "## Failed runs" in md and "| straight | 2 | the robot did not come to rest" in md
    shown = [src for src, _ in figure_captions(ts, "trial-x")]
    assert "trial-x-straight-deviation.png" not in shown  # no finished path to draw
    assert "trial-x-u-turn-deviation.png" in shown
    files = write_reports(ts, tmp_path, "x")
    csv = (tmp_path / "trial-x.csv").read_text().splitlines()
    assert csv[0].endswith(",failure,contact_x_cm,contact_y_cm")
    assert csv[1].startswith("straight,0,0,,,,") and "OBSTACLE" in csv[1]
    assert csv[1].endswith(",,")  # held back by an obstacle, it hit none
    assert csv[4].startswith("u-turn,0,0,") and csv[4].endswith(",,,")
    assert all(f.is_file() for f in files)
