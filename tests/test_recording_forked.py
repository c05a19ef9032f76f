"""A session recorded in a child process (``workbench.recording.forked``) holds what the
same session recorded in process holds; bad paths, a child that dies, a session's process
that dies and a failure in the child each end in one clear message and a whole file."""

from __future__ import annotations

import os
import signal
import subprocess
import time
import warnings
from pathlib import Path

import pytest

from tests.console_helpers import workbench_exe
from tests.recording_content import content_digest
from tests.saving_runs import saving_patrol
from tests.test_recording_square import ROUND3, room_around_square
from workbench.errors import RecordingError
from workbench.programs import load_program
from workbench.recording.files import partial_path
from workbench.recording.forked import BATCH_STEPS, ForkedRecorder, why_not_forked
from workbench.recording.mirror import Batch
from workbench.recording.options import recorder_from_options
from workbench.recording.recorder import SessionRecorder
from workbench.recording.server import RecordingServer
from workbench.runner import make_session

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def _record(path: Path, recorder_class, program: str, *, layout: bool, robots: int = 1,
            **options):
    """Run ``program`` (examples/) on the paper profile, recorded to ``path``."""
    session = make_session(["1=sim"] if layout else [], profile=str(ROUND3), seed=7)
    if layout:
        room = room_around_square()
        session.layout = room
        session.handles[1].robot.obstacles = room.to_obstacles()
    recorder = recorder_class.open(save=path, name=program, **options)
    recorder.attach(session)
    try:
        session.execute(load_program(ROOT / "examples" / program))
    finally:
        recorder.close()
        session.close()
    return session


@pytest.mark.parametrize(("program", "layout", "robots"), [
    ("square.rob", True, 1), ("two_robots.rob", False, 2)])
def test_a_session_recorded_in_a_child_holds_what_it_holds_recorded_in_process(
        tmp_path, program, layout, robots):
    """The square in the room (sonar, console, paths, grid) and two robots, the second
    joining mid-session: every entity's rows, times and values are those of the same
    session recorded in process with batches as often (the trail is drawn a stretch a
    batch)."""
    inline, forked = tmp_path / "inline.rrd", tmp_path / "forked.rrd"
    _record(inline, SessionRecorder, program, layout=layout,
            batch_rows=BATCH_STEPS * robots)
    _record(forked, ForkedRecorder, program, layout=layout)
    want, got = content_digest(inline), content_digest(forked)
    assert len(want) > 40
    assert got == want
    assert not partial_path(forked).exists()
    done = subprocess.run(["rerun", "rrd", "verify", str(forked)], capture_output=True,
                          text=True, timeout=60, env=ENV)
    assert done.returncode == 0, done.stderr


def test_a_path_that_cannot_be_written_is_refused_at_open_naming_it(tmp_path):
    where = tmp_path / "no-such-dir" / "x.rrd"
    with pytest.raises(RecordingError, match=r"x\.rrd: cannot save the recording: no "
                                             r"directory .*no-such-dir"):
        ForkedRecorder.open(save=where)
    again = tmp_path / "fine.rrd"  # the child is ready for the next one
    _record(again, ForkedRecorder, "square.rob", layout=True)
    assert again.stat().st_size > 100_000


def test_a_child_that_dies_mid_session_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "dies.rrd"
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = ForkedRecorder.open(save=path, batch_steps=50)
    recorder.attach(session)
    os.kill(recorder.server.pid, signal.SIGKILL)
    deadline = time.monotonic() + 30  # a process takes a while to end (its memory, threads)
    while recorder.server.alive():
        assert time.monotonic() < deadline, "the recording process did not end"
        time.sleep(0.01)
    with pytest.raises(RecordingError) as caught:
        session.execute(load_program(ROOT / "examples" / "square.rob"))
    message = str(caught.value)
    assert message.startswith(f"{path}: the recording process {recorder.server.pid} ended "
                              "(killed by signal 9)")
    assert str(partial_path(path)) in message
    recorder.close()  # stopped already: nothing more to say
    again = tmp_path / "next.rrd"  # a new child for the next recording
    _record(again, ForkedRecorder, "square.rob", layout=True)
    assert recorder.server not in RecordingServer._children  # let go: it ended
    assert all(server.pid != recorder.server.pid for server in RecordingServer._children)
    assert again.stat().st_size > 100_000


def test_a_failure_in_the_child_is_said_once_and_the_child_goes_on(tmp_path):
    """A batch the child cannot apply (rows out of order): the session hears of it at its
    close, once, and the child takes the next recording."""
    path = tmp_path / "bad.rrd"
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = ForkedRecorder.open(save=path)
    recorder.attach(session)
    session.execute(load_program(ROOT / "examples" / "square.rob"))
    telemetry = session.handles[1].telemetry()
    assert telemetry is not None
    drain = telemetry.drain()
    recorder.server.send("batch", Batch(session.now_s, drains=((1, drain),)))
    recorder.server.send("batch", Batch(session.now_s, drains=((1, drain),)))  # again
    with pytest.raises(RecordingError, match=r"bad\.rrd: the recording process failed: "
                                             r"ValueError: a telemetry drain from row 0"):
        recorder.close()
    assert partial_path(path).exists()  # what it got, left under the partial name
    again = tmp_path / "next.rrd"
    _record(again, ForkedRecorder, "square.rob", layout=True)
    assert again.stat().st_size > 100_000


def test_sessions_a_child_cannot_record_are_recorded_in_process(tmp_path, monkeypatch):
    paced = make_session(["1=sim"], profile="ideal", seed=0, realtime=True)
    bare = make_session(["1=sim"], profile="ideal", seed=0, record=False)
    plain = make_session(["1=sim"], profile="ideal", seed=0)
    assert why_not_forked(paced, viewer=False) == "the session runs on the wall clock"
    assert why_not_forked(bare, viewer=False) == "robot 1 keeps no telemetry (it is polled)"
    assert why_not_forked(plain, viewer=True) == "a viewer watches the session"
    assert why_not_forked(plain, viewer=False) is None
    save = tmp_path / "x.rrd"
    chosen = recorder_from_options(save, False, None, session=paced)
    assert isinstance(chosen, SessionRecorder)
    chosen.close()
    chosen = recorder_from_options(save, False, None, session=plain)
    assert isinstance(chosen, ForkedRecorder)
    chosen.close()
    monkeypatch.setenv("WORKBENCH_RECORDER", "inline")
    chosen = recorder_from_options(save, False, None, session=plain)
    assert isinstance(chosen, SessionRecorder)
    chosen.close()
    monkeypatch.setenv("WORKBENCH_RECORDER", "forked")
    with pytest.raises(RecordingError, match=r"x\.rrd: cannot record this session in a "
                                             r"child process \(WORKBENCH_RECORDER=forked\): "
                                             r"the session runs on the wall clock"):
        recorder_from_options(save, False, None, session=paced)


def test_an_unknown_recorder_choice_is_one_line_from_the_command(tmp_path, workbench_cli):
    done = workbench_cli("run", str(ROOT / "examples" / "square.rob"), "--save",
                         str(tmp_path / "x.rrd"), env={"WORKBENCH_RECORDER": "fork"})
    assert done.returncode != 0
    assert done.stderr.strip() == ("workbench: error: WORKBENCH_RECORDER='fork': not one of auto, "
                                   "inline, forked")
    assert not (tmp_path / "x.rrd").exists()


def test_a_run_killed_leaves_its_recording_whole_under_the_partial_name(tmp_path):
    """SIGKILL to `workbench run --save` (its recording process lives on): the file asked
    for is not written, and the partial file holds every batch sent, with its footer (rerun
    verifies it: no salvage needed)."""
    import rerun.chunk as rc

    target = tmp_path / "patrol.rrd"
    partial = partial_path(target)
    proc = saving_patrol(target, grown_bytes=2_000_000)
    (child,) = _children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    deadline = time.monotonic() + 60
    while _running(child):  # it closes the file once it sees the run gone, then ends
        assert time.monotonic() < deadline, "the recording process did not end"
        time.sleep(0.02)
    done = subprocess.run(["rerun", "rrd", "verify", str(partial)], capture_output=True,
                          text=True, timeout=60, env=ENV)
    assert done.returncode == 0, done.stderr
    store = rc.RrdReader(str(partial)).store()  # the indexed reader: it needs the footer
    assert "/world/robots/1/true" in store.schema().entity_paths()
    assert not target.exists()


def _running(pid: int) -> bool:
    """``pid`` is a process that has not ended (not a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def _children(pid: int) -> list[int]:
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


def test_a_run_whose_recording_process_dies_says_so_once_and_never_that_it_saved(tmp_path):
    """`workbench run --save` whose recording child is killed mid-run: exit 1, one line
    naming the file, the process and where the data is; no "recording saved" line, no
    traceback."""
    target = tmp_path / "patrol.rrd"
    partial = partial_path(target)
    proc = saving_patrol(target, grown_bytes=1_000_000, pipe=True)
    try:
        (child,) = _children(proc.pid)
        os.kill(child, signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, err
    assert err.strip() == (f"workbench: error: {target}: the recording process {child} ended "
                           f"(killed by signal 9) (what was recorded is in {partial})")
    assert "recording saved" not in out
    assert not target.exists()


def test_two_sessions_recorded_at_once_each_get_a_child_and_their_own_file(tmp_path):
    """Two recordings open together in one process (each child makes one at a time): each
    file holds its own session, as recorded alone."""
    sessions = [make_session(["1=sim"], profile="ideal", seed=0) for _ in range(2)]
    recorders = [ForkedRecorder.open(save=tmp_path / f"{i}.rrd") for i in range(2)]
    assert recorders[0].server is not recorders[1].server
    for session, recorder in zip(sessions, recorders, strict=True):
        recorder.attach(session)
    for session in sessions:
        session.execute(load_program(ROOT / "examples" / "square.rob"))
    for recorder in reversed(recorders):
        recorder.close()
    alone = tmp_path / "alone.rrd"
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = ForkedRecorder.open(save=alone)
    recorder.attach(session)
    session.execute(load_program(ROOT / "examples" / "square.rob"))
    recorder.close()
    assert content_digest(tmp_path / "0.rrd") == content_digest(alone)
    assert content_digest(tmp_path / "1.rrd") == content_digest(alone)


def test_a_process_forked_from_the_session_holds_no_end_of_its_children(tmp_path):
    """A process pool's worker (a fork) closes its copies of the recording children's
    sockets: else a child would not see its session's process die while the worker
    lives."""
    recorder = ForkedRecorder.open(save=tmp_path / "x.rrd")
    fd = recorder.server.conn.fileno()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the forked process reports through the pipe
        try:
            os.write(write, b"closed" if not RecordingServer._children and
                     _fd_closed(fd) else b"open")
        finally:
            os._exit(0)
    os.close(write)
    said = os.read(read, 16)
    os.close(read)
    os.waitpid(pid, 0)
    recorder.close()
    assert said == b"closed"


def _fd_closed(fd: int) -> bool:
    try:
        os.fstat(fd)
    except OSError:
        return True
    return False


def test_a_run_recorded_by_a_child_without_pandas_holds_what_one_in_process_holds(tmp_path):
    """`workbench run --save` as a user runs it: its recording child keeps pandas out (it
    starts 0.2 s sooner); the recording holds what the same run recorded in process holds
    (the square is one batch either way)."""
    files = {}
    for choice in ("auto", "inline"):
        files[choice] = tmp_path / f"{choice}.rrd"
        done = subprocess.run(
            [workbench_exe(), "run", "examples/square.rob", "--save", str(files[choice])],
            cwd=ROOT, env={**ENV, "WORKBENCH_RECORDER": choice}, capture_output=True,
            text=True, timeout=120)
        assert done.returncode == 0, done.stderr
    assert content_digest(files["auto"]) == content_digest(files["inline"])


def test_a_robot_without_telemetry_that_joins_stops_the_recording_with_one_message(tmp_path):
    """A session recorded in a child can follow only robots that keep telemetry; one that
    joins without (never so in `workbench run`) ends the recording at the next batch, the
    file named and what was recorded kept."""
    path = tmp_path / "joined.rrd"
    session = make_session(["1=sim"], profile="ideal", seed=0)
    recorder = ForkedRecorder.open(save=path, batch_steps=10)
    recorder.attach(session)
    session.handles[2] = make_session(["1=sim"], profile="ideal", seed=0,
                                      record=False).handles[1]
    with pytest.raises(RecordingError) as caught:
        for _ in range(20):
            session.step()
    assert str(caught.value) == (f"{path}: robot 2 joined without telemetry, which a "
                                 "recording in a child process cannot follow (what was "
                                 f"recorded is in {partial_path(path)})")
    recorder.close()
    assert not recorder.whole
    import rerun.chunk as rc

    deadline = time.monotonic() + 30  # the child closes it at once, footer and all
    while True:
        try:
            with warnings.catch_warnings():  # rerun warns of a file without its footer
                warnings.simplefilter("ignore")
                store = rc.RrdReader(str(partial_path(path))).store()
            break
        except (RuntimeError, ValueError):  # no footer yet, or nothing written yet
            assert time.monotonic() < deadline, "the child kept the recording open"
            time.sleep(0.05)
    assert "/world/grid" in store.schema().entity_paths()  # what came before the batch
    again = tmp_path / "next.rrd"  # the same child, free again
    _record(again, ForkedRecorder, "square.rob", layout=True)
    assert again.stat().st_size > 100_000
