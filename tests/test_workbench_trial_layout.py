"""`workbench trial --layout`: maneuvers put down in a room, seen by the sonar, drawn."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from robot.frames import compose
from tests.test_workbench_run import ROOT
from workbench.layout import load
from workbench.trial_layout import maneuver_rooms, placement

CORRIDOR = str(ROOT / "examples" / "layouts" / "corridor.json")


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` in this process, from the repository root."""
    return lambda *args: workbench_cli(*args, cwd=ROOT)


def test_a_maneuver_starts_at_the_layout_pose_and_the_room_is_seen_in_its_frame():
    layout, places, seen = maneuver_rooms(Path(CORRIDOR), None, ["straight"])
    start = layout.pose("start")
    t = places["straight"]
    assert t == pytest.approx((start.x_cm * 10, start.y_cm * 10, math.radians(start.theta_deg)))
    # the corridor's near wall y = 0 lies 1 m to the right of a robot starting mid-corridor
    walls = seen["straight"].segments
    assert any(abs(y0 + 1000.0) < 1e-6 and abs(y1 + 1000.0) < 1e-6 for _, y0, _, y1 in walls)


def test_placement_undoes_a_maneuver_start_that_is_not_the_origin():
    layout = load(CORRIDOR)
    t = placement(layout, "goal", (100.0, 0.0, math.pi / 2))
    goal = layout.pose("goal")
    # the maneuver's start pose, carried by T, lands on the layout pose
    assert compose(t, (100.0, 0.0, math.pi / 2)) == pytest.approx(
        (goal.x_cm * 10, goal.y_cm * 10, math.radians(goal.theta_deg)))


def test_a_trial_in_the_corridor_runs_and_records_the_room(tmp_path, workbench):
    rrd = tmp_path / "t.rrd"
    done = workbench("trial", "straight", "--n", "3", "--no-ablation", "--no-figures", "--json",
                     "--layout", CORRIDOR, "--out", str(tmp_path), "--save", str(rrd))
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["straight"]["n"] == 3
    import rerun.chunk as rc

    paths = rc.RrdReader(str(rrd)).store().schema().entity_paths()
    assert "/world/trials/straight/layout/walls" in paths
    assert "/world/trials/straight/layout/pillars" in paths


def test_a_pillar_in_the_way_fails_the_run_with_its_number_and_the_trial_reports_it(
        tmp_path, workbench):
    done = workbench("trial", "lane-change", "--n", "1", "--no-ablation", "--no-figures",
                     "--layout", CORRIDOR, "--out", str(tmp_path))
    assert done.returncode == 1  # nothing of the lane change was measured
    assert "warning: lane-change run 0 failed and is left out: the robot did not come to rest" \
        in done.stderr and "OBSTACLE" in done.stderr
    assert done.stderr.splitlines()[-1].startswith(
        "workbench: error: no run of lane-change finished")
    assert "Traceback" not in done.stderr
    md = (tmp_path / "trial-lane-change.md").read_text()  # the reports are written anyway
    assert "## Failed runs" in md and "| lane-change | 0 | the robot did not come to rest" in md
    assert "--layout" in md and "**held out**" in md
    assert done.stdout.splitlines()[-1].startswith("0 of 6 cells within x2, 0 within x1.25, "
                                                   "6 not measured")


def test_start_without_layout_is_a_usage_error(tmp_path, workbench):
    done = workbench("trial", "straight", "--n", "1", "--start", "dock", "--out", str(tmp_path))
    assert done.returncode == 2 and "give --layout FILE too" in done.stderr
