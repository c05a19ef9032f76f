"""The true bodies of N robots at once: ``robot.plant.Plant``, one row per robot.

The plant's equations live here for the lockstep path and in ``robot/plant.py`` for the
scalar one; a change to the error model is made in both, and the equality tests
(tests/test_lockstep_equal.py) fail until the two agree again.

Random draws come from each robot's own Generator in the scalar plant's order: three
placement normals, the diameter-mismatch normal and the scale normal when the body is made
(:func:`initial_draws`), then, per moving period, the half-normals of the random slips (left
then right for the acceleration part, then left then right for the per-period part). numpy's
Generator gives the same numbers drawn one at a time or in a block, so each robot's stream is
read ahead in blocks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robot.frames import Pose
from robot.lockstep.arith import py_min
from robot.lockstep.params import Fleet, taken
from robot.plant import WEAR_LIMIT
from robot.units import deg_to_rad

SLIP_BLOCK = 512
"""Half-normals read ahead per robot with random slips (a multiple of 4: see
:class:`_SlipNoise`)."""
_REFILL_CHUNK = 64
"""Robots whose blocks are drawn into one scratch array at a time and copied into the
draw-major blocks while still in cache (256 KB: a whole-fleet transposed copy was 4.3 ms a
refill for 1,000 robots, in chunks of 64 it is 0.6 ms)."""


def initial_draws(rngs: Sequence[np.random.Generator]) -> np.ndarray:
    """(N, 5): each robot's placement normals (x, y, heading), its diameter-mismatch normal
    and its scale normal, the first five numbers of its stream (``robot.sim.placed_pose``,
    then ``robot.plant.Plant``)."""
    return np.array([rng.standard_normal(5) for rng in rngs]).reshape(len(rngs), 5)


def placed_poses(fleet: Fleet, start_poses: np.ndarray, draws: np.ndarray) -> np.ndarray:
    """(N, 3): where each body really stands (``robot.sim.placed_pose``)."""
    sigma_mm = fleet.column(lambda p: p.errors.placement_sigma_mm)
    sigma_rad = fleet.column(lambda p: deg_to_rad(p.errors.placement_sigma_deg))
    return np.stack([start_poses[:, 0] + sigma_mm * draws[:, 0],
                     start_poses[:, 1] + sigma_mm * draws[:, 1],
                     start_poses[:, 2] + sigma_rad * draws[:, 2]], axis=1)


class BatchPlant:
    """N true bodies. ``x_mm``, ``y_mm``, ``theta_rad`` (N,): the true poses; ``travel``
    (2, N): each wheel's true travel over the last period (mm), left then right."""

    def __init__(self, fleet: Fleet, rngs: Sequence[np.random.Generator],
                 true_poses: np.ndarray, mismatch_draws: np.ndarray, driven_m: np.ndarray,
                 period_s: float, scale_draws: np.ndarray | None = None) -> None:
        n = len(fleet.which)
        col = fleet.column
        wear = col(lambda p: p.errors.wear_per_m)
        scaled = wear * driven_m.astype(np.float64)
        draws = np.zeros(n) if scale_draws is None else scale_draws
        scale = col(lambda p: p.errors.scale_error) + col(lambda p: p.errors.scale_sigma) * draws
        worn = (1.0 + scale) * (1.0 - py_min(scaled, WEAR_LIMIT))
        mismatch = (col(lambda p: p.errors.diameter_mismatch)
                    + col(lambda p: p.errors.diameter_mismatch_sigma) * mismatch_draws)
        self.diameter_mismatch = mismatch
        left = col(lambda p: p.true_geometry.mm_per_pulse_left) * worn * (1.0 - 0.5 * mismatch)
        right = col(lambda p: p.true_geometry.mm_per_pulse_right) * worn * (1.0 + 0.5 * mismatch)
        self.mm_per_pulse = np.stack([np.broadcast_to(left, (n,)), np.broadcast_to(right, (n,))])
        self.wheelbase_mm = col(lambda p: p.true_geometry.wheelbase_mm
                                + p.errors.wheelbase_error_mm)
        self.period_s = period_s
        self._per_accel = col(lambda p: p.errors.slip_per_accel_s2)
        self._accel_sigma = col(lambda p: p.errors.slip_accel_sigma_s2)
        self._sigma = col(lambda p: p.errors.slip_sigma)
        slips = fleet.flags(lambda p: bool(p.errors.slip_per_accel_s2
                                           or p.errors.slip_accel_sigma_s2 or p.errors.slip_sigma))
        self._set_slips(slips)
        self._noise = _SlipNoise(fleet, rngs)
        self.x_mm = true_poses[:, 0].copy()
        self.y_mm = true_poses[:, 1].copy()
        self.theta_rad = true_poses[:, 2].copy()
        self._sc = np.array([np.sin(self.theta_rad), np.cos(self.theta_rad)])
        self.travel = np.zeros((2, n))
        self._last = np.zeros((2, n))
        self._prepare()

    def _set_slips(self, slips: np.ndarray) -> None:
        """(N,) bool: the robots with any slip."""
        self._slips = slips if slips.any() else None
        self._all_slip = bool(slips.all())

    def _prepare(self) -> None:
        """The constants as arrays of the full shape, and the scratch of a step."""
        n = len(self.x_mm)
        self._sc_next = np.empty((2, n))
        self._x_next, self._y_next, self._theta_next = np.empty(n), np.empty(n), np.empty(n)
        self._diff = np.empty((2, n))
        self._s = [np.empty(n) for _ in range(4)]
        self._wheelbase = np.broadcast_to(np.asarray(self.wheelbase_mm, np.float64),
                                          (n,)).copy()
        self._half = np.full(n, 0.5)
        self._straight = np.full(n, 1e-9)
        self._straight_mask = np.empty(n, bool)
        self._w = [np.empty((2, n)) for _ in range(3)]
        self._period2 = np.full((2, n), self.period_s)
        self._per_accel2 = np.broadcast_to(np.asarray(self._per_accel, np.float64),
                                           (2, n)).copy()
        self._zero2, self._one2 = np.zeros((2, n)), np.ones((2, n))
        self._slip_now = np.empty((2, n))
        self._braking, self._moving = np.empty((2, n), bool), np.empty((2, n), bool)
        self._slipping = np.empty(n, bool)

    def taken(self, rows: np.ndarray) -> BatchPlant:
        """The bodies of robots ``rows`` (indexes into these) as they stand, between steps."""
        new = object.__new__(BatchPlant)
        new.period_s = self.period_s
        for name in ("diameter_mismatch", "mm_per_pulse", "wheelbase_mm", "_per_accel",
                     "_accel_sigma", "_sigma", "x_mm", "y_mm", "theta_rad", "_sc", "travel",
                     "_last"):
            setattr(new, name, taken(getattr(self, name), rows))
        new._set_slips(np.zeros(len(rows), bool) if self._slips is None
                       else self._slips[rows])
        new._noise = self._noise.taken(rows)
        new._prepare()
        return new

    def step(self, pulses: np.ndarray, cmd_mm_s: np.ndarray) -> None:
        """Move every body by one period of stepper pulses (``robot.plant.Plant.step``):
        ``pulses`` and the ramped wheel commands ``cmd_mm_s`` are (2, N), left and right."""
        travel = np.multiply(pulses, self.mm_per_pulse, out=self.travel)
        if self._slips is not None:
            travel = self._slip(travel, pulses, cmd_mm_s)
            np.copyto(self._last, cmd_mm_s)  # the caller's array changes in place
        self._arc(travel[0], travel[1])

    def _slip(self, travel: np.ndarray, pulses: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """The slips of ``robot.plant.Plant.step``. The scalar plant slips only a moving
        wheel pair; a still one travels 0 mm, and 0 mm times the slip factor (which lies in
        [0, 1]) is the same 0 mm, so only the random draws need the moving mask."""
        assert self._slips is not None
        w1, w2, w3 = self._w
        accel = np.divide(np.abs(np.subtract(cmd, self._last, w1), w1), self._period2, w1)
        braking = np.less(np.abs(cmd, w2), np.abs(self._last, w3),  # the body slides on:
                          self._braking)  # travel gained
        if np.count_nonzero(braking):
            np.negative(accel, out=accel, where=braking)
        slip = np.multiply(accel, self._per_accel2, self._slip_now)
        if len(self._noise.rows):
            moving = np.not_equal(pulses, self._zero2, self._moving)
            slipping = np.logical_and(np.logical_or(moving[0], moving[1], self._slipping),
                                      self._slips, self._slipping)
            self._noise.add(slipping, accel, slip, self._accel_sigma, self._sigma)
        factor = np.subtract(self._one2, np.minimum(slip, self._one2, out=w2), w2)
        if self._all_slip:  # min(slip, 1.0)'s value
            return np.multiply(travel, factor, travel)
        np.copyto(travel, np.multiply(travel, factor, w3), where=self._slips)
        return travel

    def _arc(self, travel_left: np.ndarray, travel_right: np.ndarray) -> None:
        """``robot.kinematics.arc_step`` for every body (sin and cos of the heading are kept
        from the last period: the same numbers as computing them again). Written into
        arrays made once, every operand of the full shape (see
        ``robot.lockstep.motion.BatchExecutive.tick``)."""
        mul, add, sub = np.multiply, np.add, np.subtract
        s1, s2, s3, s4 = self._s
        d_theta = np.divide(sub(travel_right, travel_left, s1), self._wheelbase, s1)
        ds = mul(self._half, add(travel_left, travel_right, s2), s2)
        straight = np.less(np.abs(d_theta, s3), self._straight, self._straight_mask)
        sc0, sc1 = self._sc, self._sc_next  # sin, cos of the heading before and after
        theta = add(self.theta_rad, d_theta, self._theta_next)
        np.sin(theta, sc1[0])
        np.cos(theta, sc1[1])
        radius = np.divide(ds, d_theta, s3)
        diff = sub(sc1, sc0, self._diff)
        x_arc = add(self.x_mm, mul(radius, diff[0], s4), self._x_next)
        y_arc = sub(self.y_mm, mul(radius, diff[1], s4), self._y_next)
        if np.count_nonzero(straight):
            np.copyto(x_arc, add(self.x_mm, mul(ds, sc0[1], s4), s4), where=straight)
            np.copyto(y_arc, add(self.y_mm, mul(ds, sc0[0], s4), s4), where=straight)
            np.copyto(theta, self.theta_rad, where=straight)
            np.copyto(sc1[0], sc0[0], where=straight)
            np.copyto(sc1[1], sc0[1], where=straight)
        self._x_next, self.x_mm = self.x_mm, x_arc
        self._y_next, self.y_mm = self.y_mm, y_arc
        self._theta_next, self.theta_rad = self.theta_rad, theta
        self._sc_next, self._sc = sc0, sc1

    def pose(self, i: int) -> Pose:
        """Robot ``i``'s true pose (x_mm, y_mm, theta_rad)."""
        return (float(self.x_mm[i]), float(self.y_mm[i]), float(self.theta_rad[i]))


class _SlipNoise:
    """The half-normal draws of the random slips, read ahead from each robot's stream.

    Each robot with random slips takes the same number of draws in every period it moves
    (2 for the acceleration part, 2 for the per-period part), and
    :data:`SLIP_BLOCK` is a multiple of every such count, so a robot's block runs out exactly
    at its end: a refill draws a whole fresh block (numpy's Generator fills ``out`` with the
    numbers it would draw one at a time), one call per robot. Nothing else reads a robot's
    stream after its first five numbers, so when its block is drawn does not change its
    numbers: the blocks used up are refilled together, in the first period in which one of
    them could be needed (counted down, not looked for in every period). The
    blocks are stored draw-major (the k-th draws of all robots side by side), so that robots
    that moved in the same periods, at the same place in their blocks, read neighbouring
    memory. A period's draws are read in the scalar plant's order: left then right, the
    acceleration part first."""

    def __init__(self, fleet: Fleet, rngs: Sequence[np.random.Generator]) -> None:
        accel = fleet.flags(lambda p: bool(p.errors.slip_accel_sigma_s2))
        per_period = fleet.flags(lambda p: bool(p.errors.slip_sigma))
        self.rows = np.flatnonzero(accel | per_period)
        self._rngs = [rngs[i] for i in self.rows.tolist()]
        self._accel = accel[self.rows]
        self._per_period = per_period[self.rows]
        count = len(self.rows)
        # draw k of robot b at [k, b]: the robots' k-th draws side by side in memory; four
        # rows more, read (and not used) for a robot that has used its block up and does
        # not move
        self._block = np.zeros((SLIP_BLOCK + 4, count))
        self._used = np.full(count, SLIP_BLOCK, np.int64)  # draws used of each block
        self._layout(fleet.which.shape[0])

    def _layout(self, n: int) -> None:
        """What follows from the noisy rows, their kinds and their blocks, in a fleet of
        ``n``."""
        both, only_accel = self._accel & self._per_period, self._accel & ~self._per_period
        self._kinds = ("both" if both.all() else "accel" if only_accel.all()
                       else "per_period" if not self._accel.any() else "mixed")
        """What every noisy robot draws: ``both`` random slips, only the ``accel`` part,
        only the ``per_period`` part, or ``mixed`` (each robot its own)."""
        self._all_rows = len(self.rows) == n
        count = len(self.rows)
        self._flat = self._block.reshape(-1)
        assert np.may_share_memory(self._flat, self._block) or not self._block.size
        self._ids = np.arange(count, dtype=np.int64)
        self._offsets = np.arange(4)[:, None] * count  # a period's draws after the first
        self._per_from = np.where(self._accel, 2 * count, 0)  # the per-period pair's place
        self._draws = 2 * self._accel.astype(np.int64) + 2 * self._per_period  # a period's
        self._safe = 0  # calls of add that need no refill (each robot moves once a call)
        self._flat_rows = np.stack([self.rows, self.rows + n])  # (2, rows) in a (2, N) array

    def taken(self, robots: np.ndarray) -> _SlipNoise:
        """The draws of robots ``robots`` (ascending indexes into this fleet), each block
        where it stands."""
        new = object.__new__(_SlipNoise)
        kept = np.flatnonzero(np.isin(self.rows, robots))  # noise rows kept
        new.rows = np.searchsorted(robots, self.rows[kept])
        new._rngs = [self._rngs[b] for b in kept.tolist()]
        new._accel, new._per_period = self._accel[kept], self._per_period[kept]
        new._block = np.ascontiguousarray(self._block[:, kept])  # _flat a view of it
        new._used = self._used[kept]
        new._layout(len(robots))
        return new

    def _refill(self, which: np.ndarray) -> None:
        """Robots ``which`` (indexes into :attr:`rows`) have used their blocks up."""
        rngs, block = self._rngs, self._block
        fresh = np.empty((_REFILL_CHUNK, SLIP_BLOCK))
        every = len(which) == len(self.rows)  # which is then 0, 1, ... in order
        for lo in range(0, len(which), _REFILL_CHUNK):
            part = which[lo:lo + _REFILL_CHUNK]
            chunk = fresh[:len(part)]
            for k, b in enumerate(part.tolist()):
                rngs[b].standard_normal(out=chunk[k])
            np.abs(chunk, out=chunk)
            if every:
                block[:SLIP_BLOCK, lo:lo + len(part)] = chunk.T
            else:
                block[:SLIP_BLOCK, part] = chunk.T
        self._used[which] = 0

    def add(self, slipping: np.ndarray, accel: np.ndarray, slip: np.ndarray,
            accel_sigma: np.ndarray | float, sigma: np.ndarray | float) -> None:
        """Add the random slips of the robots ``slipping`` (N,) to ``slip`` (2, N, in
        place), from each wheel's acceleration ``accel`` (2, N).

        Every noisy robot's next draws are read at its own place in its block (one gather
        for each part of the slip), and the sums are kept only where the robot slips (and
        has that part): the others read numbers they do not use, and their blocks stay where
        they were."""
        every = self._all_rows
        rows = self.rows
        on = slipping if every else slipping[rows]
        if not np.count_nonzero(on):
            return
        used = self._used
        if self._safe <= 0:  # a block may run out: fill every used-up block now (a robot's
            spent = used == SLIP_BLOCK  # numbers do not depend on when they are drawn)
            if np.count_nonzero(spent):
                self._refill(np.flatnonzero(spent))
            self._safe = int(((SLIP_BLOCK - used) // self._draws).min())
        self._safe -= 1
        place = used * len(rows) + self._ids
        acc, sl = (accel, slip) if every else (accel.take(self._flat_rows),
                                               slip.take(self._flat_rows))
        kinds = self._kinds
        if kinds == "mixed":
            draws = self._flat.take(place + self._offsets[:2])  # (2, rows): left, right
            added = sl + acc * _at(accel_sigma, rows, every) * draws
            np.copyto(sl, added, where=on & self._accel)
            draws = self._flat.take(place + self._per_from + self._offsets[:2])
            added = sl + _at(sigma, rows, every) * draws
            np.copyto(sl, added, where=on & self._per_period)
        else:
            draws = self._flat.take(place + self._offsets[:4 if kinds == "both" else 2])
            if kinds != "per_period":
                added = sl + acc * _at(accel_sigma, rows, every) * draws[:2]
                np.copyto(sl, added, where=on)
            if kinds != "accel":
                added = sl + _at(sigma, rows, every) * draws[2 if kinds == "both" else 0:]
                np.copyto(sl, added, where=on)
        if not every:
            slip.put(self._flat_rows, sl)
        used += on * self._draws


def _at(value: np.ndarray | float, rows: np.ndarray, every: bool) -> np.ndarray | float:
    """A per-robot constant for the noise rows ``rows`` (all robots when ``every``)."""
    return value if every or not isinstance(value, np.ndarray) else value[rows]
