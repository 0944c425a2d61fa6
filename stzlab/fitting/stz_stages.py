"""The stages of an STZ fit (:func:`.stz.fit_stz`): the global Sobol stage and lmfit least
squares from its best sets, the pointwise stage, the misfit in standard errors, and the
out-of-sample runs and slip checks of the best set."""

import lmfit
import numpy as np

from ..errors import FitError
from . import stz_checks, stz_search
from .stz_defaults import GLOBAL_SHARE
from .stz_objective import (
    Jacobian,
    chisqr,
    evaluate_chisqr,
    evaluate_model,
    make_parameters,
    objective,
    pointwise_objective,
    trial,
)
from .stz_record import JointRecord, n_residuals
from .stz_waveform import stick_curvature


def spent(budget):
    """The words of a fit stopped by its evaluation budget."""
    return f"the evaluation budget of {budget.limit} model runs (--max-nfev) was spent"


def local_fit(start, vary, record, rtol, budget, mapper, progress):
    """lmfit least squares from ``start`` with the pooled Jacobian, within what is left of
    ``budget`` (``stz_objective.Budget``): (MinimizerResult, residual). A fit the budget
    stopped is unconverged (success False, nfev the runs of the whole fit)."""
    cache = {}
    budget.cut = False
    residual = objective(start, vary, record, rtol, progress, cache, budget)
    jac = Jacobian(start, vary, record, rtol, progress, cache, mapper, budget)
    out = lmfit.minimize(
        residual,
        make_parameters(start, vary),
        method="least_squares",
        max_nfev=budget.left + 100,  # the budget binds first: lmfit counts no Jacobian runs, and
        scale_covar=False,  # rejected steps past the budget cost none
        x_scale="jac",
        jac=jac,
    )
    if budget.cut:
        out.success, out.message, out.nfev = False, spent(budget), budget.spent
    return out, residual


def fit_from(starts, vary, record, rtol, budget, mapper, progress, say):
    """The local stage from each start in turn, stopping at the first whose chi-square is
    within twice the residual count, or when ``budget`` is spent; (start, MinimizerResult,
    residual) of the best."""
    best = None
    for i, start in enumerate(starts):
        if budget.left < 1:
            if best is None:
                raise FitError(
                    f"did not converge after {budget.spent} evaluations ({spent(budget)} before the local "
                    "stage); raise --max-nfev or start closer"
                )
            break
        progress.stage = f"local stage {i + 1} of {len(starts)}"
        out, residual = local_fit(start, vary, record, rtol, budget, mapper, progress)
        say(
            f"[fit stz] {progress.stage}: chi-square {chisqr(out.residual):.4g} after {out.nfev} runs "
            f"({progress.n} evaluations in all)"
        )
        if best is None or chisqr(out.residual) < chisqr(best[1].residual):
            best = (start, out, residual)
        if chisqr(out.residual) <= 2 * len(out.residual):
            break
    return best


def pointwise_stage(base, vary, record, rtol, budget, window, say):
    """The pointwise stage from ``base`` within what is left of ``budget`` (each residual one
    trial; lmfit's own count binds, its finite-difference runs included): (MinimizerResult,
    residual, misfit, state)."""
    t = record.t
    lo_t, hi_t = window if window else (record.t_first - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    state = {}
    duration = float(t[-1] - t[0]) * 1.5 + 10.0
    if budget.left < len(vary) + 3:  # the start, one finite-difference Jacobian, one step
        raise FitError(
            f"did not converge after {budget.spent} evaluations ({spent(budget)} before the pointwise "
            "stage); raise --max-nfev or start closer"
        )
    residual = pointwise_objective(base, vary, record, sel, duration, rtol, state)
    pars = make_parameters(base, vary)
    pars.add("delta_t", value=0.0, min=-1.0, max=1.0)  # the alignment itself is fitted [s]
    left = budget.left - 1  # lmfit evaluates once more when it stops at its count
    out = lmfit.minimize(residual, pars, method="least_squares", max_nfev=left, x_scale="jac", scale_covar=False)
    budget.take(min(left + 1, out.nfev + 1))
    if out.aborted:
        out.success, out.message, out.nfev = False, spent(budget), budget.spent
    misfit = {"shear_stress_rms_MPa": float(np.sqrt(np.mean((out.residual * record.sigma) ** 2)))}
    say(f"[fit stz] pointwise: rms {misfit['shear_stress_rms_MPa']:.4g} MPa after {out.nfev} runs")
    return out, residual, misfit, state


def checks_of(best, full, rtol, mapper, loads=None):
    """(out-of-sample runs, slip character {record, model}, stick curvature {record, model},
    model statistics on the full record) of the best set; the out-of-sample runs at ``loads``
    (stz_checks.Loading; default ``stz_checks.out_of_sample_loadings`` of the record's)."""
    loads = loads or stz_checks.out_of_sample_loadings(full.velocity, full.p)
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


def misfit_of(record, residual):
    """{statistic (in standard errors): value} and, with a target, the stacked cycle's rms; of
    a JointRecord, each segment's, its label first."""
    r = np.asarray(residual, float)
    if isinstance(record, JointRecord):
        out, at = {}, 0
        for label, rec in zip(record.labels, record.records):
            n = n_residuals(rec)
            out.update({f"{label}: {k}": v for k, v in misfit_of(rec, r[at : at + n]).items()})
            at += n
        return out
    k = len(r) - len(record.stats)
    out = {f"{n} (in standard errors)": float(v) for n, v in zip(sorted(record.stats), r[k:])}
    if k:
        out["stacked cycle rms (in standard errors)"] = float(np.sqrt(np.mean(r[:k] ** 2)))
    return out


def global_stage(base, vary, record, rtol, budget, mapper, ticker, say, bar):
    """The global, stability-screened Sobol stage (``stz_search.global_start``, the start set
    among its candidates; at most GLOBAL_SHARE of ``budget``) and the local fits from its best
    sets (:func:`fit_from`, the rest): (start, MinimizerResult, residual, misfit) of the best."""
    ticker.stage = "screen"
    start = trial(base, make_parameters(base, vary), vary)
    share = max(1, int(budget.limit * GLOBAL_SHARE))
    extra = [start][:share] if start is not None else []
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
            n_eval=min(stz_search.N_EVALUATE, share - len(extra)),
            progress=ticker,
            extra=extra,
            budget=budget,
        )
    ]
    base, out, residual = fit_from(starts, vary, record, rtol, budget, mapper, ticker, say)
    return base, out, residual, misfit_of(record, out.residual)
