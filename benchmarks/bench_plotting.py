"""Timing of the report plots: ``python benchmarks/bench_plotting.py`` prints one line per case.

The brief's case: a 1000x700 PNG of 30 trajectories of 1000 points each over a square path.
Speed is measured here, not asserted in tests (house rules).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from trials.plotting.charts import endpoint_scatter, error_histograms, trajectories


def square_runs(n_runs: int, n_points: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``n_runs`` noisy laps of a 100 cm square, (n_points, 2) each, drifting run by run."""
    s = np.linspace(0.0, 400.0, n_points)
    side, along = np.divmod(s, 100.0)
    corners = np.array([[0, 0], [100, 0], [100, 100], [0, 100], [0, 0]], dtype=float)
    side = np.minimum(side.astype(int), 3)
    along = np.where(s >= 400.0, 100.0, along)
    base = corners[side] + (corners[side + 1] - corners[side]) * (along / 100.0)[:, None]
    runs = []
    for k in range(n_runs):
        drift = 0.02 * k * s[:, None] / 100.0
        noise = np.cumsum(rng.normal(0, 0.05, (n_points, 2)), axis=0)
        runs.append(base + drift + noise)
    return runs


def _time(fn, repeat: int = 5) -> tuple[float, float]:
    """Best wall-clock and best CPU seconds of ``repeat`` calls (CPU is steadier on a busy box)."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def main() -> None:
    rng = np.random.default_rng(7)
    runs = square_runs(30, 1000, rng)
    ref = [np.array([[0, 0], [100, 0], [100, 100], [0, 100], [0, 0]], dtype=float)]
    x, y = rng.normal(1, 1, 30), rng.normal(0, 0.5, 30)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        cases = {
            "trajectories 30x1000 pts, 1000x700 PNG": lambda: trajectories(
                out / "t.png", runs, reference_path=ref
            ),
            "trajectories 30x1000 pts, SVG": lambda: trajectories(
                out / "t.svg", runs, reference_path=ref
            ),
            "endpoint_scatter 30 pts, PNG": lambda: endpoint_scatter(out / "e.png", x, y),
            "error_histograms 3 panels, PNG": lambda: error_histograms(
                out / "h.png", {"x_e": x, "y_e": y, "theta_e": x * 2}
            ),
        }
        for name, fn in cases.items():
            wall, cpu = _time(fn)
            print(
                f"{name}: {wall * 1000:.0f} ms wall, {cpu * 1000:.0f} ms CPU (best of 5), "
                f"{1 / wall:.1f} files/s"
            )


if __name__ == "__main__":
    main()
