"""A trial set's recording: every run's end point and errors, the traced runs' paths, the runs
that failed and why; framed views with a grid, cm and degrees apart; `replay` lists the runs
and their end errors; an interrupted save leaves nothing."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from robot.profile import load_profile
from robot.sonar import Obstacles
from trials.batch import Job, run_jobs
from trials.trial import TrialSet, summarize_runs
from workbench.recording.files import partial_path
from workbench.recording.replay import entity_table, open_recording, summary, write_csv
from workbench.recording.robot_streams import DEFAULT_BODY_CM
from workbench.recording.trial_replay import info, maneuvers, runs_table
from workbench.recording.trials import TRACED_RUNS, save_recording

WALL = Obstacles.from_shapes(segments=[(300.0, -500.0, 300.0, 500.0)])
"""Across the straight's line 30 cm from its start (mm): the sonar holds every run there."""


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    """Three u-turns, and three straights the wall holds until they are given up (after 3 s
    of simulated time, so that the fixture stays quick)."""
    prof = load_profile("paper")
    names = ("u-turn", "straight")
    jobs = [Job("u-turn", prof, "u-turn", 3, 3, record_first=3),
            Job("straight", prof, "straight", 3, 3, record_first=3, obstacles=WALL, max_s=3.0)]
    results = run_jobs(jobs, workers=1)
    runs = [r for name in names for r in results[name]]
    frame, summary = summarize_runs(runs, names)
    ts = TrialSet("paper", 3, 3, names, runs, frame, summary)
    path = tmp_path_factory.mktemp("trial") / "trial.rrd"
    save_recording(ts, path, "all")
    return ts, path


def test_the_recording_is_whole_under_its_name(trial):
    _, path = trial
    assert not partial_path(path).exists()
    done = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr


def test_replay_reads_every_run_back_with_its_errors_and_failures(trial):
    ts, path = trial
    rec = open_recording(path)
    assert maneuvers(rec) == ["u-turn", "straight"]  # the trial's order
    assert info(rec)["n"] == 3 and info(rec)["seed"] == 3 and info(rec)["profile"] == "paper"
    table = runs_table(rec)
    assert len(table) == len(ts.runs) == 6
    for r, row in zip(ts.runs, table.itertuples(), strict=True):
        assert (row.maneuver, row.run, row.finished) == (r.maneuver, r.run, r.finished)
        if r.finished:
            assert (row.x_e_cm, row.y_e_cm, row.theta_e_deg) == (r.x_e_cm, r.y_e_cm,
                                                                 r.theta_e_deg)
            assert row.end_x_cm == pytest.approx(r.true_end[0] / 10, abs=1e-12)
            assert row.end_theta_deg == pytest.approx(math.degrees(r.true_end[2]), abs=1e-9)
            assert row.failure == ""
        else:
            assert math.isnan(row.x_e_cm) and row.failure == r.failure


def test_the_summary_lists_runs_statistics_and_failures(trial):
    ts, path = trial
    text = summary(path)
    assert text.startswith(f"{path}: trial recording, 2 maneuver(s): u-turn, straight")
    assert "u-turn: 3 runs (0..2), 3 finished" in text
    assert "straight: 3 runs (0..2), 0 finished" in text
    x = np.array([r.x_e_cm for r in ts.runs_of("u-turn")])
    assert f"x_e      mean {x.mean():+.3f} cm  sd {x.std(ddof=1):.3f} cm" in text
    assert f"  run 2 failed: {ts.runs_of('straight')[2].failure}" in text
    assert "profile paper, robot sim, seed 3, n 3" in text


def test_replay_csv_of_a_trial_is_one_row_per_run(trial, tmp_path):
    import csv

    _, path = trial
    out = tmp_path / "runs.csv"
    assert write_csv(path, out) == 6
    rows = list(csv.DictReader(out.open()))
    assert [r["maneuver"] for r in rows] == ["u-turn"] * 3 + ["straight"] * 3
    assert rows[3]["finished"] == "False" and "OBSTACLE" in rows[3]["failure"]


def test_each_maneuver_has_its_traced_paths_and_a_grid_around_them(trial):
    ts, path = trial
    rec = open_recording(path)
    for name in ("u-turn", "straight"):
        traced = [r for r in ts.runs_of(name) if r.trace is not None][:TRACED_RUNS]
        trails = entity_table(rec, f"world/trials/{name}/robots/1/trail", "run")
        assert trails.column("run").to_pylist() == [r.run for r in traced]
        pts = np.concatenate([np.array(s[0]) for s in
                              trails.column("LineStrips2D:strips").to_pylist()])
        from tests.test_recording_square import _static_rows

        lines = np.array(_static_rows(rec, f"/world/trials/{name}/grid/lines",
                                      "LineStrips2D:strips"))
        # the body drawn anywhere on a trail stays inside the grid: its corners too
        reach = 0.5 * math.hypot(*DEFAULT_BODY_CM)
        lo, hi = pts.min(axis=0) - reach, pts.max(axis=0) + reach
        assert lines[..., 0].min() <= lo[0] and hi[0] <= lines[..., 0].max()
        assert lines[..., 1].min() <= lo[1] and hi[1] <= lines[..., 1].max()
    failed = entity_table(rec, "world/trials/straight/failed", "run")
    assert failed.column("Points2D:labels").to_pylist()[0] == ["run 0 failed"]
    assert entity_table(rec, "world/trials/straight/end", "run") is None  # none finished


def test_the_blueprint_frames_each_maneuver_and_splits_cm_from_degrees(trial):
    import pyarrow as pa
    import rerun.chunk as rc

    _, path = trial
    reader = rc.RrdReader(str(path))
    store = reader.store(store=reader.blueprints()[-1])
    names, bounds, contents = [], [], []
    for chunk in store.stream().to_chunks():
        t = pa.Table.from_batches([chunk.to_record_batch()])
        for col, out in (("ViewBlueprint:display_name", names),
                         ("VisualBounds2D:range", bounds),
                         ("ViewContents:query", contents)):
            if col in t.schema.names:
                out.extend(t.column(col).to_pylist())
    shown = [n[0] for n in names]
    assert "u-turn (cm, y up)" in shown and "straight (cm, y up)" in shown
    assert "End position errors x_e, y_e (cm) by run" in shown
    assert "End heading errors theta_e (deg) by run" in shown
    assert "Runs that could not finish" in shown
    assert len(bounds) == 2  # each maneuver's view framed on its own runs
    queries = [q for c in contents for q in c]
    cm = next(q for q in queries if "/errors/u-turn/x_e_cm" in q)
    assert "theta_e_deg" not in cm


def test_an_interrupted_save_leaves_no_file(trial, tmp_path, monkeypatch):
    ts, _ = trial
    path = tmp_path / "cut.rrd"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("workbench.recording.trials.log_trial_set", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_recording(ts, path, "all")
    assert not path.exists() and not partial_path(path).exists()
