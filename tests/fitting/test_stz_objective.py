"""fitting.stz / stz_objective: the residual-count rule (refused below 1 residual per
parameter, a doubt without standard errors below 3), the mu1 - mu2 axis, the |corr| 0.95
flag on the varied axes, and the detector settings reaching the record's catalogue."""

import math

import lmfit
import numpy as np
import pytest

from stzlab import events
from stzlab.errors import FitError
from stzlab.fitting import stz, stz_objective, stz_search
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params


def test_fewer_residuals_than_parameters_is_refused_and_fewer_than_3_each_is_a_doubt():
    with pytest.raises(FitError, match="4 residuals cannot determine 5 parameters"):
        stz.check_residual_count(4, 5)
    assert "fewer than 3 per parameter" in stz.check_residual_count(14, 5)
    assert "standard errors mean nothing" in stz.check_residual_count(5, 5)
    assert stz.check_residual_count(15, 5) == ""


@pytest.fixture(scope="module")
def table():
    """120 s of the glass-beads-8mpa set at 8 MPa and 5.81 µm/s, sampled at 10 Hz."""
    tb = simulate(
        load_params("glass-beads-8mpa"), constant_rate(velocity=5.81, normal_stress=8.0, duration=120.0), dt=0.1
    ).table()
    tb["shear_stress"] += np.random.default_rng(1).normal(0, 2e-3, len(tb))
    return tb


def test_the_statistics_alone_with_five_parameters_is_a_doubt_and_the_waveform_is_not(table):
    """The fit of issue 28: 5 statistics, 5 parameters. Its residual count makes it a doubt; the
    stacked cycle gives tens of residuals per parameter."""
    five = ("mu1", "mu2", "G0", "r0", "B")
    events_only = stz.record_of(table)
    assert stz.check_residual_count(stz.n_residuals(stz.without_thickness(events_only)), len(five))
    wave = stz.without_thickness(stz.record_of(table, waveform=True))
    assert stz.n_residuals(wave) >= 10 * len(five) and stz.check_residual_count(stz.n_residuals(wave), 5) == ""


@pytest.mark.slow
def test_a_doubtful_count_gives_no_standard_errors_in_the_result(table):
    """An events fit of 2 parameters to 5 statistics: fewer than 3 per parameter, so the result
    carries no standard error, says why, and lists it among the doubts."""
    start = load_params("glass-beads-8mpa")
    fit = stz.fit_stz(table, start, ["mu2", "r0"], objective="events", max_nfev=4, jobs=1)
    assert all(v is None for v in fit.stderr.values())
    assert "fewer than 3 per parameter" in fit.why_no_uncertainties
    assert "+/-" not in fit.report()  # lmfit's own table prints no σ either
    doc = fit.to_json()
    assert (doc["n_residuals"], doc["n_varied"], doc["dof"]) == (5, 2, 3)


def test_mu1_and_mu2_are_varied_as_their_difference_and_mu2():
    pars = stz_objective.make_parameters(load_params("glass-beads-8mpa"), ["mu1", "mu2", "G0"])
    base = load_params("glass-beads-8mpa")
    assert pars["mu_low"].vary and not pars["mu1"].vary and pars["mu1"].expr == "mu_low + mu2"
    assert pars["mu1"].value == pytest.approx(base.mu1) and pars["mu_low"].value == pytest.approx(base.mu1 - base.mu2)
    pars["mu_low"].value = 0.9  # mu1 = 1.17: outside its range, a failed trial
    pars.update_constraints()
    assert stz_objective.trial(base, pars, ["mu1", "mu2", "G0"]) is None


def test_axes_correlated_beyond_0_95_are_flagged_with_the_parameters_they_move():
    from types import SimpleNamespace

    result = SimpleNamespace(
        stderr={"mu1": 0.01, "mu2": 0.01, "r0": 1e-5}, values={"mu1": 0.5, "mu2": 0.2, "r0": 2e-3}, correl={}
    )
    flags = stz_search.unconstrained(result, ["mu1", "mu2", "r0"], pairs=[("log_r0", "mu_low", 0.951)])
    assert set(flags) == {"mu1", "r0"} and "mu1 - mu2" in flags["mu1"]
    pars = lmfit.Parameters()
    pars.add("a", 1.0)
    pars.add("b", 1.0)

    class Out:
        params = pars

    pars["a"].correl, pars["b"].correl = {"b": 0.949}, {"a": 0.949}
    assert stz_objective.axis_correlations(Out, stz_search.CORREL_LIMIT) == []
    pars["a"].correl, pars["b"].correl = {"b": -0.951}, {"a": -0.951}
    assert len(stz_objective.axis_correlations(Out, stz_search.CORREL_LIMIT)) == 1
    assert stz_search.CORREL_LIMIT == 0.95


def test_the_record_is_the_catalogue_of_the_users_detector_settings(table):
    settings = events.DetectorSettings(min_drop=0.3)
    rec = stz.record_of(table, settings=settings)
    cat = events.detect(table, settings)
    assert len(rec.catalogue) == len(cat)
    late = events.late(cat)
    assert rec.stats["recurrence"] == pytest.approx(float(late.recurrence.dropna().mean()))
    assert rec.stats["mu_drop"] == pytest.approx(float(late.mu_drop.mean()))
    assert rec.settings == settings


def test_progress_lines_come_at_least_every_10_s_whatever_the_fit_is_doing():
    import time

    lines = []
    with stz_search.FitProgress(lines.append, every=0.05) as p:
        p.stage = "global stage"
        p.count(5.0)
        time.sleep(0.5)  # no evaluation ends meanwhile: the lines still come
    n = len(lines)
    time.sleep(0.2)
    assert len(lines) == n >= 4  # and stop with the fit
    assert lines[0] == "[fit stz] global stage: 1 evaluations, best chi-square 5" and math.isfinite(p.best)
    assert stz_search.PROGRESS_EVERY <= 10


def test_a_record_with_several_loadings_is_refused_not_fitted_at_one(table):
    """One STZ set fitted at a mean velocity or normal stress of several would be silently
    wrong at each: the record must be cut to one loading."""
    stepped = table.copy()
    t = stepped.time.to_numpy()
    stepped["lp_disp"] = np.where(t < 60, 5.81 * t, 5.81 * 60 + 8.0 * (t - 60))
    with pytest.raises(FitError, match="load-point velocity changes"):
        stz.record_of(stepped)
    two = table.assign(normal_stress=np.where(table.time < 60, 8.0, 8.9))
    with pytest.raises(FitError, match="normal stress changes"):
        stz.record_of(two)
    assert stz.record_of(two, normal_stress=8.0).p == 8.0  # the applied stress given: the column is not read


@pytest.mark.parametrize("quiet_recurrences, kept", [(2.0, True), (3.0, False)])
def test_a_trial_counts_only_when_its_stick_slip_goes_on_to_the_end(quiet_recurrences, kept):
    """docs/rsf.md §6: a trial's stick-slip is sustained when its last event starts within
    2.5 recurrences (SUSTAINED_WITHIN) of the run's end. Ten events every 7 s, then 2
    recurrences of quiet: sustained; 3 (a set that rang down and slides steadily): not. The
    rule moved tenfold (25 or 0.25 recurrences) turns one of the two around."""
    import pandas as pd

    onsets = 5.0 + 7.0 * np.arange(10)
    cat = pd.DataFrame({"t_onset": onsets, "recurrence": np.concatenate([[np.nan], np.diff(onsets)])})
    assert bool(stz_objective.sustained(cat, onsets[-1] + quiet_recurrences * 7.0)) is kept
