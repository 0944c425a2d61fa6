"""Per-event values of a record's other columns (friction, thickness, slip, loading slope),
computed window by window so a record of any length is catalogued in bounded memory.

Everything an event needs lies within the averaging window ``smooth`` of its onset and end,
except its loading slope, a weighted least-squares fit over the middle of the stick before
it (:func:`stzlab.events.definitions.stick_window`): that fit is made of sums (:func:`slope_sums`), over one window or added across the
chunks a long stick spans, and solved once (:func:`slopes_from_sums`). Units: s, MPa, µm.
"""

import functools
import math

import numpy as np

from . import definitions as D
from .signal import Integral, finite_or_fill, time_slice, trapezoid_weights_of

SLOW_RATIO = 5.0  # an event falling on average < 5 x faster than the stick loads is "slow"

#: local values of one event, the pieces the catalogue is assembled from
LOCAL = (
    "mu_before",
    "mu_after",
    "h_before",
    "h_after",
    "slip_before",
    "slip_after",
    "peak_slip_rate",
    "lp_before",
    "lp_after",
    "tau_before",
    "tau_after",
    "gap_in_drop",
)


def slip_signal(names, stiffness):
    """(how to form slip-like displacement [µm] or None, description, derivable rate?).

    Order of preference: ``slip`` (plastic slip, integrated state), ``ec_disp``
    (elastically corrected displacement), ``lp_disp - shear_stress/stiffness`` when a
    stiffness [MPa/µm] is given, ``lp_disp`` (load point, no correction, no slip rate).
    """
    if "slip" in names:
        return "slip", "slip (plastic slip across the shear zone, from the table)", True
    if "ec_disp" in names:
        return "ec_disp", "ec_disp (elastically corrected displacement, from the table)", True
    if "lp_disp" in names and stiffness is not None:
        return (
            "lp_corrected",
            f"lp_disp - shear_stress/stiffness (elastic correction, stiffness {stiffness:g} MPa/µm)",
            True,
        )
    if "lp_disp" in names:
        return "lp_disp", "lp_disp (load-point displacement, not elastically corrected)", False
    return None, "none (no slip, ec_disp or lp_disp column)", False


def friction(win, kind, rows=slice(None)):
    """Friction [-] at the window's rows ``rows`` (``kind`` as stream.Plan.friction): the
    ``mu`` column ("mu"), shear/normal stress where the normal stress is > 0 and NaN
    elsewhere ("ratio"), or None (no friction)."""
    if kind == "mu":
        return win["mu"][rows]
    if kind == "ratio":
        sn = win["normal_stress"][rows]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(sn > 0, win["shear_stress"][rows] / sn, np.nan)
    return None


def _signals(win, friction_kind, cfg, slip_kind):
    """{key: rows -> array} of the signals with local values (mu, h, slip, lp), formed on
    just the rows asked for (elementwise, so the numbers of the whole window's arrays)."""
    signals = {}
    if friction_kind is not None:  # friction, and the shear stress it is scaled to levels by
        signals["mu"] = functools.partial(friction, win, friction_kind)
        signals["tau"] = win["shear_stress"].__getitem__
    if "layer_thickness" in win:
        signals["h"] = win["layer_thickness"].__getitem__
    if slip_kind == "lp_corrected":
        signals["slip"] = lambda rows: win["lp_disp"][rows] - win["shear_stress"][rows] / cfg.stiffness
    elif slip_kind is not None:
        signals["slip"] = win[slip_kind].__getitem__
    if "lp_disp" in win:
        signals["lp"] = win["lp_disp"].__getitem__
    return signals


def local_values(win, on, end, friction_kind, cfg, slip_kind):
    """{name in LOCAL: array} for the events with onset/end sample indices ``on``/``end``
    inside window ``win`` (dict of arrays, time first); ``friction_kind`` as
    stream.Plan.friction. One-sided means over ``cfg.smooth`` s before the onset and after
    the end, from each event's own rows (so a value does not depend on where a chunk
    begins)."""
    t, w = win["time"], cfg.smooth
    out = {name: np.full(on.size, np.nan) for name in LOCAL}
    signals = _signals(win, friction_kind, cfg, slip_kind)
    for k in range(on.size):
        a = max(int(np.searchsorted(t, t[on[k]] - w, side="right")) - 1, 0)
        b = min(int(np.searchsorted(t, t[end[k]] + w, side="left")) + 1, t.size)
        ts = t[a:b]
        t_on, t_end = t[on[k]], t[end[k]]
        out["gap_in_drop"][k] = D.gap_in_drop(t, on[k], end[k])
        for key, rows_of in signals.items():
            ig = Integral(ts, finite_or_fill(rows_of(slice(a, b)), 0.0))
            # both one-sided means in one call (elementwise: the numbers of two calls)
            out[f"{key}_before"][k], out[f"{key}_after"][k] = ig.mean(
                np.array([t_on - w, t_end]), np.array([t_on, t_end + w])
            )
            if key == "slip":
                out["peak_slip_rate"][k] = _peak_rate(ts, ig, t_on, t_end, w)
    return out


def _peak_rate(t, slip_i, t_on, t_end, w):
    """Largest slip rate [µm/s] during one event (triangle-smoothed derivative, window w)."""
    tt = t[time_slice(t, t_on, t_end)]
    if tt.size == 0:
        return np.nan
    centres = (np.minimum(tt + w, t[-1]) - np.maximum(tt - w, t[0])) / 2
    return float(np.max((slip_i.mean(tt, tt + w) - slip_i.mean(tt - w, tt)) / centres))


def slope_sums(t, tau, lo, hi, rows=None):
    """Sums (count, sum w, sum w x, sum w x^2, sum w y, sum w x y) with x = t - lo, over the
    samples of (t, tau) among ``rows`` (a, b) (default all) with lo <= t <= hi, for each
    fit window (lo, hi) [s]; w the time each sample represents in t
    (signal.trapezoid_weights, from its neighbours). Shape (len(lo), 6)."""
    a, b = (0, len(t)) if rows is None else rows
    out = np.zeros((lo.size, 6))
    for k in range(lo.size):
        s = time_slice(t[a:b], lo[k], hi[k])
        if s.stop <= s.start:
            continue
        s = slice(a + s.start, a + s.stop)
        x, y, ww = t[s] - lo[k], tau[s], trapezoid_weights_of(t, s.start, s.stop)
        wx = ww * x
        out[k] = (s.stop - s.start, ww.sum(), wx.sum(), (wx * x).sum(), (ww * y).sum(), (wx * y).sum())
    return out


def slopes_from_sums(sums):
    """Weighted least-squares slopes [MPa/s] from :func:`slope_sums` (NaN for < 3 samples
    or no spread in time)."""
    n, s0, s1, s2, sy, sxy = sums.T
    with np.errstate(invalid="ignore", divide="ignore"):
        den = s0 * s2 - s1 * s1
        slope = (s0 * sxy - s1 * sy) / den
    return np.where((n >= 3) & (den > 0), slope, np.nan)


def aseismic_fraction(vals, has_rate):
    """Slip during the sticks between events / load-point displacement over them [-]:
    complete sticks only (end of one event to the onset of the next); NaN with fewer than
    two events, without a slip rate or without ``lp_disp``."""
    if not has_rate or vals["lp_before"].size < 2 or np.all(np.isnan(vals["lp_before"])):
        return math.nan
    creep = np.sum(vals["slip_before"][1:] - vals["slip_after"][:-1])
    load = np.sum(vals["lp_before"][1:] - vals["lp_after"][:-1])
    return float(creep / load) if load > 0 else math.nan


def assemble(plan, t_on, t_end, peak, trough, local, slope):
    """The catalogue (:class:`~stzlab.events.columns.Columns`; ``detect`` makes it a
    DataFrame) from the events' times [s], levels [MPa], local values
    (:data:`LOCAL`) and loading slopes [MPa/s] (see detect.detect); every value from its
    one definition in :mod:`stzlab.events.definitions`."""
    import dataclasses

    from .catalogue import catalogue_columns, with_catalogue_meta

    cols = {"t_end": t_end, "shear_stress_peak": peak, "shear_stress_trough": trough, "loading_slope": slope}
    if plan.friction is not None:  # at the peak and trough levels, as the stresses are
        mu_peak = D.friction_at(peak, local["mu_before"], local["tau_before"])
        mu_trough = D.friction_at(trough, local["mu_after"], local["tau_after"])
        cols["mu_peak"] = mu_peak
        cols["mu_drop"] = D.friction_drop(mu_peak, mu_trough)
    cols["thickness_drop"] = D.thickness_drop(local["h_before"], local["h_after"])
    cols["dilation_before"] = D.dilation_before(local["h_before"], local["h_after"])
    cols["slip"] = D.slip(local["slip_before"], local["slip_after"])
    if plan.has_rate:
        cols["peak_slip_rate"] = local["peak_slip_rate"]
    gap = local["gap_in_drop"]
    cols["gap_in_drop"] = gap
    cols["duration"] = np.where(gap > 0, np.nan, t_end - t_on)  # across a gap: not known
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (peak - trough) / cols["duration"] / plan.cfg.loading_rate
    cols["event_class"] = np.where(gap > 0, "unknown", np.where(ratio < SLOW_RATIO, "slow", "fast"))
    cat = catalogue_columns(t_on, **cols)
    return with_catalogue_meta(
        cat,
        settings=dataclasses.asdict(plan.cfg),
        slip_source=plan.slip_source,
        normal_stress=plan.normal_stress,
        aseismic_fraction=aseismic_fraction(local, plan.has_rate),
    )


def gap_warnings(catalogue, shown=5):
    """One warning (a list) naming the events whose drop spans a time gap (``gap_in_drop`` > 0,
    ``definitions.gap_in_drop``): their onset is the last sample before the gap, so it is
    only a lower bound, and their duration, fall rate and class are not known."""
    gap = np.asarray(catalogue["gap_in_drop"], dtype=float) if "gap_in_drop" in catalogue else np.zeros(0)
    hit = np.flatnonzero(gap > 0)
    if not hit.size:
        return []
    onset = np.asarray(catalogue["t_onset"], dtype=float)
    each = ", ".join(f"t = {onset[k]:.6g} s, {gap[k]:.3g} s" for k in hit[:shown]) + (
        ", ..." if hit.size > shown else ""
    )
    return [
        f"{hit.size} event(s) drop across a gap in the time column ({each}): the onset lies in the "
        "gap (t_onset is the sample before it); duration, fall_rate and event_class unknown (gap_in_drop)"
    ]
