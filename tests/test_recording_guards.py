"""The checks before a recording goes anywhere or is read from anywhere: a viewer URL that is
malformed or answered by something that is not a viewer, a file name that looks like an
option, a second run saving to the same name, a device instead of a file, a headless viewer
without a Vulkan driver. Each is one line, at once."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest

from workbench.errors import RecordingError
from workbench.recording.files import AtomicRecordingFile, check_readable, partial_path
from workbench.recording.sinks import check_viewer, connect_url, grpc_address, viewer_at

ROOT = Path(__file__).resolve().parents[1]
SQUARE = ROOT / "examples" / "square.rob"
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


class Listener:
    """A TCP server on 127.0.0.1 that is not a viewer: it accepts, reads and keeps quiet
    (``reply`` bytes are written back first when given, as a web server would)."""

    def __init__(self, reply: bytes = b"") -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        self.reply = reply
        self.received = b""
        self._open: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self._open.append(conn)
            try:  # close() may close conn at any point of this: that ends it too
                if self.reply:
                    conn.sendall(self.reply)
                conn.settimeout(0.1)
                while chunk := conn.recv(65536):
                    self.received += chunk
            except OSError:
                pass

    def close(self) -> None:
        for conn in self._open:
            conn.close()
        self.sock.close()


@pytest.mark.parametrize("reply", [b"", b"HTTP/1.1 400 Bad Request\r\n\r\n"])
def test_a_port_taken_by_something_else_is_refused_within_seconds(reply):
    server = Listener(reply)
    try:
        url = f"rerun+http://127.0.0.1:{server.port}/proxy"
        start = time.monotonic()
        with pytest.raises(RecordingError, match="something that is not a Rerun viewer "
                                                 "listens at"):
            check_viewer(url)
        assert time.monotonic() - start < 10  # a bound, not a speed: it used to hang for good
        assert viewer_at("127.0.0.1", server.port) == "other"
    finally:
        server.close()


def test_run_connect_to_a_foreign_listener_sends_it_nothing_of_the_session(workbench_cli):
    server = Listener()
    try:
        done = workbench_cli("run", str(SQUARE), "--connect-url", str(server.port))
        code, _, err = done.returncode, done.stdout, done.stderr
    finally:
        server.close()
    assert code == 1
    assert err.splitlines() == [
        f"workbench: error: something that is not a Rerun viewer listens at "
        f"rerun+http://127.0.0.1:{server.port}/proxy (it did not answer as a gRPC server); "
        "nothing was sent to it"]
    assert b"robot" not in server.received and len(server.received) < 100  # the probe only


def test_a_real_viewer_answers_the_probe(tmp_path):
    from workbench.recording.view import free_port, rerun_binary

    port = free_port()
    server = subprocess.Popen([rerun_binary(), "--serve-grpc", "--bind", "127.0.0.1",
                               "--port", str(port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=ENV)
    try:
        deadline = time.monotonic() + 30
        while viewer_at("127.0.0.1", port) != "viewer":
            assert server.poll() is None and time.monotonic() < deadline
            time.sleep(0.1)
        check_viewer(f"rerun+http://127.0.0.1:{port}/proxy")  # no error
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.mark.parametrize("url,words", [
    ("http://[::1", "not a URL"),
    ("rerun+http://127.0.0.1:99999/proxy", "the port is not a number in 1..65535"),
    ("70000", "port 70000 is not in 1..65535"),
    ("ftp://host:21", "scheme 'ftp' is not rerun+http"),
    ("rerun+http://:9876/proxy", "no host"),
])
def test_a_malformed_connect_url_is_one_line(url, words, workbench_cli):
    with pytest.raises(RecordingError, match=re.escape(words)):
        grpc_address(url)
    done = workbench_cli("run", str(SQUARE), "--connect-url", url)
    code, _, err = done.returncode, done.stdout, done.stderr
    assert code == 1 and len(err.splitlines()) == 1 and words in err, err


@pytest.mark.parametrize("given,full", [
    ("9999", "rerun+http://127.0.0.1:9999/proxy"),
    ("localhost:9000", "rerun+http://localhost:9000/proxy"),
    ("http://10.0.0.2:9876", "rerun+http://10.0.0.2:9876/proxy"),
    ("rerun+https://viewer.example:443/proxy", "rerun+https://viewer.example:443/proxy"),
    ("[::1]:9876", "rerun+http://[::1]:9876/proxy"),
])
def test_connect_urls_are_completed_to_the_proxy_form(given, full):
    assert connect_url(given) == full


def test_a_file_name_that_looks_like_an_option_stays_a_file_name(tmp_path, workbench_cli,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = "--save=pwn.rrd"
    (tmp_path / name).write_bytes(b"RRF2" + bytes(40))  # a damaged recording of that name
    done = workbench_cli("view", f"./{name}", "--screenshot", "s.png")
    code, _, err = done.returncode, done.stdout, done.stderr
    assert code == 1 and f"{name}: not a readable Rerun recording" in err
    assert not (tmp_path / "pwn.rrd").exists()
    done = workbench_cli("replay", f"./{name}")
    code, _, err = done.returncode, done.stdout, done.stderr
    assert code == 1 and not (tmp_path / "pwn.rrd").exists()


@pytest.mark.parametrize("command", [["replay"], ["view", "--screenshot", "x.png"], ["view"]])
def test_a_device_is_refused_at_once_without_reading_it(command, tmp_path, workbench_cli,
                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)
    done = workbench_cli(command[0], "/dev/zero", *command[1:])
    code, _, err = done.returncode, done.stdout, done.stderr
    assert code == 1
    assert err.splitlines() == ["workbench: error: /dev/zero: not a regular file (a device, "
                                "pipe or socket); a recording is read only from a regular file"]


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.rrd"
    os.mkfifo(fifo)
    with pytest.raises(RecordingError, match="not a regular file"):
        check_readable(fifo)  # opened non-blocking: no writer needed


def test_a_recording_larger_than_the_bound_is_refused(tmp_path):
    big = tmp_path / "big.rrd"
    big.write_bytes(b"RRF2" + bytes(1000))
    with pytest.raises(RecordingError, match="1004 bytes, more than the 1000 bytes"):
        check_readable(big, max_bytes=1000)


def test_two_runs_cannot_save_to_one_name_at_once(tmp_path):
    target = tmp_path / "same.rrd"
    first = AtomicRecordingFile.open(target)
    try:
        with pytest.raises(RecordingError, match="another run is saving a recording to this "
                                                 "name now"):
            AtomicRecordingFile.open(target)
    finally:
        first.discard()
    assert not partial_path(target).exists() and not target.exists()
    AtomicRecordingFile.open(target).discard()  # free again


def test_the_file_goes_to_disk_beside_the_session_and_its_sync_thread_ends_with_it(
        tmp_path, monkeypatch):
    synced: list[int] = []
    real = os.fdatasync

    def spy(fd: int) -> None:
        synced.append(os.fstat(fd).st_size)
        real(fd)

    monkeypatch.setattr(os, "fdatasync", spy)
    target = tmp_path / "run.rrd"
    file = AtomicRecordingFile.open(target)
    partial_path(target).write_bytes(b"RRF2 first batch")
    file.sync_soon()  # returns at once; the file's own thread syncs
    deadline = time.monotonic() + 10
    while not synced and time.monotonic() < deadline:
        time.sleep(0.01)
    assert synced and synced[0] == len(b"RRF2 first batch")
    assert any(t.name == "recording-sync" for t in threading.enumerate())
    file.commit()
    assert not any(t.name == "recording-sync" for t in threading.enumerate())
    assert target.read_bytes() == b"RRF2 first batch" and not partial_path(target).exists()
    other = AtomicRecordingFile.open(tmp_path / "other.rrd")
    other.sync_soon()
    other.discard()  # given up: the thread ends too, the partial file goes
    assert not any(t.name == "recording-sync" for t in threading.enumerate())
    assert not partial_path(tmp_path / "other.rrd").exists()


def test_a_rename_over_a_directory_keeps_the_partial_file_and_says_where(tmp_path):
    target = tmp_path / "run.rrd"
    file = AtomicRecordingFile.open(target)
    partial_path(target).write_bytes(b"RRF2 whole recording")
    target.mkdir()  # someone put a directory there meanwhile
    (target / "x").write_text("x")
    with pytest.raises(RecordingError, match=f"it is in {partial_path(target)}"):
        file.commit()
    assert partial_path(target).read_bytes() == b"RRF2 whole recording"


def test_without_a_vulkan_driver_the_screenshot_names_the_package(tmp_path, workbench_cli):
    """The Vulkan loader pointed at no driver file, as on a machine without one."""
    from tests.test_recording_fuzz import BASE

    env = {"VK_DRIVER_FILES": str(tmp_path / "none.json"),
           "VK_ICD_FILENAMES": str(tmp_path / "none.json")}
    done = workbench_cli("view", str(BASE), "--screenshot", str(tmp_path / "x.png"), env=env,
                         cwd=ROOT)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "no Vulkan driver to render with" in lines[0]
    assert "VK_DRIVER_FILES names no driver file that exists" in lines[0]
    assert "apt-get install mesa-vulkan-drivers" in lines[0]
    assert not (tmp_path / "x.png").exists()


def test_a_recording_named_like_an_option_is_viewed_not_obeyed(tmp_path, workbench_cli):
    """`workbench view ./--save=pwn.rrd --screenshot s.png` once had the viewer save pwn.rrd."""
    from tests.test_recording_fuzz import BASE
    from tests.test_recording_view import _ensure_vulkan_driver

    _ensure_vulkan_driver()
    name = "--save=pwn.rrd"
    (tmp_path / name).write_bytes(BASE.read_bytes())
    done = workbench_cli("view", f"./{name}", "--screenshot", "s.png", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "s.png").stat().st_size > 0
    assert not (tmp_path / "pwn.rrd").exists()
