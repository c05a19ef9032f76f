"""N robot executives in lockstep: ``robot.executive.Executive.tick`` over (N,) arrays.

The same equations in the same order as the scalar executive: take the next command when
nothing is under way, track the path segment (exit points, deceleration plan, temporary
target and the curvature cap) or turn the SPIN, ramp the wheel commands, make whole pulses,
dead-reckon. Events (a command starting, a path switch at an exit point, a rest point
reached) happen per robot under masks; the Python loops below run once per event *kind* in a
period, never once per robot. The two wheels are the rows of (2, N) arrays (left, right), so
that each operation on them is one numpy call.

What the executive does that this does not (HOLD, MANUAL, CANCEL, ERROR, sonar) is refused
when the program is compiled (``robot.lockstep.program``).

Numerics: every operation is the scalar one, elementwise; sin and cos are numpy's, which give
the C library's values (the ones ``math`` gives) on the machines tested. The curvature uses
numpy's atan2 and sqrt(dx^2 + dy^2) for ``math.hypot``, which may differ from the scalar's
in the last bit: the wheel commands then differ by about 1e-13 mm/s and the whole pulses, the
odometry and the path decisions not at all (tests/test_lockstep_equal.py).
"""

from __future__ import annotations

import math

import numpy as np

from robot.executive import REST_TOLERANCE_MM
from robot.lockstep.arith import approach_speed, ramp_toward, wrap_angle
from robot.lockstep.params import Column, ExecutiveParams
from robot.lockstep.program import PATH, SPIN, VELOCITY
from robot.lockstep.tables import FleetTables

NONE, SEGMENT, TURN = 0, 1, 2
"""What a robot is doing (:attr:`BatchExecutive.motion`): nothing, a path segment, a SPIN."""

_HALF_PI = 0.5 * math.pi
_SIGN_MARGIN = 1e-9
"""Within this of a right angle the sign of the bearing test is computed as the scalar
computes it (see :meth:`BatchExecutive._behind`)."""
_SIDES = np.array([[-1.0], [1.0]])
"""Left wheel, right wheel: the sign of the curvature's term in each wheel's speed."""


def _at(value: Column, i: np.ndarray) -> Column:
    """A per-robot constant for robots ``i``."""
    return value[i] if isinstance(value, np.ndarray) else value


def _wheels(left: Column, right: Column, n: int) -> np.ndarray:
    """(2, N) of a left and a right per-robot constant."""
    return np.stack([np.broadcast_to(left, (n,)), np.broadcast_to(right, (n,))]).astype(float)


class BatchExecutive:
    """The executives of N robots. State: the dead-reckoned pose ``x_mm``, ``y_mm``,
    ``theta_rad``; the current path frame ``fx``, ``fy``, ``ft`` (and its ``fc``, ``fs``);
    ``motion`` (:data:`NONE`, :data:`SEGMENT`, :data:`TURN`) and ``active`` (its command's
    index k); the segment's ``end_x``, ``is_stop`` and its plan ``tail``, ``rest_ahead``,
    ``succ`` (a path is queued next); ``spin_target``; ``cruise``, ``speed`` (planned centre
    speed), ``cmd`` (2, N: the ramped wheel commands, mm/s), ``rem`` (2, N: the pulse
    remainders); ``popped`` (slow commands taken from the FIFO) and ``fed`` (slow commands
    given to it). ``target_x``/``target_y`` hold the temporary target (NaN when none) when
    ``targets``. ``moved`` tells whether the last tick took a command from a FIFO."""

    def __init__(self, params: ExecutiveParams, tables: FleetTables, start_poses: np.ndarray,
                 *, targets: bool = False) -> None:
        n = len(start_poses)
        self.params = params
        self.tables = tables
        self.x_mm = start_poses[:, 0].astype(np.float64)
        self.y_mm = start_poses[:, 1].astype(np.float64)
        self.theta_rad = start_poses[:, 2].astype(np.float64)
        zeros = np.zeros(n)
        self.fx, self.fy, self.ft = zeros.copy(), zeros.copy(), zeros.copy()
        self.fc, self.fs = np.ones(n), zeros.copy()
        self.motion = np.zeros(n, np.int8)
        self.active = np.zeros(n, np.int64)
        self.end_x = zeros.copy()
        self.is_stop = np.zeros(n, bool)
        self.tail = zeros.copy()
        self.rest_ahead = np.ones(n, bool)
        self.succ = np.zeros(n, bool)
        self._switchable = np.zeros(n, bool)  # on a GO with a path queued next
        self.spin_target = zeros.copy()
        self.cruise = np.broadcast_to(params.cruise_mm_s, (n,)).astype(np.float64)
        self.speed = zeros.copy()
        self.cmd = np.zeros((2, n))
        self.rem = np.zeros((2, n))
        self.popped = np.zeros(n, np.int64)
        self.fed = np.zeros(n, np.int64)
        self.moved = self.rested = False
        self._may_start = True  # a robot may be idle with commands queued
        self._turning = 0  # robots on a SPIN
        self.targets = targets
        self.target_x = np.full(n, np.nan)
        self.target_y = np.full(n, np.nan)
        self._h = _wheels(params.h_left, params.h_right, n)
        self._h_one = bool((self._h == 1.0).all())  # x / 1.0 and 1.0 * x are x: skip them
        self._k2_zero = isinstance(params.k2_mm_per_rad, float) and params.k2_mm_per_rad == 0.0
        self._half_wheelbase = 0.5 * params.wheelbase_mm  # as 0.5 * T * kappa groups it
        self._all_quantize = bool(params.quantize.all())

    # ------------------------------------------------------------------ state

    @property
    def cmd_left(self) -> np.ndarray:
        """(N,) the left wheel's ramped speed command, mm/s."""
        return self.cmd[0]

    @property
    def cmd_right(self) -> np.ndarray:
        """(N,) the right wheel's ramped speed command, mm/s."""
        return self.cmd[1]

    def is_idle(self) -> np.ndarray:
        """(N,) bool: nothing under way, nothing queued, wheels at rest."""
        return ((self.motion == NONE) & (self.popped == self.fed)
                & ~(self.cmd != 0.0).any(axis=0))

    def active_seq(self) -> np.ndarray:
        """(N,) int: the FIFO sequence number of the command under way, 0 when none."""
        return np.where(self.motion != NONE, self.active + 1, 0)

    def path_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The dead-reckoned pose in the current path frame (theta wrapped)."""
        dx = self.x_mm - self.fx
        dy = self.y_mm - self.fy
        return (self.fc * dx + self.fs * dy, -self.fs * dx + self.fc * dy,
                wrap_angle(self.theta_rad - self.ft))

    def set_fed(self, fed: np.ndarray) -> None:
        """The FIFO now holds commands through ``fed - 1``: re-plan the segments that see
        more of it (the executive's ``_plan_dirty`` on a push)."""
        changed = fed != self.fed
        self.fed = fed
        if np.count_nonzero(changed):
            self._may_start = True
            replan = np.flatnonzero(changed & (self.motion == SEGMENT))
            if len(replan):
                self._plan(replan)

    # ------------------------------------------------------------------ events

    def _plan(self, i: np.ndarray) -> None:
        """Refresh the deceleration plan of segments ``i`` (``robot.lookahead``:
        ``tail_length``, ``successor_is_path``) for what the FIFO holds now."""
        t = self.tables
        k = self.active[i]
        g = t.base[i] + k
        fed = self.fed[i]
        succ = (t.next_move[g] < fed) & t.next_is_path[g]
        self.succ[i] = succ
        self.rest_ahead[i] = t.is_stop[g] | ~succ
        self._switchable[i] = succ & ~t.is_stop[g]
        self.tail[i] = t.tails[t.tail_start[g] + np.minimum(fed - k - 1, t.tail_len[g] - 1)]

    def _enter(self, i: np.ndarray, k: np.ndarray) -> None:
        """Robots ``i`` enter path command ``k`` (``_enter_segment``)."""
        t = self.tables
        g = t.base[i] + k
        self.fx[i], self.fy[i], self.ft[i] = t.fx[g], t.fy[g], t.ft[g]
        self.fc[i], self.fs[i] = t.fc[g], t.fs[g]
        self.end_x[i] = t.end_x_mm[g]
        self.is_stop[i] = t.is_stop[g]
        self.motion[i] = SEGMENT
        self.active[i] = k
        self._plan(i)

    def _start_next(self, i: np.ndarray) -> None:
        """``_start_next``: robots ``i`` take queued commands until one is a motion."""
        t = self.tables
        self.moved = True
        while len(i):
            k = self.popped[i]
            g = t.base[i] + k
            kind = t.kind[g]
            self.popped[i] = k + 1
            vel = kind == VELOCITY
            self.cruise[i[vel]] = t.value[g[vel]]
            turn = kind == SPIN
            if np.count_nonzero(turn):
                j = i[turn]
                self._turning += len(j)
                self.motion[j] = TURN
                self.active[j] = k[turn]
                self._switchable[j] = False
                self.spin_target[j] = self.theta_rad[j] + t.value[g[turn]]
            path = kind == PATH
            if np.count_nonzero(path):
                self._enter(i[path], k[path])
            i = i[vel]
            i = i[self.popped[i] < self.fed[i]]

    def _switch(self, i: np.ndarray, px: np.ndarray, dx: np.ndarray, dy: np.ndarray) -> None:
        """``_switch_at_exit``: robots ``i`` are at or past their GO's exit point with a path
        queued next; take it (and the VELOCITYs before it), and again while past its exit.
        ``px``, ``dx``, ``dy`` (the pose in the path frame) are updated in place."""
        t = self.tables
        self.moved = True
        while len(i):
            g = t.base[i] + self.active[i]
            nxt = t.next_move[g]
            speed = t.last_speed[g]
            has = ~np.isnan(speed)
            self.cruise[i[has]] = speed[has]
            self.popped[i] = nxt + 1
            self._enter(i, nxt)
            dx[i] = self.x_mm[i] - self.fx[i]
            dy[i] = self.y_mm[i] - self.fy[i]
            px[i] = self.fc[i] * dx[i] + self.fs[i] * dy[i]
            i = i[self._switchable[i] & (px[i] >= self.end_x[i])]

    # ------------------------------------------------------------------ the tick

    def tick(self) -> np.ndarray:
        """One control period for every robot; returns the pulses, (2, N) left and right.
        Sets ``moved`` (a command was taken from a FIFO) and ``rested`` (a robot came to
        rest: it may be idle now)."""
        p = self.params
        self.moved = self.rested = False
        if self._may_start:  # only after a rest or a FIFO push can a robot start
            start = (self.motion == NONE) & (self.popped < self.fed)
            if np.count_nonzero(start):
                self._start_next(np.flatnonzero(start))
            self._may_start = False
        seg = self.motion == SEGMENT
        dx = self.x_mm - self.fx
        dy = self.y_mm - self.fy
        px = self.fc * dx + self.fs * dy
        switch = self._switchable & (px >= self.end_x)
        if np.count_nonzero(switch):
            self._switch(np.flatnonzero(switch), px, dx, dy)
        py = -self.fs * dx + self.fc * dy
        pt = wrap_angle(self.theta_rad - self.ft)

        remaining = self.end_x - px
        distance = np.where(self.rest_ahead, remaining, remaining + self.tail)
        arrive = seg & self.rest_ahead & (remaining <= REST_TOLERANCE_MM)
        going = seg & ~arrive
        plan = approach_speed(distance, self.cruise, p.decel_mm_s2, p.period_s)
        # np.minimum picks Python's min() value (on a tie only a zero's sign may differ)
        speed = np.where(going, np.minimum(plan, self.speed + p.speed_step_mm_s),
                         np.where(arrive, 0.0, self.speed))
        steering = going & (speed != 0.0)
        want = self._steer(px, py, pt, speed, steering)
        if self._turning:
            arrive |= self._turn(np.flatnonzero(self.motion == TURN), speed, want)
        if np.count_nonzero(arrive):
            rested = arrive & ~(self.cmd != 0.0).any(axis=0)
            if np.count_nonzero(rested):
                self._turning -= int(np.count_nonzero(self.motion[rested] == TURN))
                self.motion[rested] = NONE
                self._switchable[rested] = False
                self.rested = self._may_start = True
        self.speed = speed
        return self._drive(want)

    def _steer(self, px: np.ndarray, py: np.ndarray, pt: np.ndarray, speed: np.ndarray,
               steering: np.ndarray) -> np.ndarray:
        """The temporary-target controller (``robot.controller.track_curvature`` and the
        executive's curvature cap): wheel speeds (2, N) where ``steering``, else 0.

        With K2 = 0 (every robot) its two terms are left out: adding 0 * |theta| to x_d and
        0 * theta to y_d changes at most the sign of a zero there, and neither x_d - x
        (with v > 0 where steering) nor y_d - y then changes at all."""
        p = self.params
        if self._k2_zero:
            x_d = px + p.k3_s * speed + p.k4_mm
            y_d = p.k1 * py
        else:
            x_d = px + p.k2_mm_per_rad * np.abs(pt) + p.k3_s * speed + p.k4_mm
            y_d = p.k1 * py + p.k2_mm_per_rad * pt
        ddx = x_d - px
        ddy = y_d - py
        chord = np.sqrt(ddx * ddx + ddy * ddy)
        bearing = np.arctan2(ddy, ddx) - pt
        kappa = 2.0 * np.sin(bearing) / chord
        close = chord < 1e-9
        if np.count_nonzero(close):
            kappa = np.where(close, 0.0, kappa)
        limit = p.max_curvature
        kappa = np.minimum(np.maximum(kappa, -limit), limit)
        behind = self._behind(bearing, ddx, ddy, pt)
        if np.count_nonzero(behind):
            kappa = np.where(behind, np.where(kappa >= 0.0, limit, -limit), kappa)
        if self.targets:
            self.target_x = np.where(steering, self.fx + self.fc * x_d - self.fs * y_d, np.nan)
            self.target_y = np.where(steering, self.fy + self.fs * x_d + self.fc * y_d, np.nan)
        half = self._half_wheelbase * kappa
        return np.where(steering, speed * (1.0 + _SIDES * half), 0.0)

    @staticmethod
    def _behind(bearing: np.ndarray, ddx: np.ndarray, ddy: np.ndarray, pt: np.ndarray
                ) -> np.ndarray:
        """The executive's test ``dx cos(theta) + dy sin(theta) < 0`` (the target lies behind
        the robot), from the bearing already computed: it holds where the angle between
        heading and target, taken to [0, pi], exceeds a right angle. Within
        :data:`_SIGN_MARGIN` of a right angle, where the last bits could decide, it is
        computed as the scalar computes it."""
        off = np.abs(np.abs(bearing) - math.pi)  # pi minus the angle, for |bearing| < 2 pi
        behind = off < _HALF_PI
        near = np.abs(off - _HALF_PI) < _SIGN_MARGIN
        if np.count_nonzero(near):
            for i in np.flatnonzero(near):
                theta = float(pt[i])
                behind[i] = float(ddx[i]) * math.cos(theta) + float(ddy[i]) * math.sin(theta) < 0.0
        return behind

    def _turn(self, i: np.ndarray, speed: np.ndarray, want: np.ndarray) -> np.ndarray:
        """The executive's ``_spin`` for the turning robots ``i``: their planned speed and
        wheel speeds written into ``speed`` and ``want``; returns (N,) where one reached
        its heading (within half a pulse of arc)."""
        p = self.params
        remaining = self.spin_target[i] - self.theta_rad[i]
        arc = np.abs(remaining) * 0.5 * _at(p.wheelbase_mm, i)
        arrive = arc <= REST_TOLERANCE_MM
        plan = approach_speed(arc, _at(p.spin_speed_mm_s, i), _at(p.decel_mm_s2, i),
                              p.period_s)
        turning = np.where(arrive, 0.0,
                           np.minimum(plan, self.speed[i] + _at(p.speed_step_mm_s, i)))
        speed[i] = turning
        direction = np.where(remaining > 0.0, 1.0, -1.0)
        want[:, i] = np.where(arrive, 0.0, _SIDES * direction * turning)
        out = np.zeros(len(speed), bool)
        out[i] = arrive
        return out

    def _drive(self, want: np.ndarray) -> np.ndarray:
        """Ramp the wheel commands, make the pulses, dead-reckon (eqs 3-1..3-7)."""
        p = self.params
        period = p.period_s
        self.cmd = cmd = ramp_toward(self.cmd, want, p.wheel_step_mm_s)
        pulses = self.rem + (cmd * period if self._h_one else cmd * period / self._h)
        whole = np.trunc(pulses) + 0.0  # float(int(x)): a zero is +0.0
        if self._all_quantize:
            self.rem = pulses - whole
            pulses = whole
        else:
            q = p.quantize
            self.rem = np.where(q, pulses - whole, self.rem)
            pulses = np.where(q, whole, pulses)
        v = pulses / period if self._h_one else self._h * pulses / period
        v_c = 0.5 * (v[0] + v[1])
        d_theta = (v[1] - v[0]) / p.wheelbase_mm * period
        heading = self.theta_rad + 0.5 * d_theta
        step = v_c * period
        self.x_mm = self.x_mm + step * np.cos(heading)
        self.y_mm = self.y_mm + step * np.sin(heading)
        self.theta_rad = self.theta_rad + d_theta
        return pulses
