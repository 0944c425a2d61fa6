"""What an STZ fit varies by default, where it starts when the given start does not
stick-slip, and which fitted parameters the record does not constrain.

Default parameters (:func:`default_vary`): Table 1's "B" class (bounded by experimental
measurements) plus r0, the documented misprint candidate (docs/model.md §9); never an "E" or
"P" parameter otherwise, and r stays fixed. Each constrains one statistic of the record:
mu1 the friction level, mu2 the friction drop, G0 the stick-phase loading rate (G/p, eq
(7)) and r0 the stability (the frictional rate scale 1/(r0 sqrt p), eq (10)) and with it the
recurrence; B (the steepness of eq (3), hence the compactivity change per friction drop)
joins when the record has a thickness drop.

Global stage (:func:`global_start`): a scrambled Sobol sample of the varied parameters'
PARAMETER_RANGES box (log axes in log space), screened by the linear-stability prediction
(``model.mapping.linear_stability``: a set predicted clearly stable cannot stick-slip and is
not integrated), the rest evaluated with the fit's own objective, on ``jobs`` processes.
"""

import math
import os

import numpy as np

from .. import units
from ..errors import FitError, ParameterError
from ..model.mapping import SCREEN_MARGIN, linear_stability
from ..model.params import PARAMETER_RANGES, sobol_points
from ..parallel import worker_pool

#: default varied parameters: Table 1's B class plus r0 (a record's thickness drop sets eq (18)'s
#: h1 after the fit instead: fitting.stz.h1_of)
DEFAULT_VARY = ("mu1", "mu2", "G0", "r0", "B")
#: starts the local stage refines from the global stage's best sets (its minima are many: a
#: single start ended 5-15 standard errors off records that another start fits within 1)
N_STARTS = 3
#: Sobol points screened (at most; 64 per line, doubling per dimension), and the most of the
#: unscreened ones integrated, in the global stage
N_SCREEN = 512
N_EVALUATE = 48
#: grid points of the one-parameter line (r0 alone) screened before the Sobol sets
N_LINE = 48
#: identifiability flags: a standard error above this multiple of the value, a correlation above this
SIGMA_LIMIT = 1.0
CORREL_LIMIT = 0.95


def default_vary(stats):
    """The default varied parameters for a record with statistics ``stats`` (keys of
    fitting.stz.STATISTICS): :data:`DEFAULT_VARY`, Table 1's B class plus r0, whatever the
    record holds (its thickness drop sets eq (18)'s h1 after the fit: ``fitting.stz.h1_of``)."""
    return list(DEFAULT_VARY)


def sobol_box(vary, n, seed=0):
    """n scrambled-Sobol points (list of {name: value}) in the PARAMETER_RANGES box of ``vary``."""
    return sobol_points({name: PARAMETER_RANGES[name] for name in vary}, n, seed)


def _screen(task):
    """Worker: (k/k_c, STZParams) of one Sobol set at velocity [µm/s] and normal stress p [MPa];
    None when the set is invalid."""
    base, x, velocity, p = task
    try:
        params = base.replace(**x)
    except ParameterError:
        return None
    ratio, _ = linear_stability(params, units.mpa_to_pa(p), units.um_per_s_to_m_per_s(velocity))
    return ratio, params


def line_points(base, name, n=N_LINE):
    """n sets: ``base`` with ``name`` alone on a grid over its PARAMETER_RANGES (log grid on a log axis)."""
    lo, hi, log = PARAMETER_RANGES[name]
    grid = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    return [{name: float(v)} for v in grid]


def screened_candidates(base, vary, velocity, p, n=N_SCREEN, seed=0, jobs=1):
    """[(k/k_c, STZParams)] of the valid sets predicted unstable (k/k_c < SCREEN_MARGIN) at
    velocity [µm/s] and normal stress p [MPa]: first the start with r0 alone moved along its
    range (the fewest changes, as calibration's first stage), then the Sobol sets in Sobol
    order; and how many were valid."""
    out, valid = [], 0
    line = line_points(base, "r0") if "r0" in vary else []
    for got in _map(_screen, [(base, x, velocity, p) for x in line + sobol_box(vary, n, seed)], jobs):
        if got is None:
            continue
        valid += 1
        if not got[0] >= SCREEN_MARGIN:  # NaN (no prediction) is kept
            out.append(got)
    return out, valid


def _map(func, tasks, jobs):
    """func of every task, in order, on ``jobs`` worker processes that never outlive this one
    (:func:`stzlab.parallel.worker_pool`; forked on Linux, so the compiled solver is inherited)."""
    if jobs <= 1 or len(tasks) < 2:
        for t in tasks:
            yield func(t)
        return
    with worker_pool(jobs) as pool:
        yield from pool.map(func, tasks, chunksize=max(1, len(tasks) // (4 * jobs)))


def global_start(base, vary, record, rtol, evaluate, jobs=2, say=print, bar=None, n_screen=N_SCREEN,
                 n_eval=N_EVALUATE):
    """[(STZParams, chi-square)] of the global stage, best first, at most N_STARTS of them
    (module docstring). ``evaluate``:
    the fit's chi-square of one (params, record, rtol) task, a top-level function so that the
    worker processes can pickle it (handed over by ``fitting.stz``, which imports this module).
    Raises FitError when no screened set stick-slips under the record's loading."""
    jobs = max(1, jobs or os.cpu_count() or 1)
    n_screen = min(n_screen, 64 * 2 ** (len(vary) - 1))  # 64 points on a line, 512 in 4 dimensions
    cands, valid = screened_candidates(base, vary, record.velocity, record.p, n_screen, jobs=jobs)
    say(f"[fit stz] global stage: {'r0 alone and ' if 'r0' in vary else ''}{n_screen} Sobol sets of "
        f"{', '.join(vary)}: {valid} valid, "
        f"{len(cands)} predicted unstable at {record.p:.4g} MPa and {record.velocity:.4g} µm/s")
    if not cands:
        raise FitError(f"no parameter set of {', '.join(vary)} inside their ranges is predicted to stick-slip at "
                       f"{record.p:.4g} MPa and {record.velocity:.4g} µm/s; vary other parameters (--vary) or start "
                       "from another preset (--params)")
    if len(cands) > n_eval:  # an even subsample keeps the spread over the line and the box
        cands = [cands[i] for i in np.linspace(0, len(cands) - 1, n_eval).round().astype(int)]
    light = record._replace(t=None, s=None, catalogue=None)  # what a worker needs: loading, statistics, span
    tasks = [(params, light, rtol) for _, params in cands]
    progress = bar(len(tasks), "fit stz: global stage") if bar else None
    scores = []
    for chi2 in _map(evaluate, tasks, jobs):
        scores.append(chi2)
        if progress is not None:
            progress.update(1)
    if progress is not None:
        progress.close()
    ok = [i for i, s in enumerate(scores) if math.isfinite(s)]
    say(f"[fit stz] global stage: {len(ok)} of {len(tasks)} integrated sets stick-slip"
        + (f"; best chi-square {min(scores[i] for i in ok):.4g}" if ok else ""))
    if not ok:
        raise FitError(f"none of {len(tasks)} parameter sets of {', '.join(vary)} predicted unstable stick-slips "
                       f"with at least 4 events at {record.p:.4g} MPa and {record.velocity:.4g} µm/s; vary other "
                       "parameters (--vary) or start from another preset (--params)")
    best = sorted(ok, key=lambda j: scores[j])[:N_STARTS]
    return [(cands[i][1], scores[i]) for i in best]


def unconstrained(result, vary, null=None):
    """{name: reason} of the fitted parameters the record does not constrain: a standard
    error larger than the value, |correlation| > 0.95 with another, or, when the covariance
    is singular, membership of the least-constrained direction ``null`` (names; None: every
    parameter without a standard error)."""
    flags = {}
    for n in vary:
        err, val = result.stderr.get(n), result.values.get(n)
        reasons = []
        if err is None and (null is None or n in null):
            reasons.append("the statistics do not change along it (singular covariance)" if null
                           else "no standard error")
        elif err is not None and err > SIGMA_LIMIT * abs(val):
            reasons.append(f"standard error {err:.3g} > |value| {abs(val):.3g}")
        for m, r in (result.correl.get(n) or {}).items():
            if m in vary and abs(r) > CORREL_LIMIT:
                reasons.append(f"correlation {r:+.3f} with {m}")
        if reasons:
            flags[n] = "; ".join(reasons)
    return flags


#: walkers per varied parameter of the posterior sampling, and the share of steps burnt
WALKERS_PER_PARAMETER = 4
BURN_FRACTION = 0.3


def posterior(residual, pars, vary, steps, seed=0):
    """Posterior of the varied parameters by lmfit's emcee method (``pip install stzlab[mcmc]``),
    started around the best fit ``pars``; the residuals are already in standard errors
    (is_weighted). Returns {name: {median, q16, q84}} (the parameter itself: exp of a log
    axis), the mean acceptance fraction and the lmfit result (its ``flatchain``)."""
    import lmfit

    try:
        import emcee  # noqa: F401  (lmfit's emcee method needs it)
    except ImportError:
        raise FitError("--emcee needs the emcee package: pip install emcee (or stzlab[mcmc])") from None
    nvary = sum(p.vary for p in pars.values())
    walkers = max(WALKERS_PER_PARAMETER * nvary, 2 * nvary + 2)
    out = lmfit.minimize(residual, pars, method="emcee", steps=int(steps), nwalkers=walkers,
                         burn=int(BURN_FRACTION * steps), is_weighted=True, progress=False, seed=seed)
    chain = out.flatchain
    summary = {}
    for n in vary:
        col = f"log_{n}" if f"log_{n}" in chain else n
        v = np.exp(chain[col].to_numpy()) if col != n else chain[col].to_numpy()
        q16, q50, q84 = np.percentile(v, [16, 50, 84])
        summary[n] = {"median": float(q50), "q16": float(q16), "q84": float(q84)}
    return summary, float(np.mean(out.acceptance_fraction)), out
