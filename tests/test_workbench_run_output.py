"""What `workbench run` prints (issue 13 item 4) and how far its time and memory go (issue 14
item 1), in process."""

from __future__ import annotations

import io
import itertools
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from workbench.cli import _register, app
from workbench.progress import DriveProgress
from workbench.runner import make_session
from workbench.running import REPLIES_KEPT, Replies, carry_out
from workbench.session import LOG_KEPT

ROOT = Path(__file__).resolve().parent.parent

TWO_REPLIES = """LOGON 1
GSET 1 0 0 0
GGET 1
GO 0 0 0 50
STOP 100 0 0
GET 1
GGET 1
END
"""


def invoke(*args: str):  # type: ignore[no-untyped-def]
    _register()
    return CliRunner().invoke(app, ["run", *args])


def test_the_end_pose_is_labelled_estimated_and_true_and_they_differ_on_the_paper_profile():
    result = invoke(str(ROOT / "examples/square.rob"), "--profile", "paper")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    est = [line for line in lines if line.startswith("robot 1: estimated ")]
    true = [line for line in lines if line.startswith("robot 1: true ")]
    assert len(est) == 1 and len(true) == 1
    assert "LOGON AUTO IDLE" in est[0]
    assert est[0].split("estimated ")[1].split("  ")[0] != true[0].split("true ")[1].strip()
    assert lines[-1].startswith("session time ")


def test_each_reply_is_printed_as_the_program_reaches_it_in_text_and_json(tmp_path):
    program = tmp_path / "replies.rob"
    program.write_text(TWO_REPLIES)
    text = invoke(str(program))
    assert text.exit_code == 0, text.output
    replies = [line for line in text.stdout.splitlines() if " GET: " in line or " GGET: " in line]
    assert len(replies) == 3
    assert replies[0].startswith("t=0.") and "robot 1 GGET: x=0.0 cm y=0.0 cm" in replies[0]
    assert "robot 1 GET: " in replies[1] and "robot 1 GGET: x=100.0 cm" in replies[2]
    assert text.stdout.index(replies[2]) < text.stdout.index("robot 1: estimated")
    report = json.loads(invoke(str(program), "--json").stdout)
    assert report["ok"] is True and report["replies_total"] == 3
    first, get, last = report["replies"]
    assert (first["command"], first["frame"], first["x_cm"]) == ("GGET", "reference", 0.0)
    assert get["command"] == "GET" and get["frame"] == "path"
    assert last["x_cm"] == pytest.approx(100.0, abs=0.2)
    assert last["status"] == ["LOGON", "AUTO", "IDLE"]
    assert first["time_s"] < get["time_s"] < last["time_s"] <= report["sim_time_s"]


def test_a_polling_loop_takes_session_time_and_max_s_stops_it(tmp_path):
    program = tmp_path / "poll.rob"
    program.write_text("LOGON 1\n10 GGET 1\nGOTO 10\n")
    result = invoke(str(program), "--json", "--max-s", "5")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    assert report["ok"] is False and "still busy after 5 s" in report["error"]
    assert report["sim_time_s"] == pytest.approx(5.0, abs=0.011)
    # a GGET takes 16.5 ms at 9600 baud, so the robot's 10 ms ticks give 50 a second
    assert report["replies_total"] == pytest.approx(250, abs=2)
    times = [r["time_s"] for r in report["replies"]]
    assert all(b - a == pytest.approx(0.02, abs=1e-6) for a, b in itertools.pairwise(times))
    slow = json.loads(invoke(str(program), "--json", "--max-s", "5", "--baud", "1200").stdout)
    assert slow["replies_total"] < report["replies_total"] / 3  # 11 bytes at 1200 baud


def test_a_long_polling_session_keeps_its_log_and_replies_bounded(tmp_path):
    program = tmp_path / "poll.rob"
    program.write_text("LOGON 1\n10 GGET 1\nGOTO 10\n")
    from workbench.programs import load_program

    session = make_session([], profile="ideal", seed=0, max_s=300.0, record=False)
    replies = Replies()
    session.listeners.append(replies)
    failure = carry_out(session, load_program(program))
    assert failure is not None and "still busy after 300 s" in failure
    assert replies.total == pytest.approx(15_000, abs=2)
    assert len(replies.kept) == REPLIES_KEPT and len(session.log) == LOG_KEPT
    assert replies.kept[-1]["time_s"] == pytest.approx(300.0, abs=0.03)
    assert session.handles[1].telemetry() is None  # nothing records: no telemetry kept


def test_a_recording_says_where_it_was_saved(tmp_path):
    program = tmp_path / "replies.rob"
    program.write_text(TWO_REPLIES)
    rrd = tmp_path / "out.rrd"
    result = invoke(str(program), "--save", str(rrd))
    assert result.exit_code == 0, result.output
    assert f"recording saved to {rrd} (open it with: workbench view {rrd})" in result.stdout
    assert rrd.stat().st_size > 0
    report = json.loads(invoke(str(program), "--save", str(rrd), "--json").stdout)
    assert report["recording"] == str(rrd)


def test_progress_says_where_each_robot_is_and_what_it_does():
    session = make_session(["1=sim", "2=sim"], profile="ideal", seed=0)
    out = io.StringIO()
    shown = DriveProgress(out)
    shown(session)
    shown(session)  # within the period: nothing more
    shown.close()
    lines = out.getvalue().splitlines()
    assert lines == ["t=0.0 s  robot 1: x=0.0 cm y=0.0 cm theta=0.0 deg AUTO IDLE; "
                     "robot 2: x=0.0 cm y=0.0 cm theta=0.0 deg AUTO IDLE"]


def test_a_paced_clock_that_falls_behind_jumps_to_the_wall_clock():
    session = make_session(["1=sim"], profile="ideal", seed=0, realtime=True)
    wall = [100.0]  # the wall clock the session follows, s: moved by its sleeps and the work

    def sleep(delay_s: float) -> None:
        wall[0] += delay_s

    def slow_step(s: object) -> None:  # a step whose work takes five periods
        wall[0] += 5 * session.period_s

    session.clock, session.sleep = (lambda: wall[0]), sleep
    session.step_hooks.append(slow_step)
    session.resync_clock()
    start = wall[0]
    for _ in range(10):
        session.step()
        behind_s = (wall[0] - start) - session.now_s
        # at most the step just taken (its work) and a period of rounding behind
        assert behind_s < 6 * session.period_s + 1e-9, behind_s
    # not 10 periods but the wall's time (the last step's work comes after its clock)
    assert session.now_s >= 9 * 5 * session.period_s - 1e-9
    assert session.handles[1].robot.time_s == pytest.approx(session.now_s, abs=0.011)
