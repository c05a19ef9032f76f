"""The report plots: files that decode, data where it belongs, and degenerate data handled."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trials.plotting import (
    PlotDataError,
    PlotError,
    PlotWriteError,
    endpoint_scatter,
    error_histograms,
    trajectories,
)
from trials.plotting.colors import PALETTE, sequential, to_rgb
from trials.plotting.png import decode_png

SVG = "{http://www.w3.org/2000/svg}"


def _img(path) -> np.ndarray:
    return decode_png(path.read_bytes()).astype(int)


def _has_color(img: np.ndarray, color: str, tol: int = 6) -> int:
    rgb = np.array([round(c * 255) for c in to_rgb(color)])
    return int((np.abs(img - rgb) <= tol).all(axis=2).sum())


def _svg_texts(path) -> list[str]:
    return [t.text or "" for t in ET.parse(path).getroot().iter(f"{SVG}text")]


# -- endpoint_scatter ----------------------------------------------------------------------
def test_endpoint_scatter_writes_a_png_of_the_asked_size_with_the_points_colored(tmp_path):
    rng = np.random.default_rng(0)
    x, y = rng.normal(1, 1, 30), rng.normal(0, 0.5, 30)
    out = endpoint_scatter(tmp_path / "e.png", x, y, title="GO 100")
    assert out == tmp_path / "e.png"
    img = _img(out)
    assert img.shape == (760, 900, 3)
    assert _has_color(img, PALETTE[0]) > 100


def test_endpoint_scatter_draws_one_and_two_sigma_ellipses_per_group(tmp_path):
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.normal(0, 1, 20), rng.normal(50, 2, 20)])
    y = np.concatenate([rng.normal(0, 1, 20), rng.normal(50, 1, 20)])
    groups = ["GO"] * 20 + ["SPIN"] * 20
    out = endpoint_scatter(
        tmp_path / "e.svg", x, y, by_group=groups, target={"GO": (0, 0), "SPIN": (50, 50)}
    )
    root = ET.parse(out).getroot()
    ellipses = root.findall(f".//{SVG}g[@class='data']//{SVG}ellipse")
    assert len(ellipses) == 4
    rx = sorted(float(e.get("rx")) for e in ellipses)
    # per group the 2-sigma ellipse is twice the 1-sigma one
    assert any(abs(b / a - 2.0) < 1e-3 for a in rx for b in rx if b > a)
    texts = _svg_texts(out)
    assert "GO (n=20)" in texts and "SPIN (n=20)" in texts
    assert "1σ ellipse" in texts and "2σ ellipse" in texts


def test_endpoint_scatter_ellipse_matches_the_sample_covariance(tmp_path):
    rng = np.random.default_rng(2)
    pts = rng.multivariate_normal([3, -1], [[4, 1.5], [1.5, 1]], size=200)
    out = endpoint_scatter(tmp_path / "e.svg", pts[:, 0], pts[:, 1], width_px=800, height_px=800)
    root = ET.parse(out).getroot()
    e1 = min(
        root.findall(f".//{SVG}g[@class='data']//{SVG}ellipse"), key=lambda e: float(e.get("rx"))
    )
    vals = np.linalg.eigvalsh(np.cov(pts.T, ddof=1))
    ratio = float(e1.get("rx")) / float(e1.get("ry"))
    assert ratio == pytest.approx(np.sqrt(vals[1] / vals[0]), rel=1e-3)


def test_endpoint_scatter_leaves_out_nan_points_and_says_how_many(tmp_path):
    x = np.array([1.0, np.nan, 2.0, 3.0, 2.5])
    y = np.array([1.0, 2.0, np.inf, 3.0, 1.0])
    out = endpoint_scatter(tmp_path / "e.svg", x, y)
    assert "end points (n=3, 2 NaN/inf left out)" in _svg_texts(out)


@pytest.mark.parametrize(
    ("x", "y"),
    [([], []), ([np.nan, np.nan], [1.0, np.nan]), ([4.0], [5.0]), ([2.0] * 6, [1.0] * 6)],
    ids=["empty", "all-nan", "single-point", "zero-variance"],
)
def test_endpoint_scatter_degenerate_data_gives_a_plot(tmp_path, x, y):
    out = endpoint_scatter(tmp_path / "e.png", x, y)
    img = _img(out)
    assert img.shape == (760, 900, 3)
    root = ET.parse(endpoint_scatter(tmp_path / "e.svg", x, y)).getroot()
    assert not root.findall(f".//{SVG}g[@class='data']//{SVG}ellipse")  # no spread to draw
    finite = np.isfinite(np.asarray(x, float)) & np.isfinite(np.asarray(y, float))
    texts = _svg_texts(tmp_path / "e.svg")
    if not finite.any():
        assert "no finite end points" in texts
    elif finite.sum() < 3:
        assert "end points (n=1, too few for ellipses)" in texts
    else:
        assert "end points (n=6, all equal)" in texts


def test_collinear_end_points_give_a_flat_ellipse_not_an_error(tmp_path):
    out = endpoint_scatter(tmp_path / "e.svg", [0.0, 1, 2, 3], [0.0, 1, 2, 3])
    e = ET.parse(out).getroot().findall(f".//{SVG}g[@class='data']//{SVG}ellipse")
    assert e and min(float(el.get("ry")) for el in e) == pytest.approx(0.0, abs=1e-6)


def test_endpoint_scatter_refuses_mismatched_or_non_numeric_data(tmp_path):
    with pytest.raises(PlotDataError, match="y_cm has 1 values but x_cm has 2"):
        endpoint_scatter(tmp_path / "e.png", [1, 2], [1])
    with pytest.raises(PlotDataError, match="x_cm must be numbers"):
        endpoint_scatter(tmp_path / "e.png", ["a"], [1])
    with pytest.raises(PlotDataError, match="by_group has 1 labels"):
        endpoint_scatter(tmp_path / "e.png", [1, 2], [1, 2], by_group=["a"])
    with pytest.raises(PlotDataError, match="target has no entry for group 'b'"):
        endpoint_scatter(
            tmp_path / "e.png", [1, 2], [1, 2], by_group=["a", "b"], target={"a": (0, 0)}
        )


def test_heading_arrows_are_drawn_when_headings_are_given(tmp_path):
    out = endpoint_scatter(
        tmp_path / "e.svg", [0.0, 1.0, 2.0], [0.0, 1.0, 0.5], theta_deg=[0.0, 90.0, np.nan]
    )
    root = ET.parse(out).getroot()
    heads = root.findall(f".//{SVG}g[@class='data']//{SVG}polygon")
    assert len({h.get("points") for h in heads}) == 2  # NaN heading: no arrow
    assert "heading" in _svg_texts(out)


# -- trajectories --------------------------------------------------------------------------
def test_trajectories_draws_every_run_and_the_reference_path(tmp_path):
    t = np.linspace(0, 100, 50)
    runs = [np.column_stack((t, 0.1 * k * t / 100)) for k in range(5)]
    runs.append((t, np.full_like(t, 2.0)))  # the tuple form
    ref = [np.array([[0.0, 0.0], [100.0, 0.0]])]
    out = trajectories(tmp_path / "t.svg", runs, reference_path=ref, title="GO 100 cm")
    root = ET.parse(out).getroot()
    data = root.find(f".//{SVG}g[@class='data']")
    lines = data.findall(f".//{SVG}polyline")
    assert len(lines) == 7
    assert sum(1 for ln in lines if ln.get("stroke-dasharray")) == 1  # the reference
    colors = {ln.get("stroke") for ln in lines}
    assert set(sequential(6)) <= colors
    assert {"run 1", "run 6", "reference path", "start", "GO 100 cm"} <= set(_svg_texts(out))
    white = [g for g in data.iter(f"{SVG}g") if g.get("fill") == "#ffffff"]
    assert len(white) == 1 and len(white[0].findall(f"{SVG}circle")) == 1  # the start


def test_trajectories_png_shows_the_first_and_last_run_colors(tmp_path):
    t = np.linspace(0, 100, 200)
    runs = [np.column_stack((t, k * 5 + 0 * t)) for k in range(4)]
    img = _img(trajectories(tmp_path / "t.png", runs))
    for color in (sequential(4)[0], sequential(4)[-1]):
        assert _tinted(img, color) > 150  # anti-aliased, translucent: white blended with it


def _tinted(img: np.ndarray, color: str) -> int:
    """Pixels that are white blended with at least 30 % of ``color`` (and nothing else)."""
    c = np.array(to_rgb(color)) * 255 - 255
    d = img - 255.0
    t = d @ c / (c @ c)
    residual = np.linalg.norm(d - t[..., None] * c, axis=2)
    return int(((t > 0.3) & (residual < 6)).sum())


@pytest.mark.parametrize(
    "runs",
    [[], [np.empty((0, 2))], [np.array([[1.0, 2.0]])], [np.array([[np.nan, np.nan]] * 3)]],
    ids=["no-runs", "empty-run", "one-point", "all-nan"],
)
def test_trajectories_degenerate_runs_give_a_plot(tmp_path, runs):
    out = trajectories(tmp_path / "t.png", runs)
    assert _img(out).shape == (700, 1000, 3)


def test_trajectories_refuses_a_run_of_the_wrong_shape(tmp_path):
    with pytest.raises(PlotDataError, match=r"runs\[1\] must be an \(N, 2\) array"):
        trajectories(tmp_path / "t.png", [np.zeros((3, 2)), np.zeros((3, 3))])


# -- error_histograms ----------------------------------------------------------------------
def test_error_histograms_has_one_panel_per_error_with_mean_and_std(tmp_path):
    rng = np.random.default_rng(3)
    errors = {
        "x_e": rng.normal(1, 2, 40),
        "y_e": rng.normal(0, 1, 40),
        "theta_e": rng.normal(-2, 3, 40),
    }
    out = error_histograms(tmp_path / "h.svg", errors, title="GO errors")
    root = ET.parse(out).getroot()
    assert len(root.findall(f"{SVG}g[@class='panel']")) == 3
    texts = _svg_texts(out)
    from trials.plotting.ticks import format_value

    for name, v in errors.items():
        unit = "°" if name == "theta_e" else " cm"
        assert f"mean = {format_value(v.mean())}{unit}" in texts
        assert f"±1σ = {format_value(v.std(ddof=1))}{unit}" in texts
        assert f"{name}  (n = 40)" in texts


def test_error_histogram_bars_count_the_values(tmp_path):
    values = np.array([0.1, 0.2, 0.3, 1.1, 1.2, 2.5])
    out = error_histograms(tmp_path / "h.svg", {"x_e": values})
    data = ET.parse(out).getroot().find(f".//{SVG}g[@class='data']")
    bars = [r for r in data.findall(f".//{SVG}rect") if r.get("fill") == PALETTE[0].lower()]
    heights = sorted(float(r.get("height")) for r in bars)
    assert all(h > 0 for h in heights)  # empty bins draw nothing
    unit = heights[0]  # one run
    assert sum(round(h / unit) for h in heights) == len(values)


@pytest.mark.parametrize(
    "values",
    [[], [np.nan, np.nan], [3.0], [2.0] * 10],
    ids=["empty", "all-nan", "one-value", "zero-variance"],
)
def test_error_histograms_degenerate_values_give_a_plot(tmp_path, values):
    out = error_histograms(tmp_path / "h.png", {"x_e": values, "y_e": [1.0, 2.0, 3.0]})
    assert _img(out).shape[1] == 1000
    texts = _svg_texts(error_histograms(tmp_path / "h.svg", {"x_e": values}))
    if not np.isfinite(np.asarray(values, float)).any():
        assert "no finite values" in texts
    elif len(values) == 1:
        assert "σ = n/a" in texts
    else:
        assert "σ = 0" in texts


def test_error_histograms_refuses_no_errors_or_bad_arrays(tmp_path):
    with pytest.raises(PlotDataError, match="non-empty mapping"):
        error_histograms(tmp_path / "h.png", {})
    with pytest.raises(PlotDataError, match=r"errors\['x_e'\] must be 1-D"):
        error_histograms(tmp_path / "h.png", {"x_e": np.zeros((2, 2))})


def test_an_unwritable_path_is_a_plot_write_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(PlotWriteError, match="cannot write"):
        endpoint_scatter(blocker / "e.png", [1.0], [1.0])


# -- any numbers at all ----------------------------------------------------------------------
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    values=st.lists(
        st.tuples(
            st.floats(allow_nan=True, allow_infinity=True, width=64),
            st.floats(allow_nan=True, allow_infinity=True, width=64),
        ),
        max_size=12,
    )
)
def test_any_floats_give_a_plot_or_a_plot_error_never_a_numpy_traceback(tmp_path, values):
    x = np.array([v[0] for v in values], dtype=float)
    y = np.array([v[1] for v in values], dtype=float)
    for make in (
        lambda: endpoint_scatter(tmp_path / "e.png", x, y, theta_deg=x),
        lambda: trajectories(tmp_path / "t.png", [(x, y)], reference_path=[(y, x)]),
        lambda: error_histograms(tmp_path / "h.png", {"x_e": x, "theta_e": y}),
    ):
        try:
            out = make()
        except PlotError as exc:
            assert str(exc)  # a message, from our own tree
        else:
            assert decode_png(out.read_bytes()).ndim == 3


def test_spare_grid_cells_of_error_histograms_stay_blank(tmp_path):
    errors = {name: np.arange(5.0) for name in ("x_e", "y_e", "theta_e", "v_e")}
    out = error_histograms(tmp_path / "h.svg", errors)
    assert len(ET.parse(out).getroot().findall(f"{SVG}g[@class='panel']")) == 4  # of 2x3 cells
    img = _img(error_histograms(tmp_path / "h.png", errors))
    assert (img[-150:, -250:] == 255).all()  # the last cell is white
