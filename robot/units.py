"""Units: the one place where cm, degrees, mm, radians and the wire's integers meet.

Three unit systems (DESIGN.md "Units"):

- the language and user output: positions in cm, angles in degrees, speeds in mm/s;
- the robot's internals: mm, radians, seconds;
- the wire: int16 mm, int16 0.1 degree, int16 mm/s (and the ``checked`` dialect's Y answer:
  int32 micrometres and microradians).

Every conversion between them is a function here, the wire's scaling included (this module
owns it; :mod:`protocol.wire` re-exports the functions, :mod:`protocol.translate` only clamps
to the integer ranges). The command declaration (:mod:`robot.commands`) names each
parameter's :class:`Unit` and every package converts through it. The pose formatter
(:func:`pose_text`, :func:`pose_json`) is here too, so a pose reads the same in the console,
the command log and the JSON output.

The rule, checked from the source by ``tests/test_code_shape.py``: no module of the five
packages other than this one multiplies or divides by 10, 0.1, :data:`MM_PER_CM`,
:data:`DDEG_PER_DEG`, 180/pi or pi/180, or calls math/numpy ``radians``, ``degrees``,
``deg2rad``, ``rad2deg``; a factor of ten that is no unit (a count, a decade) is a named
constant where it is used.

Shapes: the language/internal functions (``cm_to_mm`` .. ``rad_to_deg``) take a float or a
numpy array of any shape and return the same kind and shape, elementwise; each keeps the exact
arithmetic its callers had before (``x * 10.0``, ``x / 10.0``, ``math.radians``, so results
stay bit for bit). The ``*_wire`` functions take and return scalars.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import Enum
from typing import TypeVar

import numpy as np

MM_PER_CM = 10.0
"""Millimetres in a centimetre."""
DDEG_PER_DEG = 10.0
"""Wire angle units (0.1 degree) in a degree."""
UM_PER_MM = 1000.0
"""Micrometres (the Y answer's position unit) in a millimetre."""
URAD_PER_RAD = 1e6
"""Microradians (the Y answer's angle unit) in a radian."""

Pose = tuple[float, float, float]
"""(x_mm, y_mm, theta_rad)."""

F = TypeVar("F", float, np.ndarray)


# -- language / user units <-> internal units --------------------------------------------


def cm_to_mm(x_cm: F) -> F:
    """A length in cm (float or array, any shape), in mm (the same shape)."""
    return x_cm * MM_PER_CM


def mm_to_cm(x_mm: F) -> F:
    """A length in mm (float or array, any shape), in cm (the same shape)."""
    return x_mm / MM_PER_CM


def deg_to_rad(theta_deg: F) -> F:
    """An angle in degrees (float or array, any shape), in radians (the same shape)."""
    if isinstance(theta_deg, np.ndarray):
        return np.radians(theta_deg)
    return math.radians(theta_deg)


def rad_to_deg(theta_rad: F) -> F:
    """An angle in radians (float or array, any shape), in degrees (the same shape)."""
    if isinstance(theta_rad, np.ndarray):
        return np.degrees(theta_rad)
    return math.degrees(theta_rad)


def wrap_deg(theta_deg: float) -> float:
    """An angle in degrees wrapped to [-180, 180); a non-finite angle is returned as is."""
    if not math.isfinite(theta_deg):
        return theta_deg
    return (theta_deg + 180.0) % 360.0 - 180.0


def pose_from_user(x_cm: float, y_cm: float, theta_deg: float) -> Pose:
    """A pose in cm and degrees, as (x_mm, y_mm, theta_rad)."""
    return (cm_to_mm(x_cm), cm_to_mm(y_cm), deg_to_rad(theta_deg))


def pose_to_user(pose: Pose) -> tuple[float, float, float]:
    """(x_mm, y_mm, theta_rad) as (x_cm, y_cm, theta_deg), theta wrapped to [-180, 180)."""
    return (mm_to_cm(pose[0]), mm_to_cm(pose[1]), wrap_deg(rad_to_deg(pose[2])))


# -- internal units <-> wire integers ----------------------------------------------------


def mm_to_wire(value_mm: float) -> int:
    """mm -> int16 mm (rounded)."""
    return round(value_mm)


def wire_to_mm(value_mm: int) -> float:
    """int16 mm -> mm."""
    return float(value_mm)


def rad_to_wire(theta_rad: float) -> int:
    """radians -> int16 in 0.1 degree (rounded, not wrapped)."""
    return round(math.degrees(theta_rad) * DDEG_PER_DEG)


def heading_to_wire(theta_rad: float) -> int:
    """A reported heading: wrapped to [-180, 180) degrees, then int16 in 0.1 degree."""
    value = round(wrap_deg(math.degrees(theta_rad)) * DDEG_PER_DEG)
    return -1800 if value >= 1800 else value


def wire_to_rad(value_ddeg: int) -> float:
    """int16 in 0.1 degree -> radians."""
    return math.radians(value_ddeg / DDEG_PER_DEG)


def mm_to_wire_um(value_mm: float) -> int:
    """mm -> micrometres, rounded (the Y answer; the caller clamps to int32)."""
    return round(value_mm * UM_PER_MM)


def wire_um_to_mm(value_um: int) -> float:
    """Micrometres (the Y answer) -> mm."""
    return value_um / UM_PER_MM


def rad_to_wire_urad(theta_rad: float) -> int:
    """radians -> microradians, rounded, not wrapped (the Y answer; the caller clamps)."""
    return round(theta_rad * URAD_PER_RAD)


def wire_urad_to_rad(value_urad: int) -> float:
    """Microradians (the Y answer) -> radians."""
    return value_urad / URAD_PER_RAD


def speed_to_wire(speed_mm_s: float) -> int:
    """mm/s -> int16 mm/s (rounded)."""
    return round(speed_mm_s)


def wire_to_speed(value_mm_s: int) -> float:
    """int16 mm/s -> mm/s."""
    return float(value_mm_s)


# -- the unit kinds of command parameters ------------------------------------------------


class Unit(Enum):
    """What a command parameter measures, and so how it converts between the three systems.

    ``LENGTH``: cm in the language, mm inside, int16 mm on the wire. ``ANGLE``: degrees,
    radians, int16 0.1 degree. ``SPEED``: mm/s everywhere. ``CODE``: a small integer that
    travels in the type byte itself (the manual move's direction), no unit.
    """

    LENGTH = "cm"
    ANGLE = "deg"
    SPEED = "mm/s"
    CODE = ""

    @property
    def user_name(self) -> str:
        """The unit the language and the user see: ``cm``, ``deg``, ``mm/s`` (or empty)."""
        return self.value

    def from_user(self, value: float) -> float:
        """A value in language units, in internal units."""
        return _FROM_USER[self](value)

    def to_user(self, value: float) -> float:
        """A value in internal units, in language units (angles not wrapped)."""
        return _TO_USER[self](value)

    def to_wire(self, value: float) -> int:
        """A value in internal units, as the wire's integer."""
        return _TO_WIRE[self](value)

    def from_wire(self, value: int) -> float:
        """The wire's integer, in internal units."""
        return _FROM_WIRE[self](value)


def _same(value: float) -> float:
    return float(value)


_Convert = Callable[[float], float]
_FROM_USER: dict[Unit, _Convert] = {Unit.LENGTH: cm_to_mm, Unit.ANGLE: deg_to_rad,
                                    Unit.SPEED: _same, Unit.CODE: int}
_TO_USER: dict[Unit, _Convert] = {Unit.LENGTH: mm_to_cm, Unit.ANGLE: rad_to_deg,
                                  Unit.SPEED: _same, Unit.CODE: int}
_TO_WIRE: dict[Unit, Callable[[float], int]] = {
    Unit.LENGTH: mm_to_wire, Unit.ANGLE: rad_to_wire, Unit.SPEED: speed_to_wire, Unit.CODE: round}
_FROM_WIRE: dict[Unit, Callable[[int], float]] = {
    Unit.LENGTH: wire_to_mm, Unit.ANGLE: wire_to_rad, Unit.SPEED: wire_to_speed, Unit.CODE: int}


# -- the pose formatter ------------------------------------------------------------------


def _tenth(value: float) -> str:
    if not math.isfinite(value):
        return "?"
    return f"{round(value, 1) + 0.0:.1f}"


def pose_text(pose: Pose) -> str:
    """``x=.. cm y=.. cm theta=.. deg`` to 1 mm and 0.1 degree, theta in [-180, 180); a value
    not known (NaN: nothing heard from a serial robot yet) reads ``?``."""
    x_cm, y_cm, theta_deg = pose_to_user(pose)
    return f"x={_tenth(x_cm)} cm y={_tenth(y_cm)} cm theta={_tenth(theta_deg)} deg"


def pose_json(pose: Pose) -> dict[str, float]:
    """A pose as the JSON keys of DESIGN.md, ``x_cm``, ``y_cm``, ``theta_deg`` (theta in
    [-180, 180)), rounded to 0.01 cm and 0.01 degree."""
    x_cm, y_cm, theta_deg = pose_to_user(pose)
    return {"x_cm": round(x_cm, 2) + 0.0, "y_cm": round(y_cm, 2) + 0.0,
            "theta_deg": round(theta_deg, 2) + 0.0}
