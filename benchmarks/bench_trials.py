"""Trial speed: `python benchmarks/bench_trials.py [--runs 10000] [--skip-cli]`.

1. `workbench trial lane-change --n 30 --save X.rrd` end to end (start-up, runs, ablation,
   reports, plots, recording): wall seconds (target: under 3 s on the project's 2-core machine).
2. `workbench trial all --n 30` end to end: wall seconds.
3. 10,000 runs of lane-change through the process pool (telemetry off), and their statistics:
   wall seconds and runs per second (target: under 60 s).
Each is measured once per invocation; the machine's load goes into the numbers.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cli(*args: str) -> float:
    """Wall seconds of one `workbench` invocation (a fresh interpreter, as a user runs it)."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", "from workbench.cli import main; main()",
                           *args], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "RERUN_ANALYTICS": "false"})
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"workbench {' '.join(args)} failed:\n{done.stderr}")
    return wall


def many_runs(n: int) -> tuple[float, float]:
    """(wall seconds for n lane-change runs, of which the statistics took)."""
    sys.path.insert(0, str(ROOT))
    from robot.profile import load_profile
    from trials.batch import Job, make_pool, run_jobs
    from trials.stats import runs_frame, summarize

    prof = load_profile("paper")
    t0 = time.perf_counter()
    with make_pool() as pool:
        runs = run_jobs([Job("lc", prof, "lane-change", n, 0)], pool=pool)["lc"]
    t1 = time.perf_counter()
    summary = summarize(runs_frame(runs))
    t2 = time.perf_counter()
    assert summary["lane-change"]["n"] == n
    return t2 - t0, t2 - t1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--skip-cli", action="store_true")
    args = ap.parse_args()
    print(f"cores usable: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.2f} at start")
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            wall = cli("trial", "lane-change", "--n", "30", "--out", tmp, "--save",
                       f"{tmp}/lc.rrd")
            print(f"workbench trial lane-change --n 30 --save X.rrd: {wall:.2f} s wall "
                  "(target < 3 s)")
            wall = cli("trial", "lane-change", "--n", "30", "--out", tmp)
            print(f"workbench trial lane-change --n 30: {wall:.2f} s wall")
            wall = cli("trial", "all", "--n", "30", "--out", tmp)
            print(f"workbench trial all --n 30: {wall:.2f} s wall")
    wall, stats = many_runs(args.runs)
    print(f"{args.runs} lane-change runs (pool, telemetry off) + statistics: {wall:.2f} s wall "
          f"({args.runs / wall:.0f} runs/s; statistics {stats:.2f} s; target < 60 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
