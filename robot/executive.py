"""The robot's own program: command buffer, modes, path tracking, speed ramp and odometry.

Once per control period the executive takes the latest sonar range, advances its motion
(the active path segment, SPIN, manual move, or braking), computes wheel speed commands with
the temporary-target controller, ramps them within the acceleration limit, turns them into
whole step pulses, and dead-reckons its pose from those pulses (eqs 3-1..3-7). It knows
nothing of the true robot: the plant (``robot.plant``) moves by the pulses it returns.

Paths (DESIGN.md): every GO, GOREL and STOP defines a path frame; the robot tracks its X
axis. At a GO's exit point the robot switches to the next path frame without stopping when a
next path is queued, re-expressing its pose in the new frame (eq 3-14); with no next path it
decelerates to rest at the exit point. STOP comes to rest at its frame's origin. Deceleration
is planned over the queued chain of paths, so short segments are handled.
"""

from __future__ import annotations

import math

from robot import commands as c
from robot.commands import Command
from robot.errors import OutOfRange, WrongMode
from robot.fifo import CommandFifo
from robot.frames import TWO_PI, Pose, compose, to_frame, wrap_angle
from robot.lookahead import next_path_frame, successor_is_path, tail_length
from robot.motions import ActiveMotion, Brake, Segment, Spin
from robot.profile import RobotProfile
from robot.ramp import approach_speed, braking_distance
from robot.status import PoseReport, Status, status_word

_sin, _cos, _atan2, _hypot, _sqrt = math.sin, math.cos, math.atan2, math.hypot, math.sqrt
_PI = math.pi
_INF = math.inf

REST_TOLERANCE_MM = 0.5
"""A rest point counts as reached when the estimate is this close to it (half a pulse)."""

_LOGON, _MANUAL, _IDLE, _HOLD, _ERROR, _OBSTACLE = (
    int(Status.LOGON), int(Status.MANUAL), int(Status.IDLE), int(Status.HOLD),
    int(Status.ERROR), int(Status.OBSTACLE),
)

# Manual moves: (left, right) wheel speed factors of the manual speed, per Table 1 digit.
_MANUAL_WHEELS = {
    1: (1.0, 1.0), 2: (-1.0, -1.0), 3: (-0.5, 0.5), 4: (0.5, -0.5),
    5: (0.5, 1.0), 6: (1.0, 0.5), 7: (-0.5, -1.0), 8: (-1.0, -0.5),
}


class Executive:
    """One robot's controller. Drive it with :meth:`submit` and :meth:`tick`.

    State lives here and only here: the FIFO, the modes, the active motion, the ramped wheel
    commands, the pulse remainders, and the dead-reckoned pose (reference frame).
    """

    def __init__(self, profile: RobotProfile) -> None:
        self.profile = profile
        g, m = profile.geometry, profile.motion
        self._period_s = profile.timing.control_period_s
        self._wheelbase_mm = g.wheelbase_mm
        self._h_left = g.mm_per_pulse_left
        self._h_right = g.mm_per_pulse_right
        self._gains = profile.controller
        self._wheel_step = m.wheel_accel_mm_s2 * self._period_s
        self._decel = m.path_decel_mm_s2
        self._speed_step = m.path_decel_mm_s2 * self._period_s
        self._max_curvature = 2.0 / g.wheelbase_mm
        self._quantize = profile.errors.pulse_quantization
        sonar = profile.sonar
        self._stop_margin_mm = sonar.stop_margin_mm
        self._resume_mm = sonar.stop_margin_mm + sonar.resume_hysteresis_mm
        self._emergency_decel = m.wheel_accel_mm_s2

        self.fifo = CommandFifo(m.fifo_capacity)
        self.logged_on = False
        self.manual = False
        self.hold = False
        self.obstacle = False
        self.error_message: str | None = None
        self.cruise_mm_s = m.speed_default_mm_s

        self.x_mm = 0.0
        self.y_mm = 0.0
        self.theta_rad = 0.0
        self.frame: Pose = (0.0, 0.0, 0.0)
        self._frame_cos, self._frame_sin = 1.0, 0.0  # of frame's heading, as to_frame takes them
        self.motion: ActiveMotion = None
        self.speed_mm_s = 0.0  # planned centre speed
        self.cmd_left_mm_s = 0.0  # ramped wheel speed commands
        self.cmd_right_mm_s = 0.0
        self._rem_left = 0.0  # pulse remainders
        self._rem_right = 0.0
        self._manual_wheels = (0.0, 0.0)
        self._manual_left_s = 0.0
        self._aim: tuple[float, float, Segment] | None = None  # temporary target, path frame
        self.time_s = 0.0
        self.changes = 0
        """Bumped wherever the status word, the active command, the FIFO depth or the path
        frame may change (not in a steady tick). With the same count and the wheels still
        at rest or not (IDLE follows them), those are unchanged: ``robot.sim`` keeps them
        once per change."""

    # ------------------------------------------------------------------ commands

    def submit(self, command: Command) -> PoseReport | None:
        """Accept a command: slow ones go to the FIFO, fast ones act at once.

        GET and GGET return a :class:`PoseReport`; everything else returns None. Raises
        :class:`robot.errors.CommandRefused` (FIFO full, wrong mode, out of range) when the
        command is refused; then nothing was done.
        """
        if isinstance(command, c.Logon):
            self.changes += 1
            self.logged_on = True
            self.error_message = None  # logging on again acknowledges an ERROR
            return None
        if not self.logged_on:
            raise WrongMode(f"{command.mnemonic} refused: the robot is not logged on (LOGON first)")
        if command.slow:
            self.fifo.push(command)
            self.changes += 1
            self._plan_dirty()
            return None
        return self._fast(command)

    def _fast(self, command: Command) -> PoseReport | None:
        if not isinstance(command, c.Get | c.GGet):  # a pose query changes nothing
            self.changes += 1
        match command:
            case c.Get():
                x, y, t = self.path_pose_now()
                return PoseReport(x, y, wrap_angle(t), self.status_word)
            case c.GGet():
                return PoseReport(self.x_mm, self.y_mm, wrap_angle(self.theta_rad),
                                  self.status_word)
            case c.Logoff():
                self.logged_on = False
            case c.Manual():
                self.manual = True
            case c.Auto():
                self.manual = False
                self._manual_left_s = 0.0
            case c.Hold():
                self.hold = True
            case c.Start():
                self.hold = False
            case c.Cancel():
                self.fifo.clear()
                self.hold = False
                self.motion = Brake() if self._moving() else None
            case c.SetPose(x_mm=x, y_mm=y, theta_rad=t):
                self.x_mm, self.y_mm, self.theta_rad = compose(self.frame, (x, y, t))
            case c.GSetPose(x_mm=x, y_mm=y, theta_rad=t):
                self.x_mm, self.y_mm, self.theta_rad = x, y, t
            case c.ManualMove(direction=d):
                if not self.manual:
                    raise WrongMode(f"manual move {d} refused: the robot is in AUTO (MANUAL first)")
                self._manual_wheels = _MANUAL_WHEELS[d]
                self._manual_left_s = self.profile.motion.manual_hold_s
            case _:
                raise OutOfRange(f"unknown command {command!r}")
        return None

    def fail(self, message: str) -> None:
        """Enter ERROR with ``message``; motion brakes to rest and the FIFO is kept."""
        self.error_message = message
        self.changes += 1
        if self._moving():
            self.motion = Brake()

    def bumped(self, message: str) -> None:
        """The bumper is pressed (the body touched something, ``robot.contact``): ERROR with
        ``message`` and the wheels stop at once (a stepper stalled against an obstacle does
        not ramp); the motion under way is given up, the FIFO is kept, as for :meth:`fail`."""
        self.error_message = message
        self.changes += 1
        self.motion = None
        self.speed_mm_s = 0.0
        self.cmd_left_mm_s = self.cmd_right_mm_s = 0.0
        self._manual_left_s = 0.0
        self._aim = None

    def clear_error(self) -> None:
        """Leave ERROR (the master acknowledged it)."""
        self.error_message = None
        self.changes += 1

    # ------------------------------------------------------------------ status

    @property
    def flags(self) -> Status:
        """The status flags now."""
        return Status(self._flag_bits())

    def _flag_bits(self) -> int:
        bits = 0
        if self.logged_on:
            bits |= _LOGON
        if self.manual:
            bits |= _MANUAL
        if self.motion is None and not len(self.fifo) and not self._moving():
            bits |= _IDLE
        if self.hold:
            bits |= _HOLD
        if self.error_message is not None:
            bits |= _ERROR
        if self.obstacle:
            bits |= _OBSTACLE
        return bits

    @property
    def status_word(self) -> int:
        """Flags and the accepted-command count, as the wire carries them."""
        return status_word(self._flag_bits(), self.fifo.accepted)

    @property
    def is_idle(self) -> bool:
        """True when every command is done and the robot is at rest."""
        return self.motion is None and not len(self.fifo) and not self._moving()

    @property
    def active_seq(self) -> int:
        """Sequence number of the slow command being carried out, 0 when none."""
        return self.motion.seq if self.motion is not None else 0

    @property
    def estimated_pose(self) -> Pose:
        """Dead-reckoned pose in the reference frame (theta not wrapped)."""
        return (self.x_mm, self.y_mm, self.theta_rad)

    def path_pose_now(self) -> Pose:
        """Dead-reckoned pose in the current path frame."""
        return to_frame(self.frame, (self.x_mm, self.y_mm, self.theta_rad))

    @property
    def path_pose(self) -> Pose:
        """The dead-reckoned pose in the current path frame, theta wrapped (as telemetry
        records it after each tick): ``to_frame`` and ``wrap_angle`` written out."""
        fx, fy, ft = self.frame
        c, s = self._frame_cos, self._frame_sin
        dx, dy = self.x_mm - fx, self.y_mm - fy
        return (c * dx + s * dy, -s * dx + c * dy, (self.theta_rad - ft + _PI) % TWO_PI - _PI)

    @property
    def target(self) -> tuple[float, float] | None:
        """The temporary target of the last tick in the reference frame, None when there was
        none (computed when asked, from the path frame's numbers the tick kept)."""
        if self._aim is None:
            return None
        x_d, y_d, seg = self._aim
        return (seg.x_mm + seg.cos * x_d - seg.sin * y_d, seg.y_mm + seg.sin * x_d + seg.cos * y_d)

    def _moving(self) -> bool:
        return self.cmd_left_mm_s != 0.0 or self.cmd_right_mm_s != 0.0

    @property
    def at_rest(self) -> bool:
        """True when both wheel commands are zero."""
        return not self._moving()

    # ------------------------------------------------------------------ planning

    def _plan_dirty(self) -> None:
        if isinstance(self.motion, Segment):
            self.motion.tail_mm = None

    def _start_next(self) -> None:
        """Start queued commands until one is a motion (or the FIFO is empty)."""
        while self.motion is None and len(self.fifo):
            seq, command = self.fifo.pop()
            self.changes += 1
            if isinstance(command, c.Velocity):
                self.cruise_mm_s = command.speed_mm_s
            elif isinstance(command, c.Spin):
                self.motion = Spin(self.theta_rad + command.theta_rad, seq)
            else:
                nxt = next_path_frame(self.frame, command)
                assert nxt is not None
                self._enter_segment(nxt, seq)

    def _enter_segment(self, nxt: tuple[Pose, float, bool], seq: int) -> None:
        frame, end_x, is_stop = nxt
        self.frame = frame
        self.motion = seg = Segment(frame, end_x, is_stop, seq)
        self._frame_cos, self._frame_sin = seg.cos, seg.sin

    def _switch_at_exit(self, seg: Segment, x_mm: float) -> Segment:
        """At or past the exit point of a GO with a queued next path, take the next path(s)."""
        while (not seg.is_stop and x_mm >= seg.end_x_mm and successor_is_path(self.fifo)):
            seq, command = self.fifo.pop()
            self.changes += 1
            while isinstance(command, c.Velocity):
                self.cruise_mm_s = command.speed_mm_s
                seq, command = self.fifo.pop()
            nxt = next_path_frame(seg.frame, command)
            assert nxt is not None
            self._enter_segment(nxt, seq)
            seg = self.motion  # type: ignore[assignment]
            x_mm = seg.cos * (self.x_mm - seg.x_mm) + seg.sin * (self.y_mm - seg.y_mm)
        return seg

    # ------------------------------------------------------------------ the tick

    def tick(self, range_mm: float = math.inf, bumper: str | None = None
             ) -> tuple[float, float]:
        """Run one control period with the latest sonar range (mm from the sensor; inf when
        nothing echoes) and the bumper (None when free; when pressed, what it touched, the
        message of the ERROR it raises: :meth:`bumped`). Returns the pulses (left, right) to
        step this period: whole numbers (as floats) unless the profile switches
        quantization off.

        The small functions of ``robot.ramp``, ``robot.kinematics``, ``robot.frames`` and
        ``robot.controller`` are written out here (each block names the one it is): the same
        operations in the same order, without a call and a tuple per step."""
        period = self._period_s
        self.time_s += period
        if bumper is not None:
            self.bumped(bumper)
        if self.motion is None:
            self._start_next()
        motion = self.motion
        self._aim = None
        kind = type(motion)
        if kind is Segment:
            paused = self.hold or self.manual or self.error_message is not None
            want_left, want_right = self._track(motion, paused, range_mm)  # type: ignore[arg-type]
        elif kind is Spin:
            paused = self.hold or self.manual or self.error_message is not None
            want_left, want_right = self._spin(motion, paused)  # type: ignore[arg-type]
        else:
            want_left = want_right = 0.0
            if kind is Brake:
                if not self._moving():
                    self.motion = None
                    self.changes += 1
            elif self.obstacle:
                self.obstacle = False
                self.changes += 1
        if self.manual and self._manual_left_s > 0.0:
            self._manual_left_s -= period
            speed = self.profile.motion.manual_speed_mm_s
            want_left = self._manual_wheels[0] * speed
            want_right = self._manual_wheels[1] * speed

        step = self._wheel_step  # robot.ramp.ramp_toward, each wheel
        left = self.cmd_left_mm_s
        if want_left > left + step:
            left = left + step
        elif want_left < left - step:
            left = left - step
        else:
            left = want_left
        right = self.cmd_right_mm_s
        if want_right > right + step:
            right = right + step
        elif want_right < right - step:
            right = right - step
        else:
            right = want_right
        self.cmd_left_mm_s, self.cmd_right_mm_s = left, right
        h_left, h_right = self._h_left, self._h_right
        pulses_left = self._rem_left + left * period / h_left
        pulses_right = self._rem_right + right * period / h_right
        if self._quantize:
            whole_left = float(int(pulses_left))
            whole_right = float(int(pulses_right))
            self._rem_left = pulses_left - whole_left
            self._rem_right = pulses_right - whole_right
            pulses_left, pulses_right = whole_left, whole_right
        # robot.kinematics.odometry_step (eqs 3-1..3-7)
        v_left = h_left * pulses_left / period
        v_right = h_right * pulses_right / period
        d_theta = (v_right - v_left) / self._wheelbase_mm * period
        theta = self.theta_rad
        heading = theta + 0.5 * d_theta
        travel = 0.5 * (v_left + v_right) * period
        self.x_mm += travel * _cos(heading)
        self.y_mm += travel * _sin(heading)
        self.theta_rad = theta + d_theta
        return pulses_left, pulses_right

    def _track(self, seg: Segment, paused: bool, range_mm: float) -> tuple[float, float]:
        # robot.frames.to_frame, the pose in the path frame
        dx, dy = self.x_mm - seg.x_mm, self.y_mm - seg.y_mm
        x = seg.cos * dx + seg.sin * dy
        if not seg.is_stop and x >= seg.end_x_mm:
            seg = self._switch_at_exit(seg, x)
            dx, dy = self.x_mm - seg.x_mm, self.y_mm - seg.y_mm
            x = seg.cos * dx + seg.sin * dy
        y = -seg.sin * dx + seg.cos * dy
        theta = (self.theta_rad - seg.theta_rad + _PI) % TWO_PI - _PI  # robot.frames.wrap_angle
        if seg.tail_mm is None:
            seg.tail_mm = tail_length(seg, self.fifo)
            seg.rest_ahead = seg.is_stop or not successor_is_path(self.fifo)
        remaining = seg.end_x_mm - x
        rest_ahead = seg.rest_ahead
        distance = remaining + seg.tail_mm if not rest_ahead else remaining
        speed = self.speed_mm_s
        if rest_ahead and remaining <= REST_TOLERANCE_MM:
            self.speed_mm_s = 0.0
            if not self._moving():
                self.motion = None
                self.changes += 1
            return 0.0, 0.0
        period = self._period_s  # robot.ramp.approach_speed
        braking = 0.0 if distance <= 0.0 else _sqrt(2.0 * self._decel * distance)
        cruise = self.cruise_mm_s
        plan = braking if braking < cruise else cruise
        if plan * period >= distance:
            plan = (0.0 if distance < 0.0 else distance) / period  # max(distance, 0.0)
        if self.obstacle or range_mm != _INF:  # no echo, no obstacle: nothing to update
            self._update_obstacle(range_mm, speed, plan)
        if paused:
            speed = max(0.0, speed - self._speed_step)
        elif self.obstacle:
            speed = max(0.0, speed - self._emergency_decel * period)
        else:
            speed += self._speed_step
            if not speed < plan:
                speed = plan
        self.speed_mm_s = speed
        if speed == 0.0:
            return 0.0, 0.0
        gains = self._gains  # robot.controller.track_curvature
        k2 = gains.k2_mm_per_rad
        x_d = x + k2 * abs(theta) + gains.k3_s * speed + gains.k4_mm
        y_d = gains.k1 * y + k2 * theta
        dx, dy = x_d - x, y_d - y
        chord = _hypot(dx, dy)
        kappa = 0.0 if chord < 1e-9 else 2.0 * _sin(_atan2(dy, dx) - theta) / chord
        limit = self._max_curvature
        if dx * _cos(theta) + dy * _sin(theta) < 0.0:  # the target lies behind
            kappa = limit if kappa >= 0.0 else -limit
        elif kappa > limit:
            kappa = limit
        elif kappa < -limit:
            kappa = -limit
        self._aim = (x_d, y_d, seg)
        half = 0.5 * self._wheelbase_mm * kappa  # robot.kinematics.wheel_speeds_for_curvature
        return speed * (1.0 - half), speed * (1.0 + half)

    def _update_obstacle(self, range_mm: float, speed: float, plan: float) -> None:
        """Pause when an echo lies inside the stopping distance plus the margin; resume when
        the way is clear for the speed the plan wants."""
        if self.obstacle:
            needed = self._resume_mm + braking_distance(plan, self._emergency_decel)
            if range_mm > needed:
                self.obstacle = False
                self.changes += 1
        elif speed > 0.0 or plan > 0.0:
            reach = braking_distance(speed + self._speed_step, self._emergency_decel)
            if range_mm <= self._stop_margin_mm + reach + speed * self._period_s:
                self.obstacle = True
                self.changes += 1

    def _spin(self, spin: Spin, paused: bool) -> tuple[float, float]:
        remaining_rad = spin.target_rad - self.theta_rad
        arc_mm = abs(remaining_rad) * 0.5 * self._wheelbase_mm
        speed = self.speed_mm_s
        # Opposite pulses on both wheels turn the robot by 1 mm of arc at a time, so a
        # tolerance of half that is always met: tighter, it could rock about the target.
        if arc_mm <= REST_TOLERANCE_MM:
            self.speed_mm_s = 0.0
            if not self._moving():
                self.motion = None
                self.changes += 1
            return 0.0, 0.0
        plan = approach_speed(arc_mm, self.profile.motion.spin_speed_mm_s, self._decel,
                              self._period_s)  # a SPIN is rare: the function itself
        speed = max(0.0, speed - self._speed_step) if paused else min(
            plan, speed + self._speed_step)
        self.speed_mm_s = speed
        direction = 1.0 if remaining_rad > 0.0 else -1.0
        return -direction * speed, direction * speed

