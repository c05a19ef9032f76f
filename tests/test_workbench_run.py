"""`workbench run`: the end-to-end path from a program file to the robots' end poses."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` in this process, from the repository root."""
    return lambda *args: workbench_cli(*args, cwd=ROOT)


@pytest.mark.parametrize("program", ["examples/square.rob", "examples/square.cmd"])
def test_run_json_of_the_square_ends_at_the_origin_facing_minus_90(program, workbench):
    done = workbench("run", program, "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)  # stdout holds the JSON object and nothing else
    robot = report["robots"]["1"]
    for key in ("true", "estimated"):
        pose = robot[key]
        assert abs(pose["x_cm"]) < 0.3 and abs(pose["y_cm"]) < 0.3
        assert abs(pose["theta_deg"] + 90.0) < 0.5
    assert robot["status"] == ["LOGON", "AUTO", "IDLE"]
    assert report["sim_time_s"] > 5.0


def test_run_simulates_every_robot_a_program_logs_on(workbench):
    done = workbench("run", "examples/two_robots.rob", "--json")
    assert done.returncode == 0, done.stderr
    robots = json.loads(done.stdout)["robots"]
    assert set(robots) == {"1", "2"}
    assert robots["2"]["true"]["y_cm"] == pytest.approx(100.0, abs=0.3)
    assert robots["2"]["true"]["theta_deg"] == pytest.approx(180.0, abs=0.5) or \
        robots["2"]["true"]["theta_deg"] == pytest.approx(-180.0, abs=0.5)


def test_run_with_explicit_robots_refuses_one_the_program_names_but_was_not_given(workbench):
    done = workbench("run", "examples/two_robots.rob", "--robot", "1=sim")
    assert done.returncode == 1
    assert "robot 2 is not in this session" in done.stderr
    assert "Traceback" not in done.stderr


def test_same_seed_same_paper_profile_same_end_pose_and_another_seed_differs(workbench):
    a = workbench("run", "examples/square.rob", "--json", "--profile", "paper", "--seed", "3")
    b = workbench("run", "examples/square.rob", "--json", "--profile", "paper", "--seed", "3")
    c = workbench("run", "examples/square.rob", "--json", "--profile", "paper", "--seed", "4")
    assert a.stdout == b.stdout
    assert json.loads(a.stdout)["robots"]["1"]["true"] != json.loads(c.stdout)["robots"]["1"][
        "true"]


def test_dry_run_prints_the_wire_stream_and_moves_nothing(workbench):
    done = workbench("run", "examples/square.rob", "--dry-run")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert "robot 1: GO x=1000 y=0 theta=0 e=-200" in lines
    assert lines.count("robot 1: GOREL x=0 y=1000 theta=900 e=-200") == 3
    assert "robot 1: STOP x=0 y=0 theta=-900" in lines


@pytest.mark.parametrize(("text", "expected", "ran"), [
    ("LOGON 1\nGO 1 2 3\n", "prog.rob:2:1: error: GO takes 4 parameters", False),
    ("LOGON 1\nA = 0\nB = 5 / A\n", "prog.rob:3:", True),
    ("LOGON 1\nVELOCITY 100\n", "outside 200..1000 mm/s", True),
])
def test_bad_programs_give_file_line_col_messages_and_exit_1(tmp_path, text, expected, ran,
                                                            workbench):
    path = tmp_path / "prog.rob"
    path.write_text(text)
    done = workbench("run", str(path), "--json")
    assert done.returncode == 1
    assert expected in done.stderr.replace(str(tmp_path) + "/", "")
    assert "Traceback" not in done.stderr
    if not ran:  # found before anything moved: no report
        assert done.stdout == ""
    else:  # stopped while running: the report says where the robots are, and why it failed
        report = json.loads(done.stdout)
        assert report["ok"] is False
        assert expected in report["error"].replace(str(tmp_path) + "/", "")


@pytest.mark.parametrize(("args", "expected"), [
    (["run", "nosuch.rob"], "nosuch.rob: no such program file"),
    (["run", "examples"], "examples: is a directory, not a program file"),
    (["run", "examples/square.rob", "--robot", "x=sim"], "expected N=SPEC"),
    (["run", "examples/square.rob", "--robot", "1=usb"], "SPEC must be 'sim' or 'serial:URL'"),
    (["run", "examples/square.rob", "--profile", "fast"], "unknown profile 'fast'"),
])
def test_bad_options_name_what_is_wrong(args, expected, workbench):
    done = workbench(*args)
    assert done.returncode in (1, 2)
    assert expected in done.stderr
    assert "Traceback" not in done.stderr


def test_an_endless_program_stops_at_the_session_time_limit_with_a_message(workbench):
    done = workbench("run", "examples/patrol.rob", "--max-s", "30")
    assert done.returncode == 1
    assert "still busy after 30 s" in done.stderr


def test_run_in_a_layout_from_a_named_pose_draws_on_the_room_and_its_sonar_stops_at_walls(
        tmp_path, workbench):
    done = workbench("run", "examples/room_square.rob", "--layout",
                     "examples/layouts/room.json", "--start", "start", "--json")
    assert done.returncode == 0, done.stderr
    end = json.loads(done.stdout)["robots"]["1"]
    assert abs(end["true"]["x_cm"] - 100.0) < 0.3 and abs(end["true"]["y_cm"] - 100.0) < 0.3
    assert "OBSTACLE" not in end["status"]
    # straight at the east wall (x = 500 cm) from the start pose: the sonar holds it back
    wall = tmp_path / "wall.rob"
    wall.write_text("LOGON 1\nSTOP 700 100 0\n")
    done = workbench("run", str(wall), "--layout", "examples/layouts/room.json",
                     "--start", "start", "--json", "--max-s", "20")
    assert done.returncode == 1 and "still busy" in done.stderr


def test_start_without_a_layout_is_a_usage_error(workbench):
    done = workbench("run", "examples/room_square.rob", "--start", "start")
    assert done.returncode == 2
    assert "give --layout FILE too" in done.stderr
