"""Detrending a velocity step: the pre-step window, the linear slip trend fitted on it, and
the model-free steady-state estimate of a − b (docs/rsf.md §5, "Detrending").

Slow-evolving gouges keep hardening or weakening with slip, so the friction before a step
is not steady and the friction after it is read against a moving baseline. The common
practice (xlook's ``r_trend``, Giacomel et al. 2024's ``steadystate``) fits a line in slip
to the friction before the step and extrapolates it through the step. Which stretch the
line is fitted on decides the answer; :func:`pre_step_window` picks it by a stated rule:

    the longest stretch before the step, among lengths 1/16, 1/8 ... 1 of the steady part
    available (halving steps, at least MIN_PRE_POINTS rows), whose line leaves no trend
    near the step: the residual of the line over the half of the stretch nearest the step,
    averaged in equal-slip bins at least as wide as the residual's correlation length
    (``correlation_rows``, so the bin means are about independent; MIN_TREND_BINS to
    MAX_TREND_BINS of them), has a slope within the TREND_LEVEL Student t critical value of
    zero. When no stretch holds MIN_TREND_BINS such bins the record cannot decide
    (``decided`` False) and the route assuming least (no trend) is reported.

The line is a *background* only if the friction keeps it through the step: a background
of slip (hardening, weakening) is there on both sides, whereas the tail of a transient of an
earlier perturbation (a hold, a normal-stress change, a previous step) decays and is not
continued by the friction after the step. :func:`trend_persistence` tests it where the
step's own transient is over, on the last TREND_POST_SHARE of the post-step window: the
slope there (through bin means, as above) is read as the nearer of two hypotheses, the
pre-step line's slope (kept) or zero (ended); when those two are less than the critical
value of the combined standard errors apart, or either side has too few bins, the record
cannot decide. When the trend ended, the line extrapolated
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
#: fewest bin means a trend test is made on: a line through them keeps 6 degrees of freedom;
#: with fewer the record cannot decide (the test reports None, the route assuming least is used)
MIN_TREND_BINS = 8
#: most bin means of a trend test (more only thin the noise per bin, not its correlation)
MAX_TREND_BINS = 24
#: two-sided level of the trend tests (Student t on the bin means' line, its dof)
TREND_LEVEL = 0.05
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
    whether the rule's test passed (False: no stretch passed, the shortest is used, or the
    record could not decide: the longest is used), ``decided`` False when no stretch had
    MIN_TREND_BINS independent bin means to test (the record cannot decide), and ``by_rule``
    whether the rule chose the stretch (False: all of it was taken as given)."""

    start: int
    end: int
    lp_span: tuple
    time_span: tuple
    level: float
    trend: float
    trend_stderr: float
    no_trend: bool
    by_rule: bool = True
    decided: bool = True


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


def correlation_rows(r):
    """Rows over which the residual ``r`` stays correlated: the first lag at which its
    autocorrelation falls to zero or below (at least 1). Bin means this many rows apart are
    about independent, so a slope through them has an honest standard error."""
    r = np.asarray(r, dtype=float) - np.mean(r)
    n = len(r)
    if n < 3 or not np.any(r):
        return 1
    spec = np.fft.rfft(r, 2 * n)
    ac = np.fft.irfft(spec * np.conj(spec))[:n]
    below = np.flatnonzero(ac <= 0)
    return int(below[0]) if len(below) else n


def t_critical(dof, level=TREND_LEVEL):
    """Two-sided Student t critical value for ``dof`` degrees of freedom."""
    from scipy.stats import t as student

    return float(student.ppf(1 - level / 2, dof))


@dataclass(frozen=True)
class BinnedSlope:
    """Slope [1/µm] of friction through ``bins`` bin means with its standard error; the bins
    are at least the residual's correlation length wide (``correlation_rows``), so their means
    are about independent; ``decided`` whether there are MIN_TREND_BINS of them."""

    slope: float
    stderr: float
    bins: int

    @property
    def decided(self):
        return self.bins >= MIN_TREND_BINS


def binned_slope(x, y, corr_rows=None):
    """:class:`BinnedSlope` of ``y`` over ``x`` [µm]: min(MAX_TREND_BINS, rows / correlation
    rows) equal-slip bins (``corr_rows`` given, or that of y's residual about its line)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 3:
        return BinnedSlope(0.0, math.inf, 0)
    if corr_rows is None:
        s, c, _ = line_fit(x, y)
        corr_rows = correlation_rows(y - c - s * x)
    bins = int(min(MAX_TREND_BINS, len(x) // max(2, corr_rows)))
    if bins < 3:
        return BinnedSlope(0.0, math.inf, bins)
    edges = np.linspace(x[0], x[-1], bins + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
    keep = [j for j in range(bins) if np.count_nonzero(idx == j) >= 2]
    if len(keep) < 3:
        return BinnedSlope(0.0, math.inf, len(keep))
    s, _, se = line_fit(np.array([x[idx == j].mean() for j in keep]), np.array([y[idx == j].mean() for j in keep]))
    return BinnedSlope(s, se, len(keep))


def residual_has_trend(x, r):
    """Whether the residual ``r`` of a line over slip ``x`` [µm] still trends near the step:
    the slope of its bin means over the half of the stretch nearest its end (bins as wide as
    the residual's correlation over the whole stretch) beyond the TREND_LEVEL Student t
    critical value of zero. None when fewer than MIN_TREND_BINS bins fit: cannot decide."""
    half = len(x) // 2
    s, c, _ = line_fit(x, r)  # the noise's correlation, not a trend's
    q = binned_slope(x[half:], r[half:], correlation_rows(r - c - s * x))
    if not q.decided:
        return None
    return not abs(q.slope) <= t_critical(q.bins - 2) * q.stderr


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
    chosen, passed, decided = lengths[-1], False, False
    for n in lengths:
        s0 = step_index - n
        xs, ms = x[s0:step_index], mu[s0:step_index]
        slope, c, _ = line_fit(xs, ms)
        trend_left = residual_has_trend(xs, ms - c - slope * xs)
        decided = decided or trend_left is not None
        if trend_left is False:
            chosen, passed = n, True
            break
    if not decided:
        chosen = lengths[0]  # nothing could be tested: the longest stretch, no claim about it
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
        decided=decided,
    )


@dataclass(frozen=True)
class TrendPersistence:
    """Whether the pre-step trend is a background the friction keeps through the step: the
    slopes (:class:`BinnedSlope`) before the step (the pre-step window) and after it (the last
    TREND_POST_SHARE of the post-step window), and ``persists``: whether the post-step slope
    lies nearer the pre-step slope (a background kept) than zero (a transient ended). None
    (cannot decide) when either side has fewer than MIN_TREND_BINS bins or the two hypotheses,
    pre-step slope and zero, are less than the TREND_LEVEL Student t critical value (dof of the
    side with fewer bins) of the two slopes' combined standard errors apart."""

    pre: BinnedSlope
    post: BinnedSlope
    persists: object

    pre_trend = property(lambda self: self.pre.slope)
    pre_stderr = property(lambda self: self.pre.stderr)
    post_trend = property(lambda self: self.post.slope)
    post_stderr = property(lambda self: self.post.stderr)

    def to_json(self):
        return {
            "pre_step_trend": self.pre.slope,
            "pre_step_trend_stderr": self.pre.stderr,
            "pre_step_bins": self.pre.bins,
            "post_step_trend": self.post.slope,
            "post_step_trend_stderr": self.post.stderr,
            "post_step_bins": self.post.bins,
            "persists": self.persists,
        }


def trend_persistence(lp_disp, mu, pre, step_index):
    """:class:`TrendPersistence` of the step at row ``step_index`` (rows after it: the
    post-step window) with its :class:`PreWindow` ``pre`` (module docstring)."""
    x, mu = np.asarray(lp_disp, dtype=float), np.asarray(mu, dtype=float)
    before = binned_slope(x[pre.start : pre.end], mu[pre.start : pre.end])
    first = step_index + int((len(x) - step_index) * (1 - TREND_POST_SHARE))
    after = binned_slope(x[first:], mu[first:])
    if not (before.decided and after.decided):
        return TrendPersistence(before, after, None)
    crit = t_critical(min(before.bins, after.bins) - 2)
    if abs(before.slope) <= crit * math.hypot(before.stderr, after.stderr):
        return TrendPersistence(before, after, None)  # a kept trend and a stopped one look alike
    # two simple hypotheses, the post-step slope = the pre-step one or = 0: the nearer one wins
    return TrendPersistence(before, after, bool(abs(after.slope - before.slope) < abs(after.slope)))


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
