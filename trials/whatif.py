"""What-if: how close to Table 2 would the fit get with error-model features the robot core
lacks? ``python -m trials.whatif``. An experiment for the robot engineer, not used by the
workbench: it runs the maneuvers with a prototype plant (a subclass of ``robot.plant.Plant``
built here, robot/ unchanged) that adds

- ``slip_accel_sigma_s2``: random slip growing with acceleration, a per-period half-normal
  slip fraction of this times the wheel's commanded (ramped) acceleration in mm/s^2;
- ``wheelbase_sigma_mm``: a per-run draw of the true wheelbase (normal, this sigma).

The extra draws come from a stream of their own, (seed, maneuver, run, 1), so the existing
ones are unchanged; then the same linearised fit as trials.calibrate is run with 9 parameters.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from robot.plant import Plant
from robot.profile import ErrorModel, RobotProfile, load_profile
from robot.sim import SimRobot
from trials import calibrate
from trials.batch import make_pool
from trials.maneuvers import MANEUVER_NAMES, load_maneuver
from trials.measure import end_errors
from trials.seeds import maneuver_key, run_rng
from trials.simrun import execute

EXTRA: tuple[str, ...] = ("slip_accel_sigma_s2", "wheelbase_sigma_mm")
STEP_EXTRA = {"slip_accel_sigma_s2": 1e-5, "wheelbase_sigma_mm": 1.0}


class _Plant(Plant):
    def __init__(self, base: Plant, robot: SimRobot, extra: dict[str, float],
                 rng: np.random.Generator) -> None:
        self.__dict__.update(base.__dict__)
        self._robot = robot
        self._k = extra.get("slip_accel_sigma_s2", 0.0)
        self._extra_rng = rng
        self.wheelbase_mm += extra.get("wheelbase_sigma_mm", 0.0) * float(rng.standard_normal())
        self._prev = (0.0, 0.0)
        self._noise = np.abs(rng.standard_normal(200_000)).tolist()
        self._i = 0

    def step(self, pulses_left: float, pulses_right: float) -> Any:
        ex = self._robot.executive
        cmd = (ex.cmd_left_mm_s, ex.cmd_right_mm_s)
        if self._k and (pulses_left or pulses_right):
            a_l = abs(cmd[0] - self._prev[0]) / self.period_s
            a_r = abs(cmd[1] - self._prev[1]) / self.period_s
            i = self._i % len(self._noise)
            self._i += 2
            f_l = 1.0 - min(1.0, self._k * a_l * self._noise[i])
            f_r = 1.0 - min(1.0, self._k * a_r * self._noise[i + 1])
            self._prev = cmd
            return super().step(pulses_left * f_l, pulses_right * f_r)
        self._prev = cmd
        return super().step(pulses_left, pulses_right)


def _run(args: tuple[RobotProfile, str, int, int, dict[str, float]]) -> tuple[float, ...]:
    profile, name, seed, i, extra = args
    m = load_maneuver(name)
    robot = SimRobot(profile, run_rng(seed, name, i), m.start_pose, run_index=i, record=False)
    rng = np.random.default_rng(np.random.SeedSequence([seed, maneuver_key(name), i, 1]))
    robot.plant = _Plant(robot.plant, robot, extra, rng)
    execute(robot, m.commands)
    return end_errors(m.target_pose, robot.true_pose)


def run_errors(profile: RobotProfile, extra: dict[str, float], n: int, seed: int,
               pool: ProcessPoolExecutor) -> np.ndarray:
    """Per-run errors (4, n, 3) with the prototype features."""
    tasks = [(profile, name, seed, i, extra) for name in MANEUVER_NAMES for i in range(n)]
    out = list(pool.map(_run, tasks, chunksize=10))
    return np.array(out).reshape(len(MANEUVER_NAMES), n, 3)


def main(argv: Sequence[str] | None = None) -> int:
    n, seed = 30, 0
    profile = load_profile("paper")
    params = (*calibrate.PARAMS, *EXTRA)
    steps = {**calibrate.STEP, **STEP_EXTRA}
    off = ErrorModel.none()
    with make_pool() as pool:
        base = run_errors(profile.with_errors(off), {}, n, seed, pool)
        grads = []
        for p in params:
            if p in EXTRA:
                e = run_errors(profile.with_errors(off), {p: steps[p]}, n, seed, pool)
            else:
                e = run_errors(profile.with_errors(dataclasses.replace(off, **{p: steps[p]})),
                               {}, n, seed, pool)
            grads.append((e - base) / steps[p])
        grads_a = np.array(grads)
        rng = np.random.default_rng(1)
        scale = np.array([steps[p] for p in params])
        floor = calibrate.FLOOR

        def values(z: np.ndarray) -> np.ndarray:
            v = scale * z
            return np.array([x if p in calibrate.SIGNED else max(abs(x), floor.get(p, 0.0))
                             for p, x in zip(params, v, strict=True)])

        best = None
        corr = np.zeros_like(base)
        for rnd in range(3):
            def model(z: np.ndarray, c: np.ndarray = corr) -> float:
                return calibrate.cell_objective(base + c + np.tensordot(values(z), grads_a, 1))

            starts = [rng.uniform(-3, 3, len(params)) for _ in range(80)]
            if best is not None:
                starts.insert(0, best[0])
            z, val = min((calibrate.nelder_mead(model, s, 0.5, 300, lambda _s: None)
                          for s in starts), key=lambda t: t[1])
            v = values(z)
            errors = dataclasses.replace(off, **{p: float(x) for p, x in zip(params, v, strict=True)
                                                 if p not in EXTRA})
            extra = {p: float(x) for p, x in zip(params, v, strict=True) if p in EXTRA}
            sim = run_errors(profile.with_errors(errors), extra, n, seed, pool)
            sim_val = calibrate.cell_objective(sim)
            print(f"round {rnd}: model {val:.3f} simulated {sim_val:.3f}", file=sys.stderr)
            if best is None or sim_val < best[1]:
                best = (z, sim_val, v, sim)
            corr = sim - (base + np.tensordot(v, grads_a, 1))
    z, val, v, sim = best
    for p, x in zip(params, v, strict=True):
        print(f"{p} = {x:.6g}")
    mae = np.abs(sim).mean(axis=1)
    std = sim.std(axis=1, ddof=1)
    ok = 0
    for k, (stat, ours) in enumerate((("mean", mae), ("std", std))):
        for i, m in enumerate(MANEUVER_NAMES):
            for j, err in enumerate(("x_e_cm", "y_e_cm", "theta_e_deg")):
                paper = calibrate._PAPER[k, i, j]
                ratio = ours[i, j] / paper
                ok += 0.5 <= ratio <= 2.0
                print(f"# {m:12s} {err:12s} {stat:4s} ours {ours[i, j]:8.4f} paper {paper:7.3f} "
                      f"ratio {ratio:5.2f}{'' if 0.5 <= ratio <= 2 else ' OUT'}")
    print(f"# objective {val:.3f}; {ok}/24 cells within x2")
    return 0


if __name__ == "__main__":
    sys.exit(main())
