"""Reports say what was measured: the command that repeats the experiment, whether the profile
was fitted to the data it is compared with, what the wear model predicts for n runs, and what
is unknown about a robot behind a port."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from robot.errors import ProfileError
from robot.plant import Plant
from robot.profile import PROFILE_DIR, load_profile
from robot.wear import STEADY_WEAR, WEAR_LIMIT, forecast, worn_fraction
from trials.calibrate import fit_table
from trials.provenance import (
    Invocation,
    command_line,
    fit_statement,
    serial_record,
    simulated_record,
)


def test_the_regenerate_line_repeats_every_option_that_changes_the_experiment():
    assert command_line(Invocation("all", 30, 0)) == "workbench trial all --n 30 --seed 0"
    inv = Invocation("lane-change", 5, 3, "my profile.toml", "1=sim", Path("rooms/c.json"),
                     "dock", ablation=False)
    assert command_line(inv) == ("workbench trial lane-change --n 5 --seed 3 --profile "
                                 "'my profile.toml' --layout rooms/c.json --start dock "
                                 "--no-ablation")


def test_a_serial_trial_repeats_its_robot_and_names_no_seed():
    inv = Invocation("straight", 2, 0, robot="1=serial:socket://127.0.0.1:7001")
    assert command_line(inv) == ("workbench trial straight --n 2 --robot "
                                 "1=serial:socket://127.0.0.1:7001")
    rec = serial_record("serial:socket://127.0.0.1:7001", 2, 0, ("status LOGON IDLE",))
    assert rec.profile.startswith("unknown") and rec.error_sources == "unknown"
    assert rec.seeds.startswith("none") and rec.sample is None and rec.sample_note == ""
    assert rec.placement.startswith("none")  # measured through the true pose: no placement
    typed = serial_record("serial:/dev/ttyUSB0", 0, 3, ())
    assert "typed" in typed.measurement and "unknown" in typed.placement


def test_a_trial_on_the_fit_seed_is_in_sample_and_any_other_seed_held_out():
    paper = load_profile("paper")
    assert paper.fit is not None and paper.fit.data_seeds == (100, 101, 102, 103)
    assert paper.fit.runs_per_maneuver == 30 and paper.fit.target == "paper Table 2"
    text, sample = fit_statement(paper, 100, 30)
    assert sample == "in-sample" and "fit's own residuals" in text
    assert fit_statement(paper, 101, 100)[1] == "in-sample in part"
    assert fit_statement(paper, 0, 30)[1] == "held out"
    assert fit_statement(paper, 100, 30, open_floor=False)[1] == "held out"
    text, sample = fit_statement(load_profile("ideal"), 0, 30)
    assert sample is None and "no `[fit]` table" in text
    rec = simulated_record(paper, "paper", 102, 30)
    assert rec.sample_note.startswith("in-sample:") and "robot/profiles/paper.toml" in rec.profile
    assert simulated_record(paper, "paper", 0, 30).sample_note.startswith("held out")
    assert paper.fit.held_out_seeds == tuple(range(12))
    assert "one of the held-out seeds the fitted profile was judged on, 0 to 11" in (
        fit_statement(paper, 3, 30)[0])
    assert "judged on" not in fit_statement(paper, 50, 30)[0]


@pytest.mark.parametrize(("fit", "message"), [
    ('target = "Table 2"\ndata_seeds = [0]\nruns_per_maneuver = 30', "fit.method: missing"),
    ('target = "T"\ndata_seeds = []\nruns_per_maneuver = 30\nmethod = "m"',
     "fit.data_seeds: must be a list of whole numbers >= 0"),
    ('target = "T"\ndata_seeds = [0]\nruns_per_maneuver = 0\nmethod = "m"',
     "fit.runs_per_maneuver: must be a whole number >= 1"),
    ('target = "T"\ndata_seeds = [0]\nruns_per_maneuver = 3\nmethod = "m"\nwhen = 1',
     "fit.when: unknown key"),
    ('target = "T"\ndata_seeds = [0, 1]\nruns_per_maneuver = 3\nmethod = "m"\n'
     'held_out_seeds = [1, 2]', "fit.held_out_seeds: seed 1 is also a data seed"),
    ('target = "T"\ndata_seeds = [0]\nruns_per_maneuver = 3\nmethod = "m"\n'
     'held_out_seeds = [-1]', "fit.held_out_seeds: must be a list of whole numbers >= 0"),
])
def test_a_bad_fit_table_names_the_file_and_the_key(tmp_path, fit, message):
    text = (PROFILE_DIR / "ideal.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text + "\n[fit]\n" + fit + "\n")
    with pytest.raises(ProfileError, match=f"bad.toml: {message}"):
        load_profile(bad)


def test_the_calibration_prints_a_fit_table_the_profile_reads(tmp_path):
    table = tomllib.loads(fit_table((4, 7), 30, "workbench profile fit --fit-seed 2"))["fit"]
    assert table == {"target": "paper Table 2", "data_seeds": [4, 7], "runs_per_maneuver": 30,
                     "method": "workbench profile fit --fit-seed 2"}


def test_the_wear_forecast_is_the_change_of_the_plant_itself():
    paper = load_profile("paper")
    worn = dataclasses.replace(paper.errors, wear_per_m=2e-5, diameter_mismatch=0.0,
                               diameter_mismatch_sigma=0.0, scale_error=0.0, scale_sigma=0.0)
    body = paper.with_errors(worn)
    rng = np.random.default_rng(0)
    run_m = [0.5, 2.5, 1.0, 4.0]  # metres per run of each maneuver, in trial order
    for n in (1, 30, 300):
        last_start = (n - 1) * sum(run_m) + sum(run_m[:-1])  # before the last run
        first = Plant(body, rng, (0, 0, 0), driven_m=0.0).mm_per_pulse_left
        last = Plant(body, rng, (0, 0, 0), driven_m=last_start).mm_per_pulse_left
        assert forecast(worn, n, run_m).change == pytest.approx(first - last)
    f = forecast(worn, 30, run_m)
    assert not f.capped and f.steady_runs is not None
    k = f.steady_runs
    assert forecast(worn, k, run_m).steady and not forecast(worn, k + 1, run_m).steady
    assert forecast(worn, k + 1, run_m).change > STEADY_WEAR
    assert forecast(worn, 3000, run_m).capped
    assert forecast(worn, 3000, run_m).change == pytest.approx(WEAR_LIMIT)
    none = forecast(load_profile("ideal").errors, 10_000, run_m)
    assert none.steady and none.steady_runs is None and none.change == 0.0
    assert worn_fraction(worn, 10**9) == WEAR_LIMIT
