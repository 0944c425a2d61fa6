"""The slip-event detector: one detector for lab logs and simulations.

The detector works on any tidy table with ``time`` [s] and ``shear_stress`` [MPa] (and uses
``mu``, ``normal_stress``, ``layer_thickness``, ``lp_disp``, ``slip``, ``ec_disp`` where
present), so lab records and ``stzlab simulate`` output are catalogued by the same code.
Candidates come from :mod:`stzlab.events.scan` (multi-scale, defaults derived from the
record: noise, sampling, stick loading rate); the thresholds here only select among them,
so loosening one never removes an event. Every setting is in physical units (s, MPa,
MPa/s), never in samples. Algorithm, defaults, streaming contract and columns:
``docs/events.md``.
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError
from . import scan
from .catalogue import CATALOG_COLUMNS, make_catalogue
from .signal import Integral, column, finite_or_fill, time_slice, trapezoid_weights, weighted_slope


#: Defaults that are not derived from the record (docs/events.md §Defaults).
SAMPLES_PER_WINDOW = 10  # per-event values of other columns: means over 10 finest intervals
GLITCH_WINDOW = scan.GLITCH_WINDOW  # s; longest instrument glitch we reject (p655: 1.2 s)
GLITCH_FRACTION = scan.GLITCH_FRACTION  # a fast rise >= half the drop next to it marks a glitch
SLOPE_WINDOW = (0.25, 0.75)  # loading slope fitted over the central half of the stick
RATE_SPREADS = 3.0  # default min_rate: at least 3 x the spread of the stick stress rate
MU_IMPLAUSIBLE = 50.0  # median shear/normal above this: the normal stress is not a stress
SLOW_RATIO = 5.0  # an event falling on average < 5 x faster than the stick loads is "slow"


@dataclasses.dataclass(frozen=True)
class Settings:
    """Effective detector settings for one record, after defaults were resolved.

    smooth [s], min_drop [MPa], min_mu_drop [-] (None = not used), min_rate [MPa/s],
    min_duration, max_duration [s], min_separation [s], glitch_window [s], glitch_fraction [-],
    slope_window (fractions of the stick interval), noise [MPa] (per-sample noise sigma),
    stiffness [MPa/µm] (None = no elastic correction), loading_rate [MPa/s] (stick-phase
    stress rate), fine_interval [s], reach [s] (farthest any decision about an event
    looks: the overlap a chunked run needs).
    """

    smooth: float
    min_drop: float
    min_mu_drop: object
    min_rate: float
    min_duration: float
    max_duration: float
    min_separation: float
    glitch_window: float
    glitch_fraction: float
    slope_window: tuple
    noise: float
    stiffness: object
    loading_rate: float
    fine_interval: float
    reach: float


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
    absurd = scan.check_absurd(t, tau)
    if absurd is not None:
        row, value, count, lo, hi = absurd
        raise DataError(f"row {row}, column 'shear_stress': {value:.6g} MPa is absurdly far "
                        f"outside the record ({lo:.6g} to {hi:.6g} MPa for 99.8 % of it; "
                        f"{count} such row(s)); remove or repair the row (a logging spike?)")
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


def _resolve_settings(base, *, smooth=None, min_drop=None, min_mu_drop=None, min_rate=None,
                      min_duration=0.0, max_duration=scan.MAX_DURATION, min_separation=0.0, glitch_window=GLITCH_WINDOW,
                      glitch_fraction=GLITCH_FRACTION, slope_window=SLOPE_WINDOW,
                      stiffness=None):
    """Effective :class:`Settings` from the record defaults ``base`` (scan.Defaults); a
    setting of None means 'derive it' (docs/events.md §Defaults): smooth = 10 finest
    intervals; min_drop = max(10 sigma, 1 % of the stress range); max_duration = 8 s; min_rate = max(stick loading rate, 3 x the spread of
    the stick stress rate)."""
    for name, value in (("smooth", smooth), ("min_drop", min_drop), ("min_mu_drop", min_mu_drop),
                        ("min_rate", min_rate), ("glitch_window", glitch_window),
                        ("max_duration", max_duration),
                        ("stiffness", stiffness)):
        _check_positive(name, value)
    _check_positive("min_duration", min_duration, allow_zero=True)
    _check_positive("min_separation", min_separation, allow_zero=True)
    if not (isinstance(glitch_fraction, (int, float)) and math.isfinite(glitch_fraction) and glitch_fraction > 0):
        raise ParameterError(f"glitch_fraction = {glitch_fraction!r}: must be a finite number > 0")
    lo, hi = slope_window
    if not 0 <= lo < hi <= 1:
        raise ParameterError(f"slope_window = {slope_window!r}: need 0 <= start < end <= 1 "
                             f"(fractions of the stick interval)")
    if min_rate is None:
        min_rate = max(base.loading_rate, RATE_SPREADS * base.rate_spread)
    return Settings(
        smooth=SAMPLES_PER_WINDOW * base.fine_interval if smooth is None else float(smooth),
        min_drop=(max(scan.DROP_SIGMAS * base.noise, scan.DROP_FRACTION * base.stress_level)
                  if min_drop is None else float(min_drop)),
        min_mu_drop=None if min_mu_drop is None else float(min_mu_drop),
        min_rate=float(min_rate),
        min_duration=float(min_duration),
        max_duration=float(max_duration),
        min_separation=float(min_separation or 0.0),
        glitch_window=float(glitch_window),
        glitch_fraction=float(glitch_fraction),
        slope_window=(float(lo), float(hi)),
        noise=base.noise,
        stiffness=None if stiffness is None else float(stiffness),
        loading_rate=base.loading_rate,
        fine_interval=base.fine_interval,
        reach=base.reach + float(glitch_window) - scan.GLITCH_WINDOW,
    )


def _friction(table, tau):
    """(mu or None, normal stress or None, warnings): ``mu`` from the table, else
    shear_stress / normal_stress. A normal stress <= 0 is an error (friction would be
    meaningless); one implausible by orders of magnitude (median friction outside 0-50)
    gives no mu and a warning."""
    mu = column(table, "mu")
    sn = column(table, "normal_stress")
    notes = []
    if mu is not None or sn is None:
        return mu, sn, notes
    bad = np.flatnonzero(~(sn > 0))
    if bad.size > 0.5 * sn.size:
        raise DataError(f"row {bad[0]}, column 'normal_stress': {sn[bad[0]]!r} MPa is not > 0 "
                        f"(in {bad.size} of {sn.size} rows), so friction cannot be derived; give "
                        f"the applied normal stress (CLI: --normal-stress MPA) or drop the column")
    if bad.size:
        notes.append(f"normal_stress <= 0 in {bad.size} rows (first row {bad[0]}): mu is NaN there")
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(sn > 0, tau / sn, np.nan)
    med = float(np.nanmedian(mu))
    if not 0 <= med <= MU_IMPLAUSIBLE:
        notes.append(f"friction shear_stress/normal_stress has median {med:.3g}: the "
                     f"normal-stress column is not the applied stress in MPa; mu omitted "
                     f"(CLI: give --normal-stress MPA)")
        return None, None, notes
    return mu, sn, notes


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
           max_duration=scan.MAX_DURATION, min_separation=0.0, smooth=None, glitch_window=GLITCH_WINDOW,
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
        Smallest mean rate of fall, stress_drop / duration [MPa/s]; default the stick-phase
        loading rate of the record (a slip falls faster than the stick loads).
    min_duration, max_duration : float
        Shortest and longest event kept [s]; default 0 and 8 s (a slow relaxation over
        many seconds, e.g. after a velocity step down, is not a slip).
    min_separation : float
        Accepted events closer than this (end to next onset) are one event [s]; default 0.
    smooth : float
        Averaging window [s] of the per-event values of other columns (mu, thickness,
        slip); default 10 x the finest sampling interval. The detection does not use it.
    glitch_window, glitch_fraction : float
        A drop with a fast rise of >= glitch_fraction x its size within glitch_window s
        before its onset or after its end is an instrument glitch, not an event.
    slope_window : (float, float)
        Part of the stick interval (fractions) over which ``loading_slope`` is fitted.
    stiffness : float
        Apparatus stiffness [MPa/µm] for elastically corrected slip from ``lp_disp``.

    Thresholds only select among candidates found independently of them, so loosening
    min_drop, min_mu_drop, min_rate, min_duration, glitch_fraction or min_separation
    never removes an event (docs/events.md §Monotone thresholds).

    Returns
    -------
    pandas.DataFrame
        One row per event, columns :data:`CATALOG_COLUMNS`; ``attrs`` holds ``units``,
        ``settings`` (effective values), ``slip_source``, ``normal_stress`` [MPa] (median
        of the record), ``aseismic_fraction``, ``record_duration`` [s] and ``source``. No
        events is a valid answer (an empty catalogue).
    """
    t, tau = _time_and_stress(table)
    mu, sn, notes = _friction(table, tau)
    base = scan.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
    cfg = _resolve_settings(base, smooth=smooth, min_drop=min_drop, min_mu_drop=min_mu_drop,
                            min_rate=min_rate, min_duration=min_duration,
                            max_duration=max_duration,
                            min_separation=min_separation, glitch_window=glitch_window,
                            glitch_fraction=glitch_fraction, slope_window=slope_window,
                            stiffness=stiffness)
    if cfg.min_mu_drop is not None and mu is None:
        raise DataError("min_mu_drop needs a 'mu' or 'normal_stress' column in the table")

    def fast_rise(drop, duration):
        return max(scan.GLITCH_RATE_FRACTION * drop / max(duration, base.fine_interval),
                   scan.GLITCH_LOADING * base.loading_rate)

    on, end, peak, trough, rise = scan.find(t, tau, base, fast_rise, cfg.glitch_window)
    rise = _less_normal_steps(t, rise, on, end, mu, sn, cfg.glitch_window)
    keep = _accept(t, on, end, peak - trough, rise, mu, cfg)
    on, end, peak, trough = _merge(t, on[keep], end[keep], peak[keep], trough[keep],
                                   cfg.min_separation)
    cat = _catalogue(table, t, tau, peak, trough, on, end, mu, sn, cfg)
    cat.attrs["warnings"] = notes
    return cat


def _accept(t, on, end, drop, rise, mu, cfg):
    """Boolean mask of the candidates passing every threshold (each on its own values)."""
    duration = t[end] - t[on]
    ok = (drop >= cfg.min_drop) & (duration >= cfg.min_duration) & (end > on)
    ok &= duration <= cfg.max_duration
    with np.errstate(divide="ignore", invalid="ignore"):
        ok &= drop >= cfg.min_rate * duration
    ok &= rise < cfg.glitch_fraction * drop
    if cfg.min_mu_drop is not None:
        mu_i = Integral(t, finite_or_fill(mu, 0.0))
        w = cfg.smooth
        mdrop = mu_i.mean(t[on] - w, t[on]) - mu_i.mean(t[end], t[end] + w)
        ok &= mdrop >= cfg.min_mu_drop
    return ok


def _less_normal_steps(t, rise, on, end, mu, sn, window):
    """Glitch rises [MPa] less the part a normal-stress change explains (median friction x
    the normal-stress change over the glitch window before the onset or after the end): a
    shear-stress rise that follows a normal-stress step is loading, not an instrument
    glitch."""
    if sn is None or mu is None or on.size == 0:
        return rise
    friction = float(np.nanmedian(mu))
    before = np.abs(np.interp(t[on], t, sn) - np.interp(t[on] - window, t, sn))
    after = np.abs(np.interp(t[end] + window, t, sn) - np.interp(t[end], t, sn))
    return np.maximum(rise - friction * np.maximum(before, after), 0.0)


def _merge(t, on, end, peak, trough, gap):
    """Events whose end and the next onset are closer than ``gap`` s become one (first
    onset and peak, last end and trough)."""
    if on.size < 2 or gap <= 0:
        return on, end, peak, trough
    new = np.concatenate(([True], t[on[1:]] - t[end[:-1]] >= gap))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:], [on.size])) - 1
    return on[first], end[last], peak[first], trough[last]


def _catalogue(table, t, tau, peak, trough, on, end, mu, sn, cfg):
    """Catalogue DataFrame for events with onset/end sample indices ``on``/``end`` and
    stress levels ``peak``/``trough`` [MPa]."""
    w = cfg.smooth
    weights = trapezoid_weights(t)
    t_on, t_end = t[on], t[end]

    def before(signal):  # one-sided mean over the window ending at the onset
        return signal.mean(t_on - w, t_on)

    def after(signal):  # one-sided mean over the window starting at the end
        return signal.mean(t_end, t_end + w)

    cols = {"t_onset": t_on, "t_end": t_end,
            "shear_stress_peak": peak, "shear_stress_trough": trough}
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
        if name not in ("duration", "stress_drop", "recurrence", "fall_rate", "event_class"):
            cols.setdefault(name, nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (peak - trough) / (t_end - t_on) / cfg.loading_rate
    cols["event_class"] = np.where(ratio < SLOW_RATIO, "slow", "fast")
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


