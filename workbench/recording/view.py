"""Looking at a recording: the native viewer, the web viewer, or a headless screenshot.

Each runs the viewer binary that ships with rerun-sdk (``rerun_cli/rerun``) directly, not the
``rerun`` Python wrapper, so that the process started is the viewer itself and can be stopped
by its own process id.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from robot.files import write_atomic
from workbench.errors import RecordingError

Warn = Callable[[str], None]
"""Told what was read of a recording that was not whole (``Recording.note``)."""

SCREENSHOT_BASE_S = 30.0
"""The headless viewer may take this long to load a recording, plus a second per
:data:`SCREENSHOT_BYTES_PER_S` of it; then the screenshot is given up with a message."""
SCREENSHOT_BYTES_PER_S = 2_000_000
STABLE_SHOT_GAP_S = 0.5
"""Wall time between two screenshots compared by :func:`stable_shot`."""
STABLE_SHOTS = 20
"""At most this many screenshots are taken waiting for two alike; then the last is kept."""
SETTLE_S = 3.0
"""A recording that has loaded but shows no view with a timeline after this long (one with
only static data, or cut before its blueprint) is shot as the viewer shows it."""


def rerun_binary() -> str:
    """Path of the viewer binary (``RERUN_CLI_PATH`` overrides)."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return override
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or not spec.submodule_search_locations:
        raise RecordingError("the Rerun viewer is not installed (pip install rerun-sdk)")
    exe = Path(next(iter(spec.submodule_search_locations))) / "rerun"
    if not exe.exists():
        raise RecordingError(f"the Rerun viewer binary is missing: {exe}")
    return str(exe)


def viewer_env() -> dict[str, str]:
    """The environment for viewer processes: rerun's own log kept to errors unless RUST_LOG
    says otherwise (its INFO lines would bury the workbench's messages)."""
    return {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "error")}


@contextlib.contextmanager
def readable_file(path: Path, warn: Warn | None = None) -> Iterator[Path]:
    """``path`` (absolute) once a child process has read every chunk of it
    (:mod:`workbench.recording.isolated`; :class:`RecordingError` if it could not); for one
    that ends in the middle of a message (a killed run), a temporary copy of its whole
    messages: on the truncated file itself the viewer would wait for the rest forever.
    ``warn`` gets the recording's note when it was not whole."""
    from workbench.recording.isolated import check
    from workbench.recording.salvage import whole_messages_copy

    outcome = check(path)
    if outcome.note and warn is not None:
        warn(outcome.note)
    whole = outcome.whole_bytes
    if whole is None:
        yield path.absolute()
        return
    with whole_messages_copy(path, whole) as copy:
        yield copy.absolute()


def _stop(proc: subprocess.Popen[bytes], grace_s: float = 5.0) -> None:
    """Stop a process we started, by its pid: terminate, then kill."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=grace_s)


def _die_with_parent() -> None:  # pragma: no cover - runs in the child, before exec
    """Linux: the viewer gets SIGTERM if the workbench dies, even by SIGKILL."""
    import ctypes
    import signal

    with contextlib.suppress(Exception):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG


def _viewer(args: list[str], log: IO[bytes], **options: Any) -> subprocess.Popen[bytes]:
    """Start the viewer binary with ``args``; its stderr goes to ``log`` (a file: a pipe
    nobody reads would fill and stop it), and it ends when the workbench does."""
    return subprocess.Popen([rerun_binary(), *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=log, env=viewer_env(),
                            preexec_fn=_die_with_parent if sys.platform == "linux" else None,
                            **options)


def _log_text(log: IO[bytes]) -> str:
    log.flush()
    log.seek(0)
    return log.read().decode(errors="replace")


def open_viewer(path: Path, warn: Warn | None = None) -> None:
    """Open the native viewer on ``path`` and wait until it is closed (Ctrl-C or SIGTERM
    close it too)."""
    with readable_file(path, warn) as readable, tempfile.TemporaryFile() as log:
        proc = _viewer([str(readable), "--bind", "127.0.0.1"], log)
        try:
            code = proc.wait()
        finally:
            _stop(proc)
        if code != 0:
            raise RecordingError(f"the Rerun viewer failed: "
                                 f"{viewer_failure(_log_text(log), code)}")


def start_viewer(port: int, *, timeout_s: float = 15.0) -> None:
    """Start a native viewer listening on ``port``, in its own session so that it stays open
    after the workbench ends (it is the user's window now); :class:`RecordingError` when it
    does not come up (it binds its port before opening a window, so it must also still be
    running a moment later)."""
    with tempfile.TemporaryFile() as log:  # the child keeps its own copy of the descriptor
        proc = subprocess.Popen([rerun_binary(), "--bind", "127.0.0.1", "--port", str(port)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=log, start_new_session=True, env=viewer_env())
        up = _wait_listening(port, proc, timeout_s)
        if up:
            try:
                proc.wait(timeout=1.5)
            except subprocess.TimeoutExpired:
                return  # still running: it opened its window
        _stop(proc)
        why = viewer_failure(_log_text(log), proc.returncode)
    raise RecordingError(f"cannot start the Rerun viewer: {why}")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, proc: subprocess.Popen[bytes], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return True
        except OSError:
            time.sleep(0.1)
    return False


def web_url(web_port: int, grpc_port: int) -> str:
    """The page that opens the served recording in a browser."""
    return (f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}"
            "%2Fproxy")


def serve_web(path: Path, announce: Callable[[str], None], *, web_port: int = 0,
              grpc_port: int = 0, timeout_s: float = 30.0, warn: Warn | None = None) -> None:
    """Serve ``path`` to the web viewer on 127.0.0.1, announce its address, and wait until
    interrupted (Ctrl-C, SIGTERM as KeyboardInterrupt), then stop the server."""
    with readable_file(path, warn) as readable:
        _serve_web(readable, announce, web_port or free_port(), grpc_port or free_port(),
                   timeout_s)


def _serve_web(path: Path, announce: Callable[[str], None], web_port: int, grpc_port: int,
               timeout_s: float) -> None:
    with tempfile.TemporaryFile() as log:
        proc = _viewer([str(path), "--serve-web", "--bind", "127.0.0.1",
                        "--port", str(grpc_port), "--web-viewer-port", str(web_port)], log)
        try:
            if not _wait_listening(web_port, proc, timeout_s):
                _stop(proc)
                raise RecordingError("the Rerun web viewer did not start: "
                                     f"{viewer_failure(_log_text(log), proc.returncode)}")
            announce(web_url(web_port, grpc_port))
            proc.wait()
        finally:
            _stop(proc)


def screenshot(path: Path, png: Path, *, window_size: str = "1280x800",
               timeout_s: float | None = None, warn: Warn | None = None) -> None:
    """Render ``path`` headless (its stored blueprint, end state) into ``png``.

    The headless viewer is started on a free port of 127.0.0.1 and asked, once it reports
    that everything has loaded, to save a screenshot (rerun's experimental ViewerClient):
    ``--screenshot-to`` alone shoots right after opening and, on a busy machine, can catch
    views still loading. ``timeout_s`` bounds the wait (default: :data:`SCREENSHOT_BASE_S`
    plus a second per :data:`SCREENSHOT_BYTES_PER_S` of the file)."""
    from rerun.experimental import ViewerClient

    with readable_file(path, warn) as readable:
        png = png.absolute()
        if not png.parent.is_dir():
            raise RecordingError(f"{png}: cannot write the screenshot: no directory "
                                 f"{png.parent}")
        if png.exists():
            png.unlink()
        if timeout_s is None:
            timeout_s = SCREENSHOT_BASE_S + readable.stat().st_size / SCREENSHOT_BYTES_PER_S
        _screenshot_client(ViewerClient, readable, png, window_size, timeout_s)
    if not png.exists() or png.stat().st_size == 0:
        raise RecordingError("the headless viewer wrote no screenshot")


def _screenshot_client(client_cls: type, path: Path, png: Path, window_size: str,
                       timeout_s: float) -> None:
    port = free_port()
    with tempfile.TemporaryFile() as log:
        proc = _viewer([str(path), "--headless", "--bind", "127.0.0.1", "--port", str(port),
                        "--window-size", window_size], log)
        try:
            if not _wait_listening(port, proc, timeout_s):
                _stop(proc)
                raise RecordingError("the headless viewer did not start: "
                                     f"{viewer_failure(_log_text(log), proc.returncode)}")
            client = client_cls(f"rerun+http://127.0.0.1:{port}/proxy")
            deadline = time.monotonic() + timeout_s
            _wait_loaded(client, proc, log, path, timeout_s)
            try:
                shot = stable_shot(client.take_screenshot, deadline)
            except Exception as exc:
                raise RecordingError(f"the headless viewer could not take a screenshot: "
                                     f"{_first_line(exc)}") from None
        finally:
            _stop(proc)
    write_atomic(png, shot, RecordingError)


def stable_shot(shoot: Callable[[], bytes], deadline: float, *,
                gap_s: float = STABLE_SHOT_GAP_S, shots: int = STABLE_SHOTS) -> bytes:
    """The first screenshot (PNG bytes from ``shoot``) equal to the one taken ``gap_s``
    before it: the viewer reporting everything loaded does not mean its views have drawn it
    (a time-series plot still fetching its points, or still fitting its range to them, was
    caught half-drawn: points at the wrong height against its axis). After ``shots``
    screenshots, or past ``deadline`` (``time.monotonic()``), the last one is kept."""
    last = shoot()
    for _ in range(shots - 1):
        if time.monotonic() + gap_s > deadline:
            break
        time.sleep(gap_s)
        shot = shoot()
        if shot == last:
            break
        last = shot
    return last


def _wait_loaded(client: Any, proc: subprocess.Popen[bytes], log: IO[bytes], path: Path,
                 timeout_s: float) -> None:
    """Until the viewer has loaded ``path``: nothing loading, and a view with a timeline (or
    nothing changing for :data:`SETTLE_S`: a recording with nothing on a timeline)."""
    deadline = time.monotonic() + timeout_s
    settled: float | None = None
    while True:
        if proc.poll() is not None:
            raise RecordingError("the headless viewer stopped: "
                                 f"{viewer_failure(_log_text(log), proc.returncode)}")
        try:
            state = client.get_state()
            loaded = not state.loading and bool(state.recordings)
            shown = bool(state.views) and any(r.timelines for r in state.recordings)
        except Exception:  # not answering yet
            loaded = shown = False
        now = time.monotonic()
        if loaded and shown:
            return
        settled = (settled or now) if loaded else None
        if settled is not None and now - settled >= SETTLE_S:
            return
        if now > deadline:
            raise RecordingError(f"the headless viewer was still loading {path} after "
                                 f"{timeout_s:.0f} s; no screenshot")
        time.sleep(0.1)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


VULKAN_FIX = ("on Debian or Ubuntu: apt-get install mesa-vulkan-drivers (Mesa's software "
              "renderer)")
ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
RENDER_FAILURES = ("render context", "adapter", "vulkan", "wgpu", "no suitable gpu")


def viewer_failure(stderr: str, returncode: int | None) -> str:
    """Why a viewer process stopped, in one line: a missing Vulkan driver said as such (and
    how to install one), no display, a Rust panic's message, or the last line it wrote."""
    low = stderr.lower()
    if any(word in low for word in RENDER_FAILURES):
        return f"it found no Vulkan driver to render with ({vulkan_drivers()}); {VULKAN_FIX}"
    if "display" in low and ("wayland" in low or "x11" in low or "$display" in low):
        return "no display (use --web or --screenshot PNG, or --save and view it elsewhere)"
    lines = [ln.strip() for ln in stderr.splitlines()
             if ln.strip() and not ln.strip().startswith(("Troubleshooting", "Report bugs"))]
    for i, line in enumerate(lines):
        if "panicked at" in line:
            return f"it crashed: {lines[i + 1] if i + 1 < len(lines) else line}"
    if lines:
        return lines[-1]
    return f"exit code {returncode}"


def vulkan_drivers() -> str:
    """What the Vulkan loader will find, in a few words: the driver files named by
    ``VK_DRIVER_FILES``/``VK_ICD_FILENAMES``, or those in the standard directories."""
    for var in ("VK_DRIVER_FILES", "VK_ICD_FILENAMES"):
        named = os.environ.get(var)
        if named:
            found = [f for f in named.split(os.pathsep) if Path(f).is_file()]
            return (f"{var} names {', '.join(Path(f).name for f in found)}" if found else
                    f"{var} names no driver file that exists")
    found = sorted({p.name for d in ICD_DIRS if Path(d).is_dir()
                    for p in Path(d).glob("*.json")})
    if not found:
        return f"no driver file in {', '.join(ICD_DIRS)}"
    return f"installed: {', '.join(found)}, but none gave a device"
