"""A digest of the lockstep kernel's results, to hold a speed-up to "not one bit moved".

    python benchmarks/kernel_digest.py [--tree CHECKOUT] [--shed-from N] [--fit]
    python benchmarks/kernel_digest.py --against OLD_CHECKOUT [--shed-from N] [--fit]

Runs 26 fleets (the fit's round fleet on the paper profile, with and without traces; a
trial set on each kind of random slip, fractional pulses and the ideal profile; the fit's
first sensitivities' profiles in one fleet; mixed profiles; Figure 9's square with and
without telemetry; runs that fail; random command streams on mixed profiles, with and
without telemetry, some failing) and prints a SHA-256 of every number of each outcome
(poses, times, failures, flags, placements, telemetry; measured errors of trial runs), and
with ``--fit`` of the batch fit's values and objective. ``--tree`` imports the project from
another checkout; ``--against`` runs the digest from OLD_CHECKOUT and from this checkout
and says which fleets differ (exit status 1 if any). ``--shed-from``: the fleets drop their
ended robots from that many rows (where the checkout's kernel does that; 2 makes every fleet
without telemetry shed).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()  # --tree
                       if "--tree" in sys.argv else Path(__file__).resolve().parent.parent))

import trials.calibrate as cal
from protocol.dispatch import OUTBOX_HIGH_WATER
from robot import commands as c
from robot.lockstep import Lockstep, compile_program
from robot.profile import RobotProfile, load_profile
from trials.lockstep_runs import run_piece

D = math.radians
IDEAL, PAPER = load_profile("ideal"), load_profile("paper")


def _with(profile: RobotProfile, **errors: Any) -> RobotProfile:
    return dataclasses.replace(profile, errors=dataclasses.replace(profile.errors, **errors))


NOISY = _with(PAPER, slip_accel_sigma_s2=2e-5, slip_sigma=2e-3, wear_per_m=1e-4,
              scale_error=-2e-3, scale_sigma=1e-3, slip_per_accel_s2=8e-6)
KINDS = {"noisy": NOISY, "accel": _with(PAPER, slip_accel_sigma_s2=2e-5, slip_per_accel_s2=8e-6),
         "per-period": _with(PAPER, slip_sigma=2e-3), "deterministic": _with(
             PAPER, slip_per_accel_s2=8e-6), "fractional": _with(NOISY, pulse_quantization=False),
         "ideal": IDEAL}
SQUARE = [c.Logon(), c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3,
          c.Stop(0, 0, D(-90))]


def digest(*arrays: np.ndarray) -> str:
    """The first 16 hex digits of the SHA-256 of the arrays' dtypes, shapes and bytes."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def _outcome(fleet: Lockstep) -> str:
    out = fleet.run()
    parts = [out.true_end, out.estimated_end, out.time_s, out.failed, out.failed_flags]
    parts += [np.zeros(0) if out.true_start is None else out.true_start]
    for k in sorted(out.telemetry):
        parts += [np.array([k]), out.telemetry[k]]
    return digest(*parts)


def _runs(piece: list[Any]) -> str:
    parts = []
    for _, runs in run_piece(piece):
        for r in runs:
            parts.append(np.array([r.x_e_cm, r.y_e_cm, r.theta_e_deg, *r.true_end,
                                   *r.estimated_end, r.time_s], float))
            for k in sorted(r.trace or {}):
                parts.append(r.trace[k])
    return digest(*parts)


def _trial_piece(profile: RobotProfile, n: int, seeds: tuple[int, ...], traced: int = 0,
                 label: str = "") -> list[Any]:
    return [(dataclasses.replace(j, record_first=traced), 0, j.n) for s in seeds
            for j in cal.trial_jobs(profile, n, s, f"{label}{s}:")]


def _sensitivities() -> str:
    off = cal.all_off(PAPER)
    sets = [off] + [cal.with_values(off, {p: cal.STEP[p]}) for p in cal.PARAMS]
    return _runs([part for k, p in enumerate(sets)
                  for part in _trial_piece(p, 12, (1,), label=f"{k}:")])


def _mixed() -> str:
    return _runs([(j, 0, 3) for k, p in enumerate([*KINDS.values(), PAPER])
                  for j in cal.trial_jobs(p, 3, k, f"{k}:")])


def _square(profile: RobotProfile, n: int, telemetry: range | tuple[()] = ()) -> str:
    program = compile_program(SQUARE)
    return _outcome(Lockstep([profile] * n, [program] * n,
                             [np.random.default_rng(i) for i in range(n)], np.zeros((n, 3)),
                             np.zeros(n), telemetry=telemetry, max_s=60.0,
                             issue_ahead=OUTBOX_HIGH_WATER))


def _failing() -> str:
    program = compile_program([c.Logon(), c.Stop(3000, 0, 0)])
    return _outcome(Lockstep([IDEAL, PAPER, NOISY], [program] * 3,
                             [np.random.default_rng(i) for i in range(3)], np.zeros((3, 3)),
                             np.zeros(3), max_s=2.0, telemetry=range(3),
                             issue_ahead=OUTBOX_HIGH_WATER))


def _random_streams(seed: int, count: int, telemetry: bool) -> str:
    """Random command streams (every slow and fast command the kernel covers) on the paper,
    noisy, fractional and ideal profiles with FIFOs of 1 to 32, some waits too short."""
    rng = np.random.default_rng(seed)

    def r1(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 1)

    makers: list[Callable[[], c.Command]] = [
        lambda: c.Go(r1(-900, 900), r1(-900, 900), D(r1(-180, 180)), r1(-300, 900)),
        lambda: c.GoRel(r1(-400, 400), r1(-400, 400), D(r1(-180, 180)), r1(-300, 900)),
        lambda: c.Stop(r1(-900, 900), r1(-900, 900), D(r1(-180, 180))),
        lambda: c.Spin(D(float(rng.uniform(-270, 270)))),
        lambda: c.Velocity(float(rng.uniform(200, 1000))), c.Get,
        lambda: c.SetPose(r1(-400, 400), r1(-400, 400), D(r1(-180, 180))),
        lambda: c.GSetPose(r1(-900, 900), r1(-900, 900), D(r1(-180, 180)))]
    fifos = [dataclasses.replace(IDEAL, motion=dataclasses.replace(IDEAL.motion,
                                                                   fifo_capacity=k))
             for k in (1, 2, 3, 32)]
    streams, starts, profiles = [], [], []
    for _ in range(count):
        streams.append([c.Logon(), *(makers[int(rng.integers(0, len(makers)))]()
                                     for _ in range(int(rng.integers(1, 8))))])
        starts.append((r1(-400, 400), r1(-400, 400), D(r1(-180, 180))))
        profiles.append([fifos[int(rng.integers(0, 4))], NOISY, KINDS["fractional"],
                         PAPER][int(rng.integers(0, 4))])
    return _outcome(Lockstep(profiles, [compile_program(s) for s in streams],
                             [np.random.default_rng(seed * 1000 + i) for i in range(count)],
                             np.array(starts), np.zeros(count),
                             max_s=float(rng.choice([3.0, 20.0])),
                             telemetry=range(0, count, 3) if telemetry else (),
                             issue_ahead=OUTBOX_HIGH_WATER))


def _fit() -> str:
    fitted, value, _ = cal.calibrate(PAPER, log=lambda _s: None, engine="batch")
    return f"{digest(np.array(list(cal.values_of(fitted).values())))} {value!r}"


def cases(fit: bool) -> dict[str, Callable[[], str]]:
    """The digest's fleets by name."""
    out: dict[str, Callable[[], str]] = {
        "round 480 paper": lambda: _runs(_trial_piece(PAPER, 30, cal.DATA_SEEDS)),
        "round 480 paper, traced": lambda: _runs(_trial_piece(PAPER, 30, cal.DATA_SEEDS, 3))}
    for name, profile in KINDS.items():
        out[f"trial set, {name}"] = lambda p=profile: _runs(_trial_piece(p, 30, (1,), 2))
    out["sensitivities' profiles"] = _sensitivities
    out["mixed profiles"] = _mixed
    out["square 1000 paper"] = lambda: _square(PAPER, 1000)
    out["square 200 noisy, telemetry"] = lambda: _square(NOISY, 200, range(0, 200, 7))
    out["square 50 fractional, telemetry"] = lambda: _square(KINDS["fractional"], 50,
                                                             range(50))
    out["failing"] = _failing
    for s in range(6):
        out[f"random streams {s}, telemetry"] = lambda s=s: _random_streams(s, 40, True)
        out[f"random streams {s}"] = lambda s=s: _random_streams(100 + s, 120, False)
    if fit:
        out["the batch fit"] = _fit
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", type=Path)
    parser.add_argument("--against", type=Path)
    parser.add_argument("--shed-from", type=int)
    parser.add_argument("--fit", action="store_true")
    args = parser.parse_args()
    if args.against:
        extra = (["--fit"] if args.fit else []) + (
            ["--shed-from", str(args.shed_from)] if args.shed_from is not None else [])
        got = []
        for tree in (args.against.resolve(), Path(__file__).resolve().parent.parent):
            out = subprocess.run([sys.executable, __file__, "--tree", str(tree), *extra],
                                 check=True, capture_output=True, text=True).stdout
            got.append(dict(line.split("\t", 1) for line in out.splitlines()))
        differ = [name for name in got[0] if got[0][name] != got[1].get(name)]
        for name in got[0]:
            print(f"{name:34s} {'DIFFERENT' if name in differ else 'same'}")
        raise SystemExit(1 if differ else 0)
    if args.shed_from is not None and "shed_from" in (Lockstep.__init__.__kwdefaults__ or {}):
        Lockstep.__init__.__kwdefaults__["shed_from"] = args.shed_from
    for name, run in cases(args.fit).items():
        print(f"{name}\t{run()}", flush=True)


if __name__ == "__main__":
    main()
