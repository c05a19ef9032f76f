"""The scalar robot's small float functions, over numpy arrays, with the same operations in
the same order (so the same IEEE results): Python's ``min``/``max`` (which keep the first
argument on a tie), ``robot.ramp`` and ``robot.frames.wrap_angle``. Arrays are (N,) float64;
any argument may also be a float shared by every robot."""

from __future__ import annotations

import math

import numpy as np

from robot.frames import TWO_PI


def py_min(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Python's ``min(a, b)``: b where b < a, else a."""
    return np.where(b < a, b, a)


def py_max(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Python's ``max(a, b)``: b where b > a, else a."""
    return np.where(b > a, b, a)


def wrap_angle(theta_rad: np.ndarray) -> np.ndarray:
    """``robot.frames.wrap_angle``: the same angle in [-pi, pi), bit for bit (a new array;
    see :func:`wrap_angle_into`)."""
    a = np.asarray(theta_rad, np.float64) + math.pi
    return wrap_angle_into(a, np.empty_like(a))


def wrap_angle_into(a: np.ndarray, scratch: np.ndarray) -> np.ndarray:
    """``robot.frames.wrap_angle`` of ``a - pi``, computed in ``a`` (overwritten and
    returned): ``a`` is the angle plus pi, as the scalar adds it. ``scratch``: an array of
    ``a``'s shape for the work.

    Python's ``a % b`` is ``fmod(a, b)``, plus b when the signs differ, and +0.0 for a zero.
    For |a| < 2b, fmod is a itself or a - b with a's sign, both exact (Sterbenz), so the
    common case needs no division; numpy's remainder (Python's ``%``, and ten times
    slower) takes any angle beyond. (The +0.0 for a zero needs no operation of its own: -0.0
    and +0.0 less pi are the same -pi.)"""
    size = np.abs(a, out=scratch)
    if np.count_nonzero(size >= TWO_PI):
        if np.count_nonzero(size >= 2.0 * TWO_PI):
            np.remainder(a, TWO_PI, out=a)
            return np.subtract(a, math.pi, out=a)
        wide = size >= TWO_PI
        a[wide] -= np.copysign(TWO_PI, a[wide])
    np.add(a, TWO_PI, out=a, where=a < 0.0)
    return np.subtract(a, math.pi, out=a)


def approach_speed(distance_mm: np.ndarray, cruise_mm_s: np.ndarray | float,
                   decel_mm_s2: np.ndarray | float, period_s: float) -> np.ndarray:
    """``robot.ramp.approach_speed``: the centre speed (mm/s) to command this period on the
    way to a rest point ``distance_mm`` ahead. (At or past the point the braking speed does
    not matter: the last branch, max(distance, 0) / period, is taken there. np.minimum and
    np.maximum pick the values Python's min() and max() pick; on a tie only a zero's sign
    can differ.)"""
    braking = np.sqrt(2.0 * decel_mm_s2 * np.maximum(distance_mm, 0.0))
    speed = np.minimum(cruise_mm_s, braking)
    last = speed * period_s >= distance_mm
    return np.where(last, np.maximum(distance_mm, 0.0) / period_s, speed)



def wrap_angle_full(a: np.ndarray, pi: np.ndarray, two_pi: np.ndarray, zero: np.ndarray,
                    scratch: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle_into` with its constants given as arrays of ``a``'s shape (pi,
    2 pi, 0: a numpy call is cheaper on them than on a Python float) and a bool array
    ``mask`` for the work."""
    size = np.abs(a, scratch)
    if np.count_nonzero(np.greater_equal(size, two_pi, mask)):
        return wrap_angle_into(a, scratch)
    low = np.less(a, zero, mask)
    np.copyto(a, np.add(a, two_pi, scratch), where=low)
    return np.subtract(a, pi, a)
