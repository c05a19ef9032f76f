"""Contact in the simulation and sonar rings (issue 14 item 2, docs/layout.md "Contact").

    python benchmarks/bench_contact.py measure      # the collision table (a few minutes)
    python benchmarks/bench_contact.py rate         # simulated s per wall s in room.json

``measure`` drives the simulated robot into the attacks of the issue, for the ideal and the
paper profile, with the paper's single forward sonar and with the three-sonar ring of
``robot/profiles/ring3.toml`` (:data:`RING3`), and counts per attack:

- ``overlap`` (before): the runs whose body overlapped an obstacle at some tick, with the
  contact switched off (the simulation as it was: bodies passed through what the sonar
  missed); the rest of the robot is the same code;
- ``hit``: the runs that hit an obstacle with contact on (the robot stopped in ERROR);
- ``hit, 3 sonars``: the same with the ring;
- ``hit, 3 sonars, corners 30 deg out``: the same with ring3's corner sonars turned 30
  degrees outwards (:func:`ring30_of`, the first try at a ring);
- ``held``: the runs that neither hit anything nor arrived (carried out the whole program):
  the sonar stopped the robot short of the obstacle and it stayed there (3 s at rest with
  the OBSTACLE flag, or 30 s of simulated time).

Attacks: a pillar of room.json's size (15 cm radius) 1.2 m ahead, 0 to 30 cm off the robot's
axis in 2 cm steps, at 200 to 1000 mm/s (16 x 5 = 80 runs); a 3 m wall across the path 1.5 m
ahead, met at 30, 35, 40 and 45 degrees, at the same speeds (20 runs); corridor.json's
``start`` to ``goal`` line (40 runs, one a seed); examples/room_square.rob at VELOCITY 1000
(1 run). Runs are seeded (run k of an attack draws from ``default_rng([7, k])``).

``rate`` runs examples/room_square.rob in room.json from ``start`` over and over for a few
seconds of CPU time per variant, alternating: open floor, the layout with contact off (the
sonar only: the cost before this change), the layout with contact, the layout with the
three-sonar ring; it prints simulated seconds per CPU second of this process (steadier than
wall time on a shared machine) and the load average.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot import commands as c
from robot.contact import clearances, in_body
from robot.profile import RobotProfile, load_profile
from robot.sim import SimRobot
from robot.sonar import Obstacles

ROOT = Path(__file__).resolve().parents[1]
LAYOUTS = ROOT / "examples" / "layouts"
SPEEDS = (200, 400, 600, 800, 1000)
OFFSETS_CM = tuple(range(0, 31, 2))
ANGLES_DEG = (30, 35, 40, 45)
CORRIDOR_RUNS = 40
RING3 = "ring3"


def ring_of(profile: RobotProfile) -> RobotProfile:
    """``profile`` with the sonars of robot/profiles/ring3.toml."""
    return profile.with_ring(load_profile(RING3).sonars)


def ring30_of(profile: RobotProfile) -> RobotProfile:
    """``profile`` with ring3's sonars, the corner ones turned 30 degrees outwards."""
    from dataclasses import replace

    return profile.with_ring(tuple(
        replace(m, heading_deg=math.copysign(30.0, m.y_mm)) if m.y_mm else m
        for m in load_profile(RING3).sonars))


def _robot(profile: RobotProfile, run: int, start: tuple[float, float, float],
           obstacles: Obstacles, contact: bool) -> SimRobot:
    robot = SimRobot(profile, np.random.default_rng([7, run]), start, obstacles=obstacles)
    if not contact:
        robot.plant.contact_model = None
    return robot


def _overlapped(robot: SimRobot, obstacles: Obstacles) -> bool:
    """Whether the body overlapped an obstacle at some recorded tick."""
    assert robot.telemetry is not None
    cols = robot.telemetry.columns()
    g = robot.profile.geometry
    hl, hw = g.body_length_mm / 2, g.body_width_mm / 2
    for x, y, t in zip(cols["true_x_mm"], cols["true_y_mm"], cols["true_theta_rad"],
                       strict=True):
        seg, circ = in_body((float(x), float(y), float(t)), obstacles.segments,
                            obstacles.circles)
        sd, cd = clearances(seg, circ, hl, hw)
        if (sd <= 0.0).any() or (cd <= 0.0).any():
            return True
    return False


def drive(profile: RobotProfile, run: int, start: tuple[float, float, float],
          obstacles: Obstacles, commands: Sequence[c.Command], contact: bool,
          max_s: float = 30.0) -> tuple[bool, bool]:
    """One run: (the body hit (contact) or overlapped (no contact) an obstacle, the robot
    arrived: it carried out the whole program, in no ERROR)."""
    robot = _robot(profile, run, start, obstacles, contact)
    robot.submit(c.Logon())
    for command in commands:
        robot.submit(command)
    held_s = 0.0
    while robot.time_s < max_s and not robot.executive.is_idle and held_s < 3.0:
        robot.run(0.5)  # held by its sonar for 3 s: it stays held, nothing more happens
        ex = robot.executive
        held_s = held_s + 0.5 if ex.obstacle and ex.at_rest else 0.0
        if ex.error_message is not None and ex.at_rest:
            break
    arrived = robot.executive.is_idle and robot.executive.error_message is None
    if contact:
        return robot.first_contact is not None, arrived
    return _overlapped(robot, obstacles), arrived


def pillar_runs() -> list[tuple[tuple[float, float, float], Obstacles, list[c.Command]]]:
    """A 15 cm pillar at (150, 250) cm, the robot 1.2 m before it, offset to its right."""
    pillar = Obstacles.from_shapes(circles=[(1500.0, 2500.0, 150.0)])
    out = []
    for off in OFFSETS_CM:
        y = 2500.0 - 10.0 * off
        for v in SPEEDS:
            out.append(((300.0, y, 0.0), pillar, [c.Velocity(v), c.Stop(2900.0, y, 0.0)]))
    return out


def wall_runs() -> list[tuple[tuple[float, float, float], Obstacles, list[c.Command]]]:
    """A 3 m wall whose middle is 1.5 m ahead, at 30..45 degrees to the path."""
    out = []
    for a in ANGLES_DEG:
        dx, dy = 1500.0 * math.cos(math.radians(a)), 1500.0 * math.sin(math.radians(a))
        wall = Obstacles.from_shapes(segments=[(1500.0 - dx, -dy, 1500.0 + dx, dy)])
        for v in SPEEDS:
            out.append(((0.0, 0.0, 0.0), wall, [c.Velocity(v), c.Stop(4000.0, 0.0, 0.0)]))
    return out


def corridor_runs() -> list[tuple[tuple[float, float, float], Obstacles, list[c.Command]]]:
    from workbench.layout import load

    room = load(LAYOUTS / "corridor.json")
    start, goal = room.pose("start"), room.pose("goal")
    ob = room.to_obstacles()
    return [((10.0 * start.x_cm, 10.0 * start.y_cm, math.radians(start.theta_deg)), ob,
             [c.Stop(10.0 * goal.x_cm, 10.0 * goal.y_cm, math.radians(goal.theta_deg))])
            for _ in range(CORRIDOR_RUNS)]


def square_runs() -> list[tuple[tuple[float, float, float], Obstacles, list[c.Command]]]:
    from robot.commands import Logon
    from workbench.layout import load
    from workbench.programs import load_program

    room = load(LAYOUTS / "room.json")
    p = room.pose("start")
    program = [cmd for _, cmd in load_program(ROOT / "examples" / "room_square.rob")
               if not isinstance(cmd, Logon)]
    return [((10.0 * p.x_cm, 10.0 * p.y_cm, math.radians(p.theta_deg)), room.to_obstacles(),
             [c.Velocity(1000.0), *program])]


ATTACKS = {"pillar 0-30 cm off the axis": pillar_runs, "wall at 30-45 deg": wall_runs,
           "corridor start to goal": corridor_runs, "room_square.rob at 1000 mm/s": square_runs}


def _count(job: tuple[str, str, str]) -> tuple[str, str, str, int, int, int]:
    attack, profile_name, variant = job
    profile = load_profile(profile_name)
    if variant == "ring":
        profile = ring_of(profile)
    elif variant == "ring30":
        profile = ring30_of(profile)
    runs = ATTACKS[attack]()
    got = [drive(profile, k, start, ob, cmds, contact=variant != "before")
           for k, (start, ob, cmds) in enumerate(runs)]
    hits = sum(hit for hit, _ in got)
    held = sum(not hit and not arrived for hit, arrived in got)
    return attack, profile_name, variant, hits, held, len(runs)


def measure() -> None:
    from trials.batch import make_pool

    jobs = [(a, p, v) for a in ATTACKS for p in ("ideal", "paper")
            for v in ("before", "one", "ring", "ring30")]
    print(f"load average {os.getloadavg()[0]:.2f}")
    with make_pool() as pool:
        got = {(a, p, v): (h, k, n) for a, p, v, h, k, n in pool.map(_count, jobs)}
    print("| attack | profile | runs | body overlapped, no contact (before) "
          "| hit, 1 sonar | held by it | hit, 3 sonars | held by them "
          "| hit, 3 sonars, corners 30 deg out | held by them |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for a in ATTACKS:
        for p in ("ideal", "paper"):
            n = got[(a, p, "before")][2]
            cells = [str(got[(a, p, "before")][0])] + [
                str(got[(a, p, v)][i]) for v in ("one", "ring", "ring30") for i in (0, 1)]
            print(f"| {a} | {p} | {n} | " + " | ".join(cells) + " |")
    print(f"load average {os.getloadavg()[0]:.2f}")


def _square_once(profile: RobotProfile, obstacles: Obstacles | None, contact: bool,
                 program: list[c.Command], start: tuple[float, float, float]) -> float:
    robot = SimRobot(profile, np.random.default_rng(0), start, obstacles=obstacles)
    if not contact:
        robot.plant.contact_model = None
    robot.submit(c.Logon())
    for command in program:
        robot.submit(command)
    robot.run_until_idle(60.0)
    return robot.time_s


def rate(seconds: float) -> None:
    from robot.commands import Logon
    from workbench.layout import load
    from workbench.programs import load_program

    room = load(LAYOUTS / "room.json")
    p = room.pose("start")
    start = (10.0 * p.x_cm, 10.0 * p.y_cm, math.radians(p.theta_deg))
    program = [cmd for _, cmd in load_program(ROOT / "examples" / "room_square.rob")
               if not isinstance(cmd, Logon)]
    ob = room.to_obstacles()
    paper = load_profile("paper")
    variants = {
        "open floor": (paper, None, False),
        "room.json, sonar, contact off": (paper, ob, False),
        "room.json, sonar and contact": (paper, ob, True),
        "room.json, 3 sonars and contact": (ring_of(paper), ob, True),
    }
    sim = dict.fromkeys(variants, 0.0)
    wall = dict.fromkeys(variants, 0.0)
    print(f"paper profile, examples/room_square.rob; load average {os.getloadavg()[0]:.2f}")
    deadline = time.process_time() + seconds * len(variants)
    while time.process_time() < deadline:
        for name, (prof, obstacles, contact) in variants.items():
            t0 = time.process_time()
            sim[name] += _square_once(prof, obstacles, contact, program, start)
            wall[name] += time.process_time() - t0
    base = sim["room.json, sonar, contact off"] / wall["room.json, sonar, contact off"]
    for name in variants:
        r = sim[name] / wall[name]
        print(f"{name:34s} {r:7.0f} x real time per CPU s ({1e6 / (100 * r):6.1f} us a tick; "
              f"{r / base:.2f} of contact off)")
    print(f"load average {os.getloadavg()[0]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("measure", "rate"))
    parser.add_argument("--seconds", type=float, default=3.0,
                        help="rate: CPU seconds per variant")
    args = parser.parse_args()
    if args.what == "measure":
        measure()
    else:
        rate(args.seconds)


if __name__ == "__main__":
    main()

