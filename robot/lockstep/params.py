"""The per-robot constants of a fleet, taken from each robot's profile once: the executive's
(nominal geometry, gains, limits) and the error model's. A constant that every robot shares
is kept as one Python float (numpy broadcasts it; the arithmetic is the same), otherwise as a
(N,) float64 array."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from robot.errors import NotCovered
from robot.executive import REST_TOLERANCE_MM
from robot.frames import TWO_PI
from robot.profile import RobotProfile

Column: TypeAlias = "float | np.ndarray"
"""One constant per robot: a float shared by all, or a (N,) float64 array."""


class Fleet:
    """The profiles of N robots, each distinct profile object read once."""

    def __init__(self, profiles: Sequence[RobotProfile]) -> None:
        index: dict[int, int] = {}
        self.unique: list[RobotProfile] = []
        for p in profiles:
            if id(p) not in index:
                index[id(p)] = len(self.unique)
                self.unique.append(p)
        self.which = np.array([index[id(p)] for p in profiles], np.int64)

    def column(self, get: Callable[[RobotProfile], float]) -> Column:
        """``get`` of every robot's profile: one float when they all agree, else (N,)."""
        values = [float(get(p)) for p in self.unique]
        if len(set(values)) == 1:
            return values[0]
        return np.array(values, dtype=np.float64)[self.which]

    def flags(self, get: Callable[[RobotProfile], bool]) -> np.ndarray:
        """``get`` of every robot's profile as a (N,) bool array."""
        return np.array([bool(get(p)) for p in self.unique], bool)[self.which]


def taken(value: Column, rows: np.ndarray) -> Column:
    """A per-robot constant (or any per-robot array, robots last) for robots ``rows``."""
    return value[..., rows] if isinstance(value, np.ndarray) else value


@dataclass(frozen=True)
class ExecutiveParams:
    """What ``robot.executive.Executive`` reads from its profile, per robot (mm, s, rad)."""

    period_s: float
    wheelbase_mm: Column
    h_left: Column
    h_right: Column
    k1: Column
    k2_mm_per_rad: Column
    k3_s: Column
    k4_mm: Column
    wheel_step_mm_s: Column
    decel_mm_s2: Column
    speed_step_mm_s: Column
    max_curvature: Column
    spin_speed_mm_s: Column
    cruise_mm_s: Column
    quantize: np.ndarray
    capacity: np.ndarray

    def taken(self, rows: np.ndarray) -> ExecutiveParams:
        """The constants of robots ``rows`` (indexes into these robots)."""
        fields: dict[str, Any] = {f.name: taken(getattr(self, f.name), rows)
                                  for f in dataclasses.fields(self)}
        return ExecutiveParams(**fields)

    @staticmethod
    def of(fleet: Fleet) -> ExecutiveParams:
        """The constants of robots with these profiles (one per robot)."""
        periods = {p.timing.control_period_s for p in fleet.unique}
        if len(periods) != 1:
            raise NotCovered("robots of different control periods do not tick in lockstep")
        period = periods.pop()
        col = fleet.column
        return ExecutiveParams(
            period_s=period,
            wheelbase_mm=col(lambda p: p.geometry.wheelbase_mm),
            h_left=col(lambda p: p.geometry.mm_per_pulse_left),
            h_right=col(lambda p: p.geometry.mm_per_pulse_right),
            k1=col(lambda p: p.controller.k1),
            k2_mm_per_rad=col(lambda p: p.controller.k2_mm_per_rad),
            k3_s=col(lambda p: p.controller.k3_s),
            k4_mm=col(lambda p: p.controller.k4_mm),
            wheel_step_mm_s=col(lambda p: p.motion.wheel_accel_mm_s2 * period),
            decel_mm_s2=col(lambda p: p.motion.path_decel_mm_s2),
            speed_step_mm_s=col(lambda p: p.motion.path_decel_mm_s2 * period),
            max_curvature=col(lambda p: 2.0 / p.geometry.wheelbase_mm),
            spin_speed_mm_s=col(lambda p: p.motion.spin_speed_mm_s),
            cruise_mm_s=col(lambda p: p.motion.speed_default_mm_s),
            quantize=fleet.flags(lambda p: p.errors.pulse_quantization),
            capacity=np.array([p.motion.fifo_capacity for p in fleet.unique],
                              np.int64)[fleet.which],
        )


class TickConstants:
    """The constants of the lockstep tick (``robot.lockstep.motion``) as arrays of the full
    shape, (N,) or (2, N): the same values as the Python floats and the per-robot columns
    they stand for (a numpy call on a few hundred rows costs about 0.25 us on two arrays of
    one shape, 0.4 us with a Python float, 0.6 us with a broadcast row)."""

    def __init__(self, p: ExecutiveParams, n: int) -> None:
        def full(value: Column) -> np.ndarray:
            return np.broadcast_to(np.asarray(value, np.float64), (n,)).copy()

        def pair(value: Column) -> np.ndarray:
            return np.broadcast_to(np.asarray(value, np.float64), (2, n)).copy()

        self.zero, self.one, self.two, self.half = full(0.0), full(1.0), full(2.0), full(0.5)
        self.pi, self.two_pi = full(math.pi), full(TWO_PI)
        self.zero2 = pair(0.0)
        self.period, self.period2 = full(p.period_s), pair(p.period_s)
        self.tolerance = full(REST_TOLERANCE_MM)
        self.close = full(1e-9)
        self.surely_ahead = full(0.5 * math.pi - 1e-8)
        self.two_decel = full(2.0 * p.decel_mm_s2)  # as approach_speed groups it
        self.speed_step = full(p.speed_step_mm_s)
        self.k1, self.k3, self.k4 = full(p.k1), full(p.k3_s), full(p.k4_mm)
        self.limit, self.neg_limit = full(p.max_curvature), full(-p.max_curvature)
        self.half_wheelbase = full(0.5 * p.wheelbase_mm)  # as 0.5 * T * kappa groups it
        self.wheelbase = full(p.wheelbase_mm)
        self.wheel_step = pair(p.wheel_step_mm_s)

