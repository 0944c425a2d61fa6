"""Numerical helpers for records sampled at any rate: exact time integrals of the
piecewise-linear record, window means, robust noise, slopes (units are those of the input).

Every window is an integral over time, never a count of samples, so 10 kHz, 1 kHz and
non-uniform sampling give the same answers (docs/events.md).
"""

import math

import numpy as np

from . import _kernels

MAD = 1.4826  # MAD -> standard deviation for Gaussian noise


TINY = 1e-9  # relative floor of the noise level (exactly smooth records)


STAT_SAMPLES = 2_000_000  # robust statistics use an evenly strided subset of this size


class Integral:
    """Exact time integral of the piecewise-linear interpolant of samples (t, y).

    ``mean(a, b)`` is the time average over [a, b] (clipped to the record), vectorised
    over arrays a, b; an interval of zero length gives the interpolated value.

    The arrays ``y`` (samples minus ``ref``), ``slope`` and ``cum`` (integral up to each
    sample) are built on first use (one compiled pass, :func:`._kernels.integral_arrays`);
    until then ``at`` and ``mean`` continue the running integral from stored checkpoints
    to just the intervals they need (:func:`._kernels.integral_points`, the same
    arithmetic), so a catalogue column costs one pass and no record-sized arrays. ``y`` is read when
    needed, not copied: do not modify it while the Integral is in use.
    """

    def __init__(self, t, y):
        self.t = t
        self.ref = float(np.mean(y)) if len(y) else 0.0  # keeps the running sum small
        self._source = y
        self._arrays = None
        self._checkpoints = None  # running integral every _kernels.CHECKPOINT samples

    def _full(self):
        if self._arrays is None:
            y = self._source
            if len(y) == 0:
                self._arrays = (np.asarray(y, dtype=float), np.empty(0), np.zeros(1))
            else:
                self._arrays = _kernels.integral_arrays(_kernels.readonly(self.t), _kernels.readonly(y), self.ref)
        return self._arrays

    @property
    def y(self):
        return self._full()[0]

    @property
    def slope(self):
        return self._full()[1]

    @property
    def cum(self):
        return self._full()[2]

    def at(self, x):
        """(integral from t[0] to x, value at x minus ``ref``) for x inside [t[0], t[-1]]."""
        k = np.clip(np.searchsorted(self.t, x, side="right") - 1, 0, len(self.t) - 2)
        if self._arrays is not None or len(self.t) < 2:
            y, slope, cum = self._full()
            yk, sk, ck = y[k], slope[k], cum[k]
        else:
            kk = np.asarray(k, dtype=np.int64)
            t = _kernels.readonly(self.t)
            y = _kernels.readonly(self._source)
            if self._checkpoints is None:
                self._checkpoints = _kernels.integral_checkpoints(t, y, self.ref)
            ck, yk, sk = _kernels.integral_points(t, y, self.ref, kk.ravel(), self._checkpoints)
            ck, yk, sk = ck.reshape(kk.shape), yk.reshape(kk.shape), sk.reshape(kk.shape)
        dx = x - self.t[k]
        value = yk + sk * dx
        return ck + (yk + 0.5 * sk * dx) * dx, value

    _at = at

    def mean(self, a, b):
        a = np.clip(a, self.t[0], self.t[-1])
        b = np.clip(b, self.t[0], self.t[-1])
        ia, va = self._at(a)
        ib, _ = self._at(b)
        width = b - a
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(width > 0, (ib - ia) / np.where(width > 0, width, 1.0), va)
        return out + self.ref


def runs(mask):
    """First and last index (inclusive) of each run of True in a boolean array."""
    edges = np.diff(mask.astype(np.int8), prepend=0, append=0)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


def percentile_pair(values, q_low, q_high):
    """``np.percentile(values, [q_low, q_high])`` (linear method, the same numbers) of a
    float array, without partitioning the whole array: the order statistics are selected
    among the values inside brackets guessed from an evenly strided sample and counted in
    one compiled pass; np.percentile itself when a bracket misses (or for NaN, short
    arrays)."""
    x = _kernels.readonly(values)
    n = x.size
    if n < 100_000:
        return tuple(float(v) for v in np.percentile(x, [q_low, q_high]))
    quantiles = np.true_divide(np.array([q_low, q_high], dtype=float), 100)
    virtual = (n - 1) * quantiles
    if not np.all((virtual >= 0) & (virtual < n - 1)):
        return tuple(float(v) for v in np.percentile(x, [q_low, q_high]))
    previous = np.floor(virtual).astype(np.intp)
    gamma = virtual - previous
    sample = np.sort(x[:: max(1, n // 16384)])
    m = sample.size
    slack = int(8 * math.sqrt(m) + 16)
    bounds = []
    for r in previous:
        c = int(round(r * (m - 1) / (n - 1)))
        bounds += [sample[max(c - slack, 0)], sample[min(c + 1 + slack, m - 1)]]
    below1, in1, m1, below2, in2, m2, nans = _kernels.bracket(x, *bounds, cap=1 << 20)
    out = []
    for r, g, below, inside, count in zip(previous, gamma, (below1, below2), (in1, in2), (m1, m2)):
        if nans or count > inside.size or not below <= r < r + 1 < below + count:
            return tuple(float(v) for v in np.percentile(x, [q_low, q_high]))
        a, b = np.partition(inside, [r - below, r + 1 - below])[[r - below, r + 1 - below]]
        diff = b - a  # numpy's _lerp
        out.append(float(b - diff * (1 - g)) if g >= 0.5 else float(a + diff * g))
    return tuple(out)


def trapezoid_weights(t):
    """Time span each sample represents [s] (half the intervals on either side)."""
    if len(t) < 2:
        return np.diff(t)[[0, -1]] / 2  # the IndexError of a record without intervals
    return _kernels.trapezoid_weights(_kernels.readonly(t))


def trapezoid_weights_of(t, a, b):
    """``trapezoid_weights(t)[a:b]`` (b > a) from rows a-1..b of t only: the same
    arithmetic per sample, the record's ends where they are."""
    lo, hi = max(a - 1, 0), min(b + 1, len(t))
    return trapezoid_weights(t[lo:hi])[a - lo : b - lo]


def column(table, name):
    """Float array of a column, or None when the table lacks it or it is all NaN."""
    if name not in table.columns:
        return None
    import pandas as pd  # a table's column (a DataFrame's) may hold text

    values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
    return None if np.all(np.isnan(values)) else values


def noise_level(time, values):
    """Per-sample noise (standard deviation) of a record, robust to events and trends.

    Each sample is compared with the straight line through its two neighbours; the
    residual of white noise sigma has variance sigma**2 (1 + a**2 + b**2) for
    interpolation weights a, b. sigma = 1.4826 x median |normalised residual| (MAD), so
    the few samples inside events do not count (records longer than 2 M samples use an
    evenly strided subset of the samples). Works on non-uniform sampling. Units are
    those of ``values``. A quantised record whose median residual is 0 falls back to the
    residual standard deviation; an exactly smooth record to 1e-9 x max|values|.
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(values, dtype=float)
    if len(t) < 3:
        return 0.0
    centre = np.arange(1, len(t) - 1, stride(len(t)))
    h1, h2 = t[centre] - t[centre - 1], t[centre + 1] - t[centre]
    a, b = h2 / (h1 + h2), h1 / (h1 + h2)
    res = (y[centre] - a * y[centre - 1] - b * y[centre + 1]) / np.sqrt(1 + a * a + b * b)
    sigma = MAD * float(np.median(np.abs(res)))
    if sigma == 0.0:
        sigma = float(np.std(res))
    return max(sigma, TINY * float(np.max(np.abs(y))), np.finfo(float).tiny)


def binned_scatter(time, values, width=1.0):
    """Scatter of a record on time scales below ``width`` [s]: rms of ``values`` about their
    means in consecutive time bins of ``width`` (bins of fewer than 3 samples skipped); NaN
    when no bin qualifies. Units are those of ``values``.

    Not the same quantity as :func:`noise_level`, the sample-to-sample (white) noise: on a
    record sampled faster than its transducer's bandwidth neighbouring samples are
    correlated and the sample-to-sample noise is far below the scatter a smooth model fit
    leaves. The RSF fits compare their residual rms with this scatter (rms/noise,
    docs/rsf.md §5); the event detector's thresholds use :func:`noise_level`. Bin means
    are sample means (the sampling is close to uniform within one bin).
    """
    t, y = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    if len(t) < 3:
        return math.nan
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + width, width))
    dev = [y[s:e] - y[s:e].mean() for s, e in zip(edges[:-1], edges[1:]) if e - s >= 3]
    if not dev:
        return math.nan
    dev = np.concatenate(dev)
    return float(np.sqrt(np.mean(dev**2)))


def stride(n):
    """Stride of the evenly spaced subset (about STAT_SAMPLES) used for robust statistics."""
    return max(1, n // STAT_SAMPLES)


def weighted_median(x, weights):
    """Median of x with each sample weighted by the time it represents (on an evenly
    strided subset of long records)."""
    step = stride(len(x))
    x, weights = x[::step], weights[::step]
    if np.ptp(weights[1:-1]) <= 1e-3 * np.median(weights):  # uniform sampling: plain median
        return float(np.median(x))
    order = np.argsort(x, kind="stable")
    cum = np.cumsum(weights[order])
    return float(x[order][np.searchsorted(cum, 0.5 * cum[-1])])


def rate_noise(t, sigma, smooth):
    """Noise [MPa/s] of the smoothed stress rate at each sample from white noise sigma [MPa].

    A window of ``smooth`` s holds n = max(smooth/dt, 1) samples of local interval dt;
    the rate is a difference of two window means a distance max(smooth, dt) apart, so its
    noise is sigma sqrt(2/n) / max(smooth, dt).
    """
    dt = trapezoid_weights(t)
    dt[0], dt[-1] = 2 * dt[0], 2 * dt[-1]
    n = np.maximum(smooth / dt, 1.0)
    return sigma * np.sqrt(2.0 / n) / np.maximum(smooth, dt)


def smoothed(t, stress, smooth):
    """Backward and forward means over ``smooth`` s at each sample, and the stress rate.

    rate = (forward mean - backward mean) / distance of the two window centres [MPa/s]:
    the derivative of the record smoothed with a triangle of half-width ``smooth``.
    """
    left = np.maximum(t - smooth, t[0])
    right = np.minimum(t + smooth, t[-1])
    here = stress.cum  # integral up to each sample
    i_left, v_left = stress._at(left)
    i_right, v_right = stress._at(right)
    with np.errstate(invalid="ignore", divide="ignore"):
        back = np.where(t > left, (here - i_left) / (t - left), v_left) + stress.ref
        fwd = np.where(right > t, (i_right - here) / (right - t), v_right) + stress.ref
    return back, fwd, (fwd - back) / ((right - left) / 2)


def time_slice(t, lo, hi):
    """Index slice of the samples with lo <= t <= hi."""
    return slice(int(np.searchsorted(t, lo, side="left")), int(np.searchsorted(t, hi, side="right")))


def weighted_slope(t, y, weights, lo, hi):
    """Time-weighted least-squares slope of y(t) over [lo, hi] (NaN for < 3 samples)."""
    s = time_slice(t, lo, hi)
    tt, yy, ww = t[s], y[s], weights[s]
    if tt.size < 3:
        return math.nan
    tm = np.average(tt, weights=ww)
    ym = np.average(yy, weights=ww)
    den = np.sum(ww * (tt - tm) ** 2)
    return float(np.sum(ww * (tt - tm) * (yy - ym)) / den) if den > 0 else math.nan


def interp_at(x, t, y):
    """``np.interp(x, t, y)`` for a few x on a long increasing t, the same numbers: each x
    is interpolated on the two samples around it (the interval numpy's search finds; the
    record's ends as numpy treats them), so numpy never copies the whole of a read-only
    t or y (which it does for each call)."""
    x = np.asarray(x, dtype=float)
    at = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    out = np.empty(x.shape)
    for k, (xk, j) in enumerate(zip(x.ravel().tolist(), at.ravel().tolist())):
        out.flat[k] = np.interp(xk, t[j : j + 2], y[j : j + 2])
    return out


def finite_or_fill(values, fill):
    """values with non-finite samples replaced by linear interpolation over the others."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return values
    idx = np.arange(values.size)
    out = values.copy()
    out[bad] = np.interp(idx[bad], idx[~bad], values[~bad]) if (~bad).any() else fill
    return out


def grouped_mad(values, groups):
    """MAD x 1.4826 of ``values`` about the median of each group (``groups``: one label per
    value): the spread within groups, not the differences between their levels."""
    if groups.size and (groups == groups[0]).all():  # one group (one loading): no sort
        return MAD * float(np.median(np.abs(values - np.median(values))))
    labels, inverse = np.unique(groups, return_inverse=True)
    centres = np.array([np.median(values[inverse == i]) for i in range(labels.size)])
    return MAD * float(np.median(np.abs(values - centres[inverse])))
