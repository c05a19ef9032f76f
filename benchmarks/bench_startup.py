"""How fast the CLI answers when it must not load rerun or pandas, and what recording costs.

    python benchmarks/bench_startup.py [--runs N]

Startup: the wall time of whole processes (`workbench --help`, `workbench check
examples/square.rob`), median and best of N runs, next to a bare `python -c pass` and
`python -c "import rerun"` for scale. Target: under 0.3 s for --help and check.

Recording: one simulated robot driving the square 20 times, the session alone and with a
SessionRecorder saving to a file (interleaved, best of 3); reported as simulated seconds per
wall second and the ratio, measured in this one run.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def timed(cmd: list[str], runs: int) -> tuple[float, float, float]:
    """(median wall, best wall, median CPU) seconds of ``cmd`` over ``runs`` runs (after one
    warm-up). CPU is the child's user + system time: on a loaded machine it is the better
    estimate of the wall time on an idle one."""
    subprocess.run(cmd, capture_output=True, env=ENV, cwd=ROOT, check=False)
    walls, cpus = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, env=ENV, cwd=ROOT, check=False)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(walls), min(walls), statistics.median(cpus)


def startup(runs: int) -> None:
    exe = shutil.which("workbench") or "workbench"
    cases = [
        ("python -c pass", [sys.executable, "-c", "pass"]),
        ("python -c 'import rerun'", [sys.executable, "-c", "import rerun"]),
        ("workbench --help", [exe, "--help"]),
        ("workbench check examples/square.rob", [exe, "check", "examples/square.rob"]),
    ]
    load = os.getloadavg()[0]
    print(f"startup, {runs} runs each, load average {load:.1f} "
          f"on {os.cpu_count()} CPUs (wall median / best, CPU median, s):")
    for name, cmd in cases:
        med, best, cpu = timed(cmd, runs)
        print(f"  {name:40s} {med:6.3f} / {best:6.3f}   cpu {cpu:6.3f}")


def recording(laps: int = 20, repeats: int = 3) -> None:
    import math

    from robot import commands as c
    from workbench.recording.recorder import SessionRecorder
    from workbench.runner import make_session

    square = [c.Go(1000.0, 0.0, 0.0, -200.0), *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
              c.Stop(0.0, 0.0, -math.pi / 2)]
    stream = [(1, c.Logon())] + [(1, cmd) for _ in range(laps) for cmd in square]

    def run(save: Path | None) -> tuple[float, float]:
        session = make_session(["1=sim"], profile="ideal", seed=0, max_s=1e6)
        recorder = SessionRecorder.open(save=save) if save else None
        if recorder:
            recorder.attach(session)
        t0 = time.perf_counter()
        try:
            session.execute(stream)
        finally:
            if recorder:
                recorder.close()
        return session.now_s, time.perf_counter() - t0

    plain, recorded = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):  # interleaved, so machine load hits both alike
            plain.append(run(None))
            recorded.append(run(Path(tmp) / "bench.rrd"))
        size = (Path(tmp) / "bench.rrd").stat().st_size
    sim_plain, wall_plain = min(plain, key=lambda r: r[1])
    sim_rec, wall_rec = min(recorded, key=lambda r: r[1])
    print(f"recording, the square x{laps} ({sim_plain:.0f} s simulated, "
          f"{round(sim_plain / 0.01)} ticks), best of {repeats}:")
    print(f"  session alone        {sim_plain / wall_plain:8.0f} x real time")
    print(f"  with SessionRecorder {sim_rec / wall_rec:8.0f} x real time "
          f"(file {size / 1e6:.1f} MB)")
    print(f"  recording costs {wall_rec / wall_plain:.2f}x the wall time of the session alone")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    startup(args.runs)
    recording()


if __name__ == "__main__":
    main()
