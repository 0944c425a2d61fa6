"""The :class:`~stzlab.fitting.result.FitResult` of an STZ fit: its :class:`.details.STZDetails`
from what the stages of :func:`.stz.fit_stz` found (:class:`FitStages`): standard errors and
why they are missing, unconstrained directions, eq (18)'s h1 from the thickness drop, the
statistics of record and model, the posterior and the doubts."""

import dataclasses
import math

from ..model.params import STZParams
from . import stz_checks, stz_search
from .details import STZDetails
from .result import from_minimizer, null_direction, why_no_uncertainties
from .stz_objective import axis_correlations, h1_of
from .stz_record import STATISTIC_UNITS


@dataclasses.dataclass(frozen=True)
class FitStages:
    """What the stages of one STZ fit found (:func:`.stz.fit_stz`), for :func:`stz_result`.

    Attributes
    ----------
    out : lmfit.MinimizerResult
        The best least-squares fit (its ``params`` on lmfit's axes, ``log_<name>`` for log axes).
    residual : callable
        Its residual function (re-evaluated for the null direction and the posterior).
    vary : list of str
        The varied parameters.
    best : STZParams
        The best set (SI, as STZParams).
    full, record : stz_record.Record
        The record with its thickness drop, and the one fitted (without it).
    few : str
        The doubt of too few residuals per parameter ("" for none).
    misfit : dict
        {residual group: value}, in standard errors (MPa rms for the pointwise stage).
    state : dict
        The pointwise stage's alignment (``shift`` [s]); empty otherwise.
    runs, slip, curvature, model
        The out-of-sample runs, slip character, stick curvature and model statistics of the
        best set (:func:`.stz_stages.checks_of`).
    """

    out: object
    residual: object
    vary: list
    best: STZParams
    full: object
    record: object
    few: str
    misfit: dict
    state: dict
    runs: list
    slip: dict
    curvature: dict
    model: dict


def stz_result(stages, emcee_steps, objective, ticker, say):
    """The FitResult of the best fit with its STZDetails (:mod:`.stz`'s module docstring)."""
    out, residual, vary, best, full, record, few, misfit, state, runs, slip, curvature, model = (
        getattr(stages, f.name) for f in dataclasses.fields(stages)
    )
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
    cycles = stacked_cycles(record)
    checks = [few] if few else []
    checks += [stz_checks.uncalibrated(cycles)] if stz_checks.uncalibrated(cycles) else []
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
        rejected=stz_checks.reject(out, n_res - len(vary), cycles),  # after from_minimizer, which keeps the stderr
    )
    return dataclasses.replace(result, details=details)


def stacked_cycles(record):
    """Fewest stacked cycles of the record's waveform target (of every segment of a joint
    record); None when the objective has no waveform."""
    parts = getattr(record, "records", None) or (record,)
    counts = [r.target.stack.n for r in parts if r.target is not None]
    return min(counts) if counts else None
