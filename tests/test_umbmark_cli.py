"""`workbench calibrate umbmark` in process: the calibrated profile, the report before and
after, Table 2 on the calibrated profile, and bad input refused in one line with nothing
written."""

from __future__ import annotations

import json
import math
import sys
import tomllib
from dataclasses import dataclass

import pytest

from robot.profile import load_profile
from workbench.cli import main


@dataclass
class Done:
    exit_code: int
    stdout: str
    stderr: str

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


def workbench(*args: str) -> Done:
    """The command line in this process, through its one error boundary (``cli.main``)."""
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    argv = sys.argv
    sys.argv = ["workbench", *args]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                pytest.raises(SystemExit) as ended:
            main()
    finally:
        sys.argv = argv
    code = ended.value.code
    return Done(code if isinstance(code, int) else 0 if code is None else 1, out.getvalue(),
                err.getvalue())


def calibrate(*args: str) -> Done:
    return workbench("calibrate", "umbmark", *args)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """One small calibration of the paper robot: a 2 m square, 2 runs each way."""
    where = tmp_path_factory.mktemp("umbmark")
    out = where / "cal.toml"
    done = calibrate("--out", str(out), "--reports", str(where / "rep"), "--side", "200",
                     "--n", "2", "--table2-n", "3", "--seed", "1")
    assert done.exit_code == 0, done.output
    return where, out, done.output


def test_the_calibrated_profile_corrects_the_odometry_and_keeps_the_true_body(calibrated):
    where, out, _ = calibrated
    paper, cal = load_profile("paper"), load_profile(out)
    assert cal.true_geometry == paper.true_geometry  # [plant]: the body it was
    assert cal.errors == paper.errors and cal.measurement == paper.measurement
    g, e = cal.geometry, paper.errors
    # the wheels' believed ratio moves the way the body's differ (the refitted paper robot's
    # left wheel is the larger: a negative mismatch)
    assert math.copysign(1.0, g.mm_per_pulse_right - g.mm_per_pulse_left) == math.copysign(
        1.0, e.diameter_mismatch)
    assert g.mm_per_pulse_left + g.mm_per_pulse_right == pytest.approx(2.0)  # the mean kept
    # the turns: a wheelbase of 199.65 mm turns the body 0.17% too far, wheels that roll
    # 0.51% small turn it 0.51% short: the robot must believe a wider wheelbase
    turns = (200.0 + e.wheelbase_error_mm) / (200.0 * (1.0 + e.scale_error))
    assert turns > 1.0 and g.wheelbase_mm > 200.0
    numbers = json.loads((where / "rep" / "umbmark-cal.json").read_text())
    assert numbers["corrected"]["wheelbase_mm"] == g.wheelbase_mm
    assert numbers["found"]["e_d"] == pytest.approx(g.mm_per_pulse_right / g.mm_per_pulse_left)
    text = out.read_text()
    assert text.startswith("# Odometry calibrated by UMBmark")
    assert "workbench calibrate umbmark --robot 1=sim --profile paper --side 200 --n 2 " \
           "--seed 1 --table2-n 3 --out" in text
    assert "[fit]" not in tomllib.loads(text)


def test_the_report_has_both_tests_the_derivation_and_table_2_before_and_after(calibrated):
    where, _, output = calibrated
    rep = where / "rep"
    assert {p.name for p in rep.iterdir()} == {f"umbmark-cal.{s}" for s in
                                               ("md", "html", "json", "png", "svg")}
    numbers = json.loads((rep / "umbmark-cal.json").read_text())
    before, after = numbers["before"], numbers["after"]
    assert after["e_max_syst_cm"] < before["e_max_syst_cm"]
    assert len(before["cw"]["runs"]) == len(after["ccw"]["runs"]) == 2
    assert numbers["systematic"]["after_e_max_syst_cm"] < \
        numbers["systematic"]["before_e_max_syst_cm"] / 2
    cells = numbers["table2"]
    assert len(cells) == 24
    lane_y = next(c for c in cells if (c["maneuver"], c["error"], c["stat"]) ==
                  ("lane-change", "y_e_cm", "mean"))
    assert lane_y["after"] < lane_y["before"] / 2  # unequal wheels drove it
    md = (rep / "umbmark-cal.md").read_text()
    for part in ("## Return position errors", "## What the test found",
                 "## The corrected odometry", "## Table 2 after calibration", "## Every run",
                 "![return position errors"):
        assert part in md
    assert md.count(" | shrinks |") + md.count(" | grows |") + md.count(" | same |") == 24
    assert "E_max,syst" in output and "calibrated profile:" in output
    assert f"{rep / 'umbmark-cal.md'}" in output


def test_table_2_and_its_ablation_run_on_the_calibrated_profile(calibrated):
    """What `workbench trial all --profile calibrated.toml` runs (the library, without its
    figures): every maneuver, and an ablation whose diameter row is the residual of the
    calibrated wheels. (Its wheelbase row is no residual to shrink: the calibrated wheelbase
    also makes up for the wheels' scale error, which has its own row; docs/calibration.md.)"""
    from trials.maneuvers import MANEUVER_NAMES
    from trials.paper import cells
    from trials.trial import run_trial_set

    where, out, _ = calibrated
    paper, cal = load_profile("paper"), load_profile(out)
    before, after = (run_trial_set(p, MANEUVER_NAMES, 3, 1, record_first=0)
                     for p in (paper, cal))
    assert set(after.summary) == set(MANEUVER_NAMES)
    assert all(after.summary[m]["n"] == 3 for m in MANEUVER_NAMES)
    # the report's Table 2 before and after are these trials' cells (--table2-n 3, seed 1)
    reported = json.loads((where / "rep" / "umbmark-cal.json").read_text())["table2"]
    for phase, trial in (("before", before), ("after", after)):
        assert [c[phase] for c in reported] == pytest.approx(
            [c["ours"] for c in cells(trial.summary)], rel=1e-12, abs=1e-12)
    assert after.record is not None and after.record.sample is None  # fitted to nothing
    was = before.ablation["diameter"]["lane-change"]["y_e_cm"]["rms"]
    now = after.ablation["diameter"]["lane-change"]["y_e_cm"]["rms"]
    assert now < was / 2, (was, now)


@pytest.mark.parametrize(("args", "message"), [
    (["--n", "1"], "--n 1: UMBmark needs at least 2 runs each way"),
    (["--side", "5"], "--side 5: the square's side must be between 20 and 3000 cm"),
    (["--side", "nan"], "--side nan: the square's side must be between"),
    (["--start", "dock"], "--start 'dock' names a layout pose: give --layout FILE too"),
    (["--table2-n", "-1"], "--table2-n -1: must be a whole number 0 or more"),
    (["--engine", "fast"], "--engine fast: must be one of auto, scalar, batch"),
    (["--engine", "batch", "--robot", "1=serial:/dev/null"],
     "--engine batch: the kernel simulates robots; --robot 1=serial:/dev/null is not"),
])
def test_bad_options_are_refused_in_one_line_before_anything_runs(tmp_path, args, message):
    out = tmp_path / "cal.toml"
    done = calibrate("--out", str(out), "--reports", str(tmp_path / "rep"), *args)
    assert done.exit_code in (1, 2)
    assert message in done.output and "Traceback" not in done.output
    assert not out.exists() and not (tmp_path / "rep").exists()


@pytest.mark.parametrize("name", ["cal.txt", "folder", "missing/cal.toml"])
def test_an_output_that_cannot_be_a_profile_file_is_refused(tmp_path, name):
    (tmp_path / "folder").mkdir()
    done = calibrate("--out", str(tmp_path / name), "--reports", str(tmp_path / "rep"))
    assert done.exit_code == 2 and f"--out {tmp_path / name}" in done.output
    assert not (tmp_path / "rep").exists()


def test_a_square_that_does_not_fit_the_layout_is_refused_naming_what_it_meets(tmp_path):
    layout = tmp_path / "room.json"
    layout.write_text(json.dumps({
        "format": "workbench-layout", "version": 1, "units": "cm",
        "items": [{"id": 1, "type": "pose", "name": "start", "x_cm": 0.0, "y_cm": 0.0,
                   "theta_deg": 0.0},
                  {"id": 2, "type": "circle", "x_cm": 200.0, "y_cm": 430.0,
                   "radius_cm": 10.0}]}))  # 20 cm above the counter-clockwise square's top
    out = tmp_path / "cal.toml"
    done = calibrate("--out", str(out), "--reports", str(tmp_path / "rep"), "--layout",
                     str(layout), "--n", "2")
    assert done.exit_code == 1
    assert "the counter-clockwise square from pose 'start' passes" in done.output
    assert "item #2 (circle)" in done.output and "a smaller --side or another --start" in \
        done.output
    assert not out.exists() and not (tmp_path / "rep").exists()


def test_more_runs_than_the_wheels_hold_steady_warn_before_the_runs(tmp_path):
    import dataclasses

    from robot.profile_text import profile_toml
    from trials.umbmark.runs import square_metres

    paper = load_profile("paper")
    worn = dataclasses.replace(paper, name="worn", errors=dataclasses.replace(
        paper.errors, wear_per_m=1e-4))
    (tmp_path / "worn.toml").write_text(profile_toml(worn))
    metres = square_metres(worn, 20.0)
    assert 1.2 < metres < 1.6  # 4 sides of 20 cm and 4 quarter turns of the wheels
    done = calibrate("--out", str(tmp_path / "cal.toml"), "--reports", str(tmp_path), "--side",
                     "20", "--n", "30", "--table2-n", "0", "--profile",
                     str(tmp_path / "worn.toml"))
    assert done.exit_code == 0, done.output
    change = 100 * 1e-4 * 59 * metres  # worn before the last run, none before the first
    assert done.stderr.splitlines()[0] == (
        "workbench: warning: --n 30: the test's 60 runs wear the wheels of profile 'worn' by "
        f"{change:.2f}% of their mm per pulse from the first run to the last, more than the "
        "0.5% within which the robot holds steady: the calibration measures their average")
    quiet = calibrate("--out", str(tmp_path / "cal2.toml"), "--reports", str(tmp_path),
                      "--side", "20", "--n", "30", "--table2-n", "0")
    assert "warning" not in quiet.stderr  # the paper robot's rings hold for 60 squares
    assert "Table 2" not in done.stdout  # skipped
