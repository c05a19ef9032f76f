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
from robot.lockstep.params import Fleet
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
        self._slips = slips if slips.any() else None
        self._all_slip = bool(slips.all())
        self._noise = _SlipNoise(fleet, rngs)
        self.x_mm = true_poses[:, 0].copy()
        self.y_mm = true_poses[:, 1].copy()
        self.theta_rad = true_poses[:, 2].copy()
        self._sin = np.sin(self.theta_rad)
        self._cos = np.cos(self.theta_rad)
        self.travel = np.zeros((2, n))
        self._last = np.zeros((2, n))

    def step(self, pulses: np.ndarray, cmd_mm_s: np.ndarray) -> None:
        """Move every body by one period of stepper pulses (``robot.plant.Plant.step``):
        ``pulses`` and the ramped wheel commands ``cmd_mm_s`` are (2, N), left and right."""
        travel = pulses * self.mm_per_pulse
        if self._slips is not None:
            travel = self._slip(travel, pulses, cmd_mm_s)
        self._last = cmd_mm_s
        self.travel = travel
        self._arc(travel[0], travel[1])

    def _slip(self, travel: np.ndarray, pulses: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """The slips of ``robot.plant.Plant.step``. The scalar plant slips only a moving
        wheel pair; a still one travels 0 mm, and 0 mm times the slip factor (which lies in
        [0, 1]) is the same 0 mm, so only the random draws need the moving mask."""
        assert self._slips is not None
        accel = np.abs(cmd - self._last) / self.period_s
        braking = np.abs(cmd) < np.abs(self._last)  # the body slides on: travel gained
        if braking.any():
            accel = np.where(braking, -accel, accel)
        slip = accel * self._per_accel
        if len(self._noise.rows):
            slipping = self._slips & ((pulses[0] != 0.0) | (pulses[1] != 0.0))
            self._noise.add(slipping, accel, slip, self._accel_sigma, self._sigma)
        slipped = travel * (1.0 - np.minimum(slip, 1.0))  # min(slip, 1.0)'s value
        return slipped if self._all_slip else np.where(self._slips, slipped, travel)

    def _arc(self, travel_left: np.ndarray, travel_right: np.ndarray) -> None:
        """``robot.kinematics.arc_step`` for every body (sin and cos of the heading are kept
        from the last period: the same numbers as computing them again)."""
        d_theta = (travel_right - travel_left) / self.wheelbase_mm
        ds = 0.5 * (travel_left + travel_right)
        straight = np.abs(d_theta) < 1e-9
        theta = self.theta_rad + d_theta
        sin1 = np.sin(theta)
        cos1 = np.cos(theta)
        radius = ds / d_theta
        x_arc = self.x_mm + radius * (sin1 - self._sin)
        y_arc = self.y_mm - radius * (cos1 - self._cos)
        if not np.count_nonzero(straight):
            self.x_mm, self.y_mm, self.theta_rad = x_arc, y_arc, theta
            self._sin, self._cos = sin1, cos1
            return
        x_line = self.x_mm + ds * self._cos
        y_line = self.y_mm + ds * self._sin
        self.x_mm = np.where(straight, x_line, x_arc)
        self.y_mm = np.where(straight, y_line, y_arc)
        self.theta_rad = np.where(straight, self.theta_rad, theta)
        self._sin = np.where(straight, self._sin, sin1)
        self._cos = np.where(straight, self._cos, cos1)

    def pose(self, i: int) -> Pose:
        """Robot ``i``'s true pose (x_mm, y_mm, theta_rad)."""
        return (float(self.x_mm[i]), float(self.y_mm[i]), float(self.theta_rad[i]))


class _SlipNoise:
    """The half-normal draws of the random slips, read ahead from each robot's stream.

    Each robot with random slips takes the same number of draws in every period it moves
    (2 for the acceleration part, 2 for the per-period part), and
    :data:`SLIP_BLOCK` is a multiple of every such count, so a robot's block runs out exactly
    at its end: a refill draws a whole fresh block (numpy's Generator fills ``out`` with the
    numbers it would draw one at a time), one call per robot in the period it runs out. The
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
        both, only_accel = self._accel & self._per_period, self._accel & ~self._per_period
        self._kinds = ("both" if both.all() else "accel" if only_accel.all()
                       else "per_period" if not self._accel.any() else "mixed")
        """What every noisy robot draws: ``both`` random slips, only the ``accel`` part,
        only the ``per_period`` part, or ``mixed`` (each robot its own)."""
        self._all_rows = len(self.rows) == fleet.which.shape[0]
        count = len(self.rows)
        self._block = np.zeros((SLIP_BLOCK, count))  # draw k of robot b at [k, b]: the
        self._flat = self._block.reshape(-1)  # robots' k-th draws side by side in memory
        self._ids = np.arange(count, dtype=np.int64)
        self._used = np.full(count, SLIP_BLOCK, np.int64)  # draws used of each block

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
                block[:, lo:lo + len(part)] = chunk.T
            else:
                block[:, part] = chunk.T
        self._used[which] = 0

    def _take(self, rows: np.ndarray, used: np.ndarray, count: int) -> list[np.ndarray]:
        """The next ``count`` draws of robots ``rows``, of whose blocks ``used`` are used."""
        flat, stride = self._flat, len(self.rows)
        pos = used * stride + rows
        out = [flat[pos + k * stride] for k in range(count)]
        if len(rows) == stride:
            self._used = used + count
        else:
            self._used[rows] = used + count
        return out

    def add(self, slipping: np.ndarray, accel: np.ndarray, slip: np.ndarray,
            accel_sigma: np.ndarray | float, sigma: np.ndarray | float) -> None:
        """Add the random slips of the robots ``slipping`` (N,) to ``slip`` (2, N, in
        place), from each wheel's acceleration ``accel`` (2, N)."""
        on = slipping[self.rows] if not self._all_rows else slipping
        if np.count_nonzero(on) == len(self.rows):
            rows = self._ids
            spent = self._used == SLIP_BLOCK
            if np.count_nonzero(spent):
                self._refill(np.flatnonzero(spent))
            used = self._used
        else:
            rows = np.flatnonzero(on)
            if not len(rows):
                return
            used = self._used[rows]
            spent = used == SLIP_BLOCK
            if np.count_nonzero(spent):
                self._refill(rows[spent])
                used = self._used[rows]
        if self._kinds == "both":
            self._add_all(rows, used, accel, slip, accel_sigma, sigma)
        elif self._kinds == "mixed":
            self._add_mixed(rows, accel, slip, accel_sigma, sigma)
        else:
            self._add_one_kind(rows, used, accel, slip, accel_sigma, sigma)

    def _robots(self, rows: np.ndarray) -> np.ndarray | slice:
        """The fleet's robot indexes of noise rows ``rows``."""
        return slice(None) if self._all_rows and len(rows) == len(self.rows) else self.rows[rows]

    def _add_all(self, rows: np.ndarray, used: np.ndarray, accel: np.ndarray, slip: np.ndarray,
                 accel_sigma: np.ndarray | float, sigma: np.ndarray | float) -> None:
        """Every noisy robot has both random slips: four draws each."""
        r = self._robots(rows)
        a_left, a_right, p_left, p_right = self._take(rows, used, 4)
        accel_sig, sig = _at(accel_sigma, r), _at(sigma, r)
        slip[0, r] = slip[0, r] + accel[0, r] * accel_sig * a_left
        slip[1, r] = slip[1, r] + accel[1, r] * accel_sig * a_right
        slip[0, r] = slip[0, r] + sig * p_left
        slip[1, r] = slip[1, r] + sig * p_right

    def _add_one_kind(self, rows: np.ndarray, used: np.ndarray, accel: np.ndarray,
                      slip: np.ndarray, accel_sigma: np.ndarray | float,
                      sigma: np.ndarray | float) -> None:
        """Every noisy robot has one kind of random slip, the same kind: two draws each."""
        r = self._robots(rows)
        left, right = self._take(rows, used, 2)
        if self._kinds == "accel":
            accel_sig = _at(accel_sigma, r)
            slip[0, r] = slip[0, r] + accel[0, r] * accel_sig * left
            slip[1, r] = slip[1, r] + accel[1, r] * accel_sig * right
        else:
            sig = _at(sigma, r)
            slip[0, r] = slip[0, r] + sig * left
            slip[1, r] = slip[1, r] + sig * right

    def _add_mixed(self, rows: np.ndarray, accel: np.ndarray, slip: np.ndarray,
                   accel_sigma: np.ndarray | float, sigma: np.ndarray | float) -> None:
        """Robots with either or both random slips: each kind under its mask."""
        a = rows[self._accel[rows]]
        if len(a):
            r = self.rows[a]
            left, right = self._take(a, self._used[a], 2)
            accel_sig = _at(accel_sigma, r)
            slip[0, r] = slip[0, r] + accel[0, r] * accel_sig * left
            slip[1, r] = slip[1, r] + accel[1, r] * accel_sig * right
        s = rows[self._per_period[rows]]
        if len(s):
            r = self.rows[s]
            left, right = self._take(s, self._used[s], 2)
            sig = _at(sigma, r)
            slip[0, r] = slip[0, r] + sig * left
            slip[1, r] = slip[1, r] + sig * right


def _at(value: np.ndarray | float, i: np.ndarray | slice) -> np.ndarray | float:
    """A per-robot constant for robots ``i``."""
    return value[i] if isinstance(value, np.ndarray) else value
