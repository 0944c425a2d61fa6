"""Fitting STZ parameters to a stick-slip stress record with lmfit.

Two objectives, used in this order by default (``objective="both"``):

* ``events``: the record and the model (run under the record's loading: constant load-point
  velocity and normal stress read off the record, sampled like the record) are both
  catalogued by ``stzlab.events.detect``; the residuals are the differences of mean
  recurrence, peak and trough friction and thickness drop, each over its standard error
  across the record's events (with floors). This is smooth in the parameters and finds the
  basin.
* ``pointwise``: the record is shifted in time so that its first slip event starts when the
  model's does (as the paper's Fig 5 shifts the data), and the residual is the shear-stress
  difference at the record's times, over the noise level. The reported uncertainties are
  this stage's.

Bounds come from :data:`stzlab.model.params.PARAMETER_RANGES`. Parameters searched on a log
axis there (r, r0, p1, B) are varied as ``log_<name>`` with the parameter itself the lmfit
expression ``exp(log_<name>)``, so lmfit propagates its standard error and correlations. The
result is a :class:`stzlab.fitting.result.FitResult` (values in the units of STZParams).
"""

import dataclasses
import math
from typing import NamedTuple

import lmfit
import numpy as np

from .. import events
from ..errors import FitError, ParameterError
from ..loading import constant_rate
from ..model.params import MISPRINT_CANDIDATES, PARAMETER_RANGES, TABLE1_CLASS, STZParams, check_independent
from ..integrate import DEFAULT_RTOL, simulate
from .result import STZ_PENALTY, from_minimizer, why_no_uncertainties


def loading_of(table):
    """(velocity [µm/s], normal stress [MPa]) of a record from its lp_disp slope and median normal stress."""
    for col in ("time", "shear_stress", "lp_disp", "normal_stress"):
        if col not in table:
            raise FitError(f"the record needs a '{col}' column for an STZ fit")
    t, x = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    v = np.polyfit(t, x, 1)[0]
    p = float(np.median(table["normal_stress"]))
    if not (v > 0 and p > 0):
        raise FitError(f"the record's load-point velocity ({v:.3g} µm/s) and normal stress ({p:.3g} MPa) must be positive")
    return float(v), p


#: residual of a trial set that cannot be evaluated (no events, solver failure, invalid):
#: larger than any real residual so the optimizer never prefers it (result.py: failed-residual policy)
FAILED_RESIDUAL = STZ_PENALTY
#: relative finite-difference step: large enough that the change of the statistics is far
#: above the integration noise of the event times (~1e-6 s, docs/model.md §7)
DIFF_STEP = 1e-3


#: catalogue statistic (events.late_statistics key) behind each fitted statistic
STATISTICS = {"recurrence_mean": "recurrence", "mu_peak_mean": "mu_peak", "mu_trough_mean": "mu_trough",
              "thickness_drop_mean": "thickness_drop"}


def event_statistics(cat, table, noise):
    """Record side: means and standard errors of recurrence [s], peak and trough friction and
    thickness drop [µm] over the late events (:func:`stzlab.events.late`) of the record's
    ``stzlab.events.detect`` catalogue ``cat``.

    Standard errors are the event-to-event scatter over sqrt(n), floored by the record's
    resolution: 2 sampling intervals for the recurrence; for the friction extrema the larger of
    2 noise levels (in friction) and the loading rate times 10 sampling intervals (the detector's
    smoothing shifts the extrema by about that much); 0.5 µm for the thickness drop.
    """
    late = events.late(cat)
    if len(late) < 2:
        return None, None
    st = events.late_statistics(cat)
    dt = float(np.median(np.diff(table["time"].to_numpy(float))))
    p = float(np.median(table["normal_stress"]))
    # the detector's resolution: its smoothing window (~10 samples) shifts a friction extremum by
    # about the stick-phase loading rate times the window
    slope = st["mu_drop"] / st["recurrence"] if math.isfinite(st["recurrence"]) else 0.0
    mu_floor = max(2 * noise / p, 10 * dt * abs(slope))
    floors = {"recurrence_mean": 2 * dt, "mu_peak_mean": mu_floor, "mu_trough_mean": mu_floor,
              "thickness_drop_mean": 0.5}
    per_event = {"recurrence_mean": late["recurrence"], "mu_peak_mean": late["mu_peak"],
                 "mu_trough_mean": events.definitions.mu_trough(late["mu_peak"], late["mu_drop"]), "thickness_drop_mean": late["thickness_drop"]}
    means, errs = {}, {}
    for k, column in STATISTICS.items():
        v = per_event[k].to_numpy(float)
        v = v[np.isfinite(v)]
        if len(v):
            means[k] = st[column]
            errs[k] = max(float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0, floors[k])
    return means, errs


def model_statistics(sim):
    """Model side: the same statistics from the model-native catalogue (exact extrema and
    onsets, smooth in the parameters; eq (18) for the thickness drop); None for fewer than
    two late events."""
    cat = events.native_catalogue(sim)
    if len(events.late(cat)) < 2:
        return None
    st = events.late_statistics(cat)
    return {k: st[column] for k, column in STATISTICS.items()}


#: what a fit may vary: the plausible ranges, except Table 1's "P" parameters (not freely
#: adjusted; r0, the misprint candidate of docs/model.md §9, excepted)
FITTABLE = {n: r for n, r in PARAMETER_RANGES.items() if TABLE1_CLASS.get(n) != "P" or n in MISPRINT_CANDIDATES}


def make_parameters(base, vary):
    """lmfit.Parameters of the STZ parameters named in ``vary``, started at their ``base``
    values clipped into PARAMETER_RANGES. A log-axis parameter is varied as log_<name>, and
    <name> is the expression exp(log_<name>): lmfit propagates its stderr and correlations."""
    bad = [v for v in vary if v not in FITTABLE]
    if bad:
        raise ParameterError(f"cannot fit {', '.join(bad)}: fittable parameters are {', '.join(FITTABLE)}")
    check_independent(vary)
    pars = lmfit.Parameters()
    for name in vary:
        lo, hi, log = PARAMETER_RANGES[name]
        v = min(max(getattr(base, name), lo), hi)
        if log:
            pars.add(f"log_{name}", value=math.log(v), min=math.log(lo), max=math.log(hi))
            pars.add(name, expr=f"exp(log_{name})")
        else:
            pars.add(name, value=v, min=lo, max=hi)
    return pars


def _trial(base, pp, vary):
    """The STZParams of the lmfit parameters ``pp``; None when they are invalid (a failed trial)."""
    try:
        return base.replace(**{k: pp[k].value for k in vary})
    except ParameterError:
        return None


class Record(NamedTuple):
    """What the objectives need of a record: its loading (velocity [µm/s], normal stress p [MPa]),
    samples (t [s], shear stress s [MPa]), its ``events.detect`` catalogue, the onset of its
    first event t_first [s] and the noise sigma [MPa]."""

    velocity: float
    p: float
    t: np.ndarray
    s: np.ndarray
    catalogue: object
    t_first: float
    sigma: float


def record_of(table, sigma=None):
    """The :class:`Record` of a table; sigma [MPa] defaults to ``events.noise_level`` of the shear stress."""
    velocity, p = loading_of(table)
    t = table["time"].to_numpy(float)
    s = table["shear_stress"].to_numpy(float)
    catalogue = events.detect(table)  # the record's events: alignment and event statistics
    if len(catalogue) == 0:
        raise FitError("the record has no slip event to align on (stzlab.events.detect finds none)")
    return Record(velocity, p, t, s, catalogue, float(catalogue.t_onset.iloc[0]),
                  sigma or max(events.noise_level(t, s), 1e-6))


def event_objective(base, vary, record, data_stats, data_err, span, rtol):
    """Residual function of lmfit parameters: (model - record statistic) / standard error for
    each key of ``data_stats`` (sorted), the model run for ``span`` [s] under the record's loading."""
    keys = sorted(data_stats)

    def residual(pp):
        params = _trial(base, pp, vary)
        if params is None:
            return np.full(len(keys), FAILED_RESIDUAL)
        res = simulate(params, constant_rate(velocity=record.velocity, normal_stress=record.p, duration=span),
                       rtol=rtol, t_eval=[span])
        model_stats = model_statistics(res) if res.ok else None
        if model_stats is None:
            return np.full(len(keys), FAILED_RESIDUAL)
        return np.array([(model_stats[k] - data_stats[k]) / data_err[k] for k in keys])

    return residual


def pointwise_objective(base, vary, record, sel, duration, rtol, state):
    """Residual function of lmfit parameters (with delta_t [s]): (model - record) shear stress
    over sigma at the selected record times, the record shifted so that its first event starts
    at the model's first onset + delta_t; the shift used [s] is kept in ``state["shift"]``."""
    load = constant_rate(velocity=record.velocity, normal_stress=record.p, duration=duration)

    def residual(pp):
        failed = np.full(int(sel.sum()), FAILED_RESIDUAL)
        params = _trial(base, pp, vary)
        if params is None:
            return failed
        first = simulate(params, load, rtol=rtol, t_eval=[duration])  # locates the model's first event
        if not first.ok or len(first.events) == 0:
            return failed
        shift = float(first.events.t_onset.iloc[0]) - record.t_first + pp["delta_t"].value
        times = record.t[sel] + shift
        if times[0] < 0 or times[-1] > duration:
            return failed
        res = simulate(params, load, rtol=rtol, t_eval=times)  # the model exactly at the shifted record times
        if not res.ok:
            return failed
        state["shift"] = shift
        return (res.y[:, 0] * record.p - record.s[sel]) / record.sigma

    return residual


def _fit_events(base, vary, record, table, pars, rtol, max_nfev):
    """Stage 1: Nelder-Mead finds the basin (robust to trial sets without stick-slip), least
    squares polishes it and gives the covariance. Returns (MinimizerResult, residual, misfit)."""
    data_stats, data_err = event_statistics(record.catalogue, table, record.sigma)
    if data_stats is None:
        raise FitError("the record has fewer than 3 slip events: event statistics cannot be fitted")
    # long enough for >= 5 model events even when the trial recurrence is twice the record's
    span = max(float(record.t[-1] - record.t[0]), 10.0 * data_stats.get("recurrence_mean", 10.0)) + 5.0
    residual = event_objective(base, vary, record, data_stats, data_err, span, rtol)
    coarse = lmfit.minimize(residual, pars, method="nelder", max_nfev=max_nfev)
    out = lmfit.minimize(residual, coarse.params, method="least_squares", max_nfev=max_nfev, scale_covar=False,
                         x_scale="jac", diff_step=DIFF_STEP)
    misfit = {f"{k} (in standard errors)": float(v) for k, v in zip(sorted(data_stats), out.residual)}
    return out, residual, misfit


def fit_stz(table, base, vary, *, objective="events", window=None, sigma=None, rtol=None, max_nfev=200):
    """Fit the parameters named in ``vary`` to a stress record (lab units table).

    table: DataFrame with time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa];
    base: STZParams (start values of varied parameters, fixed values of the rest);
    objective: 'events', 'pointwise' or 'both' (module docstring); window: (t0, t1) [s] of the
    record (after alignment) to fit, default all of it after the first event; sigma: noise
    [MPa] (default: estimated); max_nfev: evaluation budget per stage. Returns a
    :class:`stzlab.fitting.result.FitResult` (values in the units of STZParams).
    """
    rtol = rtol or DEFAULT_RTOL
    pars = make_parameters(base, vary)
    if objective not in ("events", "pointwise", "both"):
        raise ParameterError(f"objective {objective!r}: use events, pointwise or both")
    record = record_of(table, sigma)
    t = record.t
    lo_t, hi_t = window if window else (record.t_first - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    misfit, state = {}, {}
    if objective in ("events", "both"):
        out, residual, misfit = _fit_events(base, vary, record, table, pars, rtol, max_nfev)
        pars = out.params
    if objective in ("pointwise", "both"):
        duration = float(t[-1] - t[0]) * 1.5 + 10.0
        residual = pointwise_objective(base, vary, record, sel, duration, rtol, state)
        # the alignment itself is fitted: a time offset on top of first-event alignment [s]
        pars.add("delta_t", value=0.0, min=-1.0, max=1.0)
        out = lmfit.minimize(residual, pars, method="least_squares", max_nfev=max_nfev, x_scale="jac", scale_covar=False)
        misfit["shear_stress_rms_MPa"] = float(np.sqrt(np.mean((out.residual * record.sigma) ** 2)))
    if np.any(np.abs(out.residual) >= FAILED_RESIDUAL):
        raise FitError(f"no trial parameter set could be evaluated at the best point (no stick-slip, or the solver "
                       f"failed) under the record's loading ({record.velocity:.4g} µm/s, {record.p:.4g} MPa): "
                       "start from parameters that stick-slip there (e.g. --params table1-r0x10)")
    why = why_no_uncertainties(out, residual)
    units_of = {f.name: f.metadata["unit"] for f in dataclasses.fields(STZParams) if f.metadata.get("unit")}
    return from_minimizer(out, "stz", why, {k: units_of[k] for k in vary if k in units_of}, names=vary,
                          correl_names=list(vary) + (["delta_t"] if "delta_t" in out.params else []),
                          json_names=tuple(vary), params=base.replace(**{k: out.params[k].value for k in vary}),
                          shift=state.get("shift", math.nan), sigma=record.sigma, misfit=misfit)
