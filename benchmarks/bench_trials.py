"""Trial speed, the scalar engine beside the batch engine (the lockstep kernel) in one run:

    python benchmarks/bench_trials.py [--sizes 30,300,3000,10000] [--skip-cli] [--fit]
    python benchmarks/bench_trials.py --search OLD_CHECKOUT [--repeats 7]

1. Runs per second of lane-change trials (paper profile, telemetry off) at each size, on the
   scalar engine (a process pool of SimRobots) and on the batch engine, with the statistics
   (runs_frame + summarize); the wall and the CPU seconds (this process and the pool's
   workers), the ratios. Target (issue 16): 10,000 runs with statistics at
   least 10 times faster than the pool, under 2 s.
2. Unless --skip-cli: `workbench trial lane-change --n 30 --save X.rrd` and `workbench trial
   all --n 30` end to end on each engine (a fresh interpreter, as a user runs it).
3. With --fit: `workbench profile fit` on each engine (the same fit; target: at least 10
   times faster), wall seconds and the CPU seconds of it and its workers.

Each figure is one measurement; the load average is printed (the machine is shared).

With --search, only the fit's model search, this checkout's against OLD_CHECKOUT's (a
directory with trials/fitmodel.py and trials/neldermead.py, e.g. `git worktree add /tmp/old
REV`), alternated in one process: `search_many` of the fit's first round on its real model
(the paper profile's sensitivities, 60 starts; its halves on the pool), one half's
`nelder_mead_many` (30 starts, 300 iterations) and the polish (1 start, 400 iterations) in
this process (their CPU time, steadier than the wall clock on a shared machine); medians of
--repeats, the old/new ratios, and whether both found the same points and values to the
bit.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def run(args: list[str]) -> tuple[float, float, str]:
    """(wall seconds, CPU seconds of it and its children, stdout) of one fresh
    interpreter."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "RERUN_ANALYTICS": "false"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed:\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def lane_changes(n: int, engine: str) -> tuple[float, float, float, dict]:
    """(wall seconds for n lane-change runs and their statistics, of which statistics, CPU
    seconds of this process and the pool's workers over the same stretch, the summary)."""
    from robot.profile import load_profile
    from trials.batch import Job, make_pool, run_jobs
    from trials.stats import runs_frame, summarize

    prof = load_profile("paper")
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    with make_pool() as pool:
        pool.submit(int).result()  # workers up before the clock starts, on both engines
        t0, c0 = time.perf_counter(), time.process_time()
        runs = run_jobs([Job("lc", prof, "lane-change", n, 0)], pool=pool,
                        engine=engine)["lc"]
        t1 = time.perf_counter()
        summary = summarize(runs_frame(runs))
        t2, c2 = time.perf_counter(), time.process_time()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the workers, reaped
    workers = (after.ru_utime - children.ru_utime) + (after.ru_stime - children.ru_stime)
    assert summary["lane-change"]["n"] == n
    return t2 - t0, t2 - t1, (c2 - c0) + workers, summary


def old_modules(checkout: Path) -> ModuleType:
    """OLD_CHECKOUT's trials/fitmodel.py as module ``bench_old_fitmodel``, its import of
    trials/neldermead.py pointed at that checkout's (``bench_old_neldermead``); both in
    sys.modules before the pool forks, so that its workers unpickle them."""
    def load(name: str, path: Path, *replace: tuple[str, str]) -> ModuleType:
        if not path.is_file():
            raise SystemExit(f"--search {checkout}: no {path.relative_to(checkout)} there")
        text = path.read_text()
        for old, new in replace:
            text = text.replace(old, new)
        module = ModuleType(name)
        sys.modules[name] = module
        exec(compile(text, str(path), "exec"), module.__dict__)
        return module

    load("bench_old_neldermead", checkout / "trials" / "neldermead.py")
    return load("bench_old_fitmodel", checkout / "trials" / "fitmodel.py",
                ("from trials.neldermead import", "from bench_old_neldermead import"))


def search_ab(checkout: Path, repeats: int) -> None:
    """The fit's first-round search, OLD_CHECKOUT's code against this one's (module
    docstring)."""
    import numpy as np

    import trials.fitmodel as new
    from robot.profile import load_profile
    from trials.batch import make_pool
    from trials.calibrate import DATA_SEEDS, sensitivities
    from trials.plausible import BOUNDS

    codes = {"old": old_modules(checkout), "new": new}
    params = new.PARAMS
    rng = np.random.default_rng(1)  # the fit's first round's starts (fit_seed 1)
    candidates = [rng.uniform(-3.0, 3.0, len(params)) for _ in range(60)]
    times: dict[str, dict[str, list[float]]] = {part: {"old": [], "new": []}
                                                for part in ("search", "half", "polish")}
    found: dict[str, set[bytes]] = {part: set() for part in times}
    with make_pool() as pool:
        base, grads = sensitivities(load_profile("paper"), 30, DATA_SEEDS, pool, params,
                                    "batch")
        print(f"cores usable: {len(os.sched_getaffinity(0))}; load average "
              f"{os.getloadavg()[0]:.2f} at start; the fit's first round: "
              f"{len(candidates)} starts, {len(params)} parameters, {base.shape[1]} runs "
              "of each maneuver")
        for r in range(repeats):
            for name in ("old", "new") if r % 2 == 0 else ("new", "old"):
                code = codes[name]
                model = code.LinearModel(base, grads, np.zeros_like(base), BOUNDS, params)
                t0 = time.perf_counter()
                z, value = code.search_many(model, candidates, pool)
                t1, c1 = time.perf_counter(), time.process_time()
                half, half_values = code.nelder_mead_many(model, np.array(candidates[:30]),
                                                          0.5, 300)
                c2 = time.process_time()
                polished, polished_value = code.nelder_mead_many(model, z[None], 0.1, 400)
                c3 = time.process_time()
                for part, took, got in (("search", t1 - t0, (z, np.float64(value))),
                                        ("half", c2 - c1, (half, half_values)),
                                        ("polish", c3 - c2, (polished, polished_value))):
                    times[part][name].append(took)
                    found[part].add(b"".join(np.asarray(g).tobytes() for g in got))
    for part, label in (("search", "search_many (halves on the pool, then the polish), wall"),
                        ("half", "one half's nelder_mead_many, in process, CPU"),
                        ("polish", "the polish, in process, CPU")):
        old_s, new_s = (statistics.median(times[part][n]) for n in ("old", "new"))
        print(f"{label}: old {old_s * 1e3:.1f} ms, new {new_s * 1e3:.1f} ms: "
              f"x{old_s / new_s:.2f}; the same points and values: {len(found[part]) == 1}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="30,300,3000,10000")
    ap.add_argument("--skip-cli", action="store_true")
    ap.add_argument("--fit", action="store_true")
    ap.add_argument("--search", type=Path, metavar="OLD_CHECKOUT")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    if args.search is not None:
        search_ab(args.search.resolve(), args.repeats)
        return 0
    import pandas  # noqa: F401  (imported before the clocks: not part of the statistics)

    from trials.stats import rounded

    print(f"cores usable: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.2f} at start")
    print("runs   | scalar runs/s (stats s) wall, CPU | batch runs/s (stats s) wall, CPU | "
          "ratio wall (CPU) | same Table 2")
    for n in (int(v) for v in args.sizes.split(",")):
        s_wall, s_stats, s_cpu, s_sum = lane_changes(n, "scalar")
        b_wall, b_stats, b_cpu, b_sum = lane_changes(n, "batch")
        same = rounded(s_sum, 4) == rounded(b_sum, 4)
        print(f"{n:6d} | {n / s_wall:8.0f} ({s_stats:5.2f}) {s_wall:7.2f} s, {s_cpu:6.2f} s CPU | "
              f"{n / b_wall:8.0f} ({b_stats:5.2f}) {b_wall:6.2f} s, {b_cpu:5.2f} s CPU | "
              f"x{s_wall / b_wall:5.1f} (x{s_cpu / b_cpu:5.1f}) | {same}")
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            for label, cli_args in (
                    ("trial lane-change --n 30 --save X.rrd",
                     ["trial", "lane-change", "--n", "30", "--out", tmp, "--save",
                      f"{tmp}/lc.rrd"]),
                    ("trial all --n 30", ["trial", "all", "--n", "30", "--out", tmp])):
                walls = {}
                for engine in ("scalar", "batch"):
                    walls[engine], _, _ = run(["-c", "from workbench.cli import main; main()",
                                               *cli_args, "--engine", engine])
                print(f"workbench {label}: scalar {walls['scalar']:.2f} s, batch "
                      f"{walls['batch']:.2f} s wall")
    if args.fit:
        fits = {engine: run(["-c", "from workbench.cli import main; main()", "profile", "fit",
                             "--held-out", "", "--engine", engine])
                for engine in ("scalar", "auto")}
        (s_wall, s_cpu, s_out), (a_wall, a_cpu, a_out) = fits["scalar"], fits["auto"]

        def fitted(out: str) -> list[str]:  # all but the time taken and the command line
            return [line for line in out.splitlines()
                    if not line.startswith(("# objective", "method = "))]

        print(f"workbench profile fit: scalar {s_wall:.1f} s wall ({s_cpu:.1f} s CPU), "
              f"batch {a_wall:.1f} s wall ({a_cpu:.1f} s CPU): x{s_wall / a_wall:.1f} wall, "
              f"x{s_cpu / a_cpu:.1f} CPU; the same fit: {fitted(s_out) == fitted(a_out)}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
