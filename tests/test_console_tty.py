"""The console on a real terminal (tmux): the prompt, the status viewport, arrow keys in
MANUAL mode, and the terminal given back as it was."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.console_helpers import workbench_exe

pytestmark = pytest.mark.skipif(shutil.which("tmux") is None,
                                reason="tmux is not installed (apt-get install -y tmux)")

POSE = re.compile(r"robot 1 \[sim\] (?P<flags>[A-Z ]+?)\s+x=(?P<x>-?[\d.]+) cm "
                  r"y=(?P<y>-?[\d.]+) cm theta=(?P<theta>-?[\d.]+) deg")


class Tmux:
    """One tmux server of our own (its own socket), one window running ``command``."""

    def __init__(self, command: str, cwd: Path) -> None:
        self.base = ["tmux", "-L", f"wbtest-{os.getpid()}", "-f", "/dev/null"]
        env = {**os.environ, "RERUN_ANALYTICS": "false"}
        subprocess.run([*self.base, "new-session", "-d", "-s", "c", "-x", "100", "-y", "30",
                        "-c", str(cwd), command], check=True, env=env)

    def keys(self, *keys: str) -> None:
        subprocess.run([*self.base, "send-keys", "-t", "c", *keys], check=True)

    def type(self, line: str) -> None:
        self.keys("-l", line)
        self.keys("Enter")

    def screen(self) -> list[str]:
        done = subprocess.run([*self.base, "capture-pane", "-p", "-t", "c"], check=True,
                              capture_output=True, text=True)
        return done.stdout.splitlines()

    def wait_for(self, what: str, test: Callable[[list[str]], bool],
                 deadline_s: float = 30.0) -> list[str]:
        """Poll the screen until ``test`` holds (a generous deadline, not a timed check)."""
        end = time.monotonic() + deadline_s
        while True:
            screen = self.screen()
            if test(screen):
                return screen
            if time.monotonic() > end:
                raise AssertionError(f"never saw {what}; the screen:\n" + "\n".join(screen))
            time.sleep(0.1)

    def close(self) -> None:
        subprocess.run([*self.base, "kill-server"], check=False, capture_output=True)


def robot_line(screen: list[str]) -> dict[str, str] | None:
    """The status viewport's line of robot 1 (it is in the top lines)."""
    for line in screen[:4]:
        m = POSE.search(line)
        if m:
            return m.groupdict()
    return None


def test_prompt_status_lines_and_arrow_keys_on_a_terminal(tmp_path: Path) -> None:
    (tmp_path / "loop.rob").write_text("LOGON 1\n10 GOREL 20 0 0 10\nGOTO 10\n")
    script = tmp_path / "run.sh"
    script.write_text(
        "stty -g > stty.before\n"
        f"'{workbench_exe()}' console --robot 1=sim --robot 2=sim 2> stderr.txt\n"
        "echo \"exit=$?\" > exit.txt\n"
        "stty -g > stty.after\n"
        "echo CONSOLE-EXITED\n"
        "sleep 60\n")
    # bash, not sh: on Ctrl-C a non-interactive dash would end with the console still running
    tmux = Tmux(f"bash --norc --noprofile {script}", tmp_path)
    try:
        screen = tmux.wait_for("the prompt", lambda s: any(
            line.startswith("workbench> ") or line == "workbench>" for line in s))
        assert screen[0].startswith("EXECUTION t=")  # the viewport's header, at the top

        tmux.type("LOGON 1")
        screen = tmux.wait_for("robot 1's status line",
                               lambda s: (robot_line(s) or {}).get("flags") == "LOGON AUTO IDLE")
        assert "robot 2 [sim]" not in "\n".join(screen[:4])  # not logged on: no line

        tmux.type("MANUAL 1")
        tmux.wait_for("the key map", lambda s: any("MANUAL robot 1: arrows" in x for x in s))
        for _ in range(4):
            tmux.keys("Up")
        line = tmux.wait_for("robot 1 moved forward", lambda s: float(
            (robot_line(s) or {"x": "0"})["x"]) > 2.0)
        pose = robot_line(line)
        assert pose is not None and "MANUAL" in pose["flags"] and pose["theta"] == "0.0"

        tmux.keys("Left")  # spin left: counter-clockwise
        tmux.wait_for("robot 1 turned left", lambda s: float(
            (robot_line(s) or {"theta": "0"})["theta"]) > 1.0)
        x_before = float((robot_line(tmux.screen()) or {"x": "0"})["x"])
        tmux.keys("PageUp")  # forward-right
        tmux.wait_for("robot 1 moved on", lambda s: float(
            (robot_line(s) or {"x": "0"})["x"]) > x_before + 0.5)

        tmux.keys("q")
        tmux.wait_for("the prompt again", lambda s: any(
            "stays in MANUAL" in line for line in s))
        tmux.type("GGET 1")
        screen = tmux.wait_for("the GGET reply", lambda s: any(
            line.startswith("robot 1: x=") and "MANUAL" in line for line in s))
        tmux.type("AUTO 1")
        tmux.wait_for("AUTO in the status line",
                      lambda s: "AUTO" in (robot_line(s) or {}).get("flags", ""))
        tmux.type("RUN loop.rob")
        tmux.wait_for("the program in the header", lambda s: "programs: 1 (loop.rob)" in s[0])
        tmux.keys("C-c")  # stops the program and CANCELs its robot, not the workbench
        tmux.wait_for("the interrupt reply", lambda s: any(
            "interrupted (Ctrl-C): programs stopped, CANCEL sent to robot 1" in x for x in s))
        tmux.wait_for("no program in the header", lambda s: "programs: none" in s[0])
        tmux.type("EXIT")
        tmux.wait_for("the console to end", lambda s: "CONSOLE-EXITED" in "\n".join(s))
    finally:
        tmux.close()
    assert (tmp_path / "exit.txt").read_text().strip() == "exit=0"
    assert (tmp_path / "stderr.txt").read_text() == ""
    assert (tmp_path / "stty.before").read_text() == (tmp_path / "stty.after").read_text()
