"""The slip-event detector: one detector for lab logs and simulations.

The detector works on any tidy table with ``time`` [s] and ``shear_stress`` [MPa] (and uses
``mu``, ``normal_stress``, ``layer_thickness``, ``lp_disp``, ``slip``, ``ec_disp`` where
present), so lab records and ``stzlab simulate`` output are catalogued by the same code.
Every setting is in physical units (s, MPa, MPa/s), never in samples: windows are
integrals of the piecewise-linear record over time, so 10 kHz, 1 kHz and non-uniform
sampling give the same catalogue. Algorithm, defaults and column definitions:
``docs/events.md``.
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError
from .catalogue import CATALOG_COLUMNS, make_catalogue
from .signal import (MAD, Integral, column, finite_or_fill, noise_level, rate_noise, runs, smoothed, time_slice,
                     trapezoid_weights, weighted_median, weighted_slope)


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


def _check_positive(name, value, allow_zero=False):
    if value is None:
        return
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        want = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} = {value!r}: must be a finite number {want}")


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
        weights = trapezoid_weights(t)
        centre = weighted_median(rate, weights)
        min_rate = NOISE_FACTOR * MAD * weighted_median(np.abs(rate - centre), weights)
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


def _candidates(rate, threshold, min_separation, t):
    """Spans where the stress falls faster than ``threshold`` [MPa/s].

    Each run of rate < -threshold is widened to the neighbouring samples where rate >= 0
    (the stress stops falling); runs sharing a span, or closer than ``min_separation`` s,
    are merged. Returns index arrays (i0, rs, re, i1): span start, first and last fast
    sample, span end.
    """
    starts, ends = runs(rate < -threshold)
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
    s = time_slice(t, lo, t[rs[k]] + w)
    top = s.start + int(np.argmax(back[s]))
    s = time_slice(t, t[top], t[rs[k]] + w)
    hits = np.flatnonzero(tau[s] >= back[top] - tol)
    on = s.start + int(hits[-1]) if hits.size else top
    hi = t[i1[k]] + margin
    if k + 1 < i0.size:
        hi = min(hi, t[i0[k + 1]])
    s = time_slice(t, max(t[re[k]] - w, t[on]), hi)
    bottom = s.start + int(np.argmin(fwd[s]))
    s = time_slice(t, max(t[re[k]] - w, t[on]), t[bottom])
    hits = np.flatnonzero(tau[s] <= fwd[bottom] + tol)
    end = s.start + int(hits[0]) if hits.size else bottom
    return on, end


def _fast_rise(t, rate, weights, lo, hi, fast):
    """Largest stress gain [MPa] of one fast rise (stress rate above ``fast`` [MPa/s])
    inside [lo, hi] s. Single rises, not their sum, so that noise does not add up."""
    s = time_slice(t, lo, hi)
    r = rate[s]
    starts, ends = runs(r > fast)
    if starts.size == 0:
        return 0.0
    gain = np.concatenate(([0.0], np.cumsum(r * weights[s])))
    return float(np.max(gain[ends + 1] - gain[starts]))


def _slip_signal(table, tau, stiffness):
    """(slip-like displacement [µm] or None, description, derivable rate?) for a table.

    Order of preference: ``slip`` (plastic slip, integrated state), ``ec_disp``
    (elastically corrected displacement), ``lp_disp - shear_stress/stiffness`` when a
    stiffness [MPa/µm] is given, ``lp_disp`` (load point, no correction, no slip rate).
    """
    slip = column(table, "slip")
    if slip is not None:
        return slip, "slip (plastic slip across the shear zone, from the table)", True
    ec = column(table, "ec_disp")
    if ec is not None:
        return ec, "ec_disp (elastically corrected displacement, from the table)", True
    lp = column(table, "lp_disp")
    if lp is not None and stiffness is not None:
        return (lp - tau / stiffness,
                f"lp_disp - shear_stress/stiffness (elastic correction, stiffness {stiffness:g} MPa/µm)",
                True)
    if lp is not None:
        return lp, "lp_disp (load-point displacement, not elastically corrected)", False
    return None, "none (no slip, ec_disp or lp_disp column)", False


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
    stress = Integral(t, tau)
    _check_positive("smooth", smooth)
    w = SAMPLES_PER_WINDOW * _fine_interval(t) if smooth is None else float(smooth)
    back, fwd, rate = smoothed(t, stress, w)
    cfg = _resolve_settings(t, tau, rate, smooth=w, min_drop=min_drop, min_mu_drop=min_mu_drop,
                            min_rate=min_rate, min_duration=min_duration,
                            min_separation=min_separation, glitch_window=glitch_window,
                            glitch_fraction=glitch_fraction, slope_window=slope_window,
                            stiffness=stiffness)
    threshold = cfg.min_rate
    if min_rate is None:  # also above the local rate noise (sampling varies along a record)
        threshold = np.maximum(threshold, NOISE_FACTOR * rate_noise(t, cfg.noise, w))
    i0, rs, re, i1 = _candidates(rate, threshold, cfg.min_separation, t)
    mu = column(table, "mu")
    sn = column(table, "normal_stress")
    if mu is None and sn is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            mu = tau / sn
    weights = trapezoid_weights(t)
    mu_i = None
    if cfg.min_mu_drop is not None:
        if mu is None:
            raise DataError("min_mu_drop needs a 'mu' or 'normal_stress' column in the table")
        mu_i = Integral(t, finite_or_fill(mu, 0.0))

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
        mu_i = Integral(t, finite_or_fill(mu, 0.0))
        cols["mu_peak"] = before(mu_i)
        cols["mu_drop"] = cols["mu_peak"] - after(mu_i)
    h = column(table, "layer_thickness")
    if h is not None:
        h_i = Integral(t, finite_or_fill(h, 0.0))
        h_on, h_end = before(h_i), after(h_i)
        cols["thickness_drop"] = h_on - h_end
        prev_end = np.concatenate(([np.nan], h_end[:-1]))
        cols["dilation_before"] = h_on - prev_end
    slip, slip_source, has_rate = _slip_signal(table, tau, cfg.stiffness)
    aseismic = math.nan
    if slip is not None:
        slip_i = Integral(t, finite_or_fill(slip, 0.0))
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
        s = time_slice(t, a, b)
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
    return np.array([weighted_slope(t, tau, weights, a + lo * d, a + hi * d)
                     for a, d in zip(start, span)], dtype=float)


def _aseismic_fraction(table, t, slip_i, t_on, t_end, w):
    """Slip during the sticks between events / load-point displacement over them [-].

    Counts only complete sticks (from the end of one event to the onset of the next);
    NaN with fewer than two events or without ``lp_disp``.
    """
    lp = column(table, "lp_disp")
    if lp is None or t_on.size < 2:
        return math.nan
    lp_i = Integral(t, finite_or_fill(lp, 0.0))
    a, b = t_end[:-1], t_on[1:]
    creep = np.sum(slip_i.mean(b - w, b) - slip_i.mean(a, a + w))
    load = np.sum(lp_i.mean(b - w, b) - lp_i.mean(a, a + w))
    return float(creep / load) if load > 0 else math.nan


# --------------------------------------------------------------------------- catalogues


