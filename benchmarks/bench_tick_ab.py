"""A/B of the scalar tick of two checkouts of this repository, alternating, in CPU time.

    python benchmarks/bench_tick_ab.py OLD_CHECKOUT [NEW_CHECKOUT] [--rounds 6]

Each round runs, in a fresh interpreter per checkout (old, then new), one ``SimRobot``
(paper profile, seed 0) driving Figure 9's square over and over for about 1 s of CPU time,
in three settings: open floor with telemetry off, open floor with telemetry on, and in
examples/layouts/room.json from its pose ``start`` with telemetry on (the sonar, and
for a checkout that has it, the contact). It prints simulated seconds per CPU second of
each checkout, the median over the rounds and the new/old ratio, with the load average.
CPU time (``time.process_time``) is steadier than wall time on a shared machine; the
rounds alternate so that a change in load falls on both.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r'''
import json, math, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
from robot import commands as c
from robot.profile import load_profile
from robot.sim import SimRobot
from workbench.layout import load

D = math.radians
SQUARE = [c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3, c.Stop(0, 0, D(-90))]
room = load(sys.argv[1] + "/examples/layouts/room.json")
p = room.pose("start")
place = (10.0 * p.x_cm, 10.0 * p.y_cm, D(p.theta_deg))
ROOM = room.to_obstacles().in_frame(*place)  # the square from start stays in the room
profile = load_profile("paper")
out = {}
for name, record, obstacles in (("open floor, telemetry off", False, None),
                                ("open floor, telemetry on", True, None),
                                ("room.json, telemetry on", True, ROOM)):
    sim = cpu = 0.0
    while cpu < 1.0:
        t0 = time.process_time()
        r = SimRobot(profile, np.random.default_rng(0), (0.0, 0.0, 0.0), record=record,
                     obstacles=obstacles)
        r.submit(c.Logon())
        for cmd in SQUARE:
            r.submit(cmd)
        r.run_until_idle(60.0)
        cpu += time.process_time() - t0
        sim += r.time_s
    out[name] = sim / cpu
print(json.dumps(out))
'''


def _once(root: Path) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", CHILD, str(root)], capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path, nargs="?",
                        default=Path(__file__).resolve().parents[1])
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    print(f"load average at start {os.getloadavg()[0]:.2f}")
    runs: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
    for _ in range(args.rounds):
        runs["old"].append(_once(args.old.resolve()))
        runs["new"].append(_once(args.new.resolve()))
    print(f"{'setting':28s} {'old x real time':>16s} {'new x real time':>16s}  new/old")
    for name in runs["old"][0]:
        old = statistics.median(r[name] for r in runs["old"])
        new = statistics.median(r[name] for r in runs["new"])
        print(f"{name:28s} {old:16.0f} {new:16.0f}  {new / old:.3f}")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
