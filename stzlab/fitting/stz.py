"""Fitting STZ parameters to a stick-slip stress record with lmfit (docs/rsf.md §6).

``fit_stz(table)`` works from its defaults. The record is catalogued once, by the user's
detector settings (``events.DetectorSettings``: the catalogue ``stzlab events`` gives with
the same options), and its late cycles are stacked on their slip onsets
(``fitting.stz_waveform``). Each trial set is run under the record's loading (constant
load-point velocity and normal stress, sampled like the record) and catalogued by the same
detector with the same settings: one definition on both sides.

Objectives (``objective``):

* ``waveform`` (default): the stacked cycle's mean shear stress at each grid point (stick
  and slip) less the record's, whitened by the covariance of the record's mean cycle
  (``stz_waveform.residuals``), followed by the catalogue statistics
  of ``stz_record.STATISTICS`` (Δμ, μ at peak and trough, recurrence, stick loading rate)
  over theirs (``stz_objective.trial_residual``).
* ``events``: the catalogue statistics alone (5 residuals: no test of 5 parameters).
* ``pointwise``: the record shifted so that its first slip starts when the model's does,
  the residual the shear-stress difference at the record's times over the noise; ``both``
  runs ``waveform`` first.

A fit with fewer residuals than varied parameters is refused; one with fewer than
``stz_search.RESIDUALS_PER_PARAMETER`` per parameter is a doubt and gives no standard
errors. Stages: a global, stability-screened Sobol stage (``stz_search.global_start``, the
start among its sets), then lmfit least squares from its best sets with a finite-difference
Jacobian whose runs share the pool. The best set is then run out of sample
(``fitting.stz_checks``: ±15 % velocity, ±2 MPa normal stress) and the character of its
slips compared with the record's. A record's thickness drop sets eq (18)'s h1 after the fit,
in closed form (:func:`h1_of`). Bounds come from ``model.ranges.PARAMETER_RANGES``; log-axis
parameters are varied as ``log_<name>`` (lmfit propagates their standard errors). The result
is a :class:`stzlab.fitting.result.FitResult` (values in the units of STZParams).
"""

import dataclasses
import math

import lmfit
import numpy as np

from ..errors import FitError, ParameterError
from ..model.params import STZParams
from . import stz_checks, stz_search
from .details import STZDetails
from .result import from_minimizer, null_direction, why_no_uncertainties
from .stz_defaults import OBJECTIVES
from .stz_objective import (
    DIFF_STEP,
    FAILED_RESIDUAL,
    FIT_RTOL,
    FITTABLE,
    Jacobian,
    axis_correlations,
    chisqr,
    evaluate_chisqr,
    evaluate_model,
    h1_of,
    is_failed,
    make_parameters,
    model_statistics,
    objective,
    pointwise_objective,
    residual_of,
    sustained,
    trial,
)
from .stz_record import (
    MIN_LATE,
    MODEL_DT_MIN,
    STATISTIC_UNITS,
    STATISTICS,
    Record,
    catalogue_statistics,
    event_statistics,
    loading_of,
    n_residuals,
    per_event,
    record_of,
    without_thickness,
)
from .stz_waveform import stick_curvature

__all__ = [
    "DIFF_STEP",
    "FAILED_RESIDUAL",
    "FITTABLE",
    "FIT_RTOL",
    "MIN_LATE",
    "MODEL_DT_MIN",
    "OBJECTIVES",
    "STATISTICS",
    "STATISTIC_UNITS",
    "Record",
    "catalogue_statistics",
    "event_statistics",
    "fit_stz",
    "h1_of",
    "loading_of",
    "make_parameters",
    "model_statistics",
    "n_residuals",
    "per_event",
    "record_of",
    "residual_of",
    "sustained",
    "without_thickness",
]


def _quiet(line):
    pass


def check_residual_count(n_res, n_vary):
    """FitError with fewer residuals than varied parameters; else the doubt ('' for none) of
    fewer than RESIDUALS_PER_PARAMETER residuals per parameter (its standard errors are not given)."""
    if n_res < n_vary:
        raise FitError(
            f"{n_res} residuals cannot determine {n_vary} parameters; vary fewer (--vary) or fit the "
            "stacked cycles (--objective waveform)"
        )
    if n_res < stz_search.RESIDUALS_PER_PARAMETER * n_vary:
        return (
            f"only {n_res} residuals for {n_vary} varied parameters (fewer than "
            f"{stz_search.RESIDUALS_PER_PARAMETER} per parameter): the fit is a curve through its points, its "
            "standard errors mean nothing"
        )
    return ""


def _local(start, vary, record, rtol, max_nfev, mapper, progress):
    """lmfit least squares from ``start`` with the pooled Jacobian: (MinimizerResult, residual)."""
    cache = {}
    residual = objective(start, vary, record, rtol, progress, cache)
    jac = Jacobian(start, vary, record, rtol, progress, cache, mapper)
    out = lmfit.minimize(
        residual,
        make_parameters(start, vary),
        method="least_squares",
        max_nfev=max_nfev,
        scale_covar=False,
        x_scale="jac",
        jac=jac,
    )
    return out, residual


def _fit_from(starts, vary, record, rtol, max_nfev, mapper, progress, say):
    """The local stage from each start in turn, stopping at the first whose chi-square is
    within twice the residual count; (start, MinimizerResult, residual) of the best."""
    best = None
    for i, start in enumerate(starts):
        progress.stage = f"local stage {i + 1} of {len(starts)}"
        out, residual = _local(start, vary, record, rtol, max_nfev, mapper, progress)
        say(
            f"[fit stz] {progress.stage}: chi-square {chisqr(out.residual):.4g} after {out.nfev} runs "
            f"({progress.n} evaluations in all)"
        )
        if best is None or chisqr(out.residual) < chisqr(best[1].residual):
            best = (start, out, residual)
        if chisqr(out.residual) <= 2 * len(out.residual):
            break
    return best


def _pointwise(base, vary, record, rtol, max_nfev, window, say):
    """The pointwise stage from ``base``: (MinimizerResult, residual, misfit, state)."""
    t = record.t
    lo_t, hi_t = window if window else (record.t_first - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    state = {}
    duration = float(t[-1] - t[0]) * 1.5 + 10.0
    residual = pointwise_objective(base, vary, record, sel, duration, rtol, state)
    pars = make_parameters(base, vary)
    pars.add("delta_t", value=0.0, min=-1.0, max=1.0)  # the alignment itself is fitted [s]
    out = lmfit.minimize(residual, pars, method="least_squares", max_nfev=max_nfev, x_scale="jac", scale_covar=False)
    misfit = {"shear_stress_rms_MPa": float(np.sqrt(np.mean((out.residual * record.sigma) ** 2)))}
    say(f"[fit stz] pointwise: rms {misfit['shear_stress_rms_MPa']:.4g} MPa after {out.nfev} runs")
    return out, residual, misfit, state


def _checks(best, full, rtol, mapper):
    """(out-of-sample runs, slip character {record, model}, stick curvature {record, model},
    model statistics on the full record) of the best set."""
    loads = stz_checks.out_of_sample_loadings(full.velocity, full.p)
    tasks = [(best, load, full.span, full.dt, rtol, full.settings) for load in loads]
    runs = mapper(stz_checks.run_at, tasks)
    run = evaluate_model(best, full, rtol)
    record_dt = float(np.median(np.diff(full.t)))
    slip = {
        "record": stz_checks.slip_character(full.catalogue, record_dt),
        "model": None if run is None else stz_checks.slip_character(run.catalogue, full.dt),
    }
    curvature = {
        "record": None if full.target is None else stick_curvature(full.target.stack),
        "model": None if run is None or run.stack is None else stick_curvature(run.stack),
    }
    return runs, slip, curvature, (run.stats if run is not None else {})


def _misfit(record, residual):
    """{statistic (in standard errors): value} and, with a target, the stacked cycle's rms."""
    r = np.asarray(residual, float)
    k = len(r) - len(record.stats)
    out = {f"{n} (in standard errors)": float(v) for n, v in zip(sorted(record.stats), r[k:])}
    if k:
        out["stacked cycle rms (in standard errors)"] = float(np.sqrt(np.mean(r[:k] ** 2)))
    return out


def fit_stz(
    table,
    base=None,
    vary=None,
    *,
    normal_stress=None,
    objective="waveform",
    window=None,
    sigma=None,
    rtol=None,
    max_nfev=200,
    jobs=2,
    say=None,
    bar=None,
    emcee_steps=None,
    detector=None,
    progress=None,
):
    """Fit STZ parameters to a stress record (lab units table).

    table: DataFrame with time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa]
    (optional when ``normal_stress`` [MPa] is given: it overrides the column), and
    layer_thickness [µm] if measured; base: STZParams (start values of varied parameters,
    fixed values of the rest; default Table 1); vary: names (default
    ``stz_search.DEFAULT_VARY``); objective: one of OBJECTIVES (module docstring); window:
    (t0, t1) [s] of the record (after alignment) for the pointwise fit; sigma: noise [MPa]
    (default: estimated); max_nfev: least-squares budget per start; jobs: processes of the
    fit's pool; say: callable(line) for one line per stage; bar: progress-bar factory(total,
    label) for the global stage; emcee_steps: also sample the posterior
    (``stz_search.posterior``); detector: events.DetectorSettings (or its fields as a dict)
    of the record's catalogue, and of every model run; progress: callable(line) getting a
    line (stage, evaluations, best chi-square) at least every PROGRESS_EVERY s.
    Returns a :class:`stzlab.fitting.result.FitResult` (values in the units of STZParams).
    """
    say = say or _quiet
    rtol = rtol or FIT_RTOL
    base = base if base is not None else STZParams()
    if objective not in OBJECTIVES:
        raise ParameterError(f"objective {objective!r}: use {', '.join(OBJECTIVES)}")
    if emcee_steps and objective not in ("waveform", "events"):
        raise ParameterError(
            f"--emcee samples the waveform or events objective; drop --objective {objective} or --emcee"
        )
    full = record_of(table, sigma, normal_stress, detector, waveform=objective != "events")
    record = without_thickness(full)  # the thickness drop sets eq (18)'s h1 after the fit (h1_of)
    if objective == "pointwise":
        record = record._replace(target=None)
    vary = list(vary) if vary else stz_search.default_vary()
    pars = make_parameters(base, vary)
    few = check_residual_count(n_residuals(record), len(vary)) if objective != "pointwise" else ""
    say(
        f"[fit stz] record: {len(record.catalogue)} events at {record.p:.4g} MPa, {record.velocity:.4g} µm/s; "
        f"{n_residuals(record)} residuals; "
        + ", ".join(f"{k} {v:.4g}±{record.errors[k]:.2g}" for k, v in record.stats.items())
    )
    say(f"[fit stz] varying {', '.join(vary)} (start: {', '.join(f'{n}={getattr(base, n):.4g}' for n in vary)})")
    misfit, state = {}, {}
    with stz_search.FitProgress(progress) as ticker, stz_search.Mapper(jobs) as mapper:
        if objective != "pointwise":
            ticker.stage = "global stage"
            starts = [
                s
                for s, _ in stz_search.global_start(
                    base,
                    vary,
                    record,
                    rtol,
                    evaluate_chisqr,
                    mapper,
                    say=say,
                    bar=bar,
                    progress=ticker,
                    extra=[trial(base, pars, vary)] if trial(base, pars, vary) is not None else [],
                )
            ]
            base, out, residual = _fit_from(starts, vary, record, rtol, max_nfev, mapper, ticker, say)
            misfit = _misfit(record, out.residual)
        if objective in ("pointwise", "both"):
            if objective == "both":
                base = base.replace(**{k: out.params[k].value for k in vary})
            out, residual, misfit, state = _pointwise(base, vary, record, rtol, max_nfev, window, say)
        if is_failed(out.residual):
            raise FitError(
                f"no trial parameter set could be evaluated at the best point (no stick-slip, or the "
                f"solver failed) under the record's loading ({record.velocity:.4g} µm/s, {record.p:.4g} "
                "MPa): start from parameters that stick-slip there"
            )
        best = base.replace(**{k: out.params[k].value for k in vary})
        ticker.stage = "out-of-sample runs"
        runs, slip, curvature, model = _checks(best, full, rtol, mapper)
    return _result(
        out,
        residual,
        vary,
        best,
        full,
        record,
        few,
        misfit,
        state,
        runs,
        slip,
        curvature,
        model,
        emcee_steps,
        objective,
        ticker,
        say,
    )


def _result(
    out,
    residual,
    vary,
    best,
    full,
    record,
    few,
    misfit,
    state,
    runs,
    slip,
    curvature,
    model,
    emcee_steps,
    objective,
    ticker,
    say,
):
    """The FitResult of the best fit with its STZDetails (module docstring)."""
    why = few or why_no_uncertainties(out, residual)
    if few:  # lmfit's own report prints no standard error or correlation either
        for p in out.params.values():
            p.stderr, p.correl = None, None
    units_of = {f.name: f.metadata["unit"] for f in dataclasses.fields(STZParams) if f.metadata.get("unit")}
    result = from_minimizer(
        out,
        "stz",
        why,
        {k: units_of[k] for k in vary if k in units_of},
        names=vary,
        correl_names=list(vary) + (["delta_t"] if "delta_t" in out.params else []),
        json_names=tuple(vary),
        details=STZDetails(params=best, shift=state.get("shift", math.nan), sigma=record.sigma, misfit=misfit),
    )
    null = None
    if why and not few and all(result.stderr.get(n) is None for n in vary) and not out.errorbars:
        null = null_direction(out, residual)[0]  # the parameters of the unconstrained direction
    pairs = axis_correlations(out, stz_search.CORREL_LIMIT) if out.errorbars else None
    flags = stz_search.unconstrained(result, vary, null, pairs) if not few else {}
    best, derived, model = h1_of(best, full, model or {})
    if derived:
        say(f"[fit stz] thickness drop: eq (18)'s h1 = {derived['h1']['value']:.4g} m")
    comparison = {
        k: {
            "record": full.stats[k],
            "stderr": full.errors[k],
            "model": model[k] if math.isfinite(model.get(k, math.nan)) else None,
            "unit": STATISTIC_UNITS[k],
        }
        for k in full.stats
    }
    post = {}
    if emcee_steps:
        say(f"[fit stz] posterior: emcee, {emcee_steps} steps")
        post, acceptance, _ = stz_search.posterior(residual, out.params, vary, emcee_steps)
        post["acceptance_fraction"] = acceptance
    n_res = len(out.residual)
    checks = [few] if few else []
    checks += stz_checks.out_of_sample_doubts(runs) + stz_checks.slip_doubts(slip["record"], slip["model"])
    details = dataclasses.replace(
        result.details,
        params=best,
        unconstrained=flags,
        statistics=comparison,
        posterior=post,
        derived=derived,
        objective=objective,
        n_residuals=n_res,
        n_varied=len(vary),
        out_of_sample=list(runs),
        slip_character=slip,
        stick_curvature=curvature,
        checks=checks,
        evaluations=ticker.n,
        fixed=dict(stz_search.FIXED_BY_DEFAULT) if list(vary) == list(stz_search.DEFAULT_VARY) else {},
        loading={"velocity": record.velocity, "normal_stress": record.p},
    )
    return dataclasses.replace(result, details=details)
