"""`workbench view`: a headless screenshot that shows the layout and the square, and the web
viewer served on 127.0.0.1 and stopped with its command."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from tests.test_recording_square import record_square
from workbench.recording.entities import WALL_COLOR
from workbench.recording.view import stable_shot

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def _have_vulkan_driver() -> bool:
    icd = Path("/usr/share/vulkan/icd.d")
    return icd.is_dir() and any(icd.glob("lvp_icd*.json"))


def _ensure_vulkan_driver() -> None:
    """The headless viewer renders with Mesa's software Vulkan driver (lavapipe)."""
    if _have_vulkan_driver():
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip("needs mesa-vulkan-drivers (apt-get install mesa-vulkan-drivers, as root)")
    for cmd in (["apt-get", "update", "-qq"],
                ["apt-get", "install", "-y", "-qq", "mesa-vulkan-drivers"]):
        subprocess.run(cmd, capture_output=True, timeout=600,
                       env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})
    if not _have_vulkan_driver():
        pytest.skip("could not install mesa-vulkan-drivers")


@pytest.fixture(scope="module")
def room_recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("view") / "square_room.rrd"
    record_square(path)
    return path


def _near(rgb: np.ndarray, color: tuple[int, ...], tol: int = 40) -> np.ndarray:
    return (np.abs(rgb.astype(int) - np.array(color[:3])) <= tol).all(axis=-1)


def test_screenshot_shows_the_room_and_the_square(room_recording, tmp_path, workbench_cli):
    pil = pytest.importorskip("PIL.Image")
    _ensure_vulkan_driver()
    png = tmp_path / "shot.png"
    done = workbench_cli("view", str(room_recording), "--screenshot", str(png))
    assert done.returncode == 0, done.stderr
    image = np.asarray(pil.open(png).convert("RGB"))
    h, w, _ = image.shape
    assert w >= 1280 and h >= 800
    layout = image[int(0.08 * h):int(0.95 * h), : int(0.58 * w)]  # the Layout view
    walls = _near(layout, WALL_COLOR, 25)
    rgb = layout.astype(int)
    robot = (rgb[..., 2] - rgb[..., 0] > 100) & (rgb[..., 2] > 140)  # robot 1's blue
    assert walls.sum() > 1500, "the room's walls are not drawn"
    assert robot.sum() > 400, "the robot's trail is not drawn"
    # the square lies inside the room: robot pixels sit within the walls' bounding box
    wy, wx = np.nonzero(walls)
    ry, rx = np.nonzero(robot)
    assert wx.min() < rx.min() and rx.max() < wx.max()
    assert wy.min() < ry.min() and ry.max() < wy.max()
    # y points up: the square (y 0..100 cm) is drawn below the table (y 130..210 cm),
    # i.e. in the lower half of the room's extent on screen
    assert np.median(ry) > (wy.min() + wy.max()) / 2


@pytest.mark.parametrize("ending", [signal.SIGTERM, signal.SIGKILL])
def test_web_viewer_is_served_on_localhost_and_stops_with_the_command(room_recording, ending):
    """SIGTERM: the command stops its viewer; SIGKILL (nothing handled): the viewer gets the
    parent-death signal and ends too."""
    proc = subprocess.Popen(["workbench", "view", str(room_recording), "--web"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV)
    try:
        line = proc.stdout.readline()
        match = re.search(r"(http://127\.0\.0\.1:(\d+)/\S*)", line)
        assert match, (line, proc.poll())
        url, web_port = match.group(1), int(match.group(2))
        grpc_port = int(re.search(r"127\.0\.0\.1%3A(\d+)", url).group(1))
        with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/", timeout=10) as resp:
            assert resp.status == 200
            assert b"<html" in resp.read(4096).lower()
        proc.send_signal(ending)
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    deadline = time.monotonic() + 20.0  # the viewer process it started is gone too
    open_ports = [web_port, grpc_port]
    while open_ports and time.monotonic() < deadline:
        open_ports = [port for port in open_ports if _listening(port)]
        if open_ports:
            time.sleep(0.05)
    assert not open_ports, f"port {open_ports} still open"


@pytest.mark.skipif(bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason="a display is available: the native viewer would open")
def test_the_native_viewer_without_a_display_says_what_to_do_instead(room_recording):
    env = {k: v for k, v in ENV.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run(["workbench", "view", str(room_recording)], capture_output=True,
                          text=True, timeout=120, env=env)
    assert done.returncode == 1
    assert "no display (use --web or --screenshot PNG" in done.stderr
    assert "Traceback" not in done.stderr


def _listening(port: int) -> bool:
    with socket.socket() as sock:
        return sock.connect_ex(("127.0.0.1", port)) == 0


def test_a_screenshot_is_kept_once_two_in_a_row_are_alike():
    """The headless viewer reports a trial recording loaded while its plots still fetch and
    fit their points: the screenshot kept is the first that equals the one before it."""
    frames = iter([b"plots empty", b"points half-fitted", b"drawn", b"drawn", b"later"])
    taken: list[bytes] = []

    def shoot() -> bytes:
        taken.append(next(frames))
        return taken[-1]

    assert stable_shot(shoot, time.monotonic() + 60, gap_s=0.0) == b"drawn"
    assert taken == [b"plots empty", b"points half-fitted", b"drawn", b"drawn"]


def test_a_viewer_that_keeps_changing_gives_its_last_screenshot_within_bounds():
    count = iter(range(100))

    def shoot() -> bytes:
        return str(next(count)).encode()

    assert stable_shot(shoot, time.monotonic() + 60, gap_s=0.0, shots=5) == b"4"
    assert stable_shot(shoot, time.monotonic() - 1.0, gap_s=10.0) == b"5"  # past the deadline
