"""The lockstep kernel is proven equal to the scalar SimRobot: tick by tick on the paper's
maneuvers and on random command streams, on the ideal profile and under every error source,
with the per-run random draws of the scalar path."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robot import commands as c
from robot.profile import load_profile
from tests.lockstep_helpers import D, assert_same_runs, logged_on
from trials.maneuvers import MANEUVER_NAMES, load_maneuver

IDEAL = load_profile("ideal")
PAPER = load_profile("paper")


def _with(profile, **changes):
    motion = {k: v for k, v in changes.items() if k == "fifo_capacity"}
    errors = {k: v for k, v in changes.items() if k != "fifo_capacity"}
    return dataclasses.replace(profile, motion=dataclasses.replace(profile.motion, **motion),
                               errors=dataclasses.replace(profile.errors, **errors))


def _maneuver_streams():
    return {name: [cmd for _, cmd in load_maneuver(name).commands] for name in MANEUVER_NAMES}


def test_every_maneuver_on_the_ideal_profile_matches_tick_by_tick():
    streams = _maneuver_streams()
    names = list(streams)
    assert_same_runs([IDEAL] * 4, [streams[n] for n in names], [0, 1, 2, 3],
                     [load_maneuver(n).start_pose for n in names])


def test_every_maneuver_on_the_paper_profile_matches_with_the_same_draws():
    streams = _maneuver_streams()
    names = [n for n in MANEUVER_NAMES for _ in range(3)]
    assert_same_runs([PAPER] * len(names), [streams[n] for n in names],
                     list(range(len(names))), [load_maneuver(n).start_pose for n in names],
                     driven_m=[0.0, 17.5, 229.0] * 4)


def test_the_figure_9_square_with_random_slips_and_fractional_pulses_matches():
    square = logged_on(c.Go(1000, 0, 0, -200), *[c.GoRel(0, 1000, D(90), -200)] * 3,
                       c.Stop(0, 0, D(-90)))
    noisy = _with(PAPER, slip_accel_sigma_s2=2e-5, slip_sigma=2e-3, wear_per_m=1e-4,
                  scale_error=-2e-3, scale_sigma=1e-3, slip_per_accel_s2=8e-6)
    fractional = _with(noisy, pulse_quantization=False)
    profiles = [noisy, fractional, noisy, IDEAL]
    assert_same_runs(profiles, [square] * 4, [5, 6, 7, 8], [(0.0, 0.0, 0.0)] * 4,
                     driven_m=[3.0, 0.0, 600.0, 1.0], max_s=60.0)


def test_a_run_that_cannot_rest_in_time_fails_at_the_same_tick_and_pose():
    long_way = logged_on(c.Stop(3000, 0, 0))
    assert_same_runs([IDEAL, PAPER], [long_way, long_way], [0, 1], [(0.0, 0.0, 0.0)] * 2,
                     max_s=2.0)


def test_a_fifo_smaller_than_the_stream_is_fed_as_the_master_feeds_it():
    chain = logged_on(c.Velocity(800), *[c.GoRel(200, 0, 0, 200)] * 6, c.Velocity(300),
                      c.GoRel(0, 300, D(90), 150), c.Spin(D(-90)), c.Stop(1400, 600, 0))
    profiles = [_with(IDEAL, fifo_capacity=k) for k in (1, 2, 3, 32)]
    assert_same_runs(profiles, [chain] * 4, [0, 0, 0, 0], [(0.0, 0.0, 0.0)] * 4)


# ---------------------------------------------------------------------- random streams

_mm = st.floats(-900, 900, allow_nan=False).map(lambda v: round(v, 1))
_rel = st.floats(-400, 400, allow_nan=False).map(lambda v: round(v, 1))
_deg = st.floats(-180, 180, allow_nan=False).map(lambda v: D(round(v, 1)))
_exit = st.floats(-300, 900, allow_nan=False).map(lambda v: round(v, 1))
_slow = st.one_of(
    st.builds(c.Go, _mm, _mm, _deg, _exit),
    st.builds(c.GoRel, _rel, _rel, _deg, _exit),
    st.builds(c.Stop, _mm, _mm, _deg),
    st.builds(c.Spin, st.floats(-270, 270, allow_nan=False).map(D)),
    st.builds(c.Velocity, st.floats(200, 1000, allow_nan=False)),
)
_fast = st.one_of(st.just(c.Get()), st.just(c.GGet()), st.builds(c.SetPose, _rel, _rel, _deg),
                  st.builds(c.GSetPose, _mm, _mm, _deg))
_stream = st.lists(st.one_of(_slow, _slow, _slow, _fast), min_size=1, max_size=7).map(
    lambda cmds: logged_on(*cmds))
_start = st.tuples(_rel, _rel, _deg)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(streams=st.lists(st.tuples(_stream, _start, st.sampled_from([1, 2, 32])),
                        min_size=2, max_size=5))
def test_random_command_streams_on_the_ideal_profile_match_tick_by_tick(streams):
    profiles = [_with(IDEAL, fifo_capacity=cap) for _, _, cap in streams]
    assert_same_runs(profiles, [s for s, _, _ in streams], list(range(len(streams))),
                     [start for _, start, _ in streams], max_s=20.0)


_errors = st.fixed_dictionaries({
    "placement_sigma_mm": st.floats(0, 5), "placement_sigma_deg": st.floats(0, 1),
    "slip_per_accel_s2": st.floats(0, 2e-5), "slip_accel_sigma_s2": st.sampled_from([0.0, 1e-5]),
    "slip_sigma": st.sampled_from([0.0, 1e-3]), "wear_per_m": st.floats(0, 1e-3),
    "scale_error": st.floats(-6e-3, 6e-3), "scale_sigma": st.floats(0, 2e-3),
    "diameter_mismatch": st.floats(-5e-3, 5e-3), "diameter_mismatch_sigma": st.floats(0, 1e-3),
    "wheelbase_error_mm": st.floats(-3, 3), "pulse_quantization": st.booleans(),
})


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models=st.lists(st.tuples(_errors, st.integers(0, 2**32 - 1), st.floats(0, 200)),
                       min_size=2, max_size=4),
       name=st.sampled_from(MANEUVER_NAMES))
def test_any_error_model_ends_each_run_where_the_scalar_robot_ends_it(models, name):
    maneuver = load_maneuver(name)
    stream = [cmd for _, cmd in maneuver.commands]
    assert_same_runs([_with(PAPER, **errors) for errors, _, _ in models],
                     [stream] * len(models), [seed for _, seed, _ in models],
                     [maneuver.start_pose] * len(models),
                     driven_m=[d for _, _, d in models])


def test_one_fleet_mixes_maneuvers_profiles_and_start_poses():
    streams = _maneuver_streams()
    names = list(streams)
    profiles = [IDEAL, PAPER, _with(PAPER, slip_sigma=1e-3), IDEAL]
    starts = [(100.0, -50.0, D(10)), (0.0, 0.0, 0.0), (-30.0, 20.0, D(-5)), (0.0, 0.0, math.pi)]
    assert_same_runs(profiles, [streams[n] for n in names], [11, 12, 13, 14], starts,
                     driven_m=[0.0, 5.0, 9.5, 2.0])


def test_the_kernel_reads_the_same_numbers_from_a_stream_one_at_a_time_or_in_a_block():
    a, b = np.random.default_rng(42), np.random.default_rng(42)
    singles = [*a.standard_normal(3), float(a.standard_normal()),
               *np.abs(a.standard_normal(4096))[:10]]
    block = b.standard_normal(14)
    block[4:] = np.abs(block[4:])
    assert np.array_equal(np.array(singles), block)
    c, rows = np.random.default_rng(42), np.empty((2, 7))  # the kernel's refill: a block
    c.standard_normal(out=rows[0])  # drawn into each robot's row of a scratch array
    c.standard_normal(out=rows[1])
    drawn = rows.reshape(-1)
    drawn[4:] = np.abs(drawn[4:])
    assert np.array_equal(drawn, block)


def test_a_robot_whose_odometry_believes_other_wheels_than_its_body_has_matches():
    """A calibrated profile: [geometry] (what the executive believes) apart from [plant] (the
    body the plant moves); the kernel must take each from its own table."""
    from trials.umbmark.square import square_maneuver

    believes = dataclasses.replace(PAPER, plant=PAPER.true_geometry,
                                   geometry=dataclasses.replace(
                                       PAPER.geometry, mm_per_pulse_left=0.9992,
                                       mm_per_pulse_right=1.0008, wheelbase_mm=198.3))
    square = [cmd for _, cmd in square_maneuver(100.0, "ccw").commands]
    assert_same_runs([believes, PAPER, believes], [square] * 3, [1, 2, 3],
                     [(0.0, 0.0, 0.0)] * 3, driven_m=[0.0, 40.5, 97.25], max_s=60.0)


def _half_normal_slips(kinds, moving):
    """(what _SlipNoise added, what each robot's own stream gives), per robot (t, 2): the
    periods of ``moving`` (T, N)."""
    from robot.lockstep.params import Fleet
    from robot.lockstep.plant import _SlipNoise

    on = {"accel": (1.0, 0.0), "per_period": (0.0, 1.0), "both": (1.0, 1.0)}
    profiles = [_with(PAPER, slip_accel_sigma_s2=on[k][0], slip_sigma=on[k][1]) for k in kinds]
    n = len(kinds)
    noise = _SlipNoise(Fleet(profiles), [np.random.default_rng(i) for i in range(n)])
    slips = np.zeros((len(moving), 2, n))
    for t, m in enumerate(moving):
        noise.add(m, np.ones((2, n)), slips[t], 1.0, 1.0)  # slip = the draws (their sum)
    got, want = [], []
    for i, kind in enumerate(kinds):
        got.append(slips[moving[:, i], :, i])
        per = 4 if kind == "both" else 2
        h = np.abs(np.random.default_rng(i).standard_normal(per * len(got[i]))).reshape(-1, per)
        want.append(h[:, :2] + h[:, 2:] if per == 4 else h)
    return got, want


def test_slip_draws_follow_each_robots_stream_through_block_refills_of_any_subset():
    from robot.lockstep.plant import SLIP_BLOCK

    n = 70  # more robots than one refill chunk
    half = SLIP_BLOCK // 2 + 40
    moving = np.concatenate([np.ones((half, n), bool),  # every robot, then random subsets
                             np.random.default_rng(7).random((half, n)) < 0.7])
    for kinds in (["accel"] * n, ["both"] * n,
                  [("accel", "per_period", "both")[i % 3] for i in range(n)]):
        got, want = _half_normal_slips(kinds, moving)
        assert all(len(g) > SLIP_BLOCK // 2 for g in got)  # every block ran out at least once
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
