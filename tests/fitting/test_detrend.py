"""The pre-step window rule and the steady-state estimate (stzlab.fitting.detrend), against
synthetic friction whose trend and transient are known."""

import math

import numpy as np
import pytest

from stzlab.fitting import detrend


def _pre_step(transient, seed, n=2000, noise=1e-4, trend=1e-6, efold=200.0):
    """Friction before a step at x = 1000 µm: a line of slope ``trend`` [1/µm], plus a decaying
    transient of size ``transient`` from the previous change at x = 0 (e-folding ``efold`` µm), noise."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1000.0, n)
    mu = 0.6 + trend * x + transient * np.exp(-x / efold) + rng.normal(0, noise, n)
    return x / 10.0, x, mu  # time [s] at 10 µm/s


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_straight_pre_step_record_is_used_whole_and_its_trend_found(seed):
    t, x, mu = _pre_step(0.0, seed)
    pre = detrend.pre_step_window(t, x, mu, len(x) - 1)
    assert pre.no_trend and pre.start == 0  # the longest stretch: all of it
    assert pre.trend == pytest.approx(1e-6, abs=4 * pre.trend_stderr)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_window_starts_after_the_previous_steps_transient(seed):
    # a 5e-4 transient decaying over 200 µm: the whole stretch's line leaves a residual slope
    # of 10-16 standard errors near the step (seen at 2 sigma, not at 20), the half nearest
    # the step (x > 500 µm) leaves 0.3-2.5
    t, x, mu = _pre_step(5e-4, seed)
    pre = detrend.pre_step_window(t, x, mu, len(x) - 1)
    assert pre.no_trend and pre.decided and pre.lp_span[0] >= 400.0
    # what is left of the transient beyond 400 µm (5e-4 e^-2 = 7e-5) tilts the line by < 1.5e-7 /µm
    assert pre.trend == pytest.approx(1e-6, abs=1.5e-7)
    whole = detrend.pre_step_window(t, x, mu, len(x) - 1, whole=True)
    assert whole.start == 0 and abs(whole.trend - 1e-6) > 10 * whole.trend_stderr  # what the rule avoids


def test_the_no_trend_test_on_noise_and_on_a_slope():
    # bin means of a residual with a known slope: just inside 2 sigma passes, just outside fails
    rng = np.random.default_rng(0)
    x = np.linspace(0, 100, 1200)
    noise = rng.normal(0, 1e-4, len(x))
    base = detrend.residual_has_trend(x, noise)
    assert not base
    strong = detrend.residual_has_trend(x, noise + 2e-6 * x)  # 2e-4 across the tested half: many sigmas
    assert strong


def test_steady_state_of_a_known_step():
    # friction 0.6 before, 0.6 + (a-b) ln 10 after, on a slope removed by the pre-step line
    x = np.linspace(0, 2000, 4000)
    amb, trend = 0.002, -3e-6
    mu = 0.6 + trend * (x - 1000) + np.where(x >= 1000, amb * math.log(10), 0.0)
    pre = detrend.pre_step_window(x, x, mu, 2000)
    st = detrend.steady_state(x, mu, pre, 2000, 1.0, 10.0)
    assert st.a_minus_b_detrended == pytest.approx(amb, rel=1e-6)
    # the raw medians carry the trend: 0.75 * 1000 µm * 3e-6 over the medians' distance
    assert st.a_minus_b_raw < amb - 1e-3


def _through_step(pre_slope, post_slope, seed, noise=1e-4):
    """Friction over 1000 µm before and 1000 µm after a step at row 2000 (x = 1000 µm): slope
    ``pre_slope`` [1/µm] before, ``post_slope`` after (the step's own transient left out), noise."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 2000.0, 4001)[:-1]
    mu = 0.6 + np.where(x < 1000.0, pre_slope * (x - 1000.0), post_slope * (x - 1000.0)) + rng.normal(0, noise, len(x))
    return x / 10.0, x, mu, 2000


@pytest.mark.parametrize("seed", [1, 2])
def test_a_background_trend_persists_through_the_step(seed):
    t, x, mu, i = _through_step(4e-6, 4e-6, seed)
    pre = detrend.pre_step_window(t, x, mu, i)
    q = detrend.trend_persistence(x, mu, pre, i)
    assert q.persists and q.post_trend == pytest.approx(4e-6, abs=4 * q.post_stderr)


@pytest.mark.parametrize("seed", [1, 2])
def test_a_trend_that_stops_at_the_step_is_a_transient(seed):
    # p655's 2.29 → 22.9 µm/s steps: 4.5e-6 /µm before, 0.9e-6 after (docs/rsf.md §5)
    t, x, mu, i = _through_step(4.5e-6, 0.9e-6, seed, noise=3e-4)
    pre = detrend.pre_step_window(t, x, mu, i)
    q = detrend.trend_persistence(x, mu, pre, i)
    assert not q.persists and q.post_trend == pytest.approx(0.9e-6, abs=4 * q.post_stderr)


@pytest.mark.parametrize("seed", [1, 2])
def test_the_post_step_slope_is_read_as_the_nearer_hypothesis(seed):
    # kept background (slope = the pre-step one) or ended transient (slope 0): 0.6 of the
    # pre-step slope is nearer the first, 0.4 nearer the second (the rule's midpoint)
    for share, kept in ((0.6, True), (0.4, False)):
        t, x, mu, i = _through_step(4.5e-6, share * 4.5e-6, seed, noise=3e-4)
        pre = detrend.pre_step_window(t, x, mu, i)
        assert detrend.trend_persistence(x, mu, pre, i).persists is kept


def test_a_trend_within_the_noise_cannot_be_tested_for_persistence():
    # 2e-8 /µm over 1000 µm moves friction by 2e-5, under the 24 bin means' scatter (3e-4 /
    # sqrt(83 rows) = 3.3e-5): a kept and a stopped trend are less than the critical value of
    # their combined standard errors (2.4e-8 and 5.5e-8 /µm) apart
    t, x, mu, i = _through_step(2e-8, 2e-8, 5, noise=3e-4)
    pre = detrend.pre_step_window(t, x, mu, i)
    q = detrend.trend_persistence(x, mu, pre, i)
    crit = detrend.t_critical(min(q.pre.bins, q.post.bins) - 2)
    assert q.persists is None and abs(q.pre_trend) <= crit * math.hypot(q.pre_stderr, q.post_stderr)


def test_correlated_noise_leaves_too_few_independent_bins_to_decide():
    # noise correlated over 100 rows (a running mean of white noise): 1000 rows before the step
    # hold 10 correlation lengths, its half nearest the step 5 < MIN_TREND_BINS: no claim
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 1000.0, 1000)
    mu = 0.6 + np.convolve(rng.normal(0, 1e-3, 1099), np.ones(100) / 100, mode="valid")
    rows = detrend.correlation_rows(mu - mu.mean())
    assert 30 <= rows <= 150  # the correlation length is measured, not assumed
    pre = detrend.pre_step_window(x / 10, x, mu, len(x) - 1)
    assert not pre.decided and not pre.no_trend and pre.start == 0
    # the same noise, uncorrelated (shuffled): 24 bins, decided
    shuffled = rng.permutation(mu)
    assert detrend.pre_step_window(x / 10, x, shuffled, len(x) - 1).decided


def test_the_no_trend_stretch_next_to_the_step_keeps_the_transient_below_the_scatter():
    t, x, mu, i = _through_step(4.5e-6, 0.0, 3, noise=2e-4)
    pre = detrend.pre_step_window(t, x, mu, i)
    first = detrend.near_start(t, x, mu, pre, i)
    rise = abs(pre.trend) * (x[i] - x[first])  # what the line moves friction by over the stretch
    from stzlab.events.signal import binned_scatter

    scatter = binned_scatter(t[pre.start : i], mu[pre.start : i], detrend.SCATTER_WIDTH)
    assert rise == pytest.approx(scatter, rel=0.05) and pre.start < first < i - detrend.MIN_PRE_POINTS


def test_a_steep_trend_leaves_the_fewest_rows_next_to_the_step():
    t, x, mu, i = _through_step(1e-3, 0.0, 4, noise=1e-4)  # the scatter is crossed within one row
    pre = detrend.pre_step_window(t, x, mu, i)
    assert detrend.near_start(t, x, mu, pre, i) == i - detrend.MIN_PRE_POINTS


def test_a_trend_test_is_made_on_at_most_24_bin_means():
    """docs/rsf.md §5: the bins are at least the noise's correlation length wide and at most
    MAX_TREND_BINS (24) of them (more only thin the noise per bin). White noise over 2400 rows
    (correlated over 1 row) is cut into 24; noise correlated over 400 rows (a 400-row moving
    mean) into about 4800 / 400 = 12, below the cap. A cap of 240 or 2.4 would change the 24."""
    rng = np.random.default_rng(5)
    x = np.linspace(0.0, 1000.0, 2400)
    white = detrend.binned_slope(x, 0.6 + 1e-6 * x + rng.normal(0, 1e-4, len(x)))
    assert white.bins == 24 and white.decided
    assert white.slope == pytest.approx(1e-6, abs=4 * white.stderr)
    x = np.linspace(0.0, 1000.0, 4800)
    smooth = np.convolve(rng.normal(0, 1e-4, len(x) + 399), np.ones(400) / 400, mode="valid")
    assert 9 <= detrend.binned_slope(x, 0.6 + smooth).bins <= 16


def test_the_steady_frictions_are_the_medians_of_the_windows_last_quarters():
    """PRE_STEADY_SHARE and POST_STEADY_SHARE (0.25, docs/rsf.md §5): before the step,
    friction at 0.60 over the first 60 % of the window, settled at 0.61 over the next 32 %,
    with an excursion to 0.62 over the 8 % next to the step (less than half the last
    quarter): the median of the last quarter is 0.61. After it, a transient at 0.60 over
    60 % of the window, the new steady 0.63 over 32 %, 0.64 over the last 8 %: 0.63. The last
    2.5 % would read the excursions (0.62, 0.64), more than the whole window earlier levels."""
    x = np.arange(2500.0)  # µm; the step at row 2000, 500 rows after it
    mu = np.select([x < 1200, x < 1840, x < 2000, x < 2300, x < 2460], [0.60, 0.61, 0.62, 0.60, 0.63], 0.64)
    pre = detrend.PreWindow(0, 2000, (0.0, 1999.0), (0.0, 199.9), 0.61, 0.0, 0.0, True)
    st = detrend.steady_state(x, mu, pre, 2000, 1.0, 10.0)
    assert st.mu_before == pytest.approx(0.61) and st.mu_after == pytest.approx(0.63)
    assert st.a_minus_b_raw == pytest.approx(0.02 / math.log(10.0))


def test_the_trend_test_flags_white_noise_at_its_five_percent_level():
    """TREND_LEVEL (0.05, two-sided): on residuals that are white noise (no trend, bin means
    independent) the test sees a trend in 5 % of records. Of 400 records of 1200 rows, 8-34
    (3 binomial sigmas about 20); a level of 0.5 would flag ~200, one of 0.005 ~2."""
    x = np.linspace(0.0, 100.0, 1200)
    flagged = sum(
        bool(detrend.residual_has_trend(x, np.random.default_rng(seed).normal(0, 1e-4, x.size))) for seed in range(400)
    )
    assert 8 <= flagged <= 34, flagged
