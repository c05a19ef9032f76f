"""`workbench run` on robots behind real pseudo-terminals ends where in-process robots end
(in the checked dialect, whose Y query tells the emulated body's true pose)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.test_workbench_run import ROOT

PROGRAM = """LOGON 1
GSET 1 0 0 0
LOGON 2
GSET 2 0 50 0
VELOCITY 800
GO 0 50 0 60
STOP 120 50 0
LOGON 1
GO 0 0 0 80
STOP 100 0 0
GGET 2
END
"""


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` in this process (the emulators are processes of their own)."""
    return lambda *args: workbench_cli(*args, cwd=ROOT)


@pytest.fixture
def two_emulators():
    procs = []
    try:
        paths = []
        for rid in (1, 2):
            proc = subprocess.Popen(
                [sys.executable, "-c", "from workbench.cli import main; main()", "robot",
                 "serve", "--pty", "--id", str(rid), "--profile", "paper", "--seed", "5",
                 "--dialect", "checked"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
            procs.append(proc)
            paths.append(proc.stdout.readline().strip())
        assert all(p.startswith("/dev/") for p in paths), paths
        yield paths
    finally:
        for proc in procs:
            proc.terminate()
            proc.wait(timeout=10)


def test_two_robots_on_ptys_end_exactly_where_simulated_robots_end(tmp_path, two_emulators,
                                                                  workbench):
    program = tmp_path / "two.rob"
    program.write_text(PROGRAM)
    one, two = two_emulators
    serial = workbench("run", str(program), "--json", "--profile", "paper", "--seed", "5",
                       "--robot", f"1=serial:{one}", "--robot", f"2=serial:{two}",
                       "--dialect", "checked")
    assert serial.returncode == 0, serial.stderr
    sim = workbench("run", str(program), "--json", "--profile", "paper", "--seed", "5",
                    "--robot", "1=sim", "--robot", "2=sim")
    assert sim.returncode == 0, sim.stderr
    over_pty, in_process = json.loads(serial.stdout)["robots"], json.loads(sim.stdout)["robots"]
    for rid in ("1", "2"):
        assert over_pty[rid]["true"] == in_process[rid]["true"]
        assert over_pty[rid]["estimated"] == in_process[rid]["estimated"]
        assert over_pty[rid]["status"] == in_process[rid]["status"]
    assert abs(in_process["1"]["estimated"]["x_cm"] - 100.0) < 0.3


def test_a_port_that_does_not_exist_is_named_in_the_message(workbench):
    done = workbench("run", "examples/square.rob", "--robot", "1=serial:/dev/nonexistent-tty")
    assert done.returncode == 1
    assert "/dev/nonexistent-tty" in done.stderr and "Traceback" not in done.stderr


def test_a_bad_baud_rate_is_a_usage_error(workbench):
    done = workbench("run", "examples/square.rob", "--baud", "0")
    assert done.returncode == 2 and "--baud 0" in done.stderr
