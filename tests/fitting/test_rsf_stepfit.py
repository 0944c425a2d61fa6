"""A fitted step as a record (stzlab.fitting.rsf_stepfit): the words for an undetermined sign
name the interval that holds 0 (not only the routes' values, which may all share a sign), or
the misfit when the interval excludes 0; the figure draws 'detrended data' only when a trend
was removed."""

import dataclasses

import pytest

from stzlab import plot
from stzlab.cli._plots import step_panels
from stzlab.fitting import rsf_misfit, rsf_steps
from stzlab.fitting.steps import find_steps
from tests.fitting.test_rsf_steps import synthetic_step


@pytest.fixture(scope="module")
def clean():
    table = synthetic_step(trend=0.0, noise=1e-4, seed=3)
    return rsf_steps.fit_step(table, find_steps(table)[0], detrend="none")


def test_an_interval_holding_zero_is_said_with_its_ends(clean):
    # BRAVA's velstep7: every route negative, the interval -0.0024 to +0.00018 holds 0
    fit = dataclasses.replace(clean, interval=(-0.0024, 0.00018), sign_determined=False)
    words = fit.sign_words()
    assert "its interval -0.0024 to +0.00018" in words and "holds 0" in words


def test_a_misfit_voids_an_interval_that_excludes_zero(clean):
    bad = rsf_misfit.Misfit(rms=4e-3, noise=3e-4, lag1=0.0, events=0)
    fit = dataclasses.replace(clean, misfit=bad, sign_determined=False)
    assert "excludes 0, but the rate-and-state model does not describe the step" in fit.sign_words()
    assert fit.doubts()[0].startswith("the rate-and-state model does not describe this step")


def test_no_detrended_data_in_the_legend_without_a_trend(clean):
    plot.use_agg()
    fig = plot.rsf_steps_figure(step_panels([clean]))
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "data" in labels and "detrended data" not in labels
    trended = dataclasses.replace(clean, routes=(dataclasses.replace(clean.routes[0], trend=-4e-6), *clean.routes[1:]))
    fig = plot.rsf_steps_figure(step_panels([trended]))
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "detrended data" in labels


@pytest.mark.parametrize("relative, noted", [(0.5, False), (2.0, True), (None, True)])
def test_a_fitted_stiffness_with_an_error_above_its_value_is_not_determined(relative, noted):
    """docs/rsf.md §5: a step whose fit leaves k's standard error above k (K_UNDETERMINED = 1),
    or gives none, gets the note suggesting --stiffness; half of k is determined. The rule
    moved tenfold (0.1 or 10) turns the 0.5 or the 2.0 case around."""
    from types import SimpleNamespace

    from stzlab.fitting.rsf_stepfit import _k_note

    k = 2e-3
    result = SimpleNamespace(values={"k": k}, stderr={"k": None if relative is None else relative * k})
    note = _k_note(result)
    assert bool(note) is noted
    if noted:
        assert "does not determine the machine stiffness" in note and "--stiffness K" in note
