"""The plotting package's exceptions: one small tree; only the CLI turns them into messages."""

from __future__ import annotations


class PlotError(Exception):
    """Base of every error raised by ``trials.plotting``."""


class PlotDataError(PlotError, ValueError):
    """Data handed to a plot is unusable: wrong shape, lengths that differ, not numbers.

    The message names the function and the argument, e.g.
    ``endpoint_scatter: y_cm has 9 values but x_cm has 10``.
    """


class PlotArgumentError(PlotError, ValueError):
    """An option is wrong: an unknown color, marker, legend place or file suffix."""


class PlotWriteError(PlotError, OSError):
    """The image file could not be written; the message names the path and the reason."""
