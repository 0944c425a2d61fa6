"""A fitted STZ parameter set against its record: the model run under the record's loading,
aligned on the first late event, and the per-event statistics of both sides.

Both sides are catalogued by the one detector (``stzlab.events.detect``) on their tables,
the record as read and the model sampled like the record, so that peak, trough, drop and
recurrence mean the same on both. The first event of each is the transient from the
initial state (``events.late``); the model's clock is shifted so that its first late event
starts when the record's does (as the paper's Fig 5 shifts the data). What ``stzlab fit stz
--plot`` and ``stzlab report`` draw (``stzlab.plot.stz_fit_figure``).
"""

from typing import NamedTuple

import numpy as np
import pandas as pd

from .. import events
from ..events.stats import finite_mean, finite_std
from ..integrate import DEFAULT_RTOL, simulate
from ..loading import constant_rate
from .stz import loading_of

#: per-event values compared (catalogue columns, lab units)
COMPARED = ("shear_stress_peak", "shear_stress_trough", "stress_drop", "recurrence")
#: most model samples of the overlay run (its sampling interval grows beyond)
MAX_MODEL_SAMPLES = 200_000


class Overlay(NamedTuple):
    """record: the record table; model: the model table on the record's clock (time shifted
    by ``shift`` [s], cut to the record's span); record_events, model_events: the late events
    of each (model onsets and ends shifted, inside the record's span); bands {column: (mean −
    std, mean + std)} of the record's late events; statistics {"record"|"model": {column:
    mean}}; velocity [µm/s] and normal_stress [MPa] of the run."""

    record: pd.DataFrame
    model: pd.DataFrame
    shift: float
    record_events: pd.DataFrame
    model_events: pd.DataFrame
    bands: dict
    statistics: dict
    velocity: float
    normal_stress: float


def alignment_shift(record_catalogue, model_catalogue):
    """Shift [s] putting the model's first late event onto the record's (the first events
    when either side has no late event; 0 when either has none)."""
    if not len(record_catalogue) or not len(model_catalogue):
        return 0.0
    k = 1 if len(record_catalogue) > 1 and len(model_catalogue) > 1 else 0
    return float(record_catalogue["t_onset"].iloc[k] - model_catalogue["t_onset"].iloc[k])


def model_run(table, params, rtol=None):
    """The model table of ``params`` (STZParams) under the record's loading
    (``fitting.stz.loading_of``), from t = 0 for 1.5 x the record's span + 10 s (room for the
    alignment), sampled like the record (at most MAX_MODEL_SAMPLES samples)."""
    velocity, p = loading_of(table)
    t = table["time"].to_numpy(float)
    duration = 1.5 * float(t[-1] - t[0]) + 10.0
    dt = max(float(np.median(np.diff(t))), duration / MAX_MODEL_SAMPLES)
    sim = simulate(
        params, constant_rate(velocity=velocity, normal_stress=p, duration=duration), rtol=rtol or DEFAULT_RTOL, dt=dt
    )
    return sim, velocity, p


def overlay(table, params, rtol=None):
    """The :class:`Overlay` of ``params`` (STZParams) against the record ``table`` (time [s],
    shear_stress [MPa], lp_disp [µm], normal_stress [MPa]). Without a model event the shift
    is 0 and the model has no events to compare."""
    sim, velocity, p = model_run(table, params, rtol)
    model = sim.table()
    record_cat = events.detect(table)
    model_cat = events.detect(model) if len(model) > 10 else events.make_catalogue([])
    t0, t1 = float(table["time"].iloc[0]), float(table["time"].iloc[-1])
    shift = alignment_shift(record_cat, model_cat)
    model = model.assign(time=model["time"] + shift)
    model = model[(model["time"] >= t0) & (model["time"] <= t1)].reset_index(drop=True)
    late_model = events.late(model_cat).assign(
        t_onset=lambda c: c["t_onset"] + shift, t_end=lambda c: c["t_end"] + shift
    )
    late_model = late_model[(late_model["t_onset"] >= t0) & (late_model["t_end"] <= t1)].reset_index(drop=True)
    late_record = events.late(record_cat).reset_index(drop=True)
    bands, stats = {}, {"record": {}, "model": {}}
    for column in COMPARED:
        m, s = finite_mean(late_record[column]), finite_std(late_record[column])
        bands[column] = (m - s, m + s)
        stats["record"][column] = m
        stats["model"][column] = finite_mean(late_model[column])
    return Overlay(table, model, float(shift), late_record, late_model, bands, stats, velocity, p)


class CycleOverlay(NamedTuple):
    """The stacked cycles of a record and of a fitted set (``fitting.stz_waveform``):
    ``record`` and ``model`` CycleStacks (model None when it does not stick-slip), the
    record's ``stderr`` [MPa] per grid point, and the fitted loading's run
    ({label, regime, mu_min, mu_max, recurrence}) for the out-of-sample picture."""

    record: object
    stderr: np.ndarray
    model: object
    fitted: dict


def cycle_overlay(table, params, detector=None, normal_stress=None, rtol=None):
    """The :class:`CycleOverlay` of ``params`` (STZParams) against the record ``table``, with
    the fit's own record and model runs (``fitting.stz_record.record_of``,
    ``fitting.stz_objective.evaluate_model``) and detector settings ``detector``."""
    from .stz_objective import FIT_RTOL, evaluate_model
    from .stz_record import record_of

    rec = record_of(table, normal_stress=normal_stress, settings=detector, waveform=True)
    run = evaluate_model(params, rec, rtol or FIT_RTOL)
    late = events.late(run.catalogue) if run is not None else None
    fitted = {
        "label": "fitted",
        "regime": "stick-slip" if run is not None else "steady sliding",
        "mu_min": None,
        "mu_max": None,
        "recurrence": float(np.nanmedian(late["recurrence"])) if late is not None and len(late) else None,
    }
    if run is not None:
        fitted.update(
            mu_min=float(np.nanmin(late["mu_peak"] - late["mu_drop"])), mu_max=float(np.nanmax(late["mu_peak"]))
        )
    return CycleOverlay(rec.target.stack, rec.target.stderr, None if run is None else run.stack, fitted)
