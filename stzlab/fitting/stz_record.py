"""The record side of an STZ fit: its loading, the catalogue statistics it is fitted to (the
detector's catalogue under the user's DetectorSettings, one definition per value:
``events.definitions``) and its stacked cycle (``fitting.stz_waveform``), gathered in one
:class:`Record` (docs/rsf.md §6).
"""

import math
from typing import NamedTuple

import numpy as np

from .. import events
from ..errors import FitError
from . import stz_waveform

#: the model's output interval is the record's, but no finer than this [s] (a 1 kHz record
#: would make every trial a 300 000-row table; the detector's extrema move by < 1e-4 in mu)
MODEL_DT_MIN = 0.01
#: fewest late events a record and a trial model must have for their statistics to count
MIN_LATE = 3
#: largest friction a lab record can show (as stzlab.data.plausible): above it the normal-stress column is junk
MU_MAX = 5.0


def loading_of(table, normal_stress=None):
    """(velocity [µm/s], normal stress [MPa]) of a record from its lp_disp slope and median
    normal stress; ``normal_stress`` [MPa] overrides the record's column (a column that is not
    the applied stress, as some exports write)."""
    need = ("time", "shear_stress", "lp_disp") + (() if normal_stress is not None else ("normal_stress",))
    for col in need:
        if col not in table:
            raise FitError(
                f"the record needs a '{col}' column for an STZ fit"
                + (" (or give the normal stress, --normal-stress MPA)" if col == "normal_stress" else "")
            )
    t, x = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    v = np.polyfit(t, x, 1)[0]
    p = float(np.median(table["normal_stress"])) if normal_stress is None else float(normal_stress)
    if not (math.isfinite(v) and v > 0 and math.isfinite(p) and p > 0):
        raise FitError(
            f"the record's load-point velocity ({v:.3g} µm/s) and normal stress ({p:.3g} MPa) must be positive"
        )
    mu = float(np.median(np.abs(table["shear_stress"].to_numpy(float)))) / p
    if normal_stress is None and not mu <= MU_MAX:
        raise FitError(
            f"the record's normal_stress column (median {p:.4g} MPa) is not the applied stress: shear over "
            f"normal stress is {mu:.3g}; give the applied normal stress (--normal-stress MPA)"
        )
    return float(v), p


#: relative spread of the load-point velocity (first and last third of the record) or of the
#: normal stress (5-95 % range over the median) beyond which a record holds several loadings
LOADING_SPREAD = 0.1


def one_loading(table, normal_stress=None):
    """FitError when the record holds several velocities or normal stresses (:func:`_one_loading`)."""
    v, p = loading_of(table, normal_stress)
    normal = None if normal_stress is not None else table["normal_stress"].to_numpy(float)
    _one_loading(table["time"].to_numpy(float), table["lp_disp"].to_numpy(float), normal, v, p)


def _one_loading(t, x, normal, v, p):
    """FitError when the record holds several velocities or normal stresses: one STZ set
    fitted to one loading would be silently wrong there (fit each segment, ``--time``)."""
    n = len(t) // 3
    if n >= 10:
        parts = [np.polyfit(t[s], x[s], 1)[0] for s in (slice(0, n), slice(-n, None))]
        if max(abs(q - v) for q in parts) > LOADING_SPREAD * v:
            raise FitError(
                f"the record's load-point velocity changes ({parts[0]:.3g} µm/s at its start, "
                f"{parts[1]:.3g} µm/s at its end): fit one velocity at a time (--time START:END)"
            )
    if normal is not None:
        lo, hi = np.percentile(normal, [5, 95])
        if hi - lo > LOADING_SPREAD * p:
            raise FitError(
                f"the record's normal stress changes ({lo:.3g} to {hi:.3g} MPa): fit one normal stress at "
                "a time (--time START:END) or its plateaus jointly (--segment-by normal_stress)"
            )


#: fitted statistic -> (catalogue column it averages over the late events, floor of one
#: event's value as (absolute, relative to the mean)): no model error is added, the
#: resolution floors are the record's (:func:`event_statistics`)
STATISTICS = {
    "mu_drop": ("mu_drop", (0.0, 0.0)),
    "mu_peak": ("mu_peak", (0.0, 0.0)),
    "mu_trough": ("mu_trough", (0.0, 0.0)),
    "recurrence": ("recurrence", (0.0, 0.0)),
    "loading_rate": ("loading_slope", (0.0, 0.0)),
    "thickness_drop": ("thickness_drop", (0.5, 0.02)),
}
#: units of the statistics (lab units)
STATISTIC_UNITS = {
    "mu_drop": "",
    "mu_peak": "",
    "mu_trough": "",
    "recurrence": "s",
    "loading_rate": "MPa/s",
    "thickness_drop": "µm",
}


def per_event(cat):
    """{statistic: values over the late events} of a detector catalogue (NaNs dropped)."""
    late = events.late(cat)
    cols = {"mu_trough": events.definitions.mu_trough(late["mu_peak"], late["mu_drop"])}
    out = {}
    for key, (column, _) in STATISTICS.items():
        v = (cols[key] if key in cols else late[column]).to_numpy(float)
        out[key] = v[np.isfinite(v)]
    return out


def catalogue_statistics(cat, keys=None):
    """{statistic: mean over the late events} of a detector catalogue, for ``keys`` (default
    every statistic); None with fewer than :data:`MIN_LATE` late events."""
    if len(events.late(cat)) < MIN_LATE:
        return None
    values = per_event(cat)
    out = {k: float(np.mean(values[k])) if values[k].size else math.nan for k in (keys or STATISTICS)}
    return out


def event_statistics(cat, table, noise, p):
    """Record side: {statistic: mean} and {statistic: standard error} over the late events
    of the record's detector catalogue ``cat``; (None, None) with fewer than MIN_LATE.

    Standard errors are the record's standard error of the late-event mean (event-to-event
    scatter over sqrt(n)), floored by the record's resolution of one event over sqrt(n):
    dt / sqrt(6) for the recurrence (the difference of two onsets each read to a sampling
    interval dt, uniform), and for the friction levels noise [MPa] over p [MPa] (one sample's
    noise). No model error is added: a floor of 1-3 % of the mean was about 100 times the
    statistics' real scatter, so they carried no weight. The thickness drop (set after the fit,
    ``stz_objective.h1_of``) keeps its 0.5 µm / 2 % floor, and is used only when the record
    has a ``layer_thickness`` column.
    """
    means = catalogue_statistics(cat)
    if means is None:
        return None, None
    values = per_event(cat)
    dt = float(np.median(np.diff(table["time"].to_numpy(float))))
    resolution = {"recurrence": dt / math.sqrt(6.0), "mu_peak": noise / p}
    resolution["mu_trough"] = resolution["mu_drop"] = resolution["mu_peak"]
    keys = [k for k in STATISTICS if k != "thickness_drop" or "layer_thickness" in table]
    out_m, out_e = {}, {}
    for k in keys:
        v = values[k]
        if len(v) < 2 or not math.isfinite(means[k]):
            continue
        a, rel = STATISTICS[k][1]
        floor = max(a, rel * abs(means[k]), resolution.get(k, 0.0) / math.sqrt(len(v)))
        out_m[k] = means[k]
        out_e[k] = max(float(v.std(ddof=1) / math.sqrt(len(v))), floor)
    return out_m, out_e


class Record(NamedTuple):
    """What the objectives need of a record: its loading (velocity [µm/s], normal stress p [MPa]),
    samples (t [s], shear stress s [MPa]), its ``events.detect`` catalogue, the onset of its
    first event t_first [s], the noise sigma [MPa], the statistics (means, standard errors),
    the model's run length span [s] and output interval dt [s], the detector ``settings``
    (events.DetectorSettings: the same on both sides) and the stacked-cycle ``target``
    (``stz_waveform.Target``; None: the statistics alone are fitted)."""

    velocity: float
    p: float
    t: np.ndarray
    s: np.ndarray
    catalogue: object
    t_first: float
    sigma: float
    stats: dict
    errors: dict
    span: float
    dt: float
    settings: object = None
    target: object = None


def record_of(table, sigma=None, normal_stress=None, settings=None, waveform=False):
    """The :class:`Record` of a table; sigma [MPa] defaults to ``events.noise_level`` of the
    shear stress; ``normal_stress`` [MPa] replaces the record's normal-stress column;
    ``settings`` the detector's (events.DetectorSettings or None for its defaults: the
    catalogue ``stzlab events`` gives with the same options); ``waveform``: also stack the
    record's cycles (``stz_waveform.target_of``)."""
    velocity, p = loading_of(table, normal_stress)
    if normal_stress is not None:  # the applied stress, not the file's column (as stzlab.data.with_normal_stress)
        table = table.assign(normal_stress=p)
    t = table["time"].to_numpy(float)
    s = table["shear_stress"].to_numpy(float)
    settings = events.DetectorSettings.of(settings)
    catalogue = events.detect(table, settings)  # the record's events: alignment, statistics, cycles
    if len(catalogue) == 0:
        raise FitError(
            f"the record has no slip event (stzlab.events.detect finds none in {t[-1] - t[0]:.4g} s): "
            "an STZ fit needs a stick-slip record"
        )
    sigma = sigma or max(events.noise_level(t, s), 1e-6)
    stats, errs = event_statistics(catalogue, table, sigma, p)
    if stats is None:
        raise FitError(
            f"the record has {len(catalogue)} slip event(s); its event statistics need at least "
            f"{MIN_LATE + 1} (the first is a transient)"
        )
    one_loading(table, normal_stress)
    dt = max(float(np.median(np.diff(t))), MODEL_DT_MIN)
    rec_t = stats["recurrence"]
    # the first loading (from mu_init) to about the record's peak, then the record's events or 25 of them
    first = 1.5 * stats["mu_peak"] * p / stats["loading_rate"] if stats.get("loading_rate", 0) > 0 else 5 * rec_t
    span = min(first, 200.0) + min(float(t[-1] - t[0]), max(100.0, 25.0 * rec_t))
    target = None
    if waveform:  # stacked as the model is sampled (every dt s), like with like
        k = max(1, round(dt / float(np.median(np.diff(t)))))
        coarse = table if k == 1 else table.iloc[::k].reset_index(drop=True)
        coarse_cat = catalogue if k == 1 else events.detect(coarse, settings)
        target = stz_waveform.target_of(coarse, coarse_cat, rec_t, sigma, dt)
        if target is None:
            raise FitError(
                f"the record has fewer than {stz_waveform.MIN_CYCLES} whole late cycles to stack; fit "
                "a longer record or its statistics alone (--objective events)"
            )
    return Record(
        velocity, p, t, s, catalogue, float(catalogue.t_onset.iloc[0]), sigma, stats, errs, span, dt, settings, target
    )


def without_thickness(record):
    """``record`` without its thickness drop statistic (unchanged when it has none)."""
    if "thickness_drop" not in record.stats:
        return record
    keep = {k: v for k, v in record.stats.items() if k != "thickness_drop"}
    return record._replace(stats=keep, errors={k: record.errors[k] for k in keep})


class JointRecord(NamedTuple):
    """A record with several loadings fitted jointly (``fitting.stz_segments``): one
    :class:`Record` per used segment (``records``), its ``labels``, and the reference segment
    ``main`` (the one with the most residuals: its loading, statistics and slip character
    stand for the record in the announcement and the comparison blocks)."""

    records: tuple
    labels: tuple
    main: int

    @property
    def reference(self):
        return self.records[self.main]

    def __getattr__(self, name):  # velocity, p, stats, sigma, span, ...: the reference segment's
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.records[self.main], name)

    def each(self, func):
        """This joint record with ``func`` applied to every segment's Record."""
        return self._replace(records=tuple(func(r) for r in self.records))


def light(record):
    """What a worker needs of a record (loading, statistics, target, span, settings): no
    samples and no catalogue (of every segment of a :class:`JointRecord`)."""
    if isinstance(record, JointRecord):
        return record.each(light)
    return record._replace(t=None, s=None, catalogue=None)


def n_residuals(record):
    """Residuals of the record's objective: the stacked cycle's grid points (when it has a
    target) and one per catalogue statistic; of a :class:`JointRecord`, the segments' in turn."""
    if isinstance(record, JointRecord):
        return sum(n_residuals(r) for r in record.records)
    return (0 if record.target is None else len(record.target.stack.tau)) + len(record.stats)
