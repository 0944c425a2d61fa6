"""The STZ waveform chi-square at the true set on records with few cycles (no fit): from
stz_checks.CALIBRATED_CYCLES stacked cycles on it is about its degrees of freedom and the true
set is not rejected; below, the fit does not apply the rejection test and says so. The synthetic
truth is the glass-beads-8mpa set's own record at 8 MPa and 5.81 µm/s, 10 Hz, 2e-3 MPa noise
(the table of reports/waveform_calibration.md is the same measurement on an independent solver's
records, more seeds)."""

import math

import numpy as np
import pytest

from stzlab.fitting import stz_checks, stz_objective
from stzlab.fitting.stz_record import record_of, without_thickness
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params

NOISE_MPA = 2e-3
N_VARIED = 4  # the default varied set's size (stz_defaults.DEFAULT_VARY)
RECURRENCE_S = 9.7  # the set's recurrence at this loading
LONGEST_S = 400.0
STEADY_START_S = 300.0


@pytest.fixture(scope="module")
def truth_and_clean_table():
    truth = load_params("glass-beads-8mpa")
    load = constant_rate(velocity=5.81, normal_stress=8.0, duration=LONGEST_S)
    return truth, simulate(truth, load, dt=0.1).table()


def truth_chi2(truth, table, duration, seed, start=0.0):
    """(stacked cycles, chi-square, dof) of the true set on ``duration`` s of the clean table from
    ``start`` s (its time and load point then from 0), with its own noise."""
    tb = table[(table["time"] >= start - 1e-9) & (table["time"] <= start + duration + 1e-9)].copy()
    tb["time"] -= start
    tb["lp_disp"] -= tb["lp_disp"].iloc[0]
    tb = tb.reset_index(drop=True)
    tb["shear_stress"] += np.random.default_rng(seed).normal(0.0, NOISE_MPA, len(tb))
    tb["mu"] = tb["shear_stress"] / tb["normal_stress"]
    rec = without_thickness(record_of(tb[["time", "shear_stress", "normal_stress", "lp_disp", "mu"]], waveform=True))
    r = stz_objective.trial_residual(truth, rec)
    assert not stz_objective.is_failed(r)
    return rec.target.stack.n, stz_objective.chisqr(r), len(r) - N_VARIED


def duration_for(cycles):
    """Record length [s] that stacks about ``cycles`` late cycles (the first event and the
    grid's ends take about two recurrences more)."""
    return (cycles + 2.5) * RECURRENCE_S


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_from_the_calibrated_cycle_count_on_the_true_set_scores_its_dof_and_is_not_rejected(
    truth_and_clean_table, seed
):
    """At CALIBRATED_CYCLES cycles: chi-square/dof within 0.7-1.5 and p >= P_REJECT. A count
    lowered tenfold stacks too few cycles to reach it (chi-square/dof 2-4 at 3-9 cycles)."""
    truth, table = truth_and_clean_table
    d = duration_for(stz_checks.CALIBRATED_CYCLES)
    assert d <= LONGEST_S, "the calibrated count needs a longer record than measured (reports/waveform_calibration.md)"
    n, chi2, dof = truth_chi2(truth, table, d, seed)
    assert n >= stz_checks.CALIBRATED_CYCLES - 1
    assert 0.7 < chi2 / dof < 1.5, (n, chi2 / dof)
    assert stz_checks.rejection(chi2, dof) == ""
    assert stz_checks.uncalibrated(max(n, stz_checks.CALIBRATED_CYCLES)) == ""


def test_a_record_of_six_cycles_is_not_calibrated_and_the_fit_does_not_test_the_model(truth_and_clean_table):
    """Six cycles from the initial state: the true set's chi-square is about 2-5 times its dof (the
    record's first cycles ring down; the rejection test would reject
    the truth), so the rule must leave it untested; a count raised tenfold or lowered below six
    turns this or the test above red. The sampling-phase covariance keeps it bounded (up to
    1000 times its dof before at 9-11 cycles)."""
    truth, table = truth_and_clean_table
    ratios = []
    for seed in (21, 22):
        n, chi2, dof = truth_chi2(truth, table, duration_for(6), seed)
        ratios.append(chi2 / dof)
        assert n < stz_checks.CALIBRATED_CYCLES
        assert "not calibrated with" in stz_checks.uncalibrated(n)
    assert max(ratios) > 1.5 and max(ratios) < 10, ratios
    assert math.isfinite(sum(ratios))


@pytest.mark.parametrize("cycles", [3, 8])
def test_a_few_cycles_in_steady_stick_slip_score_their_dof_at_the_true_set(truth_and_clean_table, cycles):
    """A record that starts in steady stick-slip (a window from 300 s: no ring-down): the mean
    cycle's covariance is calibrated from the fewest cycles the fit stacks (MIN_CYCLES = 3) on;
    before the sampling-phase covariance and the interpolated-noise floor 3-6 cycle records
    scored up to 3 times their dof and 8-cycle ones a median 29 times (reports/waveform_calibration.md)."""
    truth, table = truth_and_clean_table
    ratios = []
    for seed in (31, 32, 33):
        n, chi2, dof = truth_chi2(truth, table, duration_for(cycles), seed, STEADY_START_S)
        assert abs(n - cycles) <= 1
        ratios.append(chi2 / dof)
        assert stz_checks.rejection(chi2, dof) == ""
    assert all(0.7 < x < 1.5 for x in ratios), ratios
