"""Limits, nice ticks, labels and equal aspect."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from trials.plotting import Figure, PlotArgumentError
from trials.plotting.ticks import MINUS, format_tick, nice_step, nice_ticks


@pytest.mark.parametrize(
    ("lo", "hi", "expected"),
    [(0, 10, [0, 2, 4, 6, 8, 10]), (-1.3, 2.7, [-1, 0, 1, 2]), (0.0, 0.9, [0, 0.2, 0.4, 0.6, 0.8])],
)
def test_nice_ticks_are_round_numbers_inside_the_range(lo, hi, expected):
    ticks, _ = nice_ticks(lo, hi, 5)
    assert np.allclose(ticks, expected)


@given(
    lo=st.floats(-1e5, 1e5, allow_nan=False),
    span=st.floats(1e-3, 1e5, allow_nan=False),
    n=st.integers(2, 12),
)
def test_nice_step_is_one_two_two_and_a_half_or_five_times_a_power_of_ten(lo, span, n):
    step = nice_step(span, n)
    mantissa = step / 10 ** np.floor(np.log10(step))
    assert min(abs(mantissa - m) for m in (1, 2, 2.5, 5, 10)) < 1e-6
    ticks, _ = nice_ticks(lo, lo + span, n)
    assert len(ticks) <= n + 1
    assert len(ticks) >= 1 or span < step


def test_tick_labels_use_a_true_minus_and_never_minus_zero():
    assert format_tick(-2.5, 0.5) == MINUS + "2.5"
    assert format_tick(-0.0, 1.0) == "0"
    assert format_tick(3.0, 1.0) == "3"
    assert format_tick(0.25, 0.25) == "0.25"


def test_equal_aspect_gives_the_same_pixels_per_cm_on_both_axes():
    fig = Figure(900, 500)
    ax = fig.axes[0]
    ax.plot([0, 100], [0, 10])
    ax.set_equal_aspect()
    p = fig.panels()[0]
    assert p.sx == pytest.approx(p.sy, rel=1e-9)
    assert p.xlim[0] <= 0 and p.xlim[1] >= 100 and p.ylim[0] <= 0 and p.ylim[1] >= 10
    assert np.allclose(np.diff(p.xticks)[0], np.diff(p.yticks)[0])


def test_auto_limits_pad_the_data_and_set_limits_win():
    fig = Figure(400, 300)
    ax = fig.axes[0]
    ax.scatter([0, 10], [5, 6])
    p = fig.panels()[0]
    assert p.xlim[0] < 0 < 10 < p.xlim[1]
    ax.set_xlim(-1, 1)
    assert fig.panels()[0].xlim == (-1.0, 1.0)


def test_a_single_point_gets_a_nonzero_range_around_it():
    fig = Figure(400, 300)
    fig.axes[0].scatter([7.0], [7.0])
    p = fig.panels()[0]
    assert p.xlim[0] < 7 < p.xlim[1] and p.ylim[0] < 7 < p.ylim[1]


def test_histogram_bars_sit_on_zero():
    fig = Figure(400, 300)
    fig.axes[0].hist(np.array([1.0, 2.0, 2.0, 3.0]))
    assert fig.panels()[0].ylim[0] == 0.0


def test_legend_goes_to_the_emptiest_corner():
    fig = Figure(500, 400)
    ax = fig.axes[0]
    rng = np.random.default_rng(0)
    ax.scatter(rng.uniform(5, 10, 200), rng.uniform(5, 10, 200), label="crowd")  # upper right
    ax.scatter([0, 10], [0, 10], label="corners")
    ax.legend()
    p = fig.panels()[0]
    lx0, ly0, _, _ = p.legend.rect
    assert lx0 < (p.rect[0] + p.rect[2]) / 2 or ly0 > (p.rect[1] + p.rect[3]) / 2


def test_grid_of_panels_do_not_overlap():
    fig = Figure(900, 400, nrows=1, ncols=3, title="t")
    for ax in fig.axes:
        ax.plot([0, 1], [0, 1])
        ax.set_title("x").set_xlabel("x (cm)").set_ylabel("y (cm)")
    rects = [p.rect for p in fig.panels()]
    for a, b in itertools.pairwise(rects):
        assert a[2] < b[0]
    assert all(r[1] > 30 for r in rects)  # below the figure title


def test_bad_options_are_refused_with_a_message():
    ax = Figure(300, 200).axes[0]
    with pytest.raises(PlotArgumentError, match="color"):
        ax.plot([0, 1], [0, 1], color="nosuchcolor")
    with pytest.raises(PlotArgumentError, match="marker"):
        ax.scatter([0], [0], marker="*")
    with pytest.raises(PlotArgumentError, match="legend place"):
        ax.legend("middle")
    with pytest.raises(PlotArgumentError, match="lo < hi"):
        ax.set_xlim(1, 1)
    with pytest.raises(PlotArgumentError, match="suffix"):
        Figure(300, 200).save("/tmp/x.jpg")


def test_a_figure_too_big_to_hold_in_memory_is_refused():
    with pytest.raises(PlotArgumentError, match=r"16\.\.8000"):
        Figure(9000, 100)
    with pytest.raises(PlotArgumentError, match="area"):
        Figure(8000, 8000)


def test_hist_takes_a_numpy_integer_bin_count():
    counts, edges = Figure(300, 200).axes[0].hist(np.arange(10.0), bins=np.int64(5))
    assert len(edges) == 6 and counts.sum() == 10


def test_narrow_panels_still_get_three_ticks_and_counts_get_whole_number_ticks():
    fig = Figure(900, 300, ncols=3)
    for ax in fig.axes:
        ax.hist(np.array([-3.5, 3.84]))
    for p in fig.panels():
        assert len(p.xticks) >= 3
        assert np.allclose(p.yticks, np.round(p.yticks)) and len(p.yticks) >= 2


def test_positions_that_are_not_numbers_are_refused_with_a_message():
    from trials.plotting import PlotDataError

    ax = Figure(300, 200).axes[0]
    with pytest.raises(PlotDataError, match="axvline: position must be a number"):
        ax.axvline("left")
    with pytest.raises(PlotDataError, match="text: x must be a number"):
        ax.text(None, 0, "t")
    with pytest.raises(PlotDataError, match="axhspan: lo must be a number"):
        ax.axhspan("a", 1)
    with pytest.raises(PlotDataError, match="set_xlim: lo must be a number"):
        ax.set_xlim("a", 1)
