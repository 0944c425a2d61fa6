"""The stages of an STZ fit (:func:`.stz.fit_stz`): the global Sobol stage and lmfit least
squares from its best sets, the pointwise stage, the misfit in standard errors, and the
out-of-sample runs and slip checks of the best set."""

import lmfit
import numpy as np

from ..errors import FitError
from . import stz_checks, stz_search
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


def local_fit(start, vary, record, rtol, max_nfev, mapper, progress):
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


def fit_from(starts, vary, record, rtol, max_nfev, mapper, progress, say):
    """The local stage from each start in turn, stopping at the first whose chi-square is
    within twice the residual count; (start, MinimizerResult, residual) of the best."""
    best = None
    for i, start in enumerate(starts):
        progress.stage = f"local stage {i + 1} of {len(starts)}"
        out, residual = local_fit(start, vary, record, rtol, max_nfev, mapper, progress)
        say(
            f"[fit stz] {progress.stage}: chi-square {chisqr(out.residual):.4g} after {out.nfev} runs "
            f"({progress.n} evaluations in all)"
        )
        if best is None or chisqr(out.residual) < chisqr(best[1].residual):
            best = (start, out, residual)
        if chisqr(out.residual) <= 2 * len(out.residual):
            break
    return best


def pointwise_stage(base, vary, record, rtol, max_nfev, window, say):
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


def global_stage(base, vary, record, rtol, max_nfev, mapper, ticker, say, bar):
    """The global, stability-screened Sobol stage (``stz_search.global_start``, the start set
    among its candidates) and the local fits from its best sets (:func:`fit_from`):
    (start, MinimizerResult, residual, misfit) of the best."""
    ticker.stage = "global stage"
    start = trial(base, make_parameters(base, vary), vary)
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
            extra=[start] if start is not None else [],
        )
    ]
    base, out, residual = fit_from(starts, vary, record, rtol, max_nfev, mapper, ticker, say)
    return base, out, residual, misfit_of(record, out.residual)
