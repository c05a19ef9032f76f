"""The protocol over real ports: pseudo-terminals (in-thread emulator and the
`workbench robot serve` process), TCP through pyserial's socket://, loop://, and several robots
on several ports at once with one of them dead."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from protocol.dialect import CHECKED, DIALECTS, PAPER, Dialect
from protocol.emulator import Emulator, PtyTransport, serve
from protocol.errors import LinkFault, PortError
from protocol.link import LinkConfig, MasterLink
from protocol.serial_robot import SerialRobot
from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot
from robot.status import Status

FAST = LinkConfig(baud=115200, echo_timeout_s=0.3, reply_timeout_s=0.3, attempts=3,
                  resync_s=0.05)
"""Generous timeouts: they cost time only when an exchange fails, and a loaded machine must
not starve the emulator thread into a fault."""
FAST_CHECKED = LinkConfig(baud=115200, echo_timeout_s=0.3, reply_timeout_s=0.3, attempts=3,
                          resync_s=0.05, dialect=CHECKED)
"""The checked dialect: the emulator tells its true pose (Y) there."""
PATIENT_CHECKED = LinkConfig(baud=115200, echo_timeout_s=1.0, reply_timeout_s=1.0, attempts=5,
                             resync_s=0.05, dialect=CHECKED)
"""For the robot that must go on while another fails beside it: its emulator thread shares
the test process with two polling threads, and under -n 4 on a loaded machine 3 x 0.3 s went
by without its echo (a fault of the load, not of the link); patient timeouts cost nothing
while it answers."""
SQUARE = [c.Go(1000.0, 0.0, 0.0, -200.0), *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
          c.Stop(0.0, 0.0, -math.pi / 2)]


def in_process_square(profile: str, seed: int, robot_id: int) -> SimRobot:
    sim = SimRobot(load_profile(profile), np.random.default_rng([seed, robot_id]))
    for cmd in [c.Logon(), *SQUARE]:
        sim.submit(cmd)
    sim.run_until_idle()
    return sim


class ThreadEmulator:
    """An emulator on a fresh pty in a thread (poll 1 ms: ten times faster than real time)."""

    def __init__(self, profile: str = "paper", seed: int = 3, robot_id: int = 1,
                 poll_s: float = 0.001, baud: int = 115200, dialect: Dialect = PAPER) -> None:
        # a half packet is dropped after 50 ms without a byte, as `workbench robot serve`
        # does (at 1 ms polls the default 5 polls would be 5 ms: less than a loaded machine
        # may take between an echo and the bytes after it)
        self.emulator = Emulator(SimRobot(load_profile(profile),
                                          np.random.default_rng([seed, robot_id])),
                                 rx_timeout_polls=max(5, math.ceil(0.05 / poll_s)),
                                 dialect=dialect)
        self.transport = PtyTransport()
        self.device = self.transport.device
        self.stop = threading.Event()
        self.result: list[object] = []
        self.thread = threading.Thread(target=self._run, args=(baud, poll_s), daemon=True)
        self.thread.start()

    def _run(self, baud: int, poll_s: float) -> None:
        self.result.append(serve(self.emulator.poll, self.transport, baud=baud, poll_s=poll_s,
                                 stop=self.stop))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        self.transport.close()


def wait_until(predicate: object, limit_s: float = 60.0) -> bool:
    """Poll ``predicate`` until it holds (True) or ``limit_s`` passes (False): a bound for a
    failing test, generous because the emulator threads share a loaded machine."""
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        if predicate():  # type: ignore[operator]
            return True
        time.sleep(0.01)
    return False


@pytest.mark.parametrize("dialect", DIALECTS.values(), ids=DIALECTS)
def test_a_square_over_a_pty_ends_where_the_in_process_robot_ends(dialect: Dialect) -> None:
    emu = ThreadEmulator(dialect=dialect)
    try:
        link = MasterLink(emu.device, FAST_CHECKED if dialect is CHECKED else FAST)
        link.command(c.Logon())
        link.deliver(SQUARE)
        assert wait_until(lambda: link.pose().status_word & Status.IDLE)
        if dialect is CHECKED:
            true_pose, est_pose, status = link.truth()
        else:  # no Y in the paper dialect: the emulator's own body, and GGET's status
            sim = emu.emulator.sim
            true_pose, est_pose = sim.true_pose, sim.estimated_pose  # type: ignore[attr-defined]
            status = link.pose().status_word
            with pytest.raises(LinkFault, match="no Y in the paper dialect"):
                link.truth()
        link.close()
        assert wait_until(lambda: bool(emu.result))
        assert emu.result[0].ended == "master closed the line"  # type: ignore[attr-defined]
    finally:
        emu.close()
    local = in_process_square("paper", 3, 1)
    assert true_pose == pytest.approx(local.true_pose, abs=1e-3)
    assert est_pose == pytest.approx(local.estimated_pose, abs=1e-3)
    assert emu.emulator.ticks == round(local.time_s / 0.01)
    assert status & Status.IDLE and status & Status.LOGON


def test_a_serial_robot_handle_feeds_and_polls_and_ends_like_the_sim() -> None:
    emu = ThreadEmulator(seed=4, robot_id=2, dialect=CHECKED)
    robot = SerialRobot(2, MasterLink(emu.device, FAST_CHECKED), poll_hz=50.0)
    try:
        assert wait_until(robot.is_idle)  # the first status word arrived
        robot.send_fast(c.Logon())
        for cmd in SQUARE:
            robot.queue_slow(cmd)
        assert not robot.is_idle()
        assert wait_until(robot.is_idle)
        state = robot.latest()
        report = robot.send_fast(c.GGet())
    finally:
        robot.close()
        emu.close()
    local = in_process_square("paper", 4, 2)
    assert state.error is None and state.pending == 0
    assert state.true == pytest.approx(local.true_pose, abs=1e-3)
    assert state.estimated == pytest.approx(local.estimated_pose, abs=1e-3)
    assert report is not None and report.x_mm == pytest.approx(local.estimated_pose[0], abs=0.5)
    assert robot.link.stats.delivered == len(SQUARE)
    assert robot.polls > 5


def start_cli(*args: str) -> tuple[subprocess.Popen[str], str]:
    proc = subprocess.Popen([sys.executable, "-c", "from workbench.cli import main; main()",
                             *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    first = proc.stdout.readline().strip()
    return proc, first


def test_the_serve_command_answers_on_a_pty_and_ends_when_the_master_closes() -> None:
    proc, device = start_cli("robot", "serve", "--pty", "--profile", "paper", "--seed", "9",
                             "--id", "1", "--baud", "115200", "--poll-ms", "1",
                             "--dialect", "checked")
    try:
        assert device.startswith("/dev/")
        link = MasterLink(device, FAST_CHECKED)
        link.command(c.Logon())
        link.deliver(SQUARE)
        assert wait_until(lambda: link.pose().status_word & Status.IDLE)
        true_pose, _, _ = link.truth()
        link.close()
        assert proc.wait(10) == 0
    finally:
        proc.kill()
        proc.wait()
    assert true_pose == pytest.approx(in_process_square("paper", 9, 1).true_pose, abs=1e-3)
    assert "master closed the line" in proc.stderr.read()  # type: ignore[union-attr]


def test_the_serve_command_answers_on_tcp_through_socket_urls() -> None:
    proc, url = start_cli("robot", "serve", "--tcp", "127.0.0.1:0", "--baud", "115200")
    try:
        assert url.startswith("socket://127.0.0.1:")
        link = MasterLink(url, FAST)
        report = link.command(c.GGet())
        assert report is not None and report.x_mm == 0.0
        link.command(c.Logon())
        link.command(c.Velocity(300.0))
        assert link.state().count == 1  # one slow command accepted
        link.close()
        assert proc.wait(10) == 0
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_the_serve_command_stops_cleanly_on_a_signal(signum: int) -> None:
    proc, device = start_cli("robot", "serve", "--pty")
    try:
        assert os.path.exists(device)
        proc.send_signal(signum)
        assert proc.wait(10) == 0
    finally:
        proc.kill()
        proc.wait()
    assert "stopped" in proc.stderr.read()  # type: ignore[union-attr]


def test_a_port_that_cannot_be_opened_is_named() -> None:
    with pytest.raises(PortError, match="/dev/no-such-robot: cannot open port"):
        MasterLink("/dev/no-such-robot")


def test_a_loopback_url_echoes_but_never_answers() -> None:
    link = MasterLink("loop://", FAST)
    with pytest.raises(LinkFault, match="loop://: GGET: no reply after 3 attempts") as info:
        link.pose()
    assert info.value.reason == "no-reply"


def test_a_dead_port_marks_its_robot_error_while_the_other_robot_goes_on() -> None:
    master_fd, slave_fd = os.openpty()  # a line nobody answers on
    import tty

    tty.setraw(slave_fd)
    dead_device = os.ttyname(slave_fd)
    emu = ThreadEmulator(seed=5, robot_id=2, dialect=CHECKED)
    quick = LinkConfig(baud=115200, echo_timeout_s=0.1, reply_timeout_s=0.1, attempts=3,
                       resync_s=0.05, dialect=CHECKED)  # nobody answers: nothing to starve
    dead = SerialRobot(1, MasterLink(dead_device, quick), poll_hz=50.0)
    live = SerialRobot(2, MasterLink(emu.device, PATIENT_CHECKED), poll_hz=50.0)
    try:
        assert wait_until(live.is_idle)
        live.send_fast(c.Logon())
        for cmd in SQUARE:
            live.queue_slow(cmd)
        assert wait_until(lambda: dead.latest().error is not None)
        polls_when_dead_failed = live.polls
        assert wait_until(live.is_idle)
        assert live.polls > polls_when_dead_failed  # the live link went on polling
        dead_state = dead.latest()
        live_state = live.latest()
    finally:
        dead.close()
        live.close()
        emu.close()
        os.close(master_fd)
        os.close(slave_fd)
    assert dead_state.flags & Status.ERROR
    assert dead_state.error == (
        f"{dead_device}: GGET: no echo after 3 attempts (no echo within 0.100 s)")
    assert dead.is_idle()
    with pytest.raises(LinkFault, match="no echo"):
        dead.send_fast(c.GGet())
    assert live_state.error is None
    assert live_state.true == pytest.approx(in_process_square("paper", 5, 2).true_pose, abs=1e-3)


def test_workbench_run_on_the_emulator_over_a_pty_ends_where_the_sim_ends(workbench_cli) -> None:
    program = os.path.join(os.path.dirname(__file__), "..", "examples", "square.cmd")
    if not os.path.exists(program):
        pytest.skip("examples/square.cmd is not in this tree")
    proc, device = start_cli("robot", "serve", "--pty", "--profile", "paper", "--seed", "6",
                             "--poll-ms", "1", "--baud", "115200", "--dialect", "checked")
    try:
        serial_run = workbench_cli("run", program, "--robot", f"1=serial:{device}", "--profile",
                                   "paper", "--seed", "6", "--json", "--dialect", "checked")
        assert proc.wait(10) == 0  # the run closed the line
    finally:
        proc.kill()
        proc.wait()
    sim_run = workbench_cli("run", program, "--robot", "1=sim", "--profile", "paper", "--seed",
                            "6", "--json")
    import json

    assert serial_run.returncode == 0, serial_run.stderr
    over_serial = json.loads(serial_run.stdout)["robots"]["1"]
    in_process = json.loads(sim_run.stdout)["robots"]["1"]
    assert over_serial == in_process
    assert over_serial["true"] != over_serial["estimated"]  # the paper profile's errors showed


def test_an_emulator_killed_mid_run_is_a_closed_port_and_the_other_robot_goes_on() -> None:
    proc, device = start_cli("robot", "serve", "--pty", "--poll-ms", "1", "--baud", "115200",
                             "--dialect", "checked")
    emu = ThreadEmulator(seed=7, robot_id=2, dialect=CHECKED)
    doomed = SerialRobot(1, MasterLink(device, FAST_CHECKED), poll_hz=50.0)
    live = SerialRobot(2, MasterLink(emu.device, PATIENT_CHECKED), poll_hz=50.0)
    try:
        assert wait_until(doomed.is_idle) and wait_until(live.is_idle)
        for robot in (doomed, live):
            robot.send_fast(c.Logon())
            for cmd in SQUARE:
                robot.queue_slow(cmd)
        assert wait_until(lambda: doomed.latest().estimated[0] > 100.0)  # under way
        proc.kill()  # the robot vanishes mid-run
        assert wait_until(lambda: doomed.latest().error is not None)
        assert wait_until(live.is_idle)
        doomed_state, live_state = doomed.latest(), live.latest()
    finally:
        doomed.close()
        live.close()
        emu.close()
        proc.kill()
        proc.wait()
    assert doomed_state.flags & Status.ERROR
    assert doomed_state.error is not None and doomed_state.error.startswith(f"{device}: ")
    assert ": port closed (" in doomed_state.error
    assert live_state.error is None
    assert live_state.true == pytest.approx(in_process_square("paper", 7, 2).true_pose, abs=1e-3)
