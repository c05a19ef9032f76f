"""Plots for the accuracy reports, drawn with numpy and written as PNG (zlib) or SVG.

No plotting library: a small figure model (``Figure`` of ``Axes`` panels holding artists in data
coordinates), one drawing walk (``draw``) and two backends (``render_png``, ``render_svg``).
The report-level helpers are ``endpoint_scatter``, ``trajectories`` and ``error_histograms``.
"""

from __future__ import annotations

from trials.plotting.axes import Axes, covariance_ellipse
from trials.plotting.charts import endpoint_scatter, error_histograms, trajectories
from trials.plotting.errors import PlotArgumentError, PlotDataError, PlotError, PlotWriteError
from trials.plotting.figure import Figure
from trials.plotting.style import Style

__all__ = [
    "Axes",
    "Figure",
    "PlotArgumentError",
    "PlotDataError",
    "PlotError",
    "PlotWriteError",
    "Style",
    "covariance_ellipse",
    "endpoint_scatter",
    "error_histograms",
    "trajectories",
]
