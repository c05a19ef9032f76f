"""SVG output: well-formed XML with the elements the figure holds, at the layout's positions."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from trials.plotting import Figure

NS = {"s": "http://www.w3.org/2000/svg"}


def _parse(fig: Figure, tmp_path) -> ET.Element:
    path = fig.save(tmp_path / "fig.svg")
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert root.get("width") == str(fig.width_px) and root.get("height") == str(fig.height_px)
    return root


def test_svg_holds_lines_markers_ellipses_bars_text_and_a_legend(tmp_path):
    fig = Figure(640, 480, title="All <kinds> & sorts")
    ax = fig.axes[0]
    ax.plot([0, 1, 2], [0, 1, 0], label="line")
    ax.scatter([0.5, 1.5], [0.5, 0.5], label="points")
    ax.ellipse((1, 0.5), cov=[[0.1, 0], [0, 0.05]], label="1σ")
    ax.bars([0, 0.5, 1.0], [0.2, 0.3], label="bars")
    ax.axvline(1.0, dash="dashed")
    ax.arrows([1.0], [0.2], [45.0])
    ax.legend()
    root = _parse(fig, tmp_path)
    assert len(root.findall(".//s:polyline", NS)) >= 3
    assert len(root.findall(".//s:g[@class='markers']/s:circle", NS)) >= 2
    assert len(root.findall(".//s:g[@class='data']//s:ellipse", NS)) == 1
    assert root.findall(".//s:g[@class='legend']", NS)
    texts = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
    assert "All <kinds> & sorts" in texts  # escaped in the file, intact after parsing
    assert {"line", "points", "1σ", "bars"} <= set(texts)
    dashed = [
        p for p in root.iter("{http://www.w3.org/2000/svg}polyline") if p.get("stroke-dasharray")
    ]
    assert dashed


def test_svg_ellipse_has_the_covariance_semi_axes_and_angle(tmp_path):
    fig = Figure(500, 500)
    ax = fig.axes[0]
    ax.set_xlim(-5, 5).set_ylim(-5, 5).set_equal_aspect()
    theta = math.radians(30)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    cov = rot @ np.diag([4.0, 1.0]) @ rot.T
    ax.ellipse((1.0, 2.0), cov=cov, n_sigma=2.0)
    p = fig.panels()[0]
    root = _parse(fig, tmp_path)
    (el,) = root.findall(".//s:g[@class='data']//s:ellipse", NS)
    assert float(el.get("cx")) == pytest.approx(float(p.px(1.0)), abs=0.01)
    assert float(el.get("cy")) == pytest.approx(float(p.py(2.0)), abs=0.01)
    assert float(el.get("rx")) == pytest.approx(2 * 2.0 * p.sx, abs=0.02)
    assert float(el.get("ry")) == pytest.approx(2 * 1.0 * p.sx, abs=0.02)
    # SVG y points down, so a counter-clockwise 30° in data is rotate(-30) (mod 180)
    angle = float(el.get("transform").split("(")[1].split()[0])
    assert (angle + 30) % 180 == pytest.approx(0, abs=0.01) or (angle + 30) % 180 == (
        pytest.approx(180, abs=0.01)
    )


def test_svg_clips_the_data_to_the_panel(tmp_path):
    fig = Figure(400, 300)
    fig.axes[0].plot([0, 1], [0, 1])
    root = _parse(fig, tmp_path)
    clip = root.find(".//s:clipPath/s:rect", NS)
    x0, y0, x1, y1 = fig.panels()[0].rect
    assert float(clip.get("x")) == x0 and float(clip.get("width")) == x1 - x0
    assert float(clip.get("y")) == y0 and float(clip.get("height")) == y1 - y0
    assert root.find(".//s:g[@clip-path]", NS) is not None


def test_nan_splits_an_svg_line_into_separate_polylines(tmp_path):
    fig = Figure(400, 300)
    fig.axes[0].plot([0, 1, np.nan, 2, 3], [0, 1, np.nan, 1, 0])
    root = _parse(fig, tmp_path)
    lines = root.findall(".//s:g[@class='data']//s:polyline", NS)
    assert len(lines) == 2
    assert all("nan" not in ln.get("points") for ln in lines)


def test_png_and_svg_of_one_figure_put_a_point_at_the_same_pixel(tmp_path):
    from trials.plotting.png import decode_png

    fig = Figure(420, 320)
    ax = fig.axes[0]
    ax.set_xlim(-3, 3).set_ylim(-2, 2).set_grid(False)
    ax.scatter([1.25], [-0.75], color="#ff0000", size_px=10)
    root = _parse(fig, tmp_path)
    (circle,) = root.findall(".//s:g[@class='markers']/s:circle", NS)
    img = decode_png(fig.save(tmp_path / "fig.png").read_bytes()).astype(int)
    red = (img[:, :, 0] > 200) & (img[:, :, 1] < 60) & (img[:, :, 2] < 60)
    ys, xs = np.nonzero(red)
    assert xs.mean() + 0.5 == pytest.approx(float(circle.get("cx")), abs=0.75)
    assert ys.mean() + 0.5 == pytest.approx(float(circle.get("cy")), abs=0.75)
    assert float(circle.get("r")) == 5.0


@pytest.mark.parametrize(
    "place", ["best", "upper right", "upper left", "lower left", "lower right", "outside"]
)
def test_every_artist_kind_draws_in_both_backends_at_every_legend_place(tmp_path, place):
    from trials.plotting.png import decode_png

    fig = Figure(700, 500, title="kitchen sink")
    ax = fig.axes[0]
    ax.set_title("panel").set_xlabel("x (cm)").set_ylabel("θ (°)")
    for i, marker in enumerate(("o", "s", "D", "^", "v", "x", "+")):
        ax.scatter([i], [i % 3], marker=marker, edgecolor="black", label=f"m {marker}")
    ax.plot([0, 6], [2, 0], dash="dashdot", label="dashdot")
    ax.plot([0, 6], [0, 2], dash=(3.0, 2.0), alpha=0.5, label="custom dash")
    ax.ellipse((3, 1), semi_axes=(2, 0.5), angle_deg=20, facecolor="green", label="filled")
    ax.bars([0, 1, 2], [0.5, 1.0], edgecolor=None, alpha=0.4, label="bars")
    ax.axhspan(0.2, 0.4, label="band")
    ax.axvline(5.5, label="ref")
    ax.arrows([1, 2], [1, 1], [0, 135], label="heading")
    ax.text(0.5, 0.5, "note σ", coords="axes", ha="center", va="center", background="white")
    ax.legend(place)
    (panel,) = fig.panels()
    lx0, ly0, lx1, ly1 = panel.legend.rect
    if place == "outside":
        assert lx0 > panel.rect[2]
    else:
        assert panel.rect[0] < lx0 < lx1 < panel.rect[2] and panel.rect[1] < ly0 < ly1
    assert lx1 <= fig.width_px and ly1 <= fig.height_px
    img = decode_png(fig.save(tmp_path / "k.png").read_bytes())
    assert img.shape == (500, 700, 3) and (img < 250).any()
    root = _parse(fig, tmp_path)
    legend = root.find(".//s:g[@class='legend']", NS)
    labels = [t.text for t in legend.iter("{http://www.w3.org/2000/svg}text")]
    assert len(labels) == 14 and labels[0] == "m o" and labels[-1] == "heading"
    assert root.findall(".//s:g[@class='markers']/s:polygon", NS)  # D, ^, v
    assert root.findall(".//s:g[@class='markers']/s:path", NS)  # x, +
