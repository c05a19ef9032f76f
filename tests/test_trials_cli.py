"""`workbench trial`: JSON shape, files written, the printed table, errors, the recording.

In process (the ``workbench_cli`` fixture, through the console script's entry point) but
where a terminal is the point: the progress bar.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MEASURES = {"mean", "std", "mae", "rms", "max", "ci95"}


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` run from the repository root: the finished command."""

    def run(*args: str, input: str | None = None) -> subprocess.CompletedProcess[str]:
        return workbench_cli(*args, cwd=ROOT, input=input)

    return run


def test_json_prints_one_object_keyed_by_maneuver_with_the_six_measures(tmp_path, workbench):
    done = workbench("trial", "all", "--n", "3", "--seed", "5", "--json", "--no-ablation",
                     "--no-figures", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert list(report) == ["straight", "left-turn", "u-turn", "lane-change"]
    for entry in report.values():
        assert entry["n"] == 3 and entry["failed"] == [] and entry["collisions"] == 0
        assert set(entry) == {"n", "failed", "collisions", "x_e_cm", "y_e_cm", "theta_e_deg"}
        for err in ("x_e_cm", "y_e_cm", "theta_e_deg"):
            assert set(entry[err]) == MEASURES
            lo, hi = entry[err]["ci95"]
            assert lo <= entry[err]["mean"] <= hi
            assert entry[err]["mae"] <= entry[err]["max"]
    assert "runs" not in done.stderr  # no progress bar with --json
    # --no-figures: the text files and no picture, and the report says why it has none
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "trial-all.csv", "trial-all.html", "trial-all.json", "trial-all.md"]
    md = (tmp_path / "trial-all.md").read_text()
    assert "## Figures\n\nNot drawn: the trial ran with `--no-figures`" in md
    assert ".png" not in md and ".png" not in (tmp_path / "trial-all.html").read_text()
    assert json.loads((tmp_path / "trial-all.json").read_text()) == json.loads(
        json.dumps(report))


def test_the_same_seed_gives_the_same_numbers_and_another_seed_others(tmp_path, workbench):
    args = ("trial", "straight", "--n", "4", "--json", "--no-ablation", "--no-figures",
            "--out", str(tmp_path))
    a = json.loads(workbench(*args, "--seed", "7").stdout)
    c = json.loads(workbench(*args, "--seed", "8").stdout)
    # the same seed again, run by the library in this process without a pool (no figures
    # drawn a second time): the very numbers the command printed
    from robot.profile import load_profile
    from trials.report import summary_json
    from trials.trial import run_trial_set

    again = run_trial_set(load_profile("paper"), ["straight"], 4, 7, profile_name="paper",
                          ablation=False, workers=1)
    b = json.loads(json.dumps(summary_json(again)))
    assert a == b and a != c


def test_a_trial_prints_the_table_and_says_where_the_reports_are(tmp_path, workbench):
    done = workbench("trial", "lane-change", "--n", "4", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "lane-change" in out and "/1.8" in out and "/4" in out  # the paper's values
    for name in ("trial-lane-change.md", "trial-lane-change.html", "trial-lane-change.csv",
                 "trial-lane-change-endpoints.png", "trial-lane-change-deviation.png",
                 "trial-lane-change-errors.png", "trial-lane-change-table2.png"):
        assert (tmp_path / name).is_file(), name
        assert str(tmp_path / name) in out
        if name.endswith(".png"):  # an SVG beside every PNG
            assert (tmp_path / name).with_suffix(".svg").read_text().startswith("<?xml")
    assert (tmp_path / "trial-lane-change.png").exists() is False
    assert "runs" not in done.stderr  # stdout is not a terminal: no progress bar
    md = (tmp_path / "trial-lane-change.md").read_text()
    assert "Ablation" in md and "| diameter |" in md and "1.8 " in md
    assert "Regenerate with: `workbench trial lane-change --n 4 --seed 0`" in md
    assert "**held out**: the profile `paper` was fitted to paper Table 2 on data seeds 100" in md
    assert (tmp_path / "trial-lane-change-endpoints.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import re  # the terminal ends with the verdict

    assert re.fullmatch(r"\d of 6 cells within x2, \d within x1\.25 \(held out: .*\)",
                        out.splitlines()[-1])
    assert "warning" not in done.stderr  # 4 runs: the wear model holds the robot steady


def test_more_runs_than_the_wear_model_holds_steady_warn_before_the_runs(tmp_path):
    from typer.testing import CliRunner

    import workbench.cli_trial  # noqa: F401  (registers `trial`)
    from robot.profile import PROFILE_DIR, load_profile
    from trials.wearplan import trial_forecast
    from workbench.cli import app

    text = (PROFILE_DIR / "paper.toml").read_text()
    soft = tmp_path / "soft.toml"  # rings that wear 2500 times faster than the paper's
    soft.write_text(text.replace("wear_per_m = 4e-07 ", "wear_per_m = 1e-03 "))
    f = trial_forecast(load_profile(soft), ("straight",), 15)
    assert not f.steady and f.steady_runs is not None and f.steady_runs < 15
    done = CliRunner().invoke(app, ["trial", "straight", "--n", "15", "--seed", "1", "--json",
                                    "--no-ablation", "--no-figures", "--out", str(tmp_path),
                                    "--profile", str(soft)])
    assert done.exit_code == 0, done.stderr
    first = done.stderr.splitlines()[0]
    assert first.startswith(f"workbench: warning: --n 15: the wheels of profile 'paper' lose "
                            f"{100 * f.change:.2f}% of their mm per pulse from the first run "
                            "to the last (wear_per_m 0.001)")
    assert f"holds steady (up to {f.steady_runs} runs per maneuver)" in first
    assert json.loads(done.stdout)["straight"]["n"] == 15  # it warns, and runs
    md = (tmp_path / "trial-straight.md").read_text()
    assert (f"more than the 0.5% within which it holds steady (up to {f.steady_runs} runs of "
            "each)") in md
    assert "**held out**" in md  # seed 1 was not the fit's


def test_an_unknown_maneuver_is_one_line_on_stderr_and_exit_1(tmp_path, workbench):
    done = workbench("trial", "zigzag", "--n", "2", "--out", str(tmp_path))
    assert done.returncode == 1
    assert done.stderr.strip().startswith("workbench: error: unknown maneuver 'zigzag'")
    assert "Traceback" not in done.stderr


def test_a_bad_profile_and_a_bad_robot_spec_are_reported_not_raised(tmp_path, workbench):
    done = workbench("trial", "straight", "--n", "2", "--profile", "nope", "--out",
                     str(tmp_path))
    assert done.returncode == 1 and "unknown profile 'nope'" in done.stderr
    done = workbench("trial", "straight", "--robot", "1=tcp", "--out", str(tmp_path))
    assert done.returncode == 2 and "SPEC must be" in done.stderr


def test_save_writes_a_recording_with_every_run_on_the_run_timeline(tmp_path, workbench):
    import pyarrow as pa
    import rerun.chunk as rc

    rrd = tmp_path / "t.rrd"
    done = workbench("trial", "u-turn", "--n", "3", "--no-ablation", "--no-figures", "--out",
                     str(tmp_path), "--save", str(rrd))
    assert done.returncode == 0, done.stderr
    store = rc.RrdReader(str(rrd)).store()
    paths = store.schema().entity_paths()
    assert "/world/trials/u-turn/robots/1/true" in paths and "/errors/u-turn/x_e_cm" in paths
    def on_runs(entity: str) -> pa.Table:  # the rows on the run timeline (not the styles)
        tables = [pa.Table.from_batches([c.to_record_batch()])
                  for c in store.stream().filter(content=entity).to_chunks()]
        return pa.concat_tables([t for t in tables if "run" in t.schema.names])

    assert sorted(on_runs("/errors/u-turn/x_e_cm").column("run").to_pylist()) == [0, 1, 2]
    tbl = on_runs("/world/trials/u-turn/robots/1/true")
    assert set(tbl.column("run").to_pylist()) == {0, 1, 2} and tbl.num_rows > 300


def test_on_the_emulator_the_end_pose_is_read_through_its_true_pose_query(tmp_path, workbench):
    serve = subprocess.Popen(
        [sys.executable, "-c", "from workbench.cli import main; main()", "robot", "serve",
         "--tcp", "127.0.0.1:0", "--profile", "ideal", "--baud", "115200", "--dialect",
         "checked"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = serve.stdout.readline().strip()
        assert url.startswith("socket://")
        done = workbench("trial", "straight", "--n", "1", "--robot", f"1=serial:{url}",
                         "--json", "--no-figures", "--out", str(tmp_path), "--dialect",
                         "checked")
    finally:
        serve.terminate()
        serve.wait(timeout=10)
    assert done.returncode == 0, done.stderr
    entry = json.loads(done.stdout)["straight"]
    assert entry["n"] == 1  # no prompt was needed: the emulator told its true pose
    assert abs(entry["x_e_cm"]["mean"]) < 0.3 and abs(entry["y_e_cm"]["mean"]) < 0.3
    import csv

    with (tmp_path / "trial-straight.csv").open() as f:
        (row,) = list(csv.DictReader(f))
    assert row["seed"] == "" and row["failure"] == ""  # no seed of ours drove that robot
    md = (tmp_path / "trial-straight.md").read_text()
    assert "Profile: unknown: a robot behind a port does not report its profile." in md
    assert "Seed: none" in md and "profile `paper`" not in md and "placement error" not in md
    assert "Placement: none: the robot (the emulator) is not put down again" in md
    assert "answers the true-pose query `Y`: yes" in md
    assert ("Regenerate with: `workbench trial straight --n 1 --robot "
            f"1=serial:{url} --dialect checked`") in md


def test_a_terminal_gets_a_progress_bar_on_stderr(tmp_path):
    import os
    import pty

    master, slave = pty.openpty()
    try:
        done = subprocess.run(
            [sys.executable, "-c", "from workbench.cli import main; main()", "trial",
             "straight", "--n", "3", "--no-ablation", "--no-figures", "--out", str(tmp_path)],
            cwd=ROOT, stdout=slave, stderr=subprocess.PIPE, text=True, timeout=120)
        os.set_blocking(master, False)
        shown = os.read(master, 65536).decode()
    finally:
        os.close(slave)
        os.close(master)
    assert done.returncode == 0, done.stderr
    assert "trial" in done.stderr and "3/3 runs" in done.stderr  # rich's bar
    assert "straight" in shown  # the table went to the terminal
    assert "figures: not drawn (--no-figures)" in shown


def test_a_robot_without_the_true_pose_query_asks_for_the_typed_end_pose(tmp_path, workbench):
    serve = subprocess.Popen(
        [sys.executable, "-c", "from workbench.cli import main; main()", "robot", "serve",
         "--tcp", "127.0.0.1:0", "--profile", "ideal", "--baud", "115200", "--no-truth"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = serve.stdout.readline().strip()
        done = workbench("trial", "straight", "--n", "1", "--robot", f"1=serial:{url}",
                         "--json", "--no-figures", "--out", str(tmp_path),
                         input="\nnot a pose\n45.2 0.1 0.5\n")
    finally:
        serve.terminate()
        serve.wait(timeout=10)
    assert done.returncode == 0, done.stderr
    entry = json.loads(done.stdout)["straight"]  # stdout: the JSON and nothing else
    assert done.stdout.startswith("{")
    assert (entry["x_e_cm"]["mean"], entry["y_e_cm"]["mean"], entry["theta_e_deg"]["mean"]) == (
        0.2, 0.1, 0.5)
    assert "put robot 1 on the start pose" in done.stderr
    assert "not a number in 'not a pose'" in done.stderr  # asked again
