"""Does the rate-and-state model describe a step (stzlab.fitting.rsf_misfit)? The record's noise
and the residual's correlation against synthetic truth (white noise of known σ, a random walk),
the rules at their documented constants (each moved tenfold turns a test red), a synthetic RSF
step that gets no doubt, one whose data the model cannot follow, and a stick-slip record."""

import math

import numpy as np
import pandas as pd
import pytest

from stzlab.fitting import rsf_misfit, rsf_steps
from stzlab.fitting.rsf_misfit import K_CORRELATED, K_MISFIT, MAX_LAG1, Misfit
from stzlab.fitting.steps import find_steps
from tests.fitting.test_rsf_steps import synthetic_step

SIGMA = 1e-4


def test_the_noise_of_white_noise_is_its_sigma():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 100.0, 0.01)
    mu = 0.6 + 2e-5 * t + rng.normal(0.0, SIGMA, len(t))  # a slow trend is not noise
    assert rsf_misfit.noise(t, mu) == pytest.approx(SIGMA, rel=0.05)


def test_the_noise_is_at_least_the_white_noise_when_bins_are_sparse():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 200.0, 0.5)  # 2 samples per 1 s bin: no bin for the scatter
    assert rsf_misfit.noise(t, rng.normal(0.0, SIGMA, len(t))) == pytest.approx(SIGMA, rel=0.15)


def test_lag1_of_white_noise_is_near_zero_and_of_a_random_walk_near_one():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 200.0, 0.1)
    white = rsf_misfit.bin_lag1(t, rng.normal(0.0, 1.0, len(t)))
    walk = rsf_misfit.bin_lag1(t, np.cumsum(rng.normal(0.0, 1.0, len(t))))
    assert abs(white) < 3 / math.sqrt(200) and walk > 0.95
    assert math.isnan(rsf_misfit.bin_lag1(t[:50], t[:50]))  # 5 bins: no autocorrelation


def test_an_autocorrelation_needs_eight_bin_means():
    """MIN_BINS (8): a residual drifting over 8 one-second bins has a lag-1 autocorrelation, over
    7 it has none (NaN), so its run of one sign cannot be a doubt; the rule moved tenfold
    either way (80 or 0 bins) turns one of the two around."""
    t = np.arange(0.0, 8.0, 0.1)
    drift = np.cumsum(np.random.default_rng(4).normal(0.0, 1.0, len(t)))
    assert math.isfinite(rsf_misfit.bin_lag1(t, drift))  # 8 bins
    assert math.isnan(rsf_misfit.bin_lag1(t[t < 7.0], drift[t < 7.0]))  # 7 bins
    assert Misfit(0.5 * (K_MISFIT + K_CORRELATED) * SIGMA, SIGMA, math.nan).doubts() == []


@pytest.mark.parametrize(
    "rms, lag1, flagged",
    [
        (0.5 * (K_MISFIT + K_CORRELATED) * SIGMA, 0.0, False),  # above K_CORRELATED, white: scatter
        (1.5 * K_MISFIT * SIGMA, 0.0, True),  # above K_MISFIT × noise: misfit, whatever the correlation
        (0.5 * (K_MISFIT + K_CORRELATED) * SIGMA, 0.5 * (1 + MAX_LAG1), True),  # a run of misfit
        (0.5 * (K_MISFIT + K_CORRELATED) * SIGMA, 0.5 * MAX_LAG1, False),  # correlated but not a run
        (0.7 * K_CORRELATED * SIGMA, 0.99, False),  # a run within the noise: a lab record's wander
    ],
)
def test_the_misfit_rule_at_its_constants(rms, lag1, flagged):
    doubts = Misfit(rms, SIGMA, lag1).doubts()
    assert bool(doubts) is flagged
    if flagged:
        assert doubts[0].startswith("the rate-and-state model does not")


@pytest.mark.parametrize("rms, lag1", [(2e-3, 0.0), (2.5e-4, 0.99), (2.5e-4, 0.5), (1.4e-4, 0.99)])
def test_each_constant_moved_tenfold_changes_a_verdict(monkeypatch, rms, lag1):
    """The documented constants (K_MISFIT 3, K_CORRELATED 2, MAX_LAG1 0.9): for each case one of
    the constants moved tenfold flips the verdict, so the rule's numbers are pinned."""
    before = bool(Misfit(rms, SIGMA, lag1).doubts())
    flips = []
    for name, factor in (("K_MISFIT", 10), ("K_MISFIT", 0.1), ("K_CORRELATED", 10), ("K_CORRELATED", 0.1)):
        with monkeypatch.context() as m:
            m.setattr(rsf_misfit, name, getattr(rsf_misfit, name) * factor)
            flips.append(bool(Misfit(rms, SIGMA, lag1).doubts()) != before)
    with monkeypatch.context() as m:
        m.setattr(rsf_misfit, "MAX_LAG1", MAX_LAG1 / 10)
        flips.append(bool(Misfit(rms, SIGMA, lag1).doubts()) != before)
    assert any(flips)


@pytest.mark.parametrize("lag1, flagged", [(0.95, True), (0.5, False)])
def test_a_run_of_misfit_needs_a_lag1_above_0_9(lag1, flagged):
    """docs/rsf.md §5: residuals 2.5 × the noise (between K_CORRELATED and K_MISFIT) are a run
    of misfit when their 1 s means have a lag-1 autocorrelation above 0.9 (MAX_LAG1): 0.95 is,
    0.5 (a correlated but wandering residual) is not. Fixed numbers, not ones derived from the
    constant, so a bound of 9 or 0.09 turns one around."""
    doubts = Misfit(2.5 * SIGMA, SIGMA, lag1).doubts()
    assert bool(doubts) is flagged
    if flagged:
        assert "long stretches of one sign" in doubts[0]


def test_the_words_name_the_residual_and_the_noise():
    (line,) = Misfit(4.1e-3, 3e-4, 0.2).doubts()
    assert "residual rms 0.0041 against noise 0.0003" in line
    assert Misfit(1e-4, 1e-4, 0.0, events=3).doubts() == [
        "the window holds 3 slip events: rate-and-state step fits assume steady sliding"
    ]


def test_a_synthetic_rsf_step_has_no_misfit_doubt():
    table = synthetic_step(trend=0.0, noise=SIGMA, seed=3)
    fit = rsf_steps.fit_step(table, find_steps(table)[0])
    assert fit.misfit.ratio == pytest.approx(1.0, abs=0.3)  # the model is the truth: rms ≈ noise
    assert fit.misfit.events == 0 and fit.misfit.doubts() == []
    assert fit.sign_determined and fit.to_json()["misfit"]["noise"] == pytest.approx(SIGMA, rel=0.2)


def test_a_step_the_model_cannot_follow_is_a_doubt_and_its_sign_undetermined():
    """The synthetic step with an oscillation no spring-slider makes (period 20 s, 20 noise
    sigmas) after it: the fit cannot follow it, whatever its interval says."""
    table = synthetic_step(trend=0.0, noise=SIGMA, seed=3)
    t = table["time"].to_numpy()
    table["mu"] += np.where(t > 100.0, 20 * SIGMA * np.sin(2 * np.pi * (t - 100.0) / 20.0), 0.0)
    fit = rsf_steps.fit_step(table, find_steps(table)[0])
    assert fit.misfit.ratio > K_MISFIT
    assert not fit.sign_determined and "does not describe" in " ".join(fit.doubts())
    assert "the sign of a − b is not determined" in fit.sign_words()
    doc = fit.to_json()
    assert doc["sign_determined"] is False and doc["doubts"] == fit.doubts() and doc["sign_note"] == fit.sign_words()


def _stick_slip(seed=4):
    """(table, number of drops): friction loading at 2e-4 /µm and dropping by 0.03 at once on
    reaching 0.53, 100 Hz, with a load-point velocity step 5 → 10 µm/s at 100 s (lab units)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 200.0, 0.01)
    v = np.where(t < 100.0, 5.0, 10.0)
    lp = np.cumsum(v) * 0.01
    mu, m, drops = np.empty_like(t), 0.5, 0
    for i in range(len(t)):
        drops += m >= 0.53
        m += 2e-4 * v[i] * 0.01 if m < 0.53 else -0.03
        mu[i] = m
    mu += rng.normal(0.0, 2e-4, len(t))
    table = pd.DataFrame({"time": t, "lp_disp": lp, "mu": mu, "shear_stress": 10 * mu, "normal_stress": 10.0})
    return table, drops


def test_slip_events_in_a_window_are_counted():
    table, drops = _stick_slip()
    onsets = rsf_misfit.slip_onsets(table)
    assert len(onsets) == drops and rsf_misfit.slip_events(onsets, (100.0, 200.0)) == np.sum(onsets >= 100)
    assert rsf_misfit.slip_events(onsets, (100.0, 200.0)) < drops and rsf_misfit.slip_events(None, (0, 1)) is None
    quiet = synthetic_step(trend=0.0, noise=SIGMA, seed=3)
    assert len(rsf_misfit.slip_onsets(quiet)) == 0


@pytest.mark.slow
def test_a_stick_slip_record_gets_the_slip_event_doubt():
    table, _ = _stick_slip()
    onsets = rsf_misfit.slip_onsets(table)
    (fit,) = rsf_steps.fit_steps(table)
    inside = int(np.count_nonzero((onsets >= fit.routes[0].window[0]) & (onsets <= fit.routes[0].window[1])))
    assert inside > 0 and fit.misfit.events == inside and not fit.sign_determined
    assert f"the window holds {inside} slip events: rate-and-state step fits assume steady sliding" in fit.doubts()
