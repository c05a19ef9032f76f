"""The recording options of `workbench run`, `workbench replay`, bad files, SIGTERM, and the
promise that `--help`, `check` and a simulated run's `--save` load neither rerun nor pandas
(in the run's own process)."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.line_helpers import read_until
from workbench.recording.files import partial_path

ROOT = Path(__file__).resolve().parents[1]
SQUARE = ROOT / "examples" / "square.rob"
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def _workbench_process(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["workbench", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=ROOT)


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` in this process, from the repository root (a new process only
    where a signal or a kill is the point)."""
    return lambda *args: workbench_cli(*args, cwd=ROOT)


def verify(path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True,
                          text=True, timeout=60, env=ENV)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "square.rrd"
    done = _workbench_process("run", str(SQUARE), "--save", str(path), "--json")
    assert done.returncode == 0, done.stderr
    return path, json.loads(done.stdout)


def test_run_save_writes_a_verified_file_and_keeps_json_alone_on_stdout(saved):
    path, report = saved
    assert report["robots"]["1"]["status"] == ["LOGON", "AUTO", "IDLE"]
    assert verify(path).returncode == 0


def test_replay_csv_ends_at_the_pose_the_run_reported(saved, tmp_path, workbench):
    path, report = saved
    out = tmp_path / "ticks.csv"
    done = workbench("replay", str(path), "--csv", str(out))
    assert done.returncode == 0, done.stderr
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    assert int(done.stdout.split()[1]) == len(rows)
    ticks = round(report["sim_time_s"] / 0.01)
    # a row per tick, except while the robot rests unchanged (the line time of the fast
    # commands at the start): those ticks are held by the row before them
    assert ticks - 10 <= len(rows) <= ticks
    assert float(rows[-1]["time_s"]) == pytest.approx(report["sim_time_s"], abs=0.0101)
    last = rows[-1]
    true = report["robots"]["1"]["true"]
    assert float(last["true_x_cm"]) == pytest.approx(true["x_cm"], abs=0.006)
    assert float(last["true_y_cm"]) == pytest.approx(true["y_cm"], abs=0.006)
    theta = (float(last["true_theta_deg"]) + 180) % 360 - 180
    assert theta == pytest.approx(true["theta_deg"], abs=0.006)
    assert float(last["time_s"]) == pytest.approx(report["sim_time_s"])
    assert last["status"] == "LOGON AUTO IDLE"
    assert set(rows[0]) >= {"robot", "est_x_cm", "target_x_cm", "cmd_left_mm_s",
                            "sonar_range_cm", "status"}


def test_replay_prints_a_summary(saved, workbench):
    path, report = saved
    done = workbench("replay", str(path))
    assert done.returncode == 0, done.stderr
    rows, last_s = re.search(r"robot 1: (\d+) rows, sim time 0\.01 \.\. ([\d.]+) s",
                             done.stdout).groups()
    assert float(last_s) == pytest.approx(report["sim_time_s"])
    assert 800 < int(rows) <= round(report["sim_time_s"] / 0.01)
    assert "console: 8 lines" in done.stdout


@pytest.mark.parametrize("command", ["replay", "view"])
def test_missing_and_corrupt_files_give_a_message_not_a_traceback(command, tmp_path, workbench):
    missing = workbench(command, str(tmp_path / "nothing.rrd"))
    assert missing.returncode == 1
    assert "nothing.rrd: no such file" in missing.stderr
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"this is not a recording\n" * 40)
    bad = workbench(command, str(junk), *(["--screenshot", str(tmp_path / "x.png")]
                                          if command == "view" else []))
    assert bad.returncode == 1
    assert "junk.rrd: not a Rerun recording" in bad.stderr
    for done in (missing, bad):
        assert "Traceback" not in done.stderr + done.stdout


def test_save_into_a_missing_directory_fails_before_moving(tmp_path, workbench):
    done = workbench("run", str(SQUARE), "--save", str(tmp_path / "no" / "x.rrd"))
    assert done.returncode == 1
    assert "cannot save the recording: no directory" in done.stderr
    assert "Traceback" not in done.stderr


def test_connect_flag_means_the_local_viewer_and_takes_no_value(workbench):
    if _listening(9876):
        pytest.skip("a viewer listens on the default port 9876")
    done = workbench("run", str(SQUARE), "--connect", "--json")
    assert done.returncode == 1
    assert "no Rerun viewer is listening at rerun+http://127.0.0.1:9876/proxy" in done.stderr


def test_connect_to_nothing_fails_at_once_with_a_message(workbench):
    port = _free_port()
    done = workbench("run", str(SQUARE), "--connect-url", str(port))
    assert done.returncode == 1
    assert f"no Rerun viewer is listening at rerun+http://127.0.0.1:{port}/proxy" in done.stderr


def test_connect_streams_to_a_running_server_and_saves_too(tmp_path, workbench):
    from workbench.recording.view import rerun_binary

    port = _free_port()
    server = subprocess.Popen([rerun_binary(), "--serve-grpc", "--bind", "127.0.0.1",
                               "--port", str(port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=ENV)
    try:
        _wait_port(port)
        path = tmp_path / "both.rrd"
        done = workbench("run", str(SQUARE), "--connect-url",
                         f"rerun+http://127.0.0.1:{port}/proxy", "--save", str(path))
        assert done.returncode == 0, done.stderr
        assert verify(path).returncode == 0
    finally:
        server.terminate()
        server.wait(timeout=10)


def _start_driving(path: Path, *options: str) -> subprocess.Popen[str]:
    """``workbench run`` of the square, paced and recorded to ``path``, once its progress line
    (once a second) shows robot 1 30 cm along its first side (the square takes 8.4 s)."""
    proc = subprocess.Popen(["workbench", "run", str(SQUARE), "--realtime", "--save",
                             str(path), "--progress", *options], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
    assert proc.stderr is not None
    shown = read_until(proc.stderr, _along(30.0), deadline_s=60.0)
    assert shown and _along(30.0)(shown[-1]), shown
    return proc


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_run_leaves_a_whole_file_under_its_name(tmp_path, signum, workbench):
    path = tmp_path / "cut.rrd"
    proc = _start_driving(path)
    try:
        assert _wait_growth(partial_path(path), batches=2), "the recording never grew"
        assert not path.exists()  # written under the partial name until it is whole
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + signum, err  # as a shell reports a process the signal ended
    assert "interrupted" in err and "at session time" in err and str(path) in err
    assert "Traceback" not in err
    assert not partial_path(path).exists()
    assert verify(path).returncode == 0
    summary = workbench("replay", str(path))
    assert summary.returncode == 0, summary.stderr
    rows = int(summary.stdout.split("robot 1: ")[1].split()[0])
    assert 50 < rows < 842  # cut short, and the ticks up to the signal are all there


def test_a_run_killed_while_saving_over_a_good_recording_leaves_it_whole(tmp_path, saved):
    good, _ = saved
    path = tmp_path / "again.rrd"
    path.write_bytes(good.read_bytes())
    proc = _start_driving(path)
    try:
        assert _wait_growth(partial_path(path), batches=2), "the recording never grew"
        proc.kill()
    finally:
        proc.communicate(timeout=30)
    assert path.read_bytes() == good.read_bytes()
    assert verify(path).returncode == 0
    assert partial_path(path).stat().st_size > 0  # the killed run's data, for salvage


def _along(x_cm: float):  # type: ignore[no-untyped-def]
    """A test of a progress line: robot 1 is more than ``x_cm`` along x."""
    def test(line: str) -> bool:
        found = re.search(r"robot 1: x=(-?[\d.]+) cm", line)
        return found is not None and float(found.group(1)) > x_cm
    return test


def _imports_after(code: str) -> dict[str, bool]:
    probe = ("import sys, json\n" + code +
             "\nprint(json.dumps({m: m in sys.modules for m in "
             "('rerun', 'pandas', 'pyarrow')}))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=60, env=ENV, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def _run_app(args: list[str]) -> str:
    return ("from workbench.cli import _register, app\n_register()\n"
            f"try:\n    app({args!r})\nexcept SystemExit:\n    pass\n")


def test_help_loads_neither_rerun_nor_pandas():
    loaded = _imports_after(_run_app(["--help"]))
    assert loaded == {"rerun": False, "pandas": False, "pyarrow": False}


def test_check_loads_neither_rerun_nor_pandas():
    loaded = _imports_after(_run_app(["check", str(SQUARE)]))
    assert loaded == {"rerun": False, "pandas": False, "pyarrow": False}


def test_run_save_of_simulated_robots_loads_neither_rerun_nor_pandas_in_the_run(tmp_path):
    """The recording child imports rerun while the session runs; the run's own process
    never does, and the file is whole when the command returns."""
    path = tmp_path / "sq.rrd"
    loaded = _imports_after(_run_app(["run", str(SQUARE), "--save", str(path)]))
    assert loaded == {"rerun": False, "pandas": False, "pyarrow": False}
    assert verify(path).returncode == 0


def test_view_and_replay_help_load_nothing_heavy():
    loaded = _imports_after(_run_app(["view", "--help"]) + _run_app(["replay", "--help"]))
    assert loaded == {"rerun": False, "pandas": False, "pyarrow": False}


def _free_port() -> int:
    from workbench.recording.view import free_port

    return free_port()


def _wait_growth(path: Path, batches: int, timeout_s: float = 60.0) -> bool:
    """Poll until ``path`` has been seen growing ``batches`` times (the recorder is writing
    telemetry batches, so the run is under way); False at the deadline."""
    deadline = time.monotonic() + timeout_s
    sizes = {0}
    while time.monotonic() < deadline:
        size = path.stat().st_size if path.exists() else 0
        sizes.add(size)
        if len(sizes) > batches:
            return True
        time.sleep(0.05)
    return False


def _wait_port(port: int, timeout_s: float = 20.0) -> None:
    import socket

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listens on port {port}")


@pytest.mark.skipif(bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason="a display is available: --spawn would open a real window")
def test_spawn_without_a_display_says_so(tmp_path):
    env = {k: v for k, v in ENV.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if _listening(9876):
        pytest.skip("a viewer already listens on the default port 9876")
    done = subprocess.run(["workbench", "run", str(SQUARE), "--spawn"], capture_output=True,
                          text=True, timeout=120, env=env, cwd=ROOT)
    assert done.returncode == 1
    assert "cannot start the Rerun viewer: no display" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_viewer_that_goes_away_mid_run_is_an_error_but_the_file_is_whole(tmp_path):
    from workbench.recording.view import rerun_binary

    port = _free_port()
    server = subprocess.Popen([rerun_binary(), "--serve-grpc", "--bind", "127.0.0.1",
                               "--port", str(port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=ENV)
    path = tmp_path / "gone.rrd"
    try:
        _wait_port(port)
        run = subprocess.Popen(["workbench", "run", str(SQUARE), "--realtime",
                                "--connect-url", str(port), "--save", str(path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=ENV, cwd=ROOT)
        assert _wait_growth(partial_path(path), batches=5), "the recording never grew"
        server.terminate()
        server.wait(timeout=10)
        _, err = run.communicate(timeout=90)
    finally:
        for proc in (server, locals().get("run")):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
    assert run.returncode == 1
    assert "the recording could not be sent everywhere" in err
    assert "Traceback" not in err
    assert verify(path).returncode == 0


def _listening(port: int) -> bool:
    import socket

    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0
