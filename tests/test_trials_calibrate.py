"""The calibration: the committed paper profile is the documented fit, fitted on its data
seeds only, within the plausible ranges, with the paper's order of maneuvers not in its
objective; and the fit's ways of scoring and searching agree."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from robot.profile import load_profile
from trials.batch import make_pool
from trials.calibrate import (
    DATA_SEEDS,
    HELD_OUT_SEEDS,
    calibrate,
    evaluate,
    negligible,
    run_errors,
    score,
    sensitivities,
    values_of,
    with_values,
)
from trials.fitmodel import MEASUREMENT_PARAMS, PARAMS, _values, cell_objective
from trials.judge import judge
from trials.neldermead import nelder_mead
from trials.paper import PAPER_TABLE2, order_agrees
from trials.plausible import BOUNDS, outside
from trials.stats import ERRORS, rounded


@pytest.fixture(scope="module")
def pool():
    with make_pool() as p:
        yield p


def test_the_committed_paper_profile_scores_as_docs_trials_md_says(pool):
    paper = load_profile("paper")
    assert paper.fit is not None and paper.fit.data_seeds == DATA_SEEDS
    assert cell_objective(run_errors(paper, 30, DATA_SEEDS, pool)) == pytest.approx(
        1.7287, abs=1e-3)
    held = judge(paper, 30, HELD_OUT_SEEDS, pool)
    assert held.per_seed[0] == {"x2": 24, "x1.25": 13, "order": 5}  # the reference trial
    assert sorted(v["x2"] for v in held.per_seed.values())[0] >= 22
    # The paper's order, not in the objective, in all six columns of the pooled runs
    # (docs/trials.md: a single 30-run seed keeps the theta sigma column in order only
    # about half the time, Table 2's own values 83 % of the time).
    assert held.pooled_columns == dict.fromkeys(held.pooled_columns, True)
    assert len(held.pooled_columns) == 6 and held.runs_per_maneuver == 30 * 12


def test_the_data_seeds_and_the_held_out_seeds_are_disjoint_and_ten_or_more():
    assert len(HELD_OUT_SEEDS) >= 10 and not set(DATA_SEEDS) & set(HELD_OUT_SEEDS)


def test_the_fitted_values_lie_in_their_plausible_ranges_and_the_search_cannot_leave_them():
    paper = load_profile("paper")
    assert outside(values_of(paper)) == []
    e = paper.errors
    assert outside({"placement_sigma_mm": e.placement_sigma_mm,
                    "placement_sigma_deg": e.placement_sigma_deg}) == []
    wild = _values(np.full(len(PARAMS), 1e6), BOUNDS)
    assert all(x == BOUNDS[p][1] for p, x in zip(PARAMS, wild, strict=True))
    assert outside({"wear_per_m": 9.4e-5}) == ["wear_per_m = 9.4e-05 is outside 0 .. 4e-07"]


def test_a_fit_reads_only_its_data_seeds_never_a_held_out_one(tmp_path, monkeypatch):
    import trials.lockstep_runs
    import trials.simrun

    log = tmp_path / "seeds.txt"  # written by the forked workers too
    real_rngs, real_rng = trials.lockstep_runs.run_rngs, trials.simrun.run_rng

    def rngs(seed, maneuver, indexes, *spawn):
        with log.open("a") as f:
            f.write(f"{seed}\n")
        return real_rngs(seed, maneuver, indexes, *spawn)

    def rng(seed, maneuver, index):
        with log.open("a") as f:
            f.write(f"{seed}\n")
        return real_rng(seed, maneuver, index)

    monkeypatch.setattr(trials.lockstep_runs, "run_rngs", rngs)
    monkeypatch.setattr(trials.simrun, "run_rng", rng)
    _, _, summaries = calibrate(load_profile("paper"), n=3, seeds=(100, 101), starts=2,
                                     rounds=1, params=("scale_error", "heading_sigma_deg"),
                                     log=lambda _s: None)
    read = {int(line) for line in log.read_text().split()}
    assert read == {100, 101} and set(summaries) == {100, 101}
    assert not read & set(HELD_OUT_SEEDS)


def test_the_objective_has_no_order_term():
    rng = np.random.default_rng(3)
    errors = np.abs(rng.standard_normal((4, 10, 3)))  # maneuvers far out of the paper's order
    mae, std = np.abs(errors).mean(axis=1), errors.std(axis=1, ddof=1)
    paper = np.array([[[PAPER_TABLE2[m][e][k] for e in ERRORS]
                       for m in ("straight", "left-turn", "u-turn", "lane-change")]
                      for k in (0, 1)])
    logs = np.log(np.stack((mae, std)) / paper).ravel()
    excess = np.clip(np.abs(logs) - math.log(1.8), 0.0, 0.3)
    assert cell_objective(errors) == pytest.approx(float((logs ** 2).sum()
                                                         + 100 * (excess ** 2).sum()))


def test_the_fast_objective_of_per_run_errors_equals_the_summary_objective(pool):
    prof = load_profile("paper")
    assert cell_objective(run_errors(prof, 30, 5, pool)) == pytest.approx(
        evaluate(prof, 30, 5, pool)[0], rel=1e-9)


def test_the_order_of_the_maneuvers_is_reported_as_evidence(pool):
    summary = evaluate(load_profile("paper"), 30, 2, pool)[1]
    assert score(summary)["order"] == sum(order_agrees(summary).values())


def test_nelder_mead_finds_the_minimum_of_a_bowl():
    x, value = nelder_mead(lambda v: float(((v - np.array([1.0, -2.0])) ** 2).sum()),
                           np.zeros(2), 0.5, 200, lambda _s: None)
    assert x == pytest.approx([1.0, -2.0], abs=1e-3) and value < 1e-6


def test_a_parameter_the_fit_drove_to_zero_is_named_so_the_refit_fixes_it_at_zero():
    profile = with_values(load_profile("paper"), {
        "slip_accel_sigma_s2": 3e-17, "slip_per_accel_s2": 0.0, "slip_sigma": 0.0015,
        "heading_sigma_deg": 0.03, "position_sigma_mm": 0.1})
    dropped = negligible(profile)
    assert "slip_accel_sigma_s2" in dropped and "slip_per_accel_s2" in dropped
    assert "slip_sigma" not in dropped and "position_sigma_mm" not in dropped


def test_the_measurement_sigmas_are_fitted_in_their_own_table_above_zero():
    readings = {"heading_sigma_deg", "position_sigma_mm", "off_line_heading_sigma_deg"}
    assert readings | {"off_line_position_per_m_mm", "off_line_heading_per_m_deg"} == set(
        MEASUREMENT_PARAMS) and set(MEASUREMENT_PARAMS) <= set(PARAMS)
    fitted = with_values(load_profile("ideal"), {"heading_sigma_deg": 0.07,
                                                 "slip_sigma": 0.001})
    assert fitted.measurement.heading_sigma_deg == 0.07 and fitted.errors.slip_sigma == 0.001
    assert values_of(fitted)["heading_sigma_deg"] == 0.07
    v = _values(np.array([-1e-6 if p in MEASUREMENT_PARAMS else 1.0 for p in PARAMS]),
                BOUNDS)
    assert all(x == BOUNDS[p][0] > 0 for p, x in zip(PARAMS, v, strict=True) if p in readings)
    assert all(BOUNDS[p][0] == 0 <= x < 1e-6 for p, x in zip(PARAMS, v, strict=True)
               if p in set(MEASUREMENT_PARAMS) - readings)  # the per-metre parts from 0


def test_many_starts_at_once_search_exactly_as_one_start_at_a_time():
    from trials.fitmodel import LinearModel
    from trials.neldermead import nelder_mead_many

    rng = np.random.default_rng(4)
    base = rng.standard_normal((4, 12, 3)) * 0.3
    grads = rng.standard_normal((len(PARAMS), 4, 12, 3)) * 0.3
    model = LinearModel(base, grads, np.zeros_like(base), BOUNDS, PARAMS)

    def one(z):
        return cell_objective(base + np.tensordot(_values(z, BOUNDS, PARAMS), grads, axes=1))

    starts = rng.uniform(-3.0, 3.0, (7, len(PARAMS)))
    for batch in (starts, starts[:2], starts[:1]):  # the three ways of evaluating a step
        found, values = nelder_mead_many(model, batch, 0.5, 60)
        for z, x, v in zip(batch, found, values, strict=True):
            want_x, want_v = nelder_mead(one, z, 0.5, 60, lambda _s: None)
            assert np.array_equal(x, want_x) and v == want_v


def test_the_objective_of_many_sets_and_of_many_model_points_is_each_ones_own_bit_for_bit():
    from trials.fitmodel import CHUNK_POINTS, LinearModel, cell_objectives

    rng = np.random.default_rng(7)
    sets = rng.standard_normal((5, 4, 40, 3)) * 0.4  # 40 runs: numpy's pairwise sums differ
    assert [cell_objective(s) for s in sets] == cell_objectives(sets).tolist()
    base = rng.standard_normal((4, 40, 3)) * 0.3
    grads = rng.standard_normal((len(PARAMS), 4, 40, 3)) * 0.3
    correction = rng.standard_normal((4, 40, 3)) * 0.01
    model = LinearModel(base, grads, correction, BOUNDS, PARAMS)
    for k in (1, 3, 30, CHUNK_POINTS + 5):  # the last one in two parts
        z = rng.uniform(-3.0, 3.0, (k, len(PARAMS)))
        alone = [cell_objective(base + correction + np.tensordot(
            _values(p, BOUNDS, PARAMS), grads, axes=1)) for p in z]
        assert model(z).tolist() == alone


def test_the_fit_is_the_same_on_the_scalar_and_the_batch_engine():
    from trials.calibrate import fit

    params = ("scale_error", "diameter_mismatch", "heading_sigma_deg")
    kw = {"n": 3, "seeds": (100,), "starts": 2, "rounds": 1, "params": params,
          "log": lambda _s: None}
    scalar, s_value, s_summaries = fit(load_profile("paper"), engine="scalar", **kw)
    batch, b_value, b_summaries = fit(load_profile("paper"), engine="batch", **kw)
    a, b = values_of(scalar), values_of(batch)
    assert set(a) == set(b) and all(a[p] == pytest.approx(b[p], rel=1e-9, abs=1e-15) for p in a)
    assert b_value == pytest.approx(s_value, rel=1e-9)
    assert a["scale_error"] != 0.0  # it fitted something
    # the batch fit summarises its best round's runs; the scalar one runs that trial again
    assert rounded(b_summaries, 6) == rounded(s_summaries, 6)


def test_sensitivities_kept_from_one_pass_are_the_ones_the_next_would_measure(monkeypatch):
    import trials.calibrate

    params = ("scale_error", "heading_sigma_deg")
    memo: dict = {}
    first = sensitivities(load_profile("paper"), 3, (100,), None, params, "batch", memo)
    ran = []
    real = trials.calibrate.run_errors_of
    monkeypatch.setattr(trials.calibrate, "run_errors_of",
                        lambda profiles, *a, **k: ran.extend(profiles) or real(profiles, *a, **k))
    again = sensitivities(load_profile("paper"), 3, (100,), None, params, "batch", memo)
    fewer = sensitivities(load_profile("paper"), 3, (100,), None, ("scale_error", "wear_per_m"),
                          "batch", memo)
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))
    assert np.array_equal(fewer[1][0], first[1][0])  # scale_error's, kept
    assert len(ran) == 1 and ran[0].errors.wear_per_m > 0  # only the new trial set ran


def test_the_old_module_entry_point_names_the_command_that_replaced_it(monkeypatch):
    import runpy

    monkeypatch.delitem(sys.modules, "trials.calibrate", raising=False)  # run it as `-m` would
    with pytest.raises(SystemExit) as ended:
        runpy.run_module("trials.calibrate", run_name="__main__")
    assert "workbench profile fit" in str(ended.value.code)
