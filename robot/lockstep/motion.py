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
from robot.lockstep.arith import approach_speed, wrap_angle, wrap_angle_full
from robot.lockstep.params import Column, ExecutiveParams, TickConstants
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
        self._xy = np.ascontiguousarray(start_poses[:, :2].T, np.float64)  # x_mm, y_mm
        self.x_mm, self.y_mm = self._xy[0], self._xy[1]
        self.theta_rad = start_poses[:, 2].astype(np.float64)
        zeros = np.zeros(n)
        self._fxy = np.zeros((2, n))  # the path frame's origin, x and y
        self.fx, self.fy = self._fxy[0], self._fxy[1]
        self.ft = zeros.copy()
        self.fc, self.fs = np.ones(n), zeros.copy()
        self._neg_fs = -self.fs  # the factor of dx in py (-fs, as -fs * dx groups it)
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
        self._all_quantize = bool(params.quantize.all())
        self._c = TickConstants(params, n)
        self._dirty = True  # the masks below are to be made again (see _masks)
        self._seg = np.zeros(n, bool)  # motion == SEGMENT
        self._seg_rest = np.zeros(n, bool)  # ... and resting at the segment's end
        self._exit_sw = np.full(n, np.inf)  # end_x where switchable, else +inf
        self._s = [np.empty(n) for _ in range(6)]  # (N,) scratch
        self._b = [np.empty(n, bool) for _ in range(5)]  # (N,) bool scratch
        self._w1, self._w2 = np.empty((2, n)), np.empty((2, n))  # (2, N) scratch
        self._d = np.empty((2, n))  # the pose less the path frame's origin, this tick
        self._pp = np.empty((2, n))  # the pose in the path frame, x and y, this tick
        self._xd = np.empty((2, n))  # the temporary target in the path frame
        self._want = np.zeros((2, n))
        self._pulses = np.empty((2, n))
        self._whole = np.empty((2, n))
        self._cs = np.empty((2, n))

    # ------------------------------------------------------------------ state

    _ROW_STATE = ("_xy", "theta_rad", "_fxy", "ft", "fc", "fs", "_neg_fs", "motion", "active",
                  "end_x", "is_stop", "tail", "rest_ahead", "succ", "_switchable",
                  "spin_target", "cruise", "speed", "cmd", "rem", "popped", "fed", "target_x",
                  "target_y")
    """The arrays that hold the robots' state (robots last), as opposed to their constants
    and the tick's scratch."""

    def taken(self, rows: np.ndarray) -> BatchExecutive:
        """The executives of robots ``rows`` (indexes into these) as they stand, between
        ticks."""
        new = BatchExecutive(self.params.taken(rows), self.tables.taken(rows),
                             np.zeros((len(rows), 3)), targets=self.targets)
        for name in self._ROW_STATE:
            getattr(new, name)[...] = getattr(self, name)[..., rows]
        new._turning = int(np.count_nonzero(new.motion == TURN))
        new._may_start = self._may_start
        return new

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

    def _masks(self) -> None:
        """Make the masks that change only with events again: a robot's motion, its rest
        at the segment's end, whether it may switch at the exit point."""
        self._seg = seg = self.motion == SEGMENT
        self._seg_rest = seg & self.rest_ahead
        self._exit_sw = np.where(self._switchable, self.end_x, np.inf)
        self._dirty = False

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
        self._dirty = True

    def _enter(self, i: np.ndarray, k: np.ndarray) -> None:
        """Robots ``i`` enter path command ``k`` (``_enter_segment``)."""
        t = self.tables
        g = t.base[i] + k
        self.fx[i], self.fy[i], self.ft[i] = t.fx[g], t.fy[g], t.ft[g]
        self.fc[i], self.fs[i] = t.fc[g], t.fs[g]
        self._neg_fs[i] = -t.fs[g]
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
                self._dirty = True
                self.spin_target[j] = self.theta_rad[j] + t.value[g[turn]]
            path = kind == PATH
            if np.count_nonzero(path):
                self._enter(i[path], k[path])
            i = i[vel]
            i = i[self.popped[i] < self.fed[i]]

    def _switch(self, i: np.ndarray, pp: np.ndarray, d: np.ndarray) -> None:
        """``_switch_at_exit``: robots ``i`` are at or past their GO's exit point with a path
        queued next; take it (and the VELOCITYs before it), and again while past its exit.
        ``pp`` (2, N: the pose in the path frame, x and y) and ``d`` (2, N: the pose less the
        frame's origin) are updated in place."""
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
            dx = d[0, i] = self.x_mm[i] - self.fx[i]
            dy = d[1, i] = self.y_mm[i] - self.fy[i]
            px = pp[0, i] = self.fc[i] * dx + self.fs[i] * dy
            pp[1, i] = -self.fs[i] * dx + self.fc[i] * dy
            i = i[self._switchable[i] & (px >= self.end_x[i])]

    # ------------------------------------------------------------------ the tick

    def tick(self) -> np.ndarray:
        """One control period for every robot; returns the pulses, (2, N) left and right
        (an array of the executive's own, overwritten by the next tick). Sets ``moved`` (a
        command was taken from a FIFO) and ``rested`` (a robot came to rest: it may be idle
        now).

        The arithmetic is written into arrays made once, with every operand of the full
        shape (numpy's cost of a call on a few hundred rows is mostly its fixed cost, more
        with a Python float or a broadcast operand): the scalar's operations in its order."""
        self.moved = self.rested = False
        if self._may_start:  # only after a rest or a FIFO push can a robot start
            start = (self.motion == NONE) & (self.popped < self.fed)
            if np.count_nonzero(start):
                self._start_next(np.flatnonzero(start))
            self._may_start = False
        if self._dirty:
            self._masks()
        c = self._c
        s1, s2, s3, s4, s5 = self._s[:5]
        b1, b2, b3 = self._b[:3]
        mul, add, sub = np.multiply, np.add, np.subtract
        d = sub(self._xy, self._fxy, self._d)  # dx, dy
        dx, dy = d[0], d[1]
        pp = self._pp
        px, py = pp[0], pp[1]
        add(mul(self.fc, dx, s1), mul(self.fs, dy, s2), px)
        switch = np.greater_equal(px, self._exit_sw, b1)
        if np.count_nonzero(switch):
            self._switch(np.flatnonzero(switch), pp, d)
            self._masks()
        add(mul(self._neg_fs, dx, s1), mul(self.fc, dy, s2), py)
        pt = add(sub(self.theta_rad, self.ft, s1), c.pi, s1)
        pt = wrap_angle_full(pt, c.pi, c.two_pi, c.zero, s2, b1)

        remaining = sub(self.end_x, px, s2)
        distance = add(remaining, self.tail, s3)
        np.copyto(distance, remaining, where=self.rest_ahead)
        arrive = np.logical_and(np.less_equal(remaining, c.tolerance, b1), self._seg_rest, b1)
        going = np.greater(self._seg, arrive, b2)  # on a segment, not arriving
        # approach_speed (robot.ramp): min(cruise, sqrt(2 decel max(d, 0))), or at or past
        # the rest point max(d, 0) / period; np.minimum and np.maximum pick the values
        # Python's min() and max() pick (on a tie only a zero's sign may differ)
        ahead = np.maximum(distance, c.zero, out=s2)
        plan = np.sqrt(mul(c.two_decel, ahead, s4), s4)
        np.minimum(self.cruise, plan, out=plan)
        last = np.greater_equal(mul(plan, c.period, s5), distance, b3)
        np.copyto(plan, np.divide(ahead, c.period, s5), where=last)
        ramped = np.minimum(plan, add(self.speed, c.speed_step, s5), out=s5)
        speed = np.where(going, ramped, self.speed)
        arriving = np.count_nonzero(arrive)
        if arriving:
            speed[arrive] = 0.0
        steering = np.logical_and(np.not_equal(speed, c.zero, b3), going, b3)
        want = self._steer(pp, pt, speed, steering)
        if self._turning:
            turned = self._turn(np.flatnonzero(self.motion == TURN), speed, want)
            arrive |= turned
            arriving = arriving or np.count_nonzero(turned)
        if arriving:
            rested = arrive & ~(self.cmd != 0.0).any(axis=0)
            if np.count_nonzero(rested):
                self._turning -= int(np.count_nonzero(self.motion[rested] == TURN))
                self.motion[rested] = NONE
                self._switchable[rested] = False
                self.rested = self._may_start = self._dirty = True
        self.speed = speed
        return self._drive(want)

    def _steer(self, pp: np.ndarray, pt: np.ndarray, speed: np.ndarray,
               steering: np.ndarray) -> np.ndarray:
        """The temporary-target controller (``robot.controller.track_curvature`` and the
        executive's curvature cap): wheel speeds (2, N) where ``steering``, else 0. ``pp``
        (2, N): the pose in the path frame, x and y; ``pt`` its heading.

        With K2 = 0 (every robot) its two terms are left out: adding 0 * |theta| to x_d and
        0 * theta to y_d changes at most the sign of a zero there, and neither x_d - x
        (with v > 0 where steering) nor y_d - y then changes at all."""
        p, c = self.params, self._c
        mul, add, sub = np.multiply, np.add, np.subtract
        s2, s3, s4, s5 = self._s[1], self._s[2], self._s[3], self._s[4]
        b4, b5 = self._b[3], self._b[4]
        px, py = pp[0], pp[1]
        xd = self._xd
        x_d, y_d = xd[0], xd[1]
        if self._k2_zero:
            add(add(px, mul(c.k3, speed, x_d), x_d), c.k4, x_d)
            mul(c.k1, py, y_d)
        else:
            x_d[:] = px + p.k2_mm_per_rad * np.abs(pt) + p.k3_s * speed + p.k4_mm
            y_d[:] = p.k1 * py + p.k2_mm_per_rad * pt
        dd = sub(xd, pp, self._w1)  # ddx, ddy
        ddx, ddy = dd[0], dd[1]
        square = mul(dd, dd, self._w2)
        chord = np.sqrt(add(square[0], square[1], s2), s2)
        bearing = sub(np.arctan2(ddy, ddx, s3), pt, s3)
        kappa = np.divide(mul(c.two, np.sin(bearing, s4), s4), chord, s4)
        close = np.less(chord, c.close, b4)
        if np.count_nonzero(close):
            kappa[close] = 0.0
        np.minimum(np.maximum(kappa, c.neg_limit, out=kappa), c.limit, out=kappa)
        # |bearing| <= pi/2 - 1e-8 puts the target ahead and clear of _behind's margin (its
        # off is then >= pi/2 + 1e-8 less a few ulp): only a fleet with a robot beyond that
        # needs the test
        wide = np.greater(np.abs(bearing, s5), c.surely_ahead, b4)
        if np.count_nonzero(wide) and np.count_nonzero(
                behind := self._behind(bearing, ddx, ddy, pt, s5, b4, b5)):
            limit = p.max_curvature
            kappa = np.where(behind, np.where(kappa >= 0.0, limit, -limit), kappa)
        if self.targets:
            self.target_x = np.where(steering, self.fx + self.fc * x_d - self.fs * y_d, np.nan)
            self.target_y = np.where(steering, self.fy + self.fs * x_d + self.fc * y_d, np.nan)
        half = mul(c.half_wheelbase, kappa, s2)  # speed (1 -/+ T kappa / 2): 1 + (-h) is 1 - h
        wheels = self._w2
        sub(c.one, half, wheels[0])
        add(c.one, half, wheels[1])
        want = self._want
        want.fill(0.0)
        np.copyto(want[0], mul(speed, wheels[0], wheels[0]), where=steering)
        np.copyto(want[1], mul(speed, wheels[1], wheels[1]), where=steering)
        return want

    @staticmethod
    def _behind(bearing: np.ndarray, ddx: np.ndarray, ddy: np.ndarray, pt: np.ndarray,
                scratch: np.ndarray, out: np.ndarray, near: np.ndarray) -> np.ndarray:
        """The executive's test ``dx cos(theta) + dy sin(theta) < 0`` (the target lies behind
        the robot), from the bearing already computed: it holds where the angle between
        heading and target, taken to [0, pi], exceeds a right angle. Within
        :data:`_SIGN_MARGIN` of a right angle, where the last bits could decide, it is
        computed as the scalar computes it. Written into ``out`` (returned); ``scratch`` and
        ``near`` are arrays for the work."""
        off = np.abs(bearing, scratch)  # pi minus the angle, for |bearing| < 2 pi:
        off = np.abs(np.subtract(off, math.pi, off), off)
        beyond = np.subtract(off, _HALF_PI, off)  # < 0 exactly where off < pi / 2
        behind = np.less(beyond, 0.0, out)
        if np.count_nonzero(np.less(np.abs(beyond, beyond), _SIGN_MARGIN, near)):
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
        """Ramp the wheel commands, make the pulses, dead-reckon (eqs 3-1..3-7). The state
        is updated in place."""
        c = self._c
        mul, add, sub, div = np.multiply, np.add, np.subtract, np.divide
        s1, s2, s3 = self._s[0], self._s[1], self._s[2]
        cmd = self.cmd  # ramp_toward: want clamped to [cmd - step, cmd + step]
        low = np.maximum(want, sub(cmd, c.wheel_step, self._w1), out=self._w1)
        np.minimum(low, add(cmd, c.wheel_step, cmd), out=cmd)
        pulses = mul(cmd, c.period2, self._pulses)
        if not self._h_one:
            div(pulses, self._h, pulses)
        add(self.rem, pulses, pulses)
        whole = add(np.trunc(pulses, self._whole), c.zero2, self._whole)  # float(int(x)):
        if self._all_quantize:  # a zero is +0.0
            sub(pulses, whole, self.rem)
            pulses = whole
        else:
            q = self.params.quantize
            np.subtract(pulses, whole, out=self.rem, where=q)
            np.copyto(pulses, whole, where=q)
        v = self._w2
        div(pulses if self._h_one else mul(self._h, pulses, v), c.period2, v)
        left, right = v[0], v[1]
        v_c = mul(c.half, add(left, right, s1), s1)
        d_theta = mul(div(sub(right, left, s2), c.wheelbase, s2), c.period, s2)
        heading = add(self.theta_rad, mul(c.half, d_theta, s3), s3)
        step = mul(v_c, c.period, s1)
        cs = self._cs
        cos, sin = cs[0], cs[1]
        mul(step, np.cos(heading, cos), cos)
        mul(step, np.sin(heading, sin), sin)
        add(self._xy, cs, self._xy)
        add(self.theta_rad, d_theta, self.theta_rad)
        return pulses

