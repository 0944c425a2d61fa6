"""Slip events: one detector for lab logs and simulations, event catalogues and statistics.

The detector works on any tidy table with ``time`` [s] and ``shear_stress`` [MPa] (and uses
``mu``, ``normal_stress``, ``layer_thickness``, ``lp_disp``, ``slip``, ``ec_disp`` where
present), so lab records and ``stzlab simulate`` output are catalogued by the same code.
Every setting is in physical units (s, MPa, MPa/s), never in samples: windows are
integrals of the piecewise-linear record over time, so 10 kHz, 1 kHz and non-uniform
sampling give the same catalogue. Algorithm, defaults and column definitions:
``docs/events.md``.

Public functions: :func:`detect`, :func:`noise_level`, :func:`make_catalogue`,
:func:`summarize`, :func:`group_statistics`, :func:`to_json_dict`, :func:`records`.
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from .errors import DataError, ParameterError
from .units import COLUMNS

#: Catalogue columns (one row per event) and their units ("" = dimensionless).
CATALOG_COLUMNS = {
    "t_onset": "s",
    "t_end": "s",
    "duration": "s",
    "shear_stress_peak": "MPa",
    "shear_stress_trough": "MPa",
    "stress_drop": "MPa",
    "mu_peak": "",
    "mu_drop": "",
    "thickness_drop": "µm",
    "dilation_before": "µm",
    "slip": "µm",
    "peak_slip_rate": "µm/s",
    "loading_slope": "MPa/s",
    "recurrence": "s",
}

#: Per-record summary statistics, in the order they are reported.
SUMMARY_KEYS = (
    "n_events",
    "recurrence_mean",
    "recurrence_std",
    "recurrence_cv",
    "stress_drop_mean",
    "stress_drop_std",
    "thickness_drop_mean",
    "mu_peak_mean",
    "mu_trough_mean",
    "aseismic_fraction",
)

#: Defaults that are not derived from the record (docs/events.md §Defaults).
SAMPLES_PER_WINDOW = 10  # smoothing window = 10 x the finest sustained sampling interval
FINE_QUANTILE = 0.05  # "finest sustained" interval = 5th percentile of the intervals
NOISE_FACTOR = 10.0  # min_drop = 10 sigma, min_rate = 10 sigma_rate
SEPARATION_WINDOWS = 10  # min_separation = 10 smoothing windows
LOCATE_SIGMAS = 3.0  # onset/end: last/first raw sample within 3 sigma of peak/trough level
GLITCH_WINDOW = 2.0  # s; longest instrument glitch we reject (p655: 1.2 s)
GLITCH_FRACTION = 0.5  # a fast rise >= half the drop next to it marks a glitch
GLITCH_RATE_FRACTION = 0.1  # "fast" rise = faster than 10 % of the event's mean drop rate
SLOPE_WINDOW = (0.25, 0.75)  # loading slope fitted over the central half of the stick
_MAD = 1.4826  # MAD -> standard deviation for Gaussian noise
_TINY = 1e-9  # relative floor of the noise level (exactly smooth records)
STAT_SAMPLES = 2_000_000  # robust statistics use an evenly strided subset of this size


@dataclasses.dataclass(frozen=True)
class Settings:
    """Effective detector settings for one record, after defaults were resolved.

    smooth [s], min_drop [MPa], min_mu_drop [-] (None = not used), min_rate [MPa/s],
    min_duration [s], min_separation [s], glitch_window [s], glitch_fraction [-],
    slope_window (fractions of the stick interval), noise [MPa] (per-sample noise sigma),
    stiffness [MPa/µm] (None = no elastic correction).
    """

    smooth: float
    min_drop: float
    min_mu_drop: object
    min_rate: float
    min_duration: float
    min_separation: float
    glitch_window: float
    glitch_fraction: float
    slope_window: tuple
    noise: float
    stiffness: object


# --------------------------------------------------------------------------- helpers


class _Integral:
    """Exact time integral of the piecewise-linear interpolant of samples (t, y).

    ``mean(a, b)`` is the time average over [a, b] (clipped to the record), vectorised
    over arrays a, b; an interval of zero length gives the interpolated value.
    """

    def __init__(self, t, y):
        self.t = t
        self.ref = float(np.mean(y)) if len(y) else 0.0  # keeps the running sum small
        self.y = y - self.ref
        dt = np.diff(t)
        self.slope = np.diff(self.y) / dt
        self.cum = np.concatenate(([0.0], np.cumsum(0.5 * (self.y[1:] + self.y[:-1]) * dt)))

    def _at(self, x):
        """(integral from t[0] to x, value at x) for x inside [t[0], t[-1]]."""
        k = np.clip(np.searchsorted(self.t, x, side="right") - 1, 0, len(self.t) - 2)
        dx = x - self.t[k]
        value = self.y[k] + self.slope[k] * dx
        return self.cum[k] + (self.y[k] + 0.5 * self.slope[k] * dx) * dx, value

    def mean(self, a, b):
        a = np.clip(a, self.t[0], self.t[-1])
        b = np.clip(b, self.t[0], self.t[-1])
        ia, va = self._at(a)
        ib, _ = self._at(b)
        width = b - a
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(width > 0, (ib - ia) / np.where(width > 0, width, 1.0), va)
        return out + self.ref


def _runs(mask):
    """First and last index (inclusive) of each run of True in a boolean array."""
    edges = np.diff(mask.astype(np.int8), prepend=0, append=0)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


def _trapezoid_weights(t):
    """Time span each sample represents [s] (half the intervals on either side)."""
    w = np.empty_like(t)
    d = np.diff(t)
    w[0], w[-1] = d[0] / 2, d[-1] / 2
    w[1:-1] = (d[1:] + d[:-1]) / 2
    return w


def _column(table, name):
    """Float array of a column, or None when the table lacks it or it is all NaN."""
    if name not in table.columns:
        return None
    values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
    return None if np.all(np.isnan(values)) else values


def _time_and_stress(table):
    """Validated time [s] and shear stress [MPa] arrays of a table."""
    if not isinstance(table, pd.DataFrame):
        raise DataError(f"detect needs a pandas DataFrame, got {type(table).__name__}")
    for name in ("time", "shear_stress"):
        if name not in table.columns:
            raise DataError(f"table has no {name!r} column (columns: {list(table.columns)}); "
                            f"slip-event detection needs 'time' [s] and 'shear_stress' [MPa]")
    if len(table) < 3:
        raise DataError(f"table has {len(table)} rows; slip-event detection needs at least 3")
    arrays = []
    for name in ("time", "shear_stress"):
        values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise DataError(f"row {bad[0]}, column {name!r}: value {table[name].iloc[bad[0]]!r} "
                            f"is not a finite number ({bad.size} such rows)")
        arrays.append(values)
    t, tau = arrays
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = bad[0] + 1
        raise DataError(f"row {i}, column 'time': {float(t[i]):g} s does not increase on row "
                        f"{i - 1} ({float(t[i - 1]):g} s); time must increase strictly")
    return t, tau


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
    centre = np.arange(1, len(t) - 1, _stride(len(t)))
    h1, h2 = t[centre] - t[centre - 1], t[centre + 1] - t[centre]
    a, b = h2 / (h1 + h2), h1 / (h1 + h2)
    res = (y[centre] - a * y[centre - 1] - b * y[centre + 1]) / np.sqrt(1 + a * a + b * b)
    sigma = _MAD * float(np.median(np.abs(res)))
    if sigma == 0.0:
        sigma = float(np.std(res))
    return max(sigma, _TINY * float(np.max(np.abs(y))), np.finfo(float).tiny)


def _check_positive(name, value, allow_zero=False):
    if value is None:
        return
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        want = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} = {value!r}: must be a finite number {want}")


def _stride(n):
    """Stride of the evenly spaced subset (about STAT_SAMPLES) used for robust statistics."""
    return max(1, n // STAT_SAMPLES)


def _weighted_median(x, weights):
    """Median of x with each sample weighted by the time it represents (on an evenly
    strided subset of long records)."""
    step = _stride(len(x))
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
    dt = _trapezoid_weights(t)
    dt[0], dt[-1] = 2 * dt[0], 2 * dt[-1]
    n = np.maximum(smooth / dt, 1.0)
    return sigma * np.sqrt(2.0 / n) / np.maximum(smooth, dt)


def _fine_interval(t):
    """Finest sustained sampling interval [s]: 5th percentile of the intervals."""
    return float(np.quantile(np.diff(t), FINE_QUANTILE))


def _resolve_settings(t, tau, rate, *, smooth=None, min_drop=None, min_mu_drop=None,
                      min_rate=None, min_duration=0.0, min_separation=None,
                      glitch_window=GLITCH_WINDOW, glitch_fraction=GLITCH_FRACTION,
                      slope_window=SLOPE_WINDOW, stiffness=None):
    """Effective :class:`Settings` for record (t [s], tau [MPa]) with smoothed stress rate
    ``rate`` [MPa/s] at each sample; a setting of None means 'derive it'.

    Defaults (docs/events.md §Defaults): smooth = 10 x the 5th percentile of the sampling
    intervals; min_drop = 10 sigma (sigma = :func:`noise_level`); min_rate = 10 x the
    robust (time-weighted MAD) spread of the smoothed stress ``rate``; min_separation =
    10 x smooth. :func:`detect` in addition never triggers below 10 x :func:`rate_noise`
    unless min_rate is given.
    """
    for name, value in (("smooth", smooth), ("min_drop", min_drop), ("min_mu_drop", min_mu_drop),
                        ("min_rate", min_rate), ("min_separation", min_separation),
                        ("glitch_window", glitch_window), ("stiffness", stiffness)):
        _check_positive(name, value)
    _check_positive("min_duration", min_duration, allow_zero=True)
    if not 0 < glitch_fraction:
        raise ParameterError(f"glitch_fraction = {glitch_fraction!r}: must be > 0")
    lo, hi = slope_window
    if not 0 <= lo < hi <= 1:
        raise ParameterError(f"slope_window = {slope_window!r}: need 0 <= start < end <= 1 "
                             f"(fractions of the stick interval)")
    sigma = noise_level(t, tau)
    dt_fine = _fine_interval(t)
    smooth = SAMPLES_PER_WINDOW * dt_fine if smooth is None else float(smooth)
    if min_rate is None:
        weights = _trapezoid_weights(t)
        centre = _weighted_median(rate, weights)
        min_rate = NOISE_FACTOR * _MAD * _weighted_median(np.abs(rate - centre), weights)
    return Settings(
        smooth=smooth,
        min_drop=NOISE_FACTOR * sigma if min_drop is None else float(min_drop),
        min_mu_drop=None if min_mu_drop is None else float(min_mu_drop),
        min_rate=float(min_rate),
        min_duration=float(min_duration),
        min_separation=SEPARATION_WINDOWS * smooth if min_separation is None else float(min_separation),
        glitch_window=float(glitch_window),
        glitch_fraction=float(glitch_fraction),
        slope_window=(float(lo), float(hi)),
        noise=sigma,
        stiffness=None if stiffness is None else float(stiffness),
    )


def _smoothed(t, stress, smooth):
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


def _candidates(rate, threshold, min_separation, t):
    """Spans where the stress falls faster than ``threshold`` [MPa/s].

    Each run of rate < -threshold is widened to the neighbouring samples where rate >= 0
    (the stress stops falling); runs sharing a span, or closer than ``min_separation`` s,
    are merged. Returns index arrays (i0, rs, re, i1): span start, first and last fast
    sample, span end.
    """
    starts, ends = _runs(rate < -threshold)
    if starts.size == 0:
        return (np.empty(0, dtype=np.int64),) * 4
    still = np.flatnonzero(rate >= 0)
    n = len(rate)
    if still.size:
        k = np.searchsorted(still, starts) - 1
        i0 = np.where(k >= 0, still[np.maximum(k, 0)], 0)
        k = np.searchsorted(still, ends)
        i1 = np.where(k < still.size, still[np.minimum(k, still.size - 1)], n - 1)
    else:
        i0, i1 = np.zeros_like(starts), np.full_like(ends, n - 1)
    gap = t[i0[1:]] - t[i1[:-1]]
    new = np.concatenate(([True], gap >= min_separation))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:], [len(new)])) - 1
    return i0[first], starts[first], ends[last], i1[last]


def _slice(t, lo, hi):
    """Index slice of the samples with lo <= t <= hi."""
    return slice(int(np.searchsorted(t, lo, side="left")), int(np.searchsorted(t, hi, side="right")))


def _locate(t, tau, back, fwd, k, i0, rs, re, i1, w, margin, tol):
    """Onset and end sample of candidate k.

    The peak level is the largest backward mean from ``margin`` s before the span to one
    window past its first fast sample (the loading side is lower, so the maximum is the
    peak); the onset is the last raw sample before the drop still within ``tol`` MPa of
    that level. The end is found alike from the smallest forward mean: the first raw
    sample after the drop within ``tol`` of the trough level. This places a sharp corner
    to within a few samples even where the stress is flat within the noise for a long time.
    """
    lo = t[i0[k]] - margin
    if k:
        lo = max(lo, t[i1[k - 1]])
    s = _slice(t, lo, t[rs[k]] + w)
    top = s.start + int(np.argmax(back[s]))
    s = _slice(t, t[top], t[rs[k]] + w)
    hits = np.flatnonzero(tau[s] >= back[top] - tol)
    on = s.start + int(hits[-1]) if hits.size else top
    hi = t[i1[k]] + margin
    if k + 1 < i0.size:
        hi = min(hi, t[i0[k + 1]])
    s = _slice(t, max(t[re[k]] - w, t[on]), hi)
    bottom = s.start + int(np.argmin(fwd[s]))
    s = _slice(t, max(t[re[k]] - w, t[on]), t[bottom])
    hits = np.flatnonzero(tau[s] <= fwd[bottom] + tol)
    end = s.start + int(hits[0]) if hits.size else bottom
    return on, end


def _fast_rise(t, rate, weights, lo, hi, fast):
    """Largest stress gain [MPa] of one fast rise (stress rate above ``fast`` [MPa/s])
    inside [lo, hi] s. Single rises, not their sum, so that noise does not add up."""
    s = _slice(t, lo, hi)
    r = rate[s]
    starts, ends = _runs(r > fast)
    if starts.size == 0:
        return 0.0
    gain = np.concatenate(([0.0], np.cumsum(r * weights[s])))
    return float(np.max(gain[ends + 1] - gain[starts]))


def _slope(t, y, weights, lo, hi):
    """Time-weighted least-squares slope of y(t) over [lo, hi] (NaN for < 3 samples)."""
    s = _slice(t, lo, hi)
    tt, yy, ww = t[s], y[s], weights[s]
    if tt.size < 3:
        return math.nan
    tm = np.average(tt, weights=ww)
    ym = np.average(yy, weights=ww)
    den = np.sum(ww * (tt - tm) ** 2)
    return float(np.sum(ww * (tt - tm) * (yy - ym)) / den) if den > 0 else math.nan


def _slip_signal(table, tau, stiffness):
    """(slip-like displacement [µm] or None, description, derivable rate?) for a table.

    Order of preference: ``slip`` (plastic slip, integrated state), ``ec_disp``
    (elastically corrected displacement), ``lp_disp - shear_stress/stiffness`` when a
    stiffness [MPa/µm] is given, ``lp_disp`` (load point, no correction, no slip rate).
    """
    slip = _column(table, "slip")
    if slip is not None:
        return slip, "slip (plastic slip across the shear zone, from the table)", True
    ec = _column(table, "ec_disp")
    if ec is not None:
        return ec, "ec_disp (elastically corrected displacement, from the table)", True
    lp = _column(table, "lp_disp")
    if lp is not None and stiffness is not None:
        return (lp - tau / stiffness,
                f"lp_disp - shear_stress/stiffness (elastic correction, stiffness {stiffness:g} MPa/µm)",
                True)
    if lp is not None:
        return lp, "lp_disp (load-point displacement, not elastically corrected)", False
    return None, "none (no slip, ec_disp or lp_disp column)", False


def _finite_or_fill(values, fill):
    """values with non-finite samples replaced by linear interpolation over the others."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return values
    idx = np.arange(values.size)
    out = values.copy()
    out[bad] = np.interp(idx[bad], idx[~bad], values[~bad]) if (~bad).any() else fill
    return out


# --------------------------------------------------------------------------- detector


def detect(table, *, min_drop=None, min_mu_drop=None, min_rate=None, min_duration=0.0,
           min_separation=None, smooth=None, glitch_window=GLITCH_WINDOW,
           glitch_fraction=GLITCH_FRACTION, slope_window=SLOPE_WINDOW, stiffness=None):
    """Catalogue of the slip events (stress drops) in a lab or simulated record.

    Parameters (all optional; None = derived from the record, see docs/events.md)
    ----------
    table : pandas.DataFrame
        Tidy table with ``time`` [s] (strictly increasing, any sampling) and
        ``shear_stress`` [MPa]; ``mu``, ``normal_stress`` [MPa], ``layer_thickness`` [µm],
        ``lp_disp`` [µm], ``slip`` [µm], ``ec_disp`` [µm] are used where present.
    min_drop : float
        Smallest stress drop kept [MPa]; default 10 x the record's noise level.
    min_mu_drop : float
        Smallest friction drop kept [-] (needs ``mu`` or ``normal_stress``); default unused.
    min_rate : float
        The stress must fall faster than this somewhere in an event [MPa/s]; default from
        the noise and the spread of the stress rate.
    min_duration : float
        Shortest event kept [s]; default 0.
    min_separation : float
        Drops closer than this are one event [s]; default 10 x smooth.
    smooth : float
        Averaging window [s]; default 10 x the finest sampling interval.
    glitch_window, glitch_fraction : float
        A drop with a fast rise of >= glitch_fraction x its size within glitch_window s
        before its onset or after its end is an instrument glitch, not an event.
    slope_window : (float, float)
        Part of the stick interval (fractions) over which ``loading_slope`` is fitted.
    stiffness : float
        Apparatus stiffness [MPa/µm] for elastically corrected slip from ``lp_disp``.

    Returns
    -------
    pandas.DataFrame
        One row per event, columns :data:`CATALOG_COLUMNS`; ``attrs`` holds ``units``,
        ``settings`` (effective values), ``slip_source``, ``normal_stress`` [MPa] (median
        of the record), ``aseismic_fraction``, ``record_duration`` [s] and ``source``. No
        events is a valid answer (an empty catalogue).
    """
    t, tau = _time_and_stress(table)
    stress = _Integral(t, tau)
    _check_positive("smooth", smooth)
    w = SAMPLES_PER_WINDOW * _fine_interval(t) if smooth is None else float(smooth)
    back, fwd, rate = _smoothed(t, stress, w)
    cfg = _resolve_settings(t, tau, rate, smooth=w, min_drop=min_drop, min_mu_drop=min_mu_drop,
                            min_rate=min_rate, min_duration=min_duration,
                            min_separation=min_separation, glitch_window=glitch_window,
                            glitch_fraction=glitch_fraction, slope_window=slope_window,
                            stiffness=stiffness)
    threshold = cfg.min_rate
    if min_rate is None:  # also above the local rate noise (sampling varies along a record)
        threshold = np.maximum(threshold, NOISE_FACTOR * rate_noise(t, cfg.noise, w))
    i0, rs, re, i1 = _candidates(rate, threshold, cfg.min_separation, t)
    mu = _column(table, "mu")
    sn = _column(table, "normal_stress")
    if mu is None and sn is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            mu = tau / sn
    weights = _trapezoid_weights(t)
    mu_i = None
    if cfg.min_mu_drop is not None:
        if mu is None:
            raise DataError("min_mu_drop needs a 'mu' or 'normal_stress' column in the table")
        mu_i = _Integral(t, _finite_or_fill(mu, 0.0))

    onsets, ends = [], []
    tol = LOCATE_SIGMAS * cfg.noise
    for k in range(i0.size):
        on, end = _locate(t, tau, back, fwd, k, i0, rs, re, i1, w, cfg.min_separation, tol)
        drop = back[on] - fwd[end]
        duration = t[end] - t[on]
        if on == 0 or end == t.size - 1:  # cut by the record's start or end: drop unknown
            continue
        if end <= on or drop < cfg.min_drop or duration < cfg.min_duration:
            continue
        if drop < cfg.min_rate * duration:  # falls on average slower than min_rate: not a slip
            continue
        if mu_i is not None:
            mdrop = float(mu_i.mean(t[on] - w, t[on]) - mu_i.mean(t[end], t[end] + w))
            if mdrop < cfg.min_mu_drop:
                continue
        fast = GLITCH_RATE_FRACTION * drop / max(duration, w)
        before = _fast_rise(t, rate, weights, t[on] - cfg.glitch_window, t[on], fast)
        after = _fast_rise(t, rate, weights, t[end], t[end] + cfg.glitch_window, fast)
        if max(before, after) >= cfg.glitch_fraction * drop:
            continue
        onsets.append(on)
        ends.append(end)
    on = np.asarray(onsets, dtype=np.int64)
    end = np.asarray(ends, dtype=np.int64)
    return _catalogue(table, t, tau, back, fwd, weights, on, end, mu, sn, cfg)


def _catalogue(table, t, tau, back, fwd, weights, on, end, mu, sn, cfg):
    """Catalogue DataFrame for events with onset/end sample indices ``on``/``end``."""
    w = cfg.smooth
    t_on, t_end = t[on], t[end]

    def before(signal):  # one-sided mean over the window ending at the onset
        return signal.mean(t_on - w, t_on)

    def after(signal):  # one-sided mean over the window starting at the end
        return signal.mean(t_end, t_end + w)

    cols = {"t_onset": t_on, "t_end": t_end,
            "shear_stress_peak": back[on], "shear_stress_trough": fwd[end]}
    nan = np.full(on.size, np.nan)
    if mu is not None:
        mu_i = _Integral(t, _finite_or_fill(mu, 0.0))
        cols["mu_peak"] = before(mu_i)
        cols["mu_drop"] = cols["mu_peak"] - after(mu_i)
    h = _column(table, "layer_thickness")
    if h is not None:
        h_i = _Integral(t, _finite_or_fill(h, 0.0))
        h_on, h_end = before(h_i), after(h_i)
        cols["thickness_drop"] = h_on - h_end
        prev_end = np.concatenate(([np.nan], h_end[:-1]))
        cols["dilation_before"] = h_on - prev_end
    slip, slip_source, has_rate = _slip_signal(table, tau, cfg.stiffness)
    aseismic = math.nan
    if slip is not None:
        slip_i = _Integral(t, _finite_or_fill(slip, 0.0))
        cols["slip"] = after(slip_i) - before(slip_i)
        if has_rate:
            cols["peak_slip_rate"] = _peak_rates(t, slip_i, t_on, t_end, w)
            aseismic = _aseismic_fraction(table, t, slip_i, t_on, t_end, w)
    cols["loading_slope"] = _loading_slopes(t, tau, weights, t_on, t_end, cfg.slope_window)
    for name in CATALOG_COLUMNS:
        if name not in ("duration", "stress_drop", "recurrence"):
            cols.setdefault(name, nan)
    cat = make_catalogue(**cols)
    cat.attrs.update({
        "settings": dataclasses.asdict(cfg),
        "slip_source": slip_source,
        "normal_stress": float(np.nanmedian(sn)) if sn is not None else math.nan,
        "aseismic_fraction": aseismic,
        "record_duration": float(t[-1] - t[0]),
        "source": str(table.attrs.get("source", "")),
    })
    return cat


def _peak_rates(t, slip_i, t_on, t_end, w):
    """Largest slip rate [µm/s] during each event (triangle-smoothed derivative, window w)."""
    out = np.full(t_on.size, np.nan)
    for k, (a, b) in enumerate(zip(t_on, t_end)):
        s = _slice(t, a, b)
        tt = t[s]
        if tt.size == 0:
            continue
        centres = (np.minimum(tt + w, t[-1]) - np.maximum(tt - w, t[0])) / 2
        out[k] = np.max((slip_i.mean(tt, tt + w) - slip_i.mean(tt - w, tt)) / centres)
    return out


def _loading_slopes(t, tau, weights, t_on, t_end, window):
    """Stress rate [MPa/s] fitted over the ``window`` fractions of each preceding stick.

    The stick before event k runs from the end of event k-1 (the record start for the
    first event) to the onset of event k.
    """
    start = np.concatenate(([t[0]], t_end[:-1]))
    span = t_on - start
    lo, hi = window
    return np.array([_slope(t, tau, weights, a + lo * d, a + hi * d)
                     for a, d in zip(start, span)], dtype=float)


def _aseismic_fraction(table, t, slip_i, t_on, t_end, w):
    """Slip during the sticks between events / load-point displacement over them [-].

    Counts only complete sticks (from the end of one event to the onset of the next);
    NaN with fewer than two events or without ``lp_disp``.
    """
    lp = _column(table, "lp_disp")
    if lp is None or t_on.size < 2:
        return math.nan
    lp_i = _Integral(t, _finite_or_fill(lp, 0.0))
    a, b = t_end[:-1], t_on[1:]
    creep = np.sum(slip_i.mean(b - w, b) - slip_i.mean(a, a + w))
    load = np.sum(lp_i.mean(b - w, b) - lp_i.mean(a, a + w))
    return float(creep / load) if load > 0 else math.nan


# --------------------------------------------------------------------------- catalogues


def make_catalogue(t_onset, **columns):
    """A catalogue DataFrame from event onsets [s] and any of the other catalogue columns.

    Columns not given are NaN, except the derivable ones: ``duration`` = t_end - t_onset,
    ``stress_drop`` = shear_stress_peak - shear_stress_trough, ``recurrence`` = time since
    the previous onset (NaN for the first event). Rows are sorted by onset. Use it to put
    a published catalogue into the same schema (see tests/test_events.py, NIED FB03-087).
    """
    unknown = sorted(set(columns) - set(CATALOG_COLUMNS))
    if unknown:
        raise DataError(f"unknown catalogue column(s) {unknown}; known: {list(CATALOG_COLUMNS)}")
    onset = np.asarray(t_onset, dtype=float).ravel()
    n = onset.size
    data = {"t_onset": onset}
    for name in CATALOG_COLUMNS:
        if name in columns and name != "t_onset":
            values = np.asarray(columns[name], dtype=float).ravel()
            if values.size != n:
                raise DataError(f"catalogue column {name!r} has {values.size} values for {n} events")
            data[name] = values
    order = np.argsort(onset, kind="stable")
    data = {k: v[order] for k, v in data.items()}
    nan = np.full(n, np.nan)
    if "duration" not in data:
        data["duration"] = data.get("t_end", nan) - data["t_onset"]
    if "stress_drop" not in data:
        data["stress_drop"] = data.get("shear_stress_peak", nan) - data.get("shear_stress_trough", nan)
    if "recurrence" not in data:
        data["recurrence"] = np.concatenate(([np.nan], np.diff(data["t_onset"]))) if n else nan
    cat = pd.DataFrame({name: data.get(name, nan) for name in CATALOG_COLUMNS})
    cat.attrs["units"] = dict(CATALOG_COLUMNS)
    return cat


def _mean(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else math.nan


def _std(values):
    """Sample standard deviation (ddof=1); NaN for fewer than two values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1)) if v.size > 1 else math.nan


def summarize(catalogue):
    """Summary statistics of one record's catalogue, keys :data:`SUMMARY_KEYS`.

    Means and sample standard deviations (ddof=1) over the events where the value is
    defined; ``recurrence_cv`` = std/mean; ``mu_trough_mean`` = mean(mu_peak - mu_drop);
    ``aseismic_fraction`` comes from ``catalogue.attrs`` (set by :func:`detect`).
    """
    rec_mean, rec_std = _mean(catalogue["recurrence"]), _std(catalogue["recurrence"])
    return {
        "n_events": int(len(catalogue)),
        "recurrence_mean": rec_mean,
        "recurrence_std": rec_std,
        "recurrence_cv": rec_std / rec_mean if rec_mean else math.nan,
        "stress_drop_mean": _mean(catalogue["stress_drop"]),
        "stress_drop_std": _std(catalogue["stress_drop"]),
        "thickness_drop_mean": _mean(catalogue["thickness_drop"]),
        "mu_peak_mean": _mean(catalogue["mu_peak"]),
        "mu_trough_mean": _mean(catalogue["mu_peak"] - catalogue["mu_drop"]),
        "aseismic_fraction": float(catalogue.attrs.get("aseismic_fraction", math.nan)),
    }


def _plain(value):
    """JSON-ready scalar: numpy -> python, NaN/inf -> None."""
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def records(table):
    """Rows of a DataFrame as JSON-ready dicts (python scalars, NaN -> None)."""
    return [{k: _plain(v) for k, v in row.items()} for row in table.to_dict(orient="records")]


def to_json_dict(catalogue):
    """``{"summary": {...}, "events": [{...}, ...]}`` with NaN rendered as None (null)."""
    return {"summary": {k: _plain(v) for k, v in summarize(catalogue).items()},
            "events": records(catalogue[list(CATALOG_COLUMNS)])}


#: Columns of :func:`group_statistics` besides the grouping key.
GROUP_COLUMNS = ("n_records", "n_events", "recurrence_mean", "recurrence_std", "recurrence_cv",
                 "stress_drop_mean", "stress_drop_std")


def group_statistics(catalogues, by="normal_stress", resolution=0.1):
    """Recurrence and stress drop per value of a record property (the paper's Fig. 8).

    catalogues : iterable of catalogue DataFrames, each with ``attrs[by]`` (``detect``
        stores the record's median ``normal_stress`` [MPa]).
    resolution : records whose ``by`` values round to the same multiple of this are one
        group (0.1 MPa default); None = exact values.
    Events are pooled over the records of a group (each recurrence is measured within its
    own record). Returns a DataFrame with column ``by`` and :data:`GROUP_COLUMNS`.
    """
    groups = {}
    for i, cat in enumerate(catalogues):
        key = cat.attrs.get(by)
        if key is None or not np.isfinite(key):
            src = cat.attrs.get("source") or f"catalogue {i}"
            raise DataError(f"{src}: no {by!r} value to group by (the table needs a {by!r} column)")
        if resolution:
            key = round(round(float(key) / resolution) * resolution, 10)
        groups.setdefault(key, []).append(cat)
    rows = []
    for key in sorted(groups):
        cats = groups[key]
        rec = np.concatenate([c["recurrence"].to_numpy(float) for c in cats])
        drop = np.concatenate([c["stress_drop"].to_numpy(float) for c in cats])
        m, s = _mean(rec), _std(rec)
        rows.append({by: key, "n_records": len(cats), "n_events": int(sum(len(c) for c in cats)),
                     "recurrence_mean": m, "recurrence_std": s,
                     "recurrence_cv": s / m if m else math.nan,
                     "stress_drop_mean": _mean(drop), "stress_drop_std": _std(drop)})
    out = pd.DataFrame(rows, columns=[by, *GROUP_COLUMNS])
    out.attrs["units"] = {by: COLUMNS.get(by, ""), "recurrence_mean": "s", "recurrence_std": "s",
                          "stress_drop_mean": "MPa", "stress_drop_std": "MPa"}
    return out
