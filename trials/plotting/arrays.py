"""Checking arrays handed to plots: shapes, lengths and numbers, with messages naming them."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trials.plotting.errors import PlotDataError


def as_1d(values: object, name: str, where: str) -> np.ndarray:
    """``values`` as a 1-D float array (scalars become length 1); NaN is kept.

    Raises PlotDataError naming ``where: name`` if the values are not real numbers or have more
    than one dimension.
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise PlotDataError(f"{where}: {name} must be numbers, got {_describe(values)}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise PlotDataError(f"{where}: {name} must be 1-D, got shape {arr.shape}")
    check_magnitude(arr, name, where)
    return arr


#: Largest magnitude a plotted value may have; beyond it pixel arithmetic loses all precision.
MAX_MAGNITUDE = 1e15


def check_magnitude(arr: np.ndarray, name: str, where: str) -> None:
    """PlotDataError if a finite value of ``arr`` exceeds ``MAX_MAGNITUDE`` in magnitude."""
    finite = arr[np.isfinite(arr)]
    if finite.size and np.abs(finite).max() > MAX_MAGNITUDE:
        worst = float(finite[np.argmax(np.abs(finite))])
        raise PlotDataError(
            f"{where}: {name} holds {worst:g}; values beyond ±{MAX_MAGNITUDE:g} cannot be plotted"
        )


def same_length(where: str, **arrays: np.ndarray) -> int:
    """The common length of ``arrays``; PlotDataError naming the odd one out otherwise."""
    names = list(arrays)
    n = len(arrays[names[0]])
    for other in names[1:]:
        if len(arrays[other]) != n:
            raise PlotDataError(
                f"{where}: {other} has {len(arrays[other])} values but {names[0]} has {n}"
            )
    return n


def as_xy(item: object, name: str, where: str) -> tuple[np.ndarray, np.ndarray]:
    """A polyline given as a tuple ``(x, y)`` of 1-D arrays, or as an array of shape (N, 2)."""
    if isinstance(item, tuple) and len(item) == 2:
        x = as_1d(item[0], f"{name} x", where)
        y = as_1d(item[1], f"{name} y", where)
        same_length(where, **{f"{name} x": x, f"{name} y": y})
        return x, y
    try:
        arr = np.asarray(item, dtype=float)
    except (TypeError, ValueError):
        raise PlotDataError(f"{where}: {name} must be numbers, got {_describe(item)}") from None
    if arr.ndim == 2 and arr.shape[1] == 2:
        check_magnitude(arr.ravel(), name, where)
        return arr[:, 0].copy(), arr[:, 1].copy()
    if arr.ndim == 1 and arr.size == 0:
        return arr.copy(), arr.copy()
    raise PlotDataError(
        f"{where}: {name} must be an (N, 2) array or a tuple (x, y), got shape {arr.shape}"
    )


def finite_pairs(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mask of the indices where both x and y are finite."""
    return np.isfinite(x) & np.isfinite(y)


def _describe(values: object) -> str:
    if isinstance(values, Sequence) and not isinstance(values, str) and values:
        return f"a {type(values).__name__} holding {type(values[0]).__name__}"
    return type(values).__name__
