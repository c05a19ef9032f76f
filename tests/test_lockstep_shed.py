"""A lockstep fleet that drops its ended robots (``Lockstep(shed_from=...)``) ends every run
bit for bit where the whole fleet ends it: the same poses, times, failures and flags."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocol.dispatch import OUTBOX_HIGH_WATER
from robot import commands as c
from robot.lockstep import Lockstep, compile_program
from robot.profile import load_profile

D = math.radians
PAPER = load_profile("paper")


def _with(profile, **errors):
    return dataclasses.replace(profile, errors=dataclasses.replace(profile.errors, **errors))


KINDS = [  # every kind of random slip, none, and whole pulses off: noise rows of any subset
    PAPER, load_profile("ideal"),
    _with(PAPER, slip_accel_sigma_s2=2e-5, slip_sigma=2e-3, slip_per_accel_s2=8e-6),
    _with(PAPER, slip_accel_sigma_s2=2e-5), _with(PAPER, slip_sigma=2e-3),
    _with(PAPER, slip_per_accel_s2=8e-6, pulse_quantization=False),
]


def _stream(rng: np.random.Generator) -> list[c.Command]:
    def mm(span: float) -> float:
        return round(float(rng.uniform(-span, span)), 1)

    out: list[c.Command] = [c.Logon()]
    for _ in range(int(rng.integers(1, 6))):
        k = int(rng.integers(0, 5))
        out.append([c.GoRel(mm(400), mm(400), D(mm(180)), mm(300) + 300),
                    c.Stop(mm(900), mm(900), D(mm(180))), c.Spin(D(mm(270))),
                    c.Velocity(float(rng.uniform(200, 1000))),
                    c.SetPose(mm(400), mm(400), D(mm(180)))][k])
    return out


def _fleet(seed: int, n: int, max_s: float, shed_from: int | None):
    rng = np.random.default_rng(seed)
    streams = [_stream(rng) for _ in range(n)]
    profiles = [KINDS[int(k)] for k in rng.integers(0, len(KINDS), n)]
    fleet = Lockstep(profiles, [compile_program(s) for s in streams],
                     [np.random.default_rng([seed, i]) for i in range(n)],
                     rng.uniform(-300, 300, (n, 3)), rng.uniform(0, 200, n), max_s=max_s,
                     issue_ahead=OUTBOX_HIGH_WATER, shed_from=shed_from)
    sheds = 0
    while fleet.live.any():
        rows = len(fleet.rows)
        fleet.tick()
        sheds += len(fleet.rows) < rows
    return fleet.outcome(), sheds


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(4, 40), max_s=st.sampled_from([2.5, 20.0]))
def test_a_fleet_that_drops_its_ended_robots_ends_every_run_bit_for_bit_alike(seed, n, max_s):
    whole, none = _fleet(seed, n, max_s, None)
    shed, sheds = _fleet(seed, n, max_s, 2)
    assert none == 0 and sheds >= 1  # it did drop robots, several times as they ended
    for name in ("true_end", "estimated_end", "time_s", "failed", "failed_flags", "true_start"):
        a, b = getattr(whole, name), getattr(shed, name)
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name
