"""`workbench calibrate umbmark --robot 1=serial:URL` against the emulator in its own process
on a real TCP line: measured by its true pose exactly as the same robot in process; measured
by the return positions its operator types (nonsense asked again); its link cut mid-test."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import numpy as np
import pytest

from protocol.in_process import SimHandle, robot_rng
from robot.profile import load_profile
from robot.sim import SimRobot
from tests.line_helpers import ROOT, emulator, read_until
from tests.test_umbmark_cli import calibrate
from trials.umbmark.runs import run_on_handle

SIDE = "20"  # cm: the smallest square, so that the emulator's real time stays short


def test_the_emulator_is_measured_by_its_true_pose_as_the_same_robot_in_process(tmp_path):
    out = tmp_path / "cal.toml"
    with emulator("--profile", "paper", "--seed", "3", "--poll-ms", "1",
                  "--dialect", "checked") as (_emu, url):
        done = calibrate("--robot", f"1=serial:{url}", "--side", SIDE, "--n", "2", "--out",
                         str(out), "--reports", str(tmp_path), "--json", "--dialect", "checked")
    assert done.exit_code == 0, done.output
    numbers = json.loads(done.stdout)
    assert "--dialect checked --out" in (tmp_path / "umbmark-cal.md").read_text()
    assert numbers["after"] is None and numbers["table2"] is None and numbers["seed"] is None
    assert numbers["before"]["measured_by"].startswith("the robot's true pose")
    here = run_on_handle(SimHandle(1, SimRobot(load_profile("paper"), robot_rng(3, 1))), 20.0,
                         2, measure=lambda *_: pytest.fail("must not ask"))
    for d in ("cw", "ccw"):
        wire = [(r["eps_x_cm"], r["eps_y_cm"]) for r in numbers["before"][d]["runs"]]
        np.testing.assert_allclose(wire, here.eps(d) / 10.0, atol=2e-4)
    cal = load_profile(out)
    assert cal.geometry.wheelbase_mm == numbers["corrected"]["wheelbase_mm"]
    assert "umbmark run 4/4 back" in done.stderr


def test_typed_return_positions_are_asked_for_and_nonsense_is_asked_again(tmp_path,
                                                                        monkeypatch):
    answers = ["", "1 somewhere", "300 0", "0.5 -0.2",  # Enter, two nonsense lines, a position
               "", "0.4 0.3", "", "0.6 -0.1", "", "0.3 0.2"]
    monkeypatch.setattr(sys, "stdin", io.StringIO("\n".join(answers) + "\n"))
    out = tmp_path / "cal.toml"
    with emulator("--profile", "paper", "--poll-ms", "0.5") as (_emu, url):  # paper: no Y
        done = calibrate("--robot", f"1=serial:{url}", "--side", SIDE, "--n", "2", "--out",
                         str(out), "--reports", str(tmp_path))
    assert done.exit_code == 0, done.output
    err = done.stderr
    assert err.count("put robot 1 on the start marks (0, 0) heading along x") == 4
    assert "umbmark run 1/4 (clockwise 1 of 2): measured return position" in err
    assert "not a number in '1 somewhere'" in err
    assert "'300 0' is 300 cm from the start, farther than the square's side (20 cm)" in err
    numbers = json.loads((tmp_path / "umbmark-cal.json").read_text())
    first = numbers["before"]["cw"]["runs"][0]
    assert (first["eps_x_cm"], first["eps_y_cm"]) == pytest.approx((0.5, -0.2), abs=0.05)
    assert numbers["before"]["measured_by"].startswith("typed by hand")
    assert "odometry constants for the robot's firmware:" in done.stdout
    assert "wheelbase (T):" in done.stdout and out.exists()


def test_a_link_lost_mid_test_is_one_line_and_nothing_is_written(tmp_path):
    out = tmp_path / "cal.toml"
    with emulator("--profile", "paper", "--poll-ms", "2", "--dialect", "checked") as (emu, url):
        run = subprocess.Popen(
            [sys.executable, "-c", "from workbench.cli import main; main()", "calibrate",
             "umbmark", "--robot", f"1=serial:{url}", "--side", SIDE, "--n", "2", "--out",
             str(out), "--reports", str(tmp_path / "rep"), "--dialect", "checked"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        assert run.stderr is not None
        seen = read_until(run.stderr, lambda line: "umbmark run 1/4 back" in line,
                          deadline_s=120.0)
        assert seen and "umbmark run 1/4 back" in seen[-1], seen
        emu.kill()
        _, err = run.communicate(timeout=120)
    assert run.returncode == 1, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("workbench: error: ") and "Traceback" not in err
    assert "run 2 of 4)" in last or "run 3 of 4)" in last  # which run, then what happened
    assert url in last and last.endswith("; nothing was written")
    assert not out.exists() and not any((tmp_path / "rep").iterdir())
