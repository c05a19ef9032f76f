"""Signals end a trial and every worker process it started (issue 14 item 5): SIGTERM and a
terminal's Ctrl-C (sent to the whole process group) stop it with a line that says what was
interrupted and no worker's traceback; a SIGKILL of the trial takes its workers with it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from tests.line_helpers import ROOT


def children(pid: int) -> set[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    found = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid:  # state, then ppid
            found.add(int(entry))
    return found


def alive(pid: int) -> bool:
    """``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def poll(condition, deadline_s: float) -> bool:  # type: ignore[no-untyped-def]
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return bool(condition())


RUNS = 30000
"""Enough lane changes that the trial is still running when the signal comes, however fast the
lockstep kernel (about 1,300 runs/s here) and however loaded the machine."""


def start_trial(tmp_path) -> tuple[subprocess.Popen, set[int]]:  # type: ignore[no-untyped-def]
    proc = subprocess.Popen(
        [sys.executable, "-c", "from workbench.cli import main; main()", "trial",
         "lane-change", "--n", str(RUNS), "--out", str(tmp_path / "reports")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        start_new_session=True)
    cores = len(os.sched_getaffinity(0))  # the pool starts one worker per core
    assert poll(lambda: len(children(proc.pid)) >= cores, 120.0), proc.poll()
    return proc, children(proc.pid)


pytestmark = pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs Linux /proc")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["term", "ctrl-c"])
def test_a_signal_ends_the_trial_and_its_workers_with_a_line_that_says_so(tmp_path, signum):
    proc, workers = start_trial(tmp_path)
    try:
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signum)  # as a terminal's Ctrl-C: every process of the group
        else:
            proc.send_signal(signum)
        _out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signum, err
    assert "workbench: interrupted (" in err and f"workbench trial lane-change --n {RUNS}" in err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert poll(lambda: not any(alive(w) for w in workers), 30.0), workers
    assert not (tmp_path / "reports").exists() or not any((tmp_path / "reports").iterdir())


def test_a_killed_trial_takes_its_workers_with_it(tmp_path):
    proc, workers = start_trial(tmp_path)
    try:
        proc.kill()  # SIGKILL: no handler runs; the workers learn of it from the kernel
        proc.wait(timeout=60)
        assert poll(lambda: not any(alive(w) for w in workers), 30.0), workers
        proc.communicate(timeout=60)  # and nothing holds the pipes open any more
    finally:
        for w in workers:
            if alive(w):
                os.kill(w, signal.SIGKILL)


FORK_RACE = """
import os, signal
from trials.batch import make_pool
from workbench.recording.signals import terminate_as_interrupt

sent = []
def sigterm_in_the_fork_hook():  # the moment the race hits: the parent's after-fork hooks
    if not sent:
        sent.append(1)
        os.kill(os.getpid(), signal.SIGTERM)
os.register_at_fork(after_in_parent=sigterm_in_the_fork_hook)

def worker_mask():
    return sorted(int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, []))

with terminate_as_interrupt():
    pool = make_pool(2)
    try:
        try:
            pool.submit(worker_mask).result()
        except KeyboardInterrupt:
            print("interrupted")
        else:
            print("lost")
        held = {int(signal.SIGINT), int(signal.SIGTERM), int(signal.SIGHUP)}
        print("parent holds", sorted(held & set(signal.pthread_sigmask(signal.SIG_BLOCK, []))))
        print("worker holds", sorted(held & set(pool.submit(worker_mask).result())))
    finally:
        pool.terminate()
"""


def test_a_sigterm_that_lands_while_the_pool_forks_still_ends_the_trial():
    # Python swallows an exception raised in an after-fork hook: a SIGTERM turned
    # KeyboardInterrupt that arrived there was lost and the trial ran on (seen as a flaky
    # SIGTERM test). The pool holds the ending signals over its forks; the workers let them
    # through again.
    done = subprocess.run([sys.executable, "-c", FORK_RACE], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.stdout.splitlines() == ["interrupted", "parent holds []", "worker holds []"], (
        done.stdout, done.stderr)
    assert "Exception ignored" not in done.stderr, done.stderr
