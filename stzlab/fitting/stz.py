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

A record with several loadings (its load-point velocity changes, or with ``segment_by`` its
normal stress steps) is fitted jointly by one set: each segment its own record side, the
residuals concatenated (``fitting.stz_segments``; the result's ``segments`` block).
"""

import dataclasses
from typing import NamedTuple

from ..errors import FitError, ParameterError
from ..model.params import STZParams
from . import stz_search, stz_segments
from .stz_defaults import DEFAULT_MAX_NFEV, OBJECTIVES
from .stz_objective import (
    DIFF_STEP,
    FAILED_RESIDUAL,
    FIT_RTOL,
    FITTABLE,
    Budget,
    h1_of,
    is_failed,
    make_parameters,
    model_statistics,
    residual_of,
    sustained,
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
from .stz_result import FitStages, stz_result
from .stz_stages import checks_of, global_stage, pointwise_stage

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
    max_nfev=DEFAULT_MAX_NFEV,
    jobs=2,
    say=None,
    bar=None,
    emcee_steps=None,
    detector=None,
    progress=None,
    segment_by=None,
    note=None,
):
    """Fit STZ parameters to a stress record (lab units table).

    A record with several loadings is fitted jointly by one set (``fitting.stz_segments``).

    Parameters
    ----------
    table : pandas.DataFrame
        time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa] (optional when
        ``normal_stress`` is given: it overrides the column) and layer_thickness [µm] if measured.
    base : STZParams, optional
        Start values of the varied parameters, fixed values of the rest (default Table 1).
    vary : list of str, optional
        The parameters varied (default ``stz_search.DEFAULT_VARY``).
    normal_stress : float, optional
        Constant normal stress [MPa] of the record.
    objective : str
        One of OBJECTIVES (module docstring): waveform, events, pointwise or both.
    window : (float, float), optional
        (t0, t1) [s] of the record (after alignment) for the pointwise fit.
    sigma : float, optional
        Noise of the shear stress [MPa] (default: estimated).
    rtol : float, optional
        Relative tolerance of the model runs (default FIT_RTOL).
    max_nfev : int
        Model runs of the whole fit, split between its stages as
        ``stz_defaults.budget_text`` says (default DEFAULT_MAX_NFEV).
    jobs : int
        Processes of the fit's pool.
    say, progress : callable(line), optional
        One line per stage; a line (stage, evaluations, best chi-square) every PROGRESS_EVERY s.
    bar : callable(total, label), optional
        Progress-bar factory for the global stage.
    emcee_steps : int, optional
        Also sample the posterior with this many steps per walker (``stz_search.posterior``).
    detector : events.DetectorSettings or dict, optional
        The detector of the record's catalogue and of every model run.
    segment_by : str, optional
        "normal_stress": also split the record at the steps of its normal stress (it is always
        split at the changes of its load-point velocity).
    note : callable(line), optional
        Told once, in one line, when the record is fitted jointly over several segments.

    Returns
    -------
    stzlab.fitting.result.FitResult
        Values in the units of STZParams, with :class:`.details.STZDetails`.
    """
    say, rtol, base = say or _quiet, rtol or FIT_RTOL, base if base is not None else STZParams()
    _check_options(objective, emcee_steps)
    windows = stz_segments.loading_windows(table, normal_stress, segment_by)
    if len(windows) > 1:
        joint = JointFit(table, windows, normal_stress, objective, sigma, detector, segment_by, note or _quiet)
        return _fit_joint(joint, base, vary, rtol, max_nfev, jobs, say, bar, emcee_steps, progress)
    full = record_of(table, sigma, normal_stress, detector, waveform=objective != "events")
    return _fit_one(full, base, vary, objective, window, rtol, max_nfev, jobs, say, bar, emcee_steps, progress)


def _fit_one(full, base, vary, objective, window, rtol, max_nfev, jobs, say, bar, emcee_steps, progress):
    """The fit of a record at one loading (``full``: its Record, thickness drop included)."""
    record = without_thickness(full)  # the thickness drop sets eq (18)'s h1 after the fit (h1_of)
    record = record._replace(target=None) if objective == "pointwise" else record
    vary = list(vary) if vary else stz_search.default_vary()
    make_parameters(base, vary)  # a bad name or a start outside its range fails here, before any run
    few = check_residual_count(n_residuals(record), len(vary)) if objective != "pointwise" else ""
    _announce(say, record, base, vary)
    state, budget = {}, Budget(max_nfev)  # the pointwise alignment (shift [s]); the runs left
    with stz_search.FitProgress(progress) as ticker, stz_search.Mapper(jobs) as mapper:
        if objective != "pointwise":
            base, out, residual, misfit = global_stage(base, vary, record, rtol, budget, mapper, ticker, say, bar)
        if objective in ("pointwise", "both"):
            base = base.replace(**{k: out.params[k].value for k in vary}) if objective == "both" else base
            out, residual, misfit, state = pointwise_stage(base, vary, record, rtol, budget, window, say)
        _check_evaluated(out, record)
        best = base.replace(**{k: out.params[k].value for k in vary})
        ticker.stage = "out-of-sample runs"
        runs, slip, curvature, model = checks_of(best, full, rtol, mapper)
    stages = FitStages(out, residual, vary, best, full, record, few, misfit, state, runs, slip, curvature, model)
    return stz_result(stages, emcee_steps, objective, ticker, say)


def _check_options(objective, emcee_steps):
    """ParameterError for an unknown objective, or --emcee with one it cannot sample."""
    if objective not in OBJECTIVES:
        raise ParameterError(f"objective {objective!r}: use {', '.join(OBJECTIVES)}")
    if emcee_steps and objective not in ("waveform", "events"):
        raise ParameterError(
            f"--emcee samples the waveform or events objective; drop --objective {objective} or --emcee"
        )


def _announce(say, record, base, vary, label=None):
    """The record's (or segment ``label``'s) and the varied parameters' stage lines."""
    say(
        f"[fit stz] {'record' if label is None else 'segment ' + label}: {len(record.catalogue)} events at {record.p:.4g} MPa, {record.velocity:.4g} µm/s; "
        f"{n_residuals(record)} residuals; "
        + ", ".join(f"{k} {v:.4g}±{record.errors[k]:.2g}" for k, v in record.stats.items())
    )
    say(f"[fit stz] varying {', '.join(vary)} (start: {', '.join(f'{n}={getattr(base, n):.4g}' for n in vary)})")


def _check_evaluated(out, record):
    """FitError when no trial set could be evaluated at the best point."""
    if is_failed(out.residual):
        raise FitError(
            f"no trial parameter set could be evaluated at the best point (no stick-slip, or the "
            f"solver failed) under the record's loading ({record.velocity:.4g} µm/s, {record.p:.4g} "
            "MPa): start from parameters that stick-slip there"
        )


class JointFit(NamedTuple):
    """What a joint fit of a record with several loadings is given (:func:`fit_stz`'s arguments)."""

    table: object
    windows: list
    normal_stress: object
    objective: str
    sigma: object
    detector: object
    segment_by: object
    note: object


def _fit_joint(joint, base, vary, rtol, max_nfev, jobs, say, bar, emcee_steps, progress):
    """The fit of one set to every loading segment of a record (``fitting.stz_segments``): the
    segments' residuals concatenated, one chi-square; the FitResult with its ``segments`` block."""
    if joint.objective in ("pointwise", "both"):
        raise FitError(
            f"the record holds {len(joint.windows)} loadings: the {joint.objective} objective fits one "
            "(cut the record to one loading, --time START:END, or fit the stacked cycles, --objective waveform)"
        )
    segments = stz_segments.segments_of(
        joint.table,
        joint.windows,
        joint.sigma,
        joint.normal_stress,
        joint.detector,
        waveform=joint.objective != "events",
        segment_by=joint.segment_by,
    )
    full = stz_segments.joint_of(segments)
    record = full.each(without_thickness)
    used = [s for s in segments if not s.skipped]
    joint.note(
        f"[fit stz] the record holds {len(segments)} loadings ({'; '.join(s.label for s in segments)}): "
        f"fitting {len(used)} of them jointly with one set"
        + (f" ({len(segments) - len(used)} skipped: too short or a hold)" if len(used) < len(segments) else "")
    )
    vary = list(vary) if vary else stz_search.default_vary()
    make_parameters(base, vary)
    few = check_residual_count(n_residuals(record), len(vary))
    for label, rec in zip(record.labels, record.records):
        _announce(say, rec, base, vary, label)
    with stz_search.FitProgress(progress) as ticker, stz_search.Mapper(jobs) as mapper:
        budget = Budget(max_nfev)
        base, out, residual, misfit = global_stage(base, vary, record, rtol, budget, mapper, ticker, say, bar)
        _check_evaluated(out, record)
        best = base.replace(**{k: out.params[k].value for k in vary})
        ticker.stage = "out-of-sample runs"
        loads = stz_segments.joint_loadings(full)
        runs, slip, curvature, model = checks_of(best, full.reference, rtol, mapper, loads)
    ref, fitted = full.reference, record.reference
    stages = FitStages(out, residual, vary, best, ref, fitted, few, misfit, {}, runs, slip, curvature, model)
    result = stz_result(stages, emcee_steps, joint.objective, ticker, say)
    blocks, doubts = stz_segments.segment_blocks(segments, record, out.residual, len(vary), result.details.rejected)
    details = dataclasses.replace(
        result.details,
        segments=blocks,
        checks=list(result.details.checks) + doubts,
        loading={"velocity": ref.velocity, "normal_stress": ref.p, "segment": full.labels[full.main]},
    )
    return dataclasses.replace(result, details=details)
