"""Simulation speed: one robot, and fleets of robots on the scalar and the batch engine.

    python benchmarks/bench_sim.py [--seconds 2] [--fleets 1,10,100,1000]
    python benchmarks/bench_sim.py --fleet [--repeats 7] [--tree CHECKOUT]
    python benchmarks/bench_sim.py --fleet --against OLD_CHECKOUT [--rounds 5]

1. One SimRobot on Figure 9's square: times real time with telemetry on (as `workbench run`
   records it) and off, ideal and paper profiles (target, issue 2: 1,000x on one core).
2. Fleets: N robots (paper profile, each its own random stream and start) driving the
   square, as N SimRobots ticked in turn and as one lockstep fleet (robot.lockstep):
   simulated seconds per wall second of the whole fleet ("x real time") and robot-seconds
   per wall second; the same end poses on both (to 1e-6 mm). Target (issue 16): 1,000
   robots at 20x real time or better.

With --fleet, only the lockstep kernel's fleets of the calibration (``workbench profile
fit``), each carried out by ``trials.lockstep_runs.run_piece`` in this process, the least
wall time of ``--repeats``: a round's fleet (4 maneuvers x 30 runs x 4 data seeds = 480
runs, 905 periods) on the paper profile and with random slips on, the same with 16 runs, a
3,600-run fleet, and the eight fleets of the first sensitivities (7,200 runs of 15 profiles,
each run once, as ``run_jobs`` carries them out: since ``twin_jobs``, 4,800 simulated).
``--tree`` imports the project from another checkout instead of this one.
With ``--against OLD_CHECKOUT`` it runs that, alternately from OLD_CHECKOUT and from this
checkout (separate processes, ``--rounds`` each), and prints each fleet's median times and
their ratio, old / new.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()  # --tree
                       if "--tree" in sys.argv else Path(__file__).resolve().parent.parent))

from robot import commands as c
from robot.lockstep import Lockstep, compile_program
from robot.profile import RobotProfile, load_profile
from robot.sim import SimRobot

HERE = Path(__file__).resolve().parent.parent
TREE = Path(sys.path[0])
"""The checkout whose project this run imports (``--tree``, else this one)."""
D = math.radians
SQUARE = [c.Logon(), c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3,
          c.Stop(0, 0, D(-90))]


def square_robot(profile: RobotProfile, seed: int, record: bool,
                 start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> SimRobot:
    """A SimRobot given the square (all of it fits its FIFO)."""
    robot = SimRobot(profile, np.random.default_rng(seed), start, record=record)
    for command in SQUARE:
        robot.submit(command)
    return robot


def one_robot(profile: RobotProfile, record: bool, seconds: float) -> float:
    """Times real time of one robot on the square, repeated for ``seconds``."""
    sim = wall = 0.0
    while wall < seconds:
        robot = square_robot(profile, 0, record)
        ex = robot.executive
        t0 = time.perf_counter()
        while not ex.is_idle:
            robot.tick()
        wall += time.perf_counter() - t0
        sim += robot.time_s
    return sim / wall


def starts(n: int) -> list[tuple[float, float, float]]:
    """Where the robots of a fleet of n are put down: all at the square's corner (the
    simulation has no collisions; each stands off by its own placement error)."""
    return [(0.0, 0.0, 0.0)] * n


def scalar_fleet(profile: RobotProfile, n: int) -> tuple[float, float, float, np.ndarray]:
    """(simulated seconds, wall seconds, CPU seconds, true end poses) of n SimRobots ticked
    in turn."""
    robots = [square_robot(profile, i, False, p) for i, p in enumerate(starts(n))]
    busy = list(robots)
    t0, c0 = time.perf_counter(), time.process_time()
    while busy:
        for robot in busy:
            robot.tick()
        busy = [r for r in busy if not r.executive.is_idle]
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = max(r.time_s for r in robots)
    return sim, wall, cpu, np.array([r.true_pose for r in robots])


def batch_fleet(profile: RobotProfile, n: int) -> tuple[float, float, float, np.ndarray]:
    """(simulated seconds, wall seconds, CPU seconds, true end poses) of one lockstep fleet
    of n."""
    program = compile_program(SQUARE)
    fleet = Lockstep([profile] * n, [program] * n,
                     [np.random.default_rng(i) for i in range(n)], np.array(starts(n)),
                     np.zeros(n, np.int64))
    t0, c0 = time.perf_counter(), time.process_time()
    out = fleet.run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return fleet.time_s, wall, cpu, out.true_end


def fit_pieces() -> dict[str, list]:
    """The calibration's lockstep fleets by name (see the module's docstring): lists of
    ``trials.lockstep_runs`` pieces."""
    import dataclasses

    import trials.calibrate as cal
    from trials.lockstep_runs import pieces

    paper = load_profile("paper")
    slips = dataclasses.replace(paper, errors=dataclasses.replace(
        paper.errors, slip_per_accel_s2=8e-6, slip_accel_sigma_s2=2e-5, slip_sigma=2e-3))

    def piece(profile: RobotProfile, n: int, seeds: tuple[int, ...]) -> list:
        return [(j, 0, j.n) for s in seeds for j in cal.trial_jobs(profile, n, s, f"{s}:")]

    off = cal.all_off(paper)
    sets = [off]
    for p in cal.PARAMS:
        partners = ({q: cal.TINY for q in cal.SHARED_DRAWS if q != p and q in cal.PARAMS}
                    if p in cal.SHARED_DRAWS else {})
        sets.append(cal.with_values(off, {p: cal.STEP[p], **partners}))
    jobs = [job for k, profile in enumerate(sets) for s in cal.DATA_SEEDS
            for job in cal.trial_jobs(profile, 30, s, f"{k}:{s}:")]
    try:  # as run_jobs carries them out: the runs of one simulation simulated once
        from trials.lockstep_runs import twin_jobs
    except ImportError:  # a checkout from before twin jobs
        sensitivities = [(p, None) for p in pieces(jobs, 2)]
    else:
        simulated, twins = twin_jobs(jobs)
        sensitivities = [(p, {j.label: twins[j.label] for j, _, _ in p if j.label in twins})
                         for p in pieces(simulated, 2)]
    return {"round 480 paper": [(piece(paper, 30, cal.DATA_SEEDS), None)],
            "round 480 slips": [(piece(slips, 30, cal.DATA_SEEDS), None)],
            "16 paper": [(piece(paper, 4, (cal.DATA_SEEDS[0],)), None)],
            "3600 paper": [(piece(paper, 900, (cal.DATA_SEEDS[0],)), None)],
            "sensitivities 7200": sensitivities}


def fleets(repeats: int) -> dict[str, float]:
    """The least wall time (s) of each of :func:`fit_pieces`' fleets over ``repeats``."""
    from trials.lockstep_runs import run_piece

    best = {}
    for name, parts in fit_pieces().items():
        for p, twins in parts:
            run_piece(p, *(() if twins is None else (twins,)))  # parse and compile once
        times = []
        for _ in range(repeats if len(parts) == 1 else max(1, repeats // 3)):
            t0 = time.perf_counter()
            for p, twins in parts:
                run_piece(p, *(() if twins is None else (twins,)))
            times.append(time.perf_counter() - t0)
        best[name] = min(times)
    return best


def against(old: Path, rounds: int, repeats: int) -> None:
    """:func:`fleets` from ``old`` and from this checkout, alternately, in separate
    processes; medians and ratios."""
    import json
    import statistics
    import subprocess

    got: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    print(f"load average {os.getloadavg()[0]:.2f} at start; old {old}, new {HERE}")
    for _ in range(rounds):
        for side, tree in (("old", old), ("new", HERE)):
            out = subprocess.run([sys.executable, __file__, "--fleet", "--json", "--tree",
                                  str(tree), "--repeats", str(repeats)], check=True,
                                 capture_output=True, text=True).stdout
            for name, t in json.loads(out.splitlines()[-1]).items():
                got[side].setdefault(name, []).append(t)
    print("fleet                | old ms (median) | new ms (median) | old / new")
    for name, old_times in got["old"].items():
        a, b = statistics.median(old_times), statistics.median(got["new"][name])
        print(f"{name:20s} | {a * 1e3:15.1f} | {b * 1e3:15.1f} | x{a / b:.2f}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--fleets", default="1,10,100,1000")
    parser.add_argument("--fleet", action="store_true")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--tree", type=Path)
    parser.add_argument("--against", type=Path)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.fleet and args.against:
        against(args.against.resolve(), args.rounds, args.repeats)
        return
    if args.fleet:
        best = fleets(args.repeats)
        if args.json:
            import json

            print(json.dumps(best))
        else:
            import robot.lockstep.motion as motion

            print(f"{motion.__file__}: load average {os.getloadavg()[0]:.2f}")
            for name, t in best.items():
                print(f"{name:20s} {t * 1e3:8.1f} ms")
        return
    print(f"load average {os.getloadavg()[0]:.2f} at start")
    for name in ("ideal", "paper"):
        profile = load_profile(name)
        for record in (True, False):
            rate = one_robot(profile, record, args.seconds)
            print(f"{name:6s} telemetry={'on ' if record else 'off'}: {rate:7.0f} x real time "
                  f"({1e6 / (rate * 100):.1f} us per 10 ms tick)")
    profile = load_profile("paper")
    print("x real time: the fleet's simulated seconds per wall second, and per CPU second "
          "of this process (what a quiet core gives)")
    print("robots | scalar x real time: wall (CPU) | batch x real time: wall (CPU) | "
          "ratio (CPU)")
    for n in (int(v) for v in args.fleets.split(",")):
        s_sim, s_wall, s_cpu, s_end = scalar_fleet(profile, n)
        b_sim, b_wall, b_cpu, b_end = batch_fleet(profile, n)
        same = bool(np.abs(s_end[:, :2] - b_end[:, :2]).max() <= 1e-6
                    and np.abs(s_end[:, 2] - b_end[:, 2]).max() <= 1e-9)
        print(f"{n:6d} | {s_sim / s_wall:9.1f} ({s_sim / s_cpu:9.1f}) | "
              f"{b_sim / b_wall:9.1f} ({b_sim / b_cpu:9.1f}) | "
              f"x{s_wall / b_wall:5.2f} (x{s_cpu / b_cpu:5.2f})"
              f"{'' if same else '  END POSES DIFFER'}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
