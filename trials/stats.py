"""Statistics of repeated runs, as in paper Table 2 and a little more: a run table as a pandas
frame (:func:`runs_frame`, pandas imported lazily), and the summaries of a frame or of the runs
themselves (:func:`summarize`, :func:`summarize_results`: numpy, the same numbers).

For each maneuver and each error (x_e_cm, y_e_cm, theta_e_deg): the mean and the sample
standard deviation (ddof=1) of the signed error, the mean absolute error, the RMS, the largest
absolute error, and a 95% confidence interval for the mean (Student t, n - 1 degrees of
freedom).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from robot.units import mm_to_cm, rad_to_deg
from trials.simrun import RunResult

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

ERRORS: tuple[str, ...] = ("x_e_cm", "y_e_cm", "theta_e_deg")
MEASURES: tuple[str, ...] = ("mean", "std", "mae", "rms", "max", "ci95")

_T975 = (12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
         2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
         2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423)


def t_975(dof: int) -> float:
    """The 97.5% quantile of Student's t with ``dof`` degrees of freedom (table to 30, then the
    Cornish-Fisher expansion, within 1e-4)."""
    if dof < 1:
        return math.nan
    if dof <= len(_T975):
        return _T975[dof - 1]
    z = 1.959964
    return (z + (z**3 + z) / (4 * dof) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * dof**2)
            + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * dof**3))


def runs_frame(runs: Sequence[RunResult]) -> pd.DataFrame:
    """One row per run: maneuver, run, seed (empty for a robot this process did not
    simulate), the three errors (of the measured end pose; empty for a failed run), the
    measured, true and estimated end poses (cm, degrees), the run's time, ``failure``
    (why it could not finish; empty for a finished run) and where the body first hit an
    obstacle (``contact_x_cm``, ``contact_y_cm``, the maneuver's frame; empty for a run that
    hit nothing).
    The measured end pose is the true one plus the profile's ``[measurement]`` reading errors
    (trials.measure.measured_end_pose; the true one where the run has no ``measured_end``).
    Built column by column (numpy over all runs at once; the same numbers as converting
    each run)."""
    import numpy as np
    import pandas as pd

    def poses(get: Any) -> np.ndarray:
        return np.array([get(r) for r in runs], dtype=np.float64).reshape(len(runs), 3)

    meas = poses(lambda r: r.true_end if r.measured_end is None else r.measured_end)
    true, est = poses(lambda r: r.true_end), poses(lambda r: r.estimated_end)
    columns: dict[str, Any] = {
        "maneuver": [r.maneuver for r in runs], "run": [r.run for r in runs],
        "seed": pd.array([r.seed for r in runs], dtype="Int64"),  # empty where a run was
        # not simulated here
        "x_e_cm": np.array([r.x_e_cm for r in runs], dtype=np.float64),
        "y_e_cm": np.array([r.y_e_cm for r in runs], dtype=np.float64),
        "theta_e_deg": np.array([r.theta_e_deg for r in runs], dtype=np.float64),
    }
    for prefix, pose in (("meas", meas), ("true", true), ("est", est)):
        columns[f"{prefix}_x_cm"] = mm_to_cm(pose[:, 0])
        columns[f"{prefix}_y_cm"] = mm_to_cm(pose[:, 1])
        columns[f"{prefix}_theta_deg"] = rad_to_deg(pose[:, 2])
    columns["time_s"] = np.array([r.time_s for r in runs], dtype=np.float64)
    columns["failure"] = [r.failure or "" for r in runs]
    hit = np.array([(np.nan, np.nan) if r.contact is None else r.contact for r in runs],
                   dtype=np.float64).reshape(len(runs), 2)
    columns["contact_x_cm"] = mm_to_cm(hit[:, 0])
    columns["contact_y_cm"] = mm_to_cm(hit[:, 1])
    return pd.DataFrame(columns)


def describe(values: Any) -> dict[str, Any]:
    """The measures of one error column (an array, a list or a pandas Series; NaN values left
    out): floats, ci95 a [low, high] pair; std and ci95 are NaN for fewer than two values.
    numpy throughout, bit for bit what pandas' ``Series.mean``, ``std`` and ``abs`` give
    (tests/test_trials_stats.py): a summary needs no pandas."""
    import numpy as np

    v = np.asarray(values, dtype=np.float64)
    v = v[~np.isnan(v)]
    n = int(v.size)
    if n == 0:
        nan = math.nan
        return {"mean": nan, "std": nan, "mae": nan, "rms": nan, "max": nan,
                "ci95": [nan, nan]}
    mean = float(v.sum() / n)
    std = float(np.sqrt(((mean - v) ** 2).sum() / (n - 1))) if n > 1 else math.nan
    half = t_975(n - 1) * std / math.sqrt(n) if n > 1 else math.nan
    magnitude = np.abs(v)
    return {
        "mean": mean, "std": std, "mae": float(magnitude.sum() / n),
        "rms": float(math.sqrt((v * v).sum() / n)), "max": float(magnitude.max()),
        "ci95": [mean - half, mean + half],
    }


def summarize(frame: pd.DataFrame, order: Sequence[str] | None = None) -> dict[str, Any]:
    """``{maneuver: {"n": n, "failed": [{"run": i, "reason": text}, ...], "collisions": k,
    "x_e_cm": {measures}, "y_e_cm": ..., "theta_e_deg": ...}}`` in ``order`` (default:
    first appearance in the frame): ``n`` counts the finished runs, the statistics are
    theirs, ``failed`` lists the runs that could not finish and ``collisions`` counts the
    runs whose body hit an obstacle (each of them is among the failed). A frame without a
    ``failure`` column has no failed runs, one without ``contact_x_cm`` no collisions."""
    import numpy as np

    rows = len(frame)
    return _summary(
        frame["maneuver"].to_numpy(dtype=object), frame["run"].to_numpy(),
        (frame["failure"].to_numpy(dtype=object) if "failure" in frame
         else np.full(rows, "", dtype=object)),
        (frame["contact_x_cm"].notna().to_numpy() if "contact_x_cm" in frame
         else np.zeros(rows, dtype=bool)),
        {col: frame[col].to_numpy(dtype=np.float64) for col in ERRORS}, order)


def summarize_results(runs: Sequence[RunResult], order: Sequence[str] | None = None
                      ) -> dict[str, Any]:
    """:func:`summarize` of ``runs_frame(runs)``, the same numbers, from the runs themselves
    (no frame, no pandas: what the fit and the judge take of each trial)."""
    import numpy as np

    return _summary(
        np.array([r.maneuver for r in runs], dtype=object), np.array([r.run for r in runs]),
        np.array([r.failure or "" for r in runs], dtype=object),
        np.array([r.contact is not None for r in runs], dtype=bool),
        {col: np.array([getattr(r, col) for r in runs], dtype=np.float64) for col in ERRORS},
        order)


def _summary(maneuvers: np.ndarray, runs: np.ndarray, failures: np.ndarray,
             contacts: np.ndarray, errors: dict[str, np.ndarray],
             order: Sequence[str] | None) -> dict[str, Any]:
    """:func:`summarize` of runs given as columns, one value per run: the maneuver, the run
    number, why it failed ("" for a finished run), whether its body hit an obstacle, and
    each of :data:`ERRORS`."""
    names = list(order) if order is not None else list(dict.fromkeys(maneuvers.tolist()))
    out: dict[str, Any] = {}
    for name in names:
        part = maneuvers == name
        failed = part & (failures != "")
        done = part & ~failed
        entry: dict[str, Any] = {
            "n": int(done.sum()),
            "failed": [{"run": int(r), "reason": str(why)}
                       for r, why in zip(runs[failed], failures[failed], strict=True)],
            "collisions": int((part & contacts).sum())}
        for col in ERRORS:
            entry[col] = describe(errors[col][done])
        out[name] = entry
    return out


def rounded(summary: dict[str, Any], digits: int = 4) -> dict[str, Any]:
    """The summary with every float rounded (for JSON output); NaN becomes None."""

    def r(v: Any) -> Any:
        if isinstance(v, float):
            return None if math.isnan(v) else round(v, digits) + 0.0
        if isinstance(v, list):
            return [r(x) for x in v]
        if isinstance(v, dict):
            return {k: r(x) for k, x in v.items()}
        return v

    return r(summary)
