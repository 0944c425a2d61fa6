"""Detrending a velocity step: the pre-step window, the linear slip trend fitted on it, and
the model-free steady-state estimate of a − b (docs/rsf.md §5, "Detrending").

Slow-evolving gouges keep hardening or weakening with slip, so the friction before a step
is not steady and the friction after it is read against a moving baseline. The common
practice (xlook's ``r_trend``, Giacomel et al. 2024's ``steadystate``) fits a line in slip
to the friction before the step and extrapolates it through the step. Which stretch the
line is fitted on decides the answer; :func:`pre_step_window` picks it by a stated rule:

    the longest stretch before the step, among lengths 1/16, 1/8 ... 1 of the steady part
    available (halving steps, at least MIN_PRE_POINTS rows), whose line leaves no trend
    near the step: the residual of the line over the half of the stretch nearest the
    step, averaged in NO_TREND_BINS equal-slip bins (the bins average out the correlated
    noise of a lab record), has a slope within NO_TREND_SIGMAS standard errors of zero.

The line is a *background* only if the friction keeps it through the step: a background
of slip (hardening, weakening) is there on both sides, whereas the tail of a transient of an
earlier perturbation (a hold, a normal-stress change, a previous step) decays and is not
continued by the friction after the step. :func:`trend_persistence` tests it where the
step's own transient is over, on the last TREND_POST_SHARE of the post-step window: the
slope there (through NO_TREND_BINS bin means, as above) must lie within NO_TREND_SIGMAS
combined standard errors of the pre-step line's. When it does not, the line extrapolated
through the step would misread the transient as a background, so the reported fit holds no
trend and starts :func:`near_start` rows before the step: on the stretch next to the step
over which the pre-step line moves friction by less than the record's scatter (rms about
its 1 s means), so the transient left in it is below the noise (docs/rsf.md §5).

Friction and slip here are lab units: mu [-], lp_disp [µm], trend [1/µm].
"""

import math
from dataclasses import dataclass

import numpy as np

#: fewest rows of a pre-step window
MIN_PRE_POINTS = 40
#: bins of the stretch tested for a trend (half of them, those nearest the step, are tested)
NO_TREND_BINS = 12
#: a residual slope within this many standard errors of zero is "no trend"
NO_TREND_SIGMAS = 2.0
#: lengths tried, as fractions of the available pre-step record (halving from the whole)
PRE_FRACTIONS = tuple(2.0**-k for k in range(5))
#: share of the post-step window (its end) whose median is the new steady friction
POST_STEADY_SHARE = 0.25
#: share of the pre-step window (its end, next to the step) whose median is the old steady friction
PRE_STEADY_SHARE = 0.25
#: share of the post-step window (its end, past the step's transient) whose slope tests whether
#: the pre-step trend persists through the step
TREND_POST_SHARE = 0.5
#: time bins [s] of the scatter that bounds the transient left in the no-trend stretch
SCATTER_WIDTH = 1.0


@dataclass(frozen=True)
class PreWindow:
    """The pre-step stretch of a step and its line: rows [start, end) of the arrays handed in,
    slip span lp_disp [µm] and time span [s], the line mu = level + trend (lp_disp − x_step)
    (level: friction at the step [-], trend [1/µm] with its standard error), ``no_trend``
    whether the rule's test passed (False: no stretch passed, the shortest is used) and
    ``by_rule`` whether the rule chose the stretch (False: all of it was taken as given)."""

    start: int
    end: int
    lp_span: tuple
    time_span: tuple
    level: float
    trend: float
    trend_stderr: float
    no_trend: bool
    by_rule: bool = True


def line_fit(x, y):
    """Least-squares y = c + s x: (s, c, standard error of s)."""
    xc = x - x.mean()
    sxx = float(xc @ xc)
    if len(x) < 3 or sxx <= 0:
        return 0.0, float(np.mean(y)), math.inf
    s = float(xc @ (y - y.mean())) / sxx
    c = float(y.mean() - s * x.mean())
    r = y - c - s * x
    return s, c, math.sqrt(float(r @ r) / (len(x) - 2) / sxx)


def residual_has_trend(x, r, bins=NO_TREND_BINS, sigmas=NO_TREND_SIGMAS):
    """Whether the residual ``r`` of a line over slip ``x`` [µm] still trends near the step:
    the bin means of r over the half of the stretch nearest its end (``bins`` equal-slip bins
    over the whole) have a slope beyond ``sigmas`` standard errors of zero."""
    edges = np.linspace(x[0], x[-1], bins + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
    keep = [j for j in range(bins // 2, bins) if np.count_nonzero(idx == j) >= 2]
    if len(keep) < 3:
        return True
    xm = np.array([x[idx == j].mean() for j in keep])
    rm = np.array([r[idx == j].mean() for j in keep])
    s, _, se = line_fit(xm, rm)
    return not abs(s) <= sigmas * se


def pre_step_window(t, lp_disp, mu, step_index, first=0, whole=False):
    """The pre-step window of the step at row ``step_index`` (module rule): the longest of the
    stretches [step_index − L, step_index), L a halving fraction of the rows since ``first``
    (the previous velocity change or the record start), whose line in slip leaves no trend.
    ``whole``: take all rows from ``first`` (a window the user chose; ``no_trend`` still
    reports the test). Returns a :class:`PreWindow` (rows index the arrays given)."""
    t, x, mu = (np.asarray(v, dtype=float) for v in (t, lp_disp, mu))
    available = step_index - first
    x_step = x[step_index] if step_index < len(x) else x[-1]
    lengths = sorted({max(MIN_PRE_POINTS, int(available * f)) for f in PRE_FRACTIONS}, reverse=True)
    lengths = [n for n in lengths if n <= available] or [available]
    if whole:
        lengths = [available]
    chosen, passed = lengths[-1], False
    for n in lengths:
        s0 = step_index - n
        xs, ms = x[s0:step_index], mu[s0:step_index]
        slope, c, _ = line_fit(xs, ms)
        if not residual_has_trend(xs, ms - c - slope * xs):
            chosen, passed = n, True
            break
    s0 = step_index - chosen
    xs, ms = x[s0:step_index], mu[s0:step_index]
    slope, c, se = line_fit(xs - x_step, ms)
    return PreWindow(
        start=int(s0),
        end=int(step_index),
        lp_span=(float(xs[0]), float(xs[-1])),
        time_span=(float(t[s0]), float(t[step_index - 1])),
        level=c,
        trend=slope,
        trend_stderr=se,
        no_trend=passed,
        by_rule=not whole,
    )


def binned_slope(x, y, bins=NO_TREND_BINS):
    """(slope, its standard error) of the line through the means of ``y`` in ``bins`` equal
    bins of ``x`` (bins of fewer than 2 rows skipped; the bin means average out correlated
    noise); standard error inf when fewer than 3 bins qualify."""
    edges = np.linspace(x[0], x[-1], bins + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
    keep = [j for j in range(bins) if np.count_nonzero(idx == j) >= 2]
    if len(keep) < 3:
        return 0.0, math.inf
    s, _, se = line_fit(np.array([x[idx == j].mean() for j in keep]), np.array([y[idx == j].mean() for j in keep]))
    return s, se


@dataclass(frozen=True)
class TrendPersistence:
    """Whether the pre-step trend is a background the friction keeps through the step: the
    slopes [1/µm] before the step (the pre-step window) and after it (the last
    TREND_POST_SHARE of the post-step window), each through bin means with its standard
    error, and ``persists``: their difference within NO_TREND_SIGMAS combined errors."""

    pre_trend: float
    pre_stderr: float
    post_trend: float
    post_stderr: float
    persists: bool

    def to_json(self):
        return {
            "pre_step_trend": self.pre_trend,
            "pre_step_trend_stderr": self.pre_stderr,
            "post_step_trend": self.post_trend,
            "post_step_trend_stderr": self.post_stderr,
            "persists": self.persists,
        }


def trend_persistence(lp_disp, mu, pre, step_index):
    """:class:`TrendPersistence` of the step at row ``step_index`` (rows after it: the
    post-step window) with its :class:`PreWindow` ``pre`` (module docstring)."""
    x, mu = np.asarray(lp_disp, dtype=float), np.asarray(mu, dtype=float)
    s_pre, e_pre = binned_slope(x[pre.start : pre.end], mu[pre.start : pre.end])
    first = step_index + int((len(x) - step_index) * (1 - TREND_POST_SHARE))
    s_post, e_post = binned_slope(x[first:], mu[first:])
    persists = abs(s_post - s_pre) <= NO_TREND_SIGMAS * math.hypot(e_pre, e_post)
    return TrendPersistence(float(s_pre), float(e_pre), float(s_post), float(e_post), bool(persists))


def near_start(t, lp_disp, mu, pre, step_index):
    """First row of the no-trend stretch next to the step: the rows before ``step_index``
    within scatter / |trend| of slip [µm] from the step (scatter: rms of the pre-step friction
    about its SCATTER_WIDTH means, ``events.signal.binned_scatter``), at least MIN_PRE_POINTS
    rows and at most the pre-step window ``pre``."""
    from ..events.signal import binned_scatter

    x = np.asarray(lp_disp, dtype=float)
    scatter = binned_scatter(np.asarray(t)[pre.start : pre.end], np.asarray(mu)[pre.start : pre.end], SCATTER_WIDTH)
    if not pre.trend or not math.isfinite(scatter):
        return pre.start
    x_step = x[step_index] if step_index < len(x) else x[-1]
    inside = np.flatnonzero(x[pre.start : step_index] >= x_step - scatter / abs(pre.trend))
    first = pre.start + int(inside[0]) if len(inside) else step_index
    return int(min(max(first, pre.start), step_index - min(MIN_PRE_POINTS, step_index - pre.start)))


@dataclass(frozen=True)
class SteadyState:
    """Model-free steady-state estimate of a step from v_before to v_after [µm/s]: medians of
    friction next to the step (the last PRE_STEADY_SHARE of the pre-step window) and at the end
    of the post-step window (its last POST_STEADY_SHARE), raw and with the pre-step trend
    removed, and a − b = Δμss / ln(v_after / v_before) of each."""

    mu_before: float
    mu_after: float
    a_minus_b_raw: float
    mu_before_detrended: float
    mu_after_detrended: float
    a_minus_b_detrended: float

    def to_json(self):
        return {
            "mu_before": self.mu_before,
            "mu_after": self.mu_after,
            "a_minus_b_raw": self.a_minus_b_raw,
            "mu_before_detrended": self.mu_before_detrended,
            "mu_after_detrended": self.mu_after_detrended,
            "a_minus_b_detrended": self.a_minus_b_detrended,
        }


def steady_state(lp_disp, mu, pre, step_index, v_before, v_after):
    """:class:`SteadyState` of one step: ``pre`` its :class:`PreWindow`, rows from
    ``step_index`` to the end of the arrays the post-step window."""
    x, mu = np.asarray(lp_disp, dtype=float), np.asarray(mu, dtype=float)
    ln = math.log(v_after / v_before)
    n_pre = max(3, int((pre.end - pre.start) * PRE_STEADY_SHARE))
    n_post = max(3, int((len(x) - step_index) * POST_STEADY_SHARE))
    before, after = slice(pre.end - n_pre, pre.end), slice(len(x) - n_post, len(x))
    flat = mu - pre.trend * (x - x[step_index])
    raw = float(np.median(mu[before])), float(np.median(mu[after]))
    det = float(np.median(flat[before])), float(np.median(flat[after]))
    return SteadyState(
        mu_before=raw[0],
        mu_after=raw[1],
        a_minus_b_raw=(raw[1] - raw[0]) / ln,
        mu_before_detrended=det[0],
        mu_after_detrended=det[1],
        a_minus_b_detrended=(det[1] - det[0]) / ln,
    )
