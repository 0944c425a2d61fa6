"""Statistics of event catalogues: the one implementation of every catalogue statistic.

Per-record summaries, the transient rule (which events count as "late"), recurrence and
its coefficient of variation (sample standard deviation, ddof = 1), drops, loading slopes,
stick phases and group statistics over records (the paper's Fig. 8).
"""

import math
import sys

import numpy as np

from ..errors import DataError
from ..units import COLUMNS
from .catalogue import CATALOG_COLUMNS, CatalogueMeta, catalogue_meta, plain, records, with_catalogue_meta
from .columns import Columns
from .definitions import mu_trough, stick_window
from .settings import JSON_KEYS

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


def _require_catalogue(catalogue, what):
    """DataError unless ``catalogue`` is a DataFrame with the catalogue's columns (a record
    given by mistake names what it lacks and what to run first). ``stzlab events`` hands
    over its catalogue as :class:`~stzlab.events.columns.Columns` (no pandas)."""
    if not isinstance(catalogue, Columns) and not _is_frame(catalogue):
        raise DataError(
            f"{what} needs an event catalogue (a DataFrame from stzlab.events.detect), got {type(catalogue).__name__}"
        )
    missing = [
        c for c in ("recurrence", "stress_drop", "thickness_drop", "mu_peak", "mu_drop") if c not in catalogue.columns
    ]
    if missing:
        raise DataError(
            f"{what} needs an event catalogue; this table lacks {missing} (columns "
            f"{list(catalogue.columns)[:8]}): is it a record? run stzlab.events.detect on it first"
        )


def _is_frame(table):
    """True for a pandas DataFrame (pandas not imported unless it is already: a DataFrame
    cannot exist without it)."""
    pd = sys.modules.get("pandas")
    return pd is not None and isinstance(table, pd.DataFrame)


def finite_mean(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else math.nan


def finite_std(values):
    """Sample standard deviation (ddof=1); NaN for fewer than two values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1)) if v.size > 1 else math.nan


def cv(values):
    """Coefficient of variation std (ddof=1) / mean; NaN for fewer than two values."""
    m, s = finite_mean(values), finite_std(values)
    return s / m if m and math.isfinite(s) else math.nan


def summarize(catalogue):
    """Summary statistics of one record's catalogue, keys :data:`SUMMARY_KEYS`.

    Means and sample standard deviations (ddof=1) over the events where the value is
    defined; ``recurrence_cv`` = std/mean; ``mu_trough_mean`` = mean(mu_peak - mu_drop);
    ``aseismic_fraction`` comes from the catalogue's ``CatalogueMeta`` (set by :func:`detect`).

    Parameters
    ----------
    catalogue : pandas.DataFrame
        A catalogue of ``detect`` (or ``native_catalogue``), schema ``CATALOG_COLUMNS``.

    Returns
    -------
    dict
        {key of ``SUMMARY_KEYS``: value} in the catalogue's units (s, MPa, µm, -); NaN
        where no event defines the value.
    """
    _require_catalogue(catalogue, "summarize")
    return {
        "n_events": int(len(catalogue)),
        "recurrence_mean": finite_mean(catalogue["recurrence"]),
        "recurrence_std": finite_std(catalogue["recurrence"]),
        "recurrence_cv": cv(catalogue["recurrence"]),
        "stress_drop_mean": finite_mean(catalogue["stress_drop"]),
        "stress_drop_std": finite_std(catalogue["stress_drop"]),
        "thickness_drop_mean": finite_mean(catalogue["thickness_drop"]),
        "mu_peak_mean": finite_mean(catalogue["mu_peak"]),
        "mu_trough_mean": finite_mean(mu_trough(catalogue["mu_peak"], catalogue["mu_drop"])),
        "aseismic_fraction": float(catalogue_meta(catalogue).aseismic_fraction),
    }


#: the detection settings a catalogue's JSON shows (docs/events.md §Defaults; lab units)
SETTINGS_KEYS = JSON_KEYS


def to_json_dict(catalogue):
    """``{"summary": {...}, "settings": {...}, "events": [{...}, ...]}`` with NaN rendered as
    None (null); settings are those the detection used (defaults derived from the record
    included), so a reader can see why an event was or was not kept."""
    settings = catalogue_meta(catalogue).settings or {}
    return {
        "summary": {k: plain(v) for k, v in summarize(catalogue).items()},
        "settings": {
            k: (list(map(plain, settings[k])) if isinstance(settings[k], tuple | list) else plain(settings[k]))
            for k in SETTINGS_KEYS
            if k in settings
        },
        "events": records(catalogue[list(CATALOG_COLUMNS)]),
    }


#: Columns of :func:`group_statistics` besides the grouping key.
GROUP_COLUMNS = (
    "n_records",
    "n_events",
    "recurrence_mean",
    "recurrence_std",
    "recurrence_cv",
    "stress_drop_mean",
    "stress_drop_std",
)


def group_statistics(catalogues, by="normal_stress", resolution=0.1):
    """Recurrence and stress drop per value of a record property (the paper's Fig. 8).

    catalogues : iterable of catalogue DataFrames, each with a ``by`` value in its ``CatalogueMeta`` (``detect``
        stores the record's median ``normal_stress`` [MPa]).
    resolution : records whose ``by`` values round to the same multiple of this are one
        group (0.1 MPa default); None = exact values.
    Events are pooled over the records of a group (each recurrence is measured within its
    own record). Returns a DataFrame with column ``by`` and :data:`GROUP_COLUMNS`.
    """
    groups = {}
    for i, cat in enumerate(catalogues):
        key = catalogue_meta(cat).value_of(by)
        if key is None or not np.isfinite(key):
            src = catalogue_meta(cat).source or f"catalogue {i}"
            raise DataError(f"{src}: no {by!r} value to group by (the table needs a {by!r} column)")
        if resolution:
            key = round(round(float(key) / resolution) * resolution, 10)
        groups.setdefault(key, []).append(cat)
    rows = []
    for key in sorted(groups):
        cats = groups[key]
        rec = np.concatenate([np.asarray(c["recurrence"], dtype=float) for c in cats])
        drop = np.concatenate([np.asarray(c["stress_drop"], dtype=float) for c in cats])
        rows.append(
            {
                by: key,
                "n_records": len(cats),
                "n_events": int(sum(len(c) for c in cats)),
                "recurrence_mean": finite_mean(rec),
                "recurrence_std": finite_std(rec),
                "recurrence_cv": cv(rec),
                "stress_drop_mean": finite_mean(drop),
                "stress_drop_std": finite_std(drop),
            }
        )
    import pandas as pd

    out = pd.DataFrame(rows, columns=[by, *GROUP_COLUMNS])
    units = {
        by: COLUMNS.get(by, ""),
        "recurrence_mean": "s",
        "recurrence_std": "s",
        "stress_drop_mean": "MPa",
        "stress_drop_std": "MPa",
    }
    return with_catalogue_meta(out, CatalogueMeta(units=units))


# ------------------------------------------------------------------ the transient rule


def late(catalogue):
    """The events after the first: the first event ends the loading from the initial state
    (not a stick phase), so it is a transient in every record (docs/events.md §Statistics).
    The one rule for "late events" in scenes, calibration, sweeps and fits."""
    return catalogue.iloc[1:]


#: keys of :func:`late_statistics`
LATE_KEYS = (
    "n_events",
    "n_late",
    "recurrence",
    "recurrence_cv",
    "stress_drop",
    "stress_drop_cv",
    "mu_drop",
    "mu_drop_cv",
    "mu_peak",
    "mu_trough",
    "thickness_drop",
    "dilation_fraction",
)


def late_statistics(catalogue):
    """Statistics over the late events (:func:`late`) of one record's catalogue.

    n_events (all), n_late; means of recurrence [s], stress_drop [MPa], mu_drop, mu_peak,
    mu_trough (= mu_peak - mu_drop), thickness_drop [µm]; their coefficients of variation
    (ddof = 1); dilation_fraction = share of the late stick phases over which the layer
    dilated (dilation_before > 0; chi rises over the stick, eq (18)). NaN where undefined.
    """
    lc = late(catalogue)
    dil = lc["dilation_before"].to_numpy(float)
    dil = dil[np.isfinite(dil)]
    return {
        "n_events": int(len(catalogue)),
        "n_late": int(len(lc)),
        "recurrence": finite_mean(lc["recurrence"]),
        "recurrence_cv": cv(lc["recurrence"]),
        "stress_drop": finite_mean(lc["stress_drop"]),
        "stress_drop_cv": cv(lc["stress_drop"]),
        "mu_drop": finite_mean(lc["mu_drop"]),
        "mu_drop_cv": cv(lc["mu_drop"]),
        "mu_peak": finite_mean(lc["mu_peak"]),
        "mu_trough": finite_mean(mu_trough(lc["mu_peak"], lc["mu_drop"])),
        "thickness_drop": finite_mean(lc["thickness_drop"]),
        "dilation_fraction": float(np.mean(dil > 0)) if dil.size else math.nan,
    }


def stick_mask(time, catalogue):
    """True at the times [s] inside a stick phase after the first event: after the end of
    event k and before the onset of event k+1."""
    t = np.asarray(time, dtype=float)
    mask = np.zeros(t.size, dtype=bool)
    ends, onsets = catalogue["t_end"].to_numpy(float), catalogue["t_onset"].to_numpy(float)
    for end, nxt in zip(ends[:-1], onsets[1:]):
        lo, hi = np.searchsorted(t, end, side="right"), np.searchsorted(t, nxt, side="left")
        mask[lo:hi] = True
    return mask


#: share of the time to the first onset over which the initial loading slope is fitted
INITIAL_SLOPE_FRACTION = 0.2


def _slope(t, y):
    return float(np.polyfit(t, y, 1)[0]) if t.size >= 3 else math.nan


def loading_slopes(time, stress, catalogue):
    """(initial, stick) loading slopes of the shear stress [MPa/s]: the initial one over the
    first 20 % of the time to the first onset, the stick one the median over the late stick
    phases of a line fitted to their central half (``definitions.stick_window``). NaN where there is no such phase."""
    t, s = np.asarray(time, dtype=float), np.asarray(stress, dtype=float)
    if not len(catalogue):
        return math.nan, math.nan
    t1 = float(catalogue["t_onset"].iloc[0])
    first = t <= t[0] + INITIAL_SLOPE_FRACTION * (t1 - t[0])
    stick = []
    for lo, hi in zip(*stick_window(catalogue["t_end"].to_numpy(float)[:-1], catalogue["t_onset"].to_numpy(float)[1:])):
        m = (t > lo) & (t < hi)
        stick.append(_slope(t[m], s[m]))
    stick = [x for x in stick if math.isfinite(x)]
    return _slope(t[first], s[first]), float(np.median(stick)) if stick else math.nan


def recurrence_slope(normal_stress, recurrence):
    """Least-squares slope [s/MPa] of mean recurrence [s] against normal stress [MPa] over
    the finite points; NaN for fewer than two (the paper's Fig 8 trend)."""
    p, r = np.asarray(normal_stress, dtype=float), np.asarray(recurrence, dtype=float)
    ok = np.isfinite(p) & np.isfinite(r)
    return float(np.polyfit(p[ok], r[ok], 1)[0]) if ok.sum() >= 2 else math.nan
