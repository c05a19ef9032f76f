"""SessionRecorder beyond the square: robots without telemetry (polled, and a real serial
robot behind the emulator), realtime sessions with wall_time, robots that join late, batching,
and the pure geometry (paths from the commands, trails)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from protocol.in_process import SimHandle, robot_rng
from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot
from workbench.recording.geometry import PathTracker, TrailSegments
from workbench.recording.recorder import SessionRecorder
from workbench.recording.replay import entity_table, open_recording, read_table
from workbench.runner import make_session
from workbench.session import Session

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}
SQUARE_CMDS = [c.Logon(), c.Go(1000.0, 0.0, 0.0, -200.0),
               *[c.GoRel(0.0, 1000.0, np.pi / 2, -200.0)] * 3, c.Stop(0.0, 0.0, -np.pi / 2)]


def _record(session: Session, path: Path, commands, robot_id: int = 1, **options):
    recorder = SessionRecorder.open(save=path, **options)
    recorder.attach(session)
    session.resync_clock()  # as run does: a paced session's clock starts with the commands
    try:
        session.execute((robot_id, cmd) for cmd in commands)
    finally:
        recorder.close()
    return recorder


def test_a_robot_without_telemetry_is_polled_and_recorded(tmp_path):
    prof = load_profile("ideal")
    handle = SimHandle(1, SimRobot(prof, robot_rng(0, 1), record=False))
    session = Session({1: handle}, period_s=prof.timing.control_period_s)
    path = tmp_path / "polled.rrd"
    _record(session, path, SQUARE_CMDS)
    df = read_table(path)
    x, y, theta = handle.latest().estimated
    assert len(df) > 300  # a row whenever the polled state changed
    assert df.est_x_cm.iloc[-1] == pytest.approx(x / 10, abs=1e-9)
    assert df.est_theta_deg.iloc[-1] == pytest.approx(np.degrees(theta), abs=1e-9)
    assert df.cmd_left_mm_s.isna().all()  # no wheel data without telemetry
    assert df.status.iloc[-1] == "LOGON AUTO IDLE"
    trail = entity_table(open_recording(path), "world/robots/1/trail")
    end = trail.column("LineStrips2D:strips").to_pylist()[-1][0][-1]
    assert end == pytest.approx([x / 10, y / 10], abs=1e-3)


def test_a_serial_robot_behind_the_emulator_is_recorded(tmp_path):
    serve = subprocess.Popen([sys.executable, "-c", "from workbench.cli import main; main()",
                              "robot", "serve", "--tcp", "127.0.0.1:0", "--baud", "115200"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        url = serve.stdout.readline().strip()
        assert url.startswith("socket://"), serve.stderr.read() if serve.poll() else url
        program = tmp_path / "short.cmd"
        program.write_text("GO 40 0 0 0\nSTOP 40 20 90\n")
        path = tmp_path / "serial.rrd"
        done = subprocess.run(["workbench", "run", str(program), "--robot", f"1=serial:{url}",
                               "--save", str(path), "--json"], capture_output=True, text=True,
                              timeout=120, env=ENV)
        assert done.returncode == 0, done.stderr
    finally:
        serve.terminate()
        serve.wait(timeout=10)
    report = json.loads(done.stdout)["robots"]["1"]
    df = read_table(path)
    assert len(df) > 5
    last = df.iloc[-1]
    assert last.est_x_cm == pytest.approx(report["estimated"]["x_cm"], abs=0.01)
    assert last.est_y_cm == pytest.approx(report["estimated"]["y_cm"], abs=0.01)
    assert "IDLE" in last.status.split()
    paths = open_recording(path).entity_paths
    assert {"/world/robots/1/estimate", "/world/robots/1/trail", "/world/robots/1/path",
            "/robots/1/status", "/console"} <= set(paths)


def test_a_realtime_session_carries_wall_time(tmp_path):
    import time

    session = make_session(["1=sim"], profile="ideal", seed=0, realtime=True)
    path = tmp_path / "live.rrd"
    before = time.time()
    _record(session, path, [c.Logon(), c.Go(150.0, 0.0, 0.0, 0.0)])
    after = time.time()
    table = entity_table(open_recording(path), "world/robots/1/true")
    assert "wall_time" in table.schema.names
    wall = table.column("wall_time").cast("int64").to_numpy() / 1e9
    assert before - 1 <= wall.min() and wall.max() <= after + 1
    assert np.all(np.diff(wall) >= 0)
    sim = table.column("sim_time").cast("int64").to_numpy() / 1e9
    # paced: wall time advances with simulated time
    assert (wall[-1] - wall[0]) == pytest.approx(sim[-1] - sim[0], abs=0.3)
    console = entity_table(open_recording(path), "console")
    assert "wall_time" in console.schema.names


def test_a_fast_session_has_no_wall_time(tmp_path):
    session = make_session(["1=sim"], profile="ideal", seed=0)
    path = tmp_path / "fast.rrd"
    _record(session, path, [c.Logon(), c.Go(150.0, 0.0, 0.0, 0.0)])
    table = entity_table(open_recording(path), "world/robots/1/true")
    assert "wall_time" not in table.schema.names


def test_a_robot_that_joins_later_is_recorded_too(tmp_path):
    session = make_session(["1=sim"], profile="ideal", seed=0)
    path = tmp_path / "join.rrd"
    recorder = SessionRecorder.open(save=path)
    recorder.attach(session)
    try:
        session.execute([(1, c.Logon()), (1, c.Go(300.0, 0.0, 0.0, 0.0))])
        prof = load_profile("ideal")
        session.add_robot(2, SimHandle(2, SimRobot(prof, robot_rng(0, 2))))
        session.execute([(2, c.Logon()), (2, c.Go(0.0, 300.0, np.pi / 2, 0.0))])
    finally:
        recorder.close()
    rec = open_recording(path)
    assert rec.robot_ids == [1, 2]
    df = read_table(path)
    two = df[df.robot == 2]
    assert two.est_y_cm.iloc[-1] == pytest.approx(30.0, abs=0.1)


def test_telemetry_is_sent_in_batches(tmp_path):
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = SessionRecorder.open(save=tmp_path / "b.rrd", batch_rows=256)
    calls: dict[str, int] = {}
    send = recorder.rec.send_columns

    def counting(entity, **kw):
        calls[entity] = calls.get(entity, 0) + 1
        return send(entity, **kw)

    recorder.rec.send_columns = counting
    recorder.attach(session)
    assert session.step_hooks == []  # not watched live: called when a batch is due, not a step
    try:
        session.execute((1, cmd) for cmd in SQUARE_CMDS)
    finally:
        recorder.close()
    ticks = len(session.handles[1].robot.telemetry)
    assert ticks > 800
    for entity in ("robots/1/wheels/left/command", "world/robots/1/true"):
        assert 2 <= calls[entity] <= ticks // 256 + 2  # + the rows held for the close


def test_a_live_session_sends_the_robot_while_it_drives_not_only_at_the_end(tmp_path):
    """A realtime session (what a viewer watches live) sends batches every live_flush_s of
    wall time, even with batches far larger than the drive: the viewer sees the robot move."""
    session = make_session(["1=sim"], profile="ideal", seed=0, realtime=True)
    recorder = SessionRecorder.open(save=tmp_path / "live.rrd", batch_rows=1 << 20)
    sent_at_s: list[float] = []  # the session time of each send of the true pose
    send = recorder.rec.send_columns

    def noting(entity, **kw):
        if entity == "world/robots/1/true":
            sent_at_s.append(session.now_s)
        return send(entity, **kw)

    recorder.rec.send_columns = noting
    recorder.attach(session)
    session.resync_clock()  # as `run` does: opening the recording is no part of the drive
    try:
        session.execute([(1, c.Logon()), (1, c.Stop(500.0, 0.0, 0.0))])  # 1.8 s of driving
        during = list(sent_at_s)
        end_s = session.now_s
    finally:
        recorder.close()
    assert end_s > 1.5
    assert len(during) >= 2, during  # batches went out while the robot drove
    assert during[0] < end_s - 0.5  # the first one long before the drive ended


def test_closing_detaches_and_is_safe_twice(tmp_path):
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = SessionRecorder.open(save=tmp_path / "d.rrd")
    recorder.attach(session)
    recorder.close()
    recorder.close()
    assert session.step_hooks == [] and session.listeners == []
    session.execute([(1, c.Logon()), (1, c.Go(100.0, 0.0, 0.0, 0.0))])  # still runs


def test_a_call_after_steps_comes_once_at_that_step_unless_cancelled():
    session = Session({})
    seen: list[int] = []

    def dropped(s: Session) -> None:
        seen.append(100 + s.steps)

    session.call_after(3, lambda s: seen.append(s.steps))
    session.call_after(1, lambda s: seen.append(-s.steps))
    session.call_after(2, dropped)
    session.cancel_calls(dropped)
    for _ in range(5):
        session.step()
    assert seen == [-1, 3] and session.steps == 5


def test_path_frames_follow_the_executive_through_gorel():
    session = make_session(["1=sim"], profile="ideal", seed=0)
    tracker = PathTracker()
    commands = [*SQUARE_CMDS, c.Spin(0.5), c.GoRel(5000.0, 0.0, 0.3, -4700.0)]
    for cmd in commands:
        tracker.add(cmd, (0.0, 0.0))
    session.execute((1, cmd) for cmd in commands)
    assert tracker.frame == pytest.approx(session.handles[1].robot.executive.frame)
    assert [ln.label for ln in tracker.lines] == ["GO", *["GOREL"] * 3, "STOP", "GOREL"]
    # each line ends on its frame's X axis at the exit point
    ln = tracker.lines[-1]
    fx, fy, ft = ln.frame
    ex, ey = ln.end_mm
    assert (ex - fx) * np.cos(ft) + (ey - fy) * np.sin(ft) == pytest.approx(-4700.0)
    assert -(ex - fx) * np.sin(ft) + (ey - fy) * np.cos(ft) == pytest.approx(0.0, abs=1e-9)


def test_trail_stretches_are_a_point_a_centimetre_and_end_at_the_newest():
    trail = TrailSegments(step_cm=1.0)
    xs = np.linspace(0.0, 200.0, 4001)
    first = trail.extend(xs[:2000], np.zeros(2000))
    second = trail.extend(xs[2000:], np.zeros(2001))
    last = trail.extend(np.array([200.3]), np.array([0.1]))
    assert first[0] == pytest.approx([0.0, 0.0])
    assert second[0] == pytest.approx(first[-1]) and last[0] == pytest.approx(second[-1])
    assert last[-1] == pytest.approx([200.3, 0.1])
    whole = np.concatenate([first, second[1:], last[1:]])
    assert 195 <= len(whole) <= 205
    assert trail.extend(np.array([200.3]), np.array([0.1])).shape == (0, 2)  # no move


def test_a_layout_changed_mid_session_replaces_the_old_one(tmp_path):
    from workbench.layout import Circle, Layout, Segment

    session = make_session(["1=sim"], profile="ideal", seed=0)
    session.layout = Layout("first", (Segment(1, 0, -50, 300, -50), Circle(2, 100, 80, 10)))
    path = tmp_path / "relayout.rrd"
    recorder = SessionRecorder.open(save=path)
    recorder.attach(session)
    try:
        session.execute([(1, c.Logon()), (1, c.Go(300.0, 0.0, 0.0, 0.0))])
        session.layout = Layout("second", (Segment(1, -20, 60, 200, 60),))
        session.execute([(1, c.Go(600.0, 0.0, 0.0, 0.0))])
    finally:
        recorder.close()
    rec = open_recording(path)

    def static(entity: str, column: str):
        import pyarrow as pa

        chunks = rec.store.stream().filter(content=entity).to_chunks()
        tables = [pa.Table.from_batches([ch.to_record_batch()]) for ch in chunks]
        values = [t.column(column).to_pylist()[-1] for t in tables if column in t.schema.names]
        return values[-1]

    walls = static("/world/layout/walls", "LineStrips2D:strips")
    assert walls == [[[-20.0, 60.0], [200.0, 60.0]]]
    assert static("/world/layout/pillars", "Points2D:positions") == []
    assert static("/world/layout", "layout_name") == ["second"]


@pytest.mark.parametrize("span_cm", [0.0, 3.0, 120.0, 999.0, 4321.0])
def test_a_grid_has_a_125_step_and_covers_its_area(span_cm):
    from workbench.recording.grid import Bounds, make_grid

    area = Bounds()
    area.add(np.array([[-span_cm / 3, 10.0], [span_cm * 2 / 3, 10.0 + span_cm / 2]]))
    grid = make_grid(area)
    mantissa = grid.step_cm / 10 ** np.floor(np.log10(grid.step_cm))
    assert round(mantissa, 9) in (1.0, 2.0, 5.0)
    assert grid.extent.contains(area)
    lines = max(grid.extent.x_max - grid.extent.x_min,
                grid.extent.y_max - grid.extent.y_min) / grid.step_cm
    assert 3 <= lines <= 12
    assert len(grid.labels) == len(grid.lines) - 1 == len(grid.label_xy)  # not the corner
