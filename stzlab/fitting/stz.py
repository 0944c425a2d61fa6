"""Fitting STZ parameters to a stick-slip stress record with lmfit.

``fit_stz(table)`` works from its defaults: the varied parameters default to a small set
of Table 1 "B" parameters the record's statistics constrain, plus r0 (the misprint
candidate, docs/model.md §9) (:func:`stzlab.fitting.stz_search.default_vary`); a start that
does not stick-slip under the record's loading is replaced by the best of a global,
stability-screened Sobol stage (:func:`stzlab.fitting.stz_search.global_start`); lmfit
Nelder-Mead then least squares refine it.

Two objectives (``objective``):

* ``events`` (default): the record and the model (run under the record's loading: constant
  load-point velocity and normal stress, sampled like the record) are both catalogued by the
  same detector, ``stzlab.events.detect`` (the model on ``Simulation.table()``: one
  definition on both sides). Residuals are the differences of the late-event means of
  :data:`STATISTICS` (Δμ, μ at peak and trough, recurrence and stick-phase loading rate),
  each over the record's standard error of the mean with a floor (:func:`event_statistics`).
  A record's thickness drop sets eq (18)'s h1 after the fit, in closed form (:func:`h1_of`):
  h1 scales the model's thickness drop without entering the dynamics, and it is the
  layer's own, not the paper's 1 mm, so the thickness cannot pull the friction parameters.
* ``pointwise``: the record is shifted in time so that its first slip event starts when the
  model's does (as the paper's Fig 5 shifts the data), and the residual is the shear-stress
  difference at the record's times, over the noise level. ``both`` runs ``events`` first.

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
from ..model.params import (MISPRINT_CANDIDATES, PARAMETER_RANGES, TABLE1_CLASS, STZParams, check_independent,
                            fit_axes)
from ..integrate import DEFAULT_RTOL, simulate
from . import stz_search
from .details import STZDetails
from .result import STZ_PENALTY, null_direction, from_minimizer, why_no_uncertainties

#: residual of a trial set that cannot be evaluated (no events, solver failure, invalid):
#: larger than any real residual so the optimizer never prefers it (result.py: failed-residual policy)
FAILED_RESIDUAL = STZ_PENALTY
#: relative finite-difference step: the detected statistics move by whole samples as events
#: shift against the output grid, so the step must change them far more than that jitter
DIFF_STEP = 1e-2
#: the model's output interval is the record's, but no finer than this [s] (a 1 kHz record
#: would make every trial a 300 000-row table; the detector's extrema move by < 1e-4 in mu)
MODEL_DT_MIN = 0.01
#: fewest late events a record and a trial model must have for their statistics to count
MIN_LATE = 3
#: largest friction a lab record can show (as stzlab.data.plausible): above it the normal-stress column is junk
MU_MAX = 5.0
#: a model's stick-slip is sustained when its last event starts within this many recurrences of the run's end
SUSTAINED_WITHIN = 2.5
#: solver tolerance of the trials: the solver's default. At 1e-6 a set near the stability boundary
#: can skip cycles (a 61 s gap among 7.1 s recurrences, mean recurrence 23 % long) or keep
#: decaying cycles alive, so the fit would chase the solver's error
FIT_RTOL = DEFAULT_RTOL


def loading_of(table, normal_stress=None):
    """(velocity [µm/s], normal stress [MPa]) of a record from its lp_disp slope and median
    normal stress; ``normal_stress`` [MPa] overrides the record's column (a column that is not
    the applied stress, as some exports write)."""
    need = ("time", "shear_stress", "lp_disp") + (() if normal_stress is not None else ("normal_stress",))
    for col in need:
        if col not in table:
            raise FitError(f"the record needs a '{col}' column for an STZ fit"
                           + (" (or give the normal stress, --normal-stress MPA)" if col == "normal_stress" else ""))
    t, x = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    v = np.polyfit(t, x, 1)[0]
    p = float(np.median(table["normal_stress"])) if normal_stress is None else float(normal_stress)
    if not (math.isfinite(v) and v > 0 and math.isfinite(p) and p > 0):
        raise FitError(f"the record's load-point velocity ({v:.3g} µm/s) and normal stress ({p:.3g} MPa) must be positive")
    mu = float(np.median(np.abs(table["shear_stress"].to_numpy(float)))) / p
    if normal_stress is None and not mu <= MU_MAX:
        raise FitError(f"the record's normal_stress column (median {p:.4g} MPa) is not the applied stress: shear over "
                       f"normal stress is {mu:.3g}; give the applied normal stress (--normal-stress MPA)")
    return float(v), p


#: fitted statistic -> (catalogue column it averages over the late events, floor of its
#: standard error as (absolute, relative to the mean)): the floors are the detector's
#: resolution and the model error we accept (a 1 % recurrence, 2 % drop, 3 % loading rate)
STATISTICS = {
    "mu_drop": ("mu_drop", (0.0, 0.02)),
    "mu_peak": ("mu_peak", (0.002, 0.0)),
    "mu_trough": ("mu_trough", (0.002, 0.0)),
    "recurrence": ("recurrence", (0.0, 0.01)),
    "loading_rate": ("loading_slope", (0.0, 0.03)),
    "thickness_drop": ("thickness_drop", (0.5, 0.02)),
}
#: units of the statistics (lab units)
STATISTIC_UNITS = {"mu_drop": "", "mu_peak": "", "mu_trough": "", "recurrence": "s", "loading_rate": "MPa/s",
                   "thickness_drop": "µm"}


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

    Standard errors are the event-to-event scatter over sqrt(n), floored by the record's
    resolution and the accepted model error (:data:`STATISTICS`): 2 sampling intervals for
    the recurrence; for the friction levels the larger of 2 noise levels (noise [MPa] over
    p [MPa]) and the loading rate times 10 sampling intervals (the detector's smoothing
    shifts the extrema by about that much). The thickness drop is used only when the record
    has a ``layer_thickness`` column.
    """
    means = catalogue_statistics(cat)
    if means is None:
        return None, None
    values = per_event(cat)
    dt = float(np.median(np.diff(table["time"].to_numpy(float))))
    mu_rate = abs(means["loading_rate"]) / p if math.isfinite(means["loading_rate"]) else 0.0
    resolution = {"recurrence": 2 * dt, "mu_peak": max(2 * noise / p, 10 * dt * mu_rate)}
    resolution["mu_trough"] = resolution["mu_drop"] = resolution["mu_peak"]
    keys = [k for k in STATISTICS if k != "thickness_drop" or "layer_thickness" in table]
    out_m, out_e = {}, {}
    for k in keys:
        v = values[k]
        if len(v) < 2 or not math.isfinite(means[k]):
            continue
        a, rel = STATISTICS[k][1]
        floor = max(a, rel * abs(means[k]), resolution.get(k, 0.0))
        out_m[k] = means[k]
        out_e[k] = max(float(v.std(ddof=1) / math.sqrt(len(v))), floor)
    return out_m, out_e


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
    pars.add_many(*fit_axes({n: getattr(base, n) for n in vary}, {n: PARAMETER_RANGES[n] for n in vary}))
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
    first event t_first [s], the noise sigma [MPa], the statistics (means, standard errors)
    and the model's run length span [s] and output interval dt [s]."""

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


def record_of(table, sigma=None, normal_stress=None):
    """The :class:`Record` of a table; sigma [MPa] defaults to ``events.noise_level`` of the
    shear stress; ``normal_stress`` [MPa] replaces the record's normal-stress column."""
    velocity, p = loading_of(table, normal_stress)
    if normal_stress is not None:  # the applied stress, not the file's column (as stzlab.data.with_normal_stress)
        table = table.assign(normal_stress=p)
    t = table["time"].to_numpy(float)
    s = table["shear_stress"].to_numpy(float)
    catalogue = events.detect(table)  # the record's events: alignment and event statistics
    if len(catalogue) == 0:
        raise FitError(f"the record has no slip event (stzlab.events.detect finds none in {t[-1] - t[0]:.4g} s): "
                       "an STZ fit needs a stick-slip record")
    sigma = sigma or max(events.noise_level(t, s), 1e-6)
    stats, errs = event_statistics(catalogue, table, sigma, p)
    if stats is None:
        raise FitError(f"the record has {len(catalogue)} slip event(s); its event statistics need at least "
                       f"{MIN_LATE + 1} (the first is a transient)")
    dt = max(float(np.median(np.diff(t))), MODEL_DT_MIN)
    rec_t = stats["recurrence"]
    # the first loading (from mu_init) to about the record's peak, then the record's events or 25 of them
    first = 1.5 * stats["mu_peak"] * p / stats["loading_rate"] if stats.get("loading_rate", 0) > 0 else 5 * rec_t
    span = min(first, 200.0) + min(float(t[-1] - t[0]), max(100.0, 25.0 * rec_t))
    return Record(velocity, p, t, s, catalogue, float(catalogue.t_onset.iloc[0]), sigma, stats, errs,
                  span, dt)


def model_statistics(params, record, rtol=FIT_RTOL):
    """Model side: the statistics of ``record.stats`` from the same detector on the model's
    table, the model run for ``record.span`` s under the record's loading and sampled every
    ``record.dt`` s; None when the run fails or has fewer than MIN_LATE late events."""
    load = constant_rate(velocity=record.velocity, normal_stress=record.p, duration=record.span)
    res = simulate(params, load, rtol=rtol, dt=record.dt, max_steps=200_000)
    if not res.ok or len(res.events) < MIN_LATE + 1:  # the native events are a cheap pre-check
        return None
    cat = events.detect(res.table())
    if not sustained(cat, record.span):
        return None
    return catalogue_statistics(cat, list(record.stats))


def sustained(cat, span):
    """True when the model's events go on to the end of its run of ``span`` s: the last one
    starts within SUSTAINED_WITHIN recurrences of the end. A set near the stability boundary
    can ring down from the first loading in a few decaying cycles and then slide steadily;
    those cycles are no stick-slip to fit (and a looser solver tolerance keeps them alive)."""
    late = events.late(cat)
    if len(late) < MIN_LATE:
        return False
    recurrence = float(np.nanmedian(late["recurrence"].to_numpy(float)))
    return math.isfinite(recurrence) and span - float(cat["t_onset"].iloc[-1]) <= SUSTAINED_WITHIN * recurrence


def residual_of(stats, record):
    """(model - record) / standard error for each statistic of the record (sorted keys);
    FAILED_RESIDUAL everywhere when the model has none."""
    keys = sorted(record.stats)
    if stats is None or not all(math.isfinite(stats.get(k, math.nan)) for k in keys):
        return np.full(len(keys), FAILED_RESIDUAL)
    return np.array([(stats[k] - record.stats[k]) / record.errors[k] for k in keys])


def event_objective(base, vary, record, rtol):
    """Residual function of lmfit parameters: (model - record statistic) / standard error."""
    def residual(pp):
        params = _trial(base, pp, vary)
        return residual_of(None if params is None else model_statistics(params, record, rtol), record)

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


def _fit_events(base, vary, record, pars, rtol, max_nfev, say):
    """Nelder-Mead finds the basin (robust to trial sets without stick-slip), least squares
    polishes it and gives the covariance. Returns (MinimizerResult, residual, misfit)."""
    residual = event_objective(base, vary, record, rtol)
    # scipy stops Nelder-Mead at max_nfev; lmfit's allowance above it covers the overshoot of a
    # last simplex step and lmfit's final evaluation (at exactly its limit lmfit raises instead)
    coarse = lmfit.minimize(residual, pars, method="nelder", max_nfev=max_nfev + len(vary) + 3,
                            options={"maxfev": max_nfev})
    say(f"[fit stz] Nelder-Mead: chi-square {_chisqr(coarse.residual):.4g} after {coarse.nfev} runs")
    out = lmfit.minimize(residual, coarse.params, method="least_squares", max_nfev=max_nfev, scale_covar=False,
                         x_scale="jac", diff_step=DIFF_STEP)
    say(f"[fit stz] least squares: chi-square {_chisqr(out.residual):.4g} after {out.nfev} runs")
    misfit = {f"{k} (in standard errors)": float(v) for k, v in zip(sorted(record.stats), out.residual)}
    return out, residual, misfit


def _fit_events_from(starts, vary, record, rtol, max_nfev, say):
    """:func:`_fit_events` from each start in turn (the global stage's best sets), stopping at
    the first whose chi-square is within the number of statistics (about 1 standard error
    each); returns (its start, MinimizerResult, residual, misfit) of the best."""
    best = None
    for i, start in enumerate(starts):
        if len(starts) > 1:
            say(f"[fit stz] local stage from start {i + 1} of {len(starts)}")
        out, residual, misfit = _fit_events(start, vary, record, make_parameters(start, vary), rtol, max_nfev, say)
        if best is None or _chisqr(out.residual) < _chisqr(best[1].residual):
            best = (start, out, residual, misfit)
        if _chisqr(out.residual) <= len(record.stats):
            break
    return best


def _chisqr(r):
    return float(np.sum(np.asarray(r, float) ** 2))


def _quiet(line):
    pass


def _evaluate(task):
    """Worker of the global stage: chi-square of one (params, record, rtol) under the events
    objective (inf when it fails); top level so that a process pool can pickle it."""
    params, record, rtol = task
    r = residual_of(model_statistics(params, record, rtol), record)
    return math.inf if np.any(r >= FAILED_RESIDUAL) else float(np.sum(r * r))


def without_thickness(record):
    """``record`` without its thickness drop statistic (unchanged when it has none)."""
    if "thickness_drop" not in record.stats:
        return record
    keep = {k: v for k, v in record.stats.items() if k != "thickness_drop"}
    return record._replace(stats=keep, errors={k: record.errors[k] for k in keep})


def h1_of(params, record, model):
    """(params with eq (18)'s h1 set to the record's thickness drop, {"h1": {value, stderr,
    unit, from}}, ``model`` with its thickness drop scaled to match). ``model``: the
    statistics of ``params`` (:func:`model_statistics` on ``record``). The layer thickness is
    h0 + h1 chi (eq (18)), so the model's thickness drop is h1 times its compactivity drop: h1
    scales it without entering the dynamics, and the record's thickness drop fixes h1 in
    closed form (the layer's own, not Table 1's 1 mm); stderr from the record's. Unchanged,
    with {}, when the record or the model has no thickness drop."""
    drop = model.get("thickness_drop", math.nan)
    if "thickness_drop" not in record.stats or not (math.isfinite(drop) and drop > 0):
        return params, {}, model
    target = record.stats["thickness_drop"]
    h1 = params.h1 * target / drop
    derived = {"h1": {"value": h1, "stderr": h1 * record.errors["thickness_drop"] / target, "unit": "m",
                      "from": "eq (18), the record's thickness drop"}}
    return params.replace(h1=h1), derived, {**model, "thickness_drop": target}


def fit_stz(table, base=None, vary=None, *, normal_stress=None, objective="events", window=None, sigma=None,
            rtol=None, max_nfev=200, jobs=2, say=None, bar=None, emcee_steps=None):
    """Fit STZ parameters to a stress record (lab units table).

    table: DataFrame with time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa]
    (optional when ``normal_stress`` [MPa] is given: it overrides the column), and
    layer_thickness [µm] if measured; base: STZParams (start values of varied parameters,
    fixed values of the rest; default Table 1); vary: names (default
    :func:`stz_search.default_vary`); objective: 'events', 'pointwise' or 'both' (module
    docstring); window: (t0, t1) [s] of the record (after alignment) for the pointwise fit;
    sigma: noise [MPa] (default: estimated); max_nfev: evaluation budget per stage; jobs:
    processes of the global stage; say: callable(line) for one progress line per stage; bar:
    progress-bar factory(total, label) for the global stage (``stzlab.explore.progress``);
    emcee_steps: also sample the posterior of the events objective (``stz_search.posterior``)
    with this many steps per walker.
    Returns a :class:`stzlab.fitting.result.FitResult` (values in the units of STZParams).
    """
    say = say or _quiet
    rtol = rtol or FIT_RTOL
    base = base if base is not None else STZParams()
    if objective not in ("events", "pointwise", "both"):
        raise ParameterError(f"objective {objective!r}: use events, pointwise or both")
    if emcee_steps and objective != "events":
        raise ParameterError(f"--emcee samples the events objective; drop --objective {objective} or --emcee")
    full = record_of(table, sigma, normal_stress)
    # the thickness drop sets eq (18)'s h1 after the fit (h1_of): it never pulls the dynamics
    record = without_thickness(full)
    vary = list(vary) if vary else stz_search.default_vary(record.stats)
    pars = make_parameters(base, vary)
    say(f"[fit stz] record: {len(record.catalogue)} events at {record.p:.4g} MPa, {record.velocity:.4g} µm/s; "
        + ", ".join(f"{k} {v:.4g}±{record.errors[k]:.2g}" for k, v in record.stats.items()))
    say(f"[fit stz] varying {', '.join(vary)} (start: {', '.join(f'{n}={getattr(base, n):.4g}' for n in vary)})")
    start = _trial(base, pars, vary)
    r0 = residual_of(None if start is None else model_statistics(start, record, rtol), record)
    starts = [base]
    if np.any(r0 >= FAILED_RESIDUAL):
        say("[fit stz] the start does not stick-slip under the record's loading: global stage")
        starts = [s for s, _ in stz_search.global_start(base, vary, record, rtol, _evaluate, jobs=jobs, say=say,
                                                        bar=bar)]
    else:
        say(f"[fit stz] the start stick-slips: chi-square {_chisqr(r0):.4g}")
    t = record.t
    lo_t, hi_t = window if window else (record.t_first - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    misfit, state = {}, {}
    if objective in ("events", "both"):
        base, out, residual, misfit = _fit_events_from(starts, vary, record, rtol, max_nfev, say)
        pars = out.params
    else:
        base = starts[0]
        pars = make_parameters(base, vary)
    if objective in ("pointwise", "both"):
        duration = float(t[-1] - t[0]) * 1.5 + 10.0
        residual = pointwise_objective(base, vary, record, sel, duration, rtol, state)
        # the alignment itself is fitted: a time offset on top of first-event alignment [s]
        pars.add("delta_t", value=0.0, min=-1.0, max=1.0)
        out = lmfit.minimize(residual, pars, method="least_squares", max_nfev=max_nfev, x_scale="jac", scale_covar=False)
        misfit["shear_stress_rms_MPa"] = float(np.sqrt(np.mean((out.residual * record.sigma) ** 2)))
        say(f"[fit stz] pointwise: rms {misfit['shear_stress_rms_MPa']:.4g} MPa after {out.nfev} runs")
    if np.any(np.abs(out.residual) >= FAILED_RESIDUAL):
        raise FitError(f"no trial parameter set could be evaluated at the best point (no stick-slip, or the solver "
                       f"failed) under the record's loading ({record.velocity:.4g} µm/s, {record.p:.4g} MPa): "
                       "start from parameters that stick-slip there")
    why = why_no_uncertainties(out, residual)
    units_of = {f.name: f.metadata["unit"] for f in dataclasses.fields(STZParams) if f.metadata.get("unit")}
    best = base.replace(**{k: out.params[k].value for k in vary})
    result = from_minimizer(out, "stz", why, {k: units_of[k] for k in vary if k in units_of}, names=vary,
                            correl_names=list(vary) + (["delta_t"] if "delta_t" in out.params else []),
                            json_names=tuple(vary), details=STZDetails(params=best, shift=state.get("shift", math.nan),
                                                                       sigma=record.sigma, misfit=misfit))
    null = None
    if why and all(result.stderr.get(n) is None for n in vary) and not out.errorbars:
        null = null_direction(out, residual)[0]  # the parameters of the unconstrained direction
    flags = stz_search.unconstrained(result, vary, null)
    best, derived, model = h1_of(best, full, model_statistics(best, full, rtol) or {})
    if derived:
        say(f"[fit stz] thickness drop: eq (18)'s h1 = {derived['h1']['value']:.4g} m")
    comparison = {k: {"record": full.stats[k], "stderr": full.errors[k],
                      "model": model[k] if math.isfinite(model.get(k, math.nan)) else None,
                      "unit": STATISTIC_UNITS[k]} for k in full.stats}
    post = {}
    if emcee_steps and objective == "events":
        say(f"[fit stz] posterior: emcee, {emcee_steps} steps")
        post, acceptance, _ = stz_search.posterior(residual, out.params, vary, emcee_steps)
        post["acceptance_fraction"] = acceptance
    details = dataclasses.replace(result.details, params=best, unconstrained=flags, statistics=comparison,
                                  posterior=post, derived=derived,
                                  loading={"velocity": record.velocity, "normal_stress": record.p})
    return dataclasses.replace(result, details=details)
