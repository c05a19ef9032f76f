"""Our wire against peers written from DESIGN.md's text alone (tests/design_peers.py), in the
paper dialect, over real pseudo-terminals: their master against our emulator, our master
(`workbench run`) against their robot."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

from tests.design_peers import ACK, CAN, NAK, DesignMaster, DesignRobot
from tests.test_protocol_ports import start_cli
from tests.test_protocol_urls import run_main

LOGON, MANUAL, IDLE, HOLD = 1, 2, 4, 8
T = TypeVar("T")


def wait_idle(master: DesignMaster, limit_s: float = 20.0) -> tuple[int, int, int, int]:
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        report = master.c("N")
        if report[3] & IDLE:
            return report
    raise AssertionError("the robot never came to rest")


def retry(exchange: Callable[[], T], limit_s: float = 6.0) -> T:
    """``exchange()`` again until it succeeds (a link fault is an AssertionError here)."""
    end = time.monotonic() + limit_s
    while True:
        try:
            return exchange()
        except AssertionError:
            if time.monotonic() > end:
                raise


def until(condition: Callable[[], bool], limit_s: float = 5.0) -> bool:
    """Poll ``condition`` until it holds or ``limit_s`` passes; its last value."""
    end = time.monotonic() + limit_s
    while not (held := condition()) and time.monotonic() < end:
        pass
    return held


def test_a_design_master_drives_our_emulator_in_the_paper_dialect() -> None:
    proc, device = start_cli("robot", "serve", "--pty", "--profile", "ideal", "--poll-ms", "2")
    master = DesignMaster(device)
    try:
        x, y, t, s = master.c("N")
        assert (x, y, t) == (0, 0, 0) and not s & LOGON and s & IDLE
        assert master.b("G", 100, 0, 0, 0) == CAN  # not logged on: refused
        master.a("L")  # the byte and its echo are the whole exchange
        assert master.c("N")[3] & LOGON
        assert master.b("V", 400) == ACK
        assert master.b("V", 400, good=False) == NAK
        # the robot ignores the rest of a NAKed packet until a quiet poll (docs/protocol.md):
        # a master that meets no echo tries again
        assert retry(lambda: master.c("N"))[3] >> 8 == 1  # one accepted, the NAKed one not
        assert master.b("Q", 300, 0, 0) == ACK
        x, y, t, s = wait_idle(master)
        assert abs(x - 300) <= 2 and abs(y) <= 2 and s >> 8 == 2
        assert master.run([("P", (900,)), ("V", (600,)), ("Q", (300, 200, 900))]) == ACK
        x, y, t, s = wait_idle(master)
        assert abs(x - 300) <= 2 and abs(y - 200) <= 2 and abs(t - 900) <= 2 and s >> 8 == 5
        gx, gy, gt, _ = master.c("Z")  # GET: in the path frame of that STOP, at its origin
        assert abs(gx) <= 2 and abs(gy) <= 2 and abs(gt) <= 2
        assert master.b("U", 1000, -500, 450) == ACK  # GSET
        assert master.c("N")[:3] == (1000, -500, 450)
        master.a("H")
        assert master.c("N")[3] & HOLD
        master.a("S")
        assert not master.c("N")[3] & HOLD
        master.a("M")
        assert master.c("N")[3] & MANUAL
        master.a("1")  # forward, by hand
        assert until(lambda: master.c("N")[0] > 1000)
        master.a("A")
        assert not master.c("N")[3] & MANUAL
        master.a("H")
        assert master.run([("V", (500,))] * 3) == ACK
        master.a("C")  # CANCEL empties the FIFO (and leaves HOLD)
        assert not master.c("N")[3] & HOLD
        assert wait_idle(master, 5.0)[3] >> 8 == 8  # nothing left to do: the three are gone
        assert master.silent(ord("W")) and master.silent(ord("Y"))  # not in the paper dialect
        master.a("F")
        assert not master.c("N")[3] & LOGON
    finally:
        master.close()
        proc.terminate()
        proc.wait(10)


PROGRAM = """LOGON 1
VELOCITY 400
GO 100 0 0 20
GOREL 0 50 90 10
SPIN 45
STOP 120 40 90
GGET 1
"""


def test_workbench_run_drives_a_design_robot_in_the_paper_dialect(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    program = tmp_path / "design.rob"
    program.write_text(PROGRAM)
    robot = DesignRobot()
    try:
        code, out, err = run_main(capsys, "run", str(program), "--robot",
                                  f"1=serial:{robot.device}", "--json")
    finally:
        robot.close()
    assert code == 0, err
    slow = [r for r in robot.received if r[0] in "GQRPV"]
    assert slow == [("V", (400,)), ("G", (1000, 0, 0, 200)), ("R", (0, 500, 900, 100)),
                    ("P", (450,)), ("Q", (1200, 400, 900))]  # each once, in order
    assert robot.received[0] == ("L", ())
    report = json.loads(out)["robots"]["1"]
    assert "true" not in report  # the paper dialect cannot tell the true pose
    assert report["estimated"] == {"x_cm": 120.0, "y_cm": 40.0, "theta_deg": 90.0}
    assert report["status"] == ["LOGON", "AUTO", "IDLE"]
    assert set(robot.ignored) == set()  # nothing but DESIGN.md's type bytes was sent


def test_a_design_robot_s_full_fifo_is_learned_from_can_and_nothing_is_lost(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    program = tmp_path / "many.rob"
    lines = ["LOGON 1"] + [f"VELOCITY {200 + 10 * i}" for i in range(8)]
    program.write_text("\n".join(lines) + "\n")
    robot = DesignRobot(capacity=3, work_polls=2)
    try:
        code, _, err = run_main(capsys, "run", str(program), "--robot",
                                f"1=serial:{robot.device}", "--json")
    finally:
        robot.close()
    assert code == 0, err
    assert [r for r in robot.received if r[0] == "V"] == [
        ("V", (200 + 10 * i,)) for i in range(8)]
    assert robot.accepted == 8
    assert robot.refused > 0  # it did fill up


class FinishesAfterGget(DesignRobot):
    """A robot whose motion ends between the master's GGET and its GET of one poll: it answers
    GGET (N) still moving, then carries out everything queued before it answers the GET (Z)."""

    def __init__(self) -> None:
        super().__init__(work_polls=10**9)  # nothing is carried out on its own
        self._answering = ""

    def _write(self, data: bytes) -> None:
        super()._write(data)
        if len(data) == 1 and chr(data[0]) in "NZ":
            self._answering = chr(data[0])
        elif len(data) == 9 and self._answering == "N":
            while self.fifo:
                self._carry_out(*self.fifo.pop(0))


def test_a_robot_that_ends_its_motion_between_two_reads_is_seen_idle_where_it_stopped() -> None:
    from protocol.link import LinkConfig, MasterLink
    from protocol.serial_robot import SerialRobot
    from robot import commands as c

    robot = FinishesAfterGget()
    config = LinkConfig(baud=115200, echo_timeout_s=1.0, reply_timeout_s=1.0, attempts=5)
    serial = SerialRobot(1, MasterLink(robot.device, config), poll_hz=50.0, path_every=1)
    try:
        serial.send_fast(c.Logon())
        serial.queue_slow(c.Stop(1200.0, 400.0, 0.0))
        assert serial.advance(serial.is_idle, 20.0)
        state = serial.latest()
    finally:
        serial.close()
        robot.close()
    assert robot.pose[:2] == [1200.0, 400.0]
    # the GGET that said "moving" came before the GET that said IDLE: the pose given once
    # idle is read after that, not the stale one
    assert state.estimated[:2] == pytest.approx((1200.0, 400.0), abs=0.5)
