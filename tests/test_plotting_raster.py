"""Pixels land where the data says: points, ellipses, lines, fills, text, clipping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trials.plotting import Figure
from trials.plotting.png import decode_png
from trials.plotting.raster import Canvas, dash_polyline, line_coverage, polygon_coverage

WHITE = (1.0, 1.0, 1.0)


def _png_pixels(fig: Figure, tmp_path) -> np.ndarray:
    path = fig.save(tmp_path / "fig.png")
    img = decode_png(path.read_bytes())
    assert img.shape == (fig.height_px, fig.width_px, 3)
    return img.astype(int)


def _mask(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> np.ndarray:
    return (np.abs(img - np.array(rgb)) <= tol).all(axis=2)


def test_a_red_point_lands_on_the_pixel_of_its_data_coordinate(tmp_path):
    fig = Figure(400, 300)
    ax = fig.axes[0]
    ax.set_xlim(0, 10).set_ylim(0, 5)
    ax.scatter([3.0], [4.0], color="#ff0000", size_px=9)
    panel = fig.panels()[0]
    img = _png_pixels(fig, tmp_path)
    ys, xs = np.nonzero(_mask(img, (255, 0, 0)))
    assert xs.size > 20
    # pixel (i, j) has its centre at (i + 0.5, j + 0.5)
    assert abs(xs.mean() + 0.5 - float(panel.px(3.0))) < 0.75
    assert abs(ys.mean() + 0.5 - float(panel.py(4.0))) < 0.75
    assert float(panel.py(4.0)) < float(panel.py(0.0))  # data y up is pixel y down


def test_ellipse_outline_lies_on_the_covariance_contour(tmp_path):
    cov = np.array([[9.0, 3.0], [3.0, 4.0]])
    fig = Figure(600, 600)
    ax = fig.axes[0]
    ax.set_xlim(-10, 10).set_ylim(-10, 10).set_grid(False)
    ax.ellipse((1.0, -2.0), cov=cov, n_sigma=2.0, edgecolor="#0000ff", width_px=1.5)
    panel = fig.panels()[0]
    img = _png_pixels(fig, tmp_path)
    ys, xs = np.nonzero(_mask(img, (0, 0, 255), tol=60))
    assert xs.size > 200
    x = panel.xlim[0] + (xs + 0.5 - panel.rect[0]) / panel.sx
    y = panel.ylim[0] + (panel.rect[3] - (ys + 0.5)) / panel.sy
    d = np.column_stack((x - 1.0, y + 2.0))
    maha = np.sqrt(np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d))
    assert np.allclose(maha, 2.0, atol=0.08)
    # and it goes all the way round: points in every quadrant of angle
    ang = np.arctan2(d[:, 1], d[:, 0])
    assert len(np.unique(np.floor((ang + math.pi) / (math.pi / 4)))) == 8


def test_filled_ellipse_covers_the_area_pi_a_b():
    canvas = Canvas(200, 200, WHITE)
    from trials.plotting.render_png import RasterSurface

    surf = RasterSurface(200, 200, WHITE)
    surf.ellipse(100.3, 99.7, 60.0, 25.0, 0.4, (0.0, 0.0, 0.0), 1.0, None, 1.0, 1.0, None)
    ink = 1.0 - surf.canvas.img[:, :, 0]
    assert ink.sum() == pytest.approx(math.pi * 60 * 25, rel=0.01)
    assert canvas.img.min() == 1.0  # a fresh canvas is all background


def test_polygon_coverage_of_a_unit_square_offset_by_half_a_pixel_is_shared():
    cov, bx, by = polygon_coverage(
        np.array([[2.5, 2.0], [3.5, 2.0], [3.5, 3.0], [2.5, 3.0]]), (0, 0, 10, 10)
    )
    assert cov.sum() == pytest.approx(1.0)
    assert (bx, by) == (2, 2)
    assert cov[0, 0] == pytest.approx(0.5) and cov[0, 1] == pytest.approx(0.5)


def test_fill_rect_has_exact_partial_coverage_at_fractional_edges():
    canvas = Canvas(10, 10, WHITE)
    canvas.fill_rect(2.25, 3.0, 5.0, 4.0, (0.0, 0.0, 0.0))
    row = canvas.img[3, :, 0]
    assert row[2] == pytest.approx(0.25)
    assert row[3] == pytest.approx(0.0) and row[4] == pytest.approx(0.0)
    assert row[5] == pytest.approx(1.0) and canvas.img[4, 3, 0] == pytest.approx(1.0)


def test_lines_are_anti_aliased_and_as_thick_as_asked():
    cov, bx, _by = line_coverage(np.array([[5.0, 10.3], [45.0, 14.1]]), 2.0, (0, 0, 60, 30))
    column = cov[:, 25 - bx]
    assert column.sum() == pytest.approx(2.0 * math.hypot(40, 3.8) / 40, rel=0.1)
    partial = (cov > 0.05) & (cov < 0.95)
    assert partial.any()  # edges blend, not stair-steps


def test_a_translucent_polyline_is_not_darker_where_its_segments_join():
    canvas = Canvas(60, 60, WHITE)
    t = np.linspace(0, 2 * math.pi, 400)
    pts = np.column_stack((30 + 20 * np.cos(t), 30 + 20 * np.sin(t)))
    canvas.stroke(pts, 3.0, (0.0, 0.0, 0.0), alpha=0.5)
    assert canvas.img.min() == pytest.approx(0.5, abs=0.01)


def test_nan_breaks_a_line_into_pieces():
    pts = np.array([[5.0, 5.0], [25.0, 5.0], [np.nan, np.nan], [35.0, 5.0], [55.0, 5.0]])
    cov, bx, _ = line_coverage(pts, 2.0, (0, 0, 60, 10))
    ink = cov.max(axis=0)
    assert ink[30 - bx] == 0.0  # the gap
    assert ink[15 - bx] > 0.9 and ink[45 - bx] > 0.9


def test_dashes_have_the_pattern_lengths():
    pts = np.array([[0.0, 0.0], [100.0, 0.0]])
    dashed = dash_polyline(pts, (10.0, 5.0))
    pieces = [p for p in np.split(dashed, np.flatnonzero(np.isnan(dashed[:, 0]))) if len(p)]
    pieces = [p[np.isfinite(p[:, 0])] for p in pieces]
    pieces = [p for p in pieces if len(p)]
    assert len(pieces) == 7
    assert pieces[0][0, 0] == 0.0 and pieces[0][-1, 0] == pytest.approx(10.0)
    assert pieces[1][0, 0] == pytest.approx(15.0)


def test_artists_are_clipped_to_their_panel(tmp_path):
    fig = Figure(300, 300)
    ax = fig.axes[0]
    ax.set_xlim(0, 1).set_ylim(0, 1)
    ax.plot([-5, 5], [0.5, 0.5], color="#ff0000", width_px=4)
    panel = fig.panels()[0]
    img = _png_pixels(fig, tmp_path)
    _ys, xs = np.nonzero(_mask(img, (255, 0, 0)))
    assert xs.size > 0
    assert xs.min() >= panel.rect[0] and xs.max() < panel.rect[2]


def test_title_text_is_inked_above_the_panel(tmp_path):
    fig = Figure(400, 300, title="HELLO")
    img = _png_pixels(fig, tmp_path)
    panel = fig.panels()[0]
    dark = (img < 100).all(axis=2)
    band = dark[: int(panel.rect[1]) - 10]  # clear of the top y tick label
    _ys, xs = np.nonzero(band)
    assert xs.size > 50
    assert abs((xs.min() + xs.max()) / 2 - 200) < 3  # centred
    assert xs.max() - xs.min() + 1 == pytest.approx(29 * 3, abs=2)  # "HELLO" at scale 3


def test_background_is_white_and_palette_is_the_color_blind_safe_one(tmp_path):
    fig = Figure(200, 150)
    ax = fig.axes[0]
    ax.plot([0, 1], [0, 1], width_px=6)
    img = _png_pixels(fig, tmp_path)
    assert (img[0, 0] == 255).all() and (img[-1, -1] == 255).all()
    assert _mask(img, (0x00, 0x72, 0xB2), tol=3).sum() > 50  # Okabe-Ito blue, first in cycle
