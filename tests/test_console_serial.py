"""The console with a robot behind a real TCP serial URL (the emulator), and the port vanishing
under it: a message, and the session goes on."""

from __future__ import annotations

import os
import select
import subprocess
from pathlib import Path

from tests.console_helpers import workbench_exe

ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


class Lines:
    """Lines of a child's stdout, read with a generous deadline (never hangs the suite)."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.proc = proc
        self.seen: list[str] = []

    def until(self, prefix: str, deadline_s: float = 30.0) -> list[str]:
        """Read until a line starting with ``prefix``; every line read so far."""
        assert self.proc.stdout is not None
        while True:
            ready, _, _ = select.select([self.proc.stdout], [], [], deadline_s)
            assert ready, f"no line starting {prefix!r}; got {self.seen}"
            line = self.proc.stdout.readline()
            assert line, f"output ended before {prefix!r}; got {self.seen}"
            self.seen.append(line.rstrip("\n"))
            if line.startswith(prefix):
                return self.seen


def test_a_serial_robot_in_the_console_and_its_port_vanishing(tmp_path: Path) -> None:
    emulator = subprocess.Popen([workbench_exe(), "robot", "serve", "--tcp", "127.0.0.1:0"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=ENV)
    console = None
    try:
        assert emulator.stdout is not None
        url = emulator.stdout.readline().strip()
        assert url.startswith("socket://127.0.0.1:")
        console = subprocess.Popen(
            [workbench_exe(), "console", "--robot", f"1=serial:{url}"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=ENV)
        assert console.stdin is not None
        out = Lines(console)
        console.stdin.write("LOGON 1\nGO 0 0 0 20\nWAIT\nGGET 1\n")
        console.stdin.flush()
        seen = out.until("robot 1:")
        assert seen[:2] == ["ok", "ok: queued for robot 1"]
        assert seen[-1] == "robot 1: x=20.0 cm y=0.0 cm theta=0.0 deg status=LOGON AUTO IDLE"

        # SIMULATION copies the serial robot into a simulated one at its pose
        console.stdin.write("SIMULATION\nGO 0 0 0 50\nWAIT\nGGET 1\nEND SIMULATION\nGGET 1\n")
        console.stdin.flush()
        seen = out.until("ok: execution mode")
        assert "robot 1: x=50.0 cm y=0.0 cm theta=0.0 deg status=LOGON AUTO IDLE" in seen
        seen = out.until("robot 1:")
        assert seen[-1] == "robot 1: x=20.0 cm y=0.0 cm theta=0.0 deg status=LOGON AUTO IDLE"

        emulator.terminate()  # the port vanishes
        emulator.wait(timeout=30)
        seen = out.until("event: robot 1: ERROR:")
        assert "socket://127.0.0.1:" in seen[-1]
        console.stdin.write("HOLD 1\nGO 0 0 0 10\nSTATUS\n")
        console.stdin.close()
        console.wait(timeout=30)
        assert console.stdout is not None
        rest = console.stdout.read().splitlines()
        assert rest[0].startswith("error: robot 1: socket://127.0.0.1:")
        assert rest[1].startswith("error: robot 1: socket://127.0.0.1:")
        assert "LOGON AUTO IDLE ERROR" in rest[3] and "ERROR: socket://" in rest[3]
        assert rest[-1] == "ok: bye"
        assert console.returncode == 0
        assert console.stderr is not None and console.stderr.read() == ""
    finally:
        for proc in (console, emulator):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
