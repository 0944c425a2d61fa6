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
The global stage screens each set also at ±15 % of the record's velocity
(``fitting.stz_checks.VELOCITY_STEP``): a set predicted to stick-slip at the record's
velocity but not there is not integrated (a screened constraint; when no set passes, the
screen at the record's velocity alone is used and said). The fitted set is then run there
(``fitting.stz_checks``).
"""

import math
import os
import threading

import numpy as np

from .. import units
from ..errors import FitError, ParameterError
from ..model.mapping import SCREEN_MARGIN, linear_stability
from ..model.ranges import PARAMETER_RANGES, sobol_points
from ..parallel import worker_pool
from . import stz_record
from .stz_checks import VELOCITY_STEP
from .stz_defaults import (  # noqa: F401
    DEFAULT_START,
    DEFAULT_VARY,
    FIXED_BY_DEFAULT,
    RESIDUALS_PER_PARAMETER,
    default_vary_text,
)

#: most seconds between two progress lines of a fit whose stderr is not a terminal (<= 10)
PROGRESS_EVERY = 5.0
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


def default_vary(stats=None):
    """The default varied parameters: :data:`DEFAULT_VARY`, whatever the record holds (its
    thickness drop sets eq (18)'s h1 after the fit: ``fitting.stz.h1_of``)."""
    return list(DEFAULT_VARY)


class FitProgress:
    """Counts a fit's model evaluations and its best chi-square, and the sets the stability
    screen has predicted (``screened`` of ``to_screen``); while it is entered (a context
    manager), a daemon thread gives ``say`` (callable(line) or None) a line "[fit stz]
    STAGE: N evaluations, best chi-square X" (in the screen: "[fit stz] screen: K of N sets
    screened") every ``every`` s, whatever the fit is doing (a scripted run is never silent
    for long)."""

    def __init__(self, say=None, every=PROGRESS_EVERY):
        self.say, self.every = say, every
        self.stage, self.n, self.best = "start", 0, math.inf
        self.screened, self.to_screen = 0, 0
        self._stop = threading.Event()
        self._thread = None

    def count(self, chi2):
        self.n += 1
        self.best = min(self.best, chi2)

    def line(self):
        if self.stage == "screen":
            return f"[fit stz] screen: {self.screened} of {self.to_screen} sets screened (stability, no model runs)"
        return f"[fit stz] {self.stage}: {self.n} evaluations, best chi-square {self.best:.4g}"

    def _run(self):
        while not self._stop.wait(self.every):
            self.say(self.line())

    def __enter__(self):
        if self.say is not None:
            self._thread = threading.Thread(target=self._run, name="fit-stz-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        return False


def sobol_box(vary, n, seed=0):
    """n scrambled-Sobol points (list of {name: value}) in the PARAMETER_RANGES box of ``vary``."""
    return sobol_points({name: PARAMETER_RANGES[name] for name in vary}, n, seed)


def _screen(task):
    """Worker: (k/k_c at the velocity, STZParams, largest k/k_c at the velocity and ±15 % of
    it) of one Sobol set at velocity [µm/s] and normal stress p [MPa]; None when invalid."""
    base, x, velocity, p = task
    try:
        params = base.replace(**x)
    except ParameterError:
        return None
    ratios = [
        linear_stability(params, units.mpa_to_pa(p), units.um_per_s_to_m_per_s(velocity * f))[0]
        for f in (1.0, 1 - VELOCITY_STEP, 1 + VELOCITY_STEP)
    ]
    return ratios[0], params, max(ratios, key=lambda r: -math.inf if math.isnan(r) else r)


def line_points(base, name, n=N_LINE):
    """n sets: ``base`` with ``name`` alone on a grid over its PARAMETER_RANGES (log grid on a log axis)."""
    lo, hi, log = PARAMETER_RANGES[name]
    grid = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    return [{name: float(v)} for v in grid]


#: sets the screen predicts between two updates of its progress (``FitProgress.screened``)
SCREEN_CHUNK = 64


def screened_candidates(base, vary, velocity, p, n=N_SCREEN, seed=0, jobs=1, mapper=None, robust=True, progress=None):
    """[(k/k_c, STZParams)] of the valid sets predicted unstable (k/k_c < SCREEN_MARGIN) at
    velocity [µm/s] and normal stress p [MPa], and with ``robust`` also at ±15 % of the
    velocity: first the start with r0 alone moved along its range (the fewest changes, as
    calibration's first stage), then the Sobol sets in Sobol order; how many were valid;
    and whether the ±15 % screen was applied (False when no set passed it). ``progress``: a
    FitProgress whose ``screened`` counts the sets predicted so far."""
    line = line_points(base, "r0") if "r0" in vary else []
    tasks = [(base, x, velocity, p) for x in line + sobol_box(vary, n, seed)]
    if progress is not None:
        progress.screened, progress.to_screen = 0, len(tasks)
    got = []
    for i in range(0, len(tasks), SCREEN_CHUNK):
        chunk = tasks[i : i + SCREEN_CHUNK]
        got += [g for g in (mapper(_screen, chunk) if mapper else _map(_screen, chunk, jobs)) if g is not None]
        if progress is not None:
            progress.screened += len(chunk)
    at_v = [(g[0], g[1]) for g in got if not g[0] >= SCREEN_MARGIN]  # NaN (no prediction) is kept
    both = [(g[0], g[1]) for g in got if not g[0] >= SCREEN_MARGIN and not g[2] >= SCREEN_MARGIN]
    if robust and both:
        return both, len(got), True
    return at_v, len(got), False


def _map(func, tasks, jobs):
    """func of every task, in order, on ``jobs`` worker processes that never outlive this one
    (:func:`stzlab.parallel.worker_pool`; forked on Linux, so the compiled solver is inherited)."""
    if jobs <= 1 or len(tasks) < 2:
        for t in tasks:
            yield func(t)
        return
    with worker_pool(jobs) as pool:
        yield from pool.map(func, tasks, chunksize=max(1, len(tasks) // (4 * jobs)))


class Mapper:
    """func of every task, in order, on one pool of ``jobs`` worker processes kept for a
    whole fit (global stage, Jacobians, out-of-sample runs); in this process with jobs = 1.
    A context manager: the pool ends with it."""

    def __init__(self, jobs):
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.pool = None

    def __enter__(self):
        if self.jobs > 1:
            self.pool = worker_pool(self.jobs)
        return self

    def __exit__(self, *exc):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
        return False

    def __call__(self, func, tasks):
        tasks = list(tasks)
        if self.pool is None or len(tasks) < 2:
            return [func(t) for t in tasks]
        return list(self.pool.map(func, tasks, chunksize=max(1, len(tasks) // (4 * self.jobs))))


def global_start(
    base,
    vary,
    record,
    rtol,
    evaluate,
    mapper,
    say=print,
    bar=None,
    n_screen=N_SCREEN,
    n_eval=N_EVALUATE,
    progress=None,
    extra=(),
    budget=None,
):
    """[(STZParams, chi-square)] of the global stage, best first, at most N_STARTS of them
    (module docstring). ``evaluate``: the fit's chi-square of one (params, record, rtol)
    task, a top-level function so that the worker processes can pickle it; ``mapper``
    (worker, tasks) -> results in order (the fit's pool); ``extra``: sets evaluated beside
    the screened ones (the given start); ``progress`` a FitProgress counting evaluations;
    ``budget`` (``stz_objective.Budget``) pays for the sets integrated (``n_eval`` and
    ``extra`` fit in it). Raises FitError when no set stick-slips under the record's loading."""
    n_screen = min(n_screen, 64 * 2 ** (len(vary) - 1))  # 64 points on a line, 512 in 4 dimensions
    cands, valid, robust = screened_candidates(
        base, vary, record.velocity, record.p, n_screen, mapper=mapper, progress=progress
    )
    if progress is not None:
        progress.stage = "global stage"
    say(
        f"[fit stz] global stage: {'r0 alone and ' if 'r0' in vary else ''}{n_screen} Sobol sets of "
        f"{', '.join(vary)}: {valid} valid, {len(cands)} predicted unstable at {record.p:.4g} MPa and "
        f"{record.velocity:.4g} µm/s"
        + (
            f" and at ±{VELOCITY_STEP:.0%} of it"
            if robust
            else f" (none also at ±{VELOCITY_STEP:.0%} of it: that screen is dropped)"
        )
    )
    if len(cands) > n_eval:  # an even subsample keeps the spread over the line and the box
        cands = [cands[i] for i in np.linspace(0, len(cands) - 1, max(n_eval, 0)).round().astype(int)]
    sets = list(extra) + [params for _, params in cands]
    if budget is not None and not budget.take(len(sets)):
        raise FitError(f"{len(sets)} global-stage runs do not fit in the {budget.left} runs left of --max-nfev")
    if not sets:
        raise FitError(
            f"no parameter set of {', '.join(vary)} inside their ranges is predicted to stick-slip at "
            f"{record.p:.4g} MPa and {record.velocity:.4g} µm/s; vary other parameters (--vary) or start "
            "from another preset (--params)"
        )
    light = stz_record.light(record)  # what a worker needs: loading, statistics, target
    progress_bar = bar(len(sets), "fit stz: global stage") if bar else None
    scores = []
    for chi2 in mapper(evaluate, [(params, light, rtol) for params in sets]):
        scores.append(chi2)
        if progress is not None:
            progress.count(chi2)
        if progress_bar is not None:
            progress_bar.update(1)
    if progress_bar is not None:
        progress_bar.close()
    ok = [i for i, s in enumerate(scores) if math.isfinite(s)]
    say(
        f"[fit stz] global stage: {len(ok)} of {len(sets)} integrated sets stick-slip"
        + (f"; best chi-square {min(scores[i] for i in ok):.4g}" if ok else "")
    )
    if not ok:
        raise FitError(
            f"none of {len(sets)} parameter sets of {', '.join(vary)} predicted unstable stick-slips "
            f"with at least 4 events at {record.p:.4g} MPa and {record.velocity:.4g} µm/s; vary other "
            "parameters (--vary) or start from another preset (--params)"
        )
    best = sorted(ok, key=lambda j: scores[j])[:N_STARTS]
    return [(sets[i], scores[i]) for i in best]


def unconstrained(result, vary, null=None, pairs=None):
    """{name: reason} of the fitted parameters the record does not constrain: a standard
    error larger than the value, |correlation| > 0.95 with another, or, when the covariance
    is singular, membership of the least-constrained direction ``null`` (names; None: every
    parameter without a standard error). ``pairs``: [(axis, other, r)] of the varied lmfit
    axes (``stz_objective.axis_correlations``; log_<name> and mu_low = mu1 - mu2 read as the
    parameter they move) instead of the correlations of the parameters themselves."""
    flags = {}
    for n in vary:
        err, val = result.stderr.get(n), result.values.get(n)
        reasons = []
        if err is None and (null is None or n in null):
            reasons.append(
                "the statistics do not change along it (singular covariance)" if null else "no standard error"
            )
        elif err is not None and err > SIGMA_LIMIT * abs(val):
            reasons.append(f"standard error {err:.3g} > |value| {abs(val):.3g}")
        if pairs is None:
            reasons += [
                f"correlation {r:+.3f} with {m} (|r| > {CORREL_LIMIT:g})"
                for m, r in (result.correl.get(n) or {}).items()
                if m in vary and abs(r) > CORREL_LIMIT
            ]
        else:
            reasons += [
                f"correlation {r:+.3f} of {_axis(a)} with {_axis(b)} (|r| > {CORREL_LIMIT:g})"
                for a, b, r in pairs
                if n in (_param(a), _param(b))
            ]
        if reasons:
            flags[n] = "; ".join(reasons)
    return flags


def _param(axis):
    """The parameter an lmfit axis moves (log_r0 -> r0, mu_low -> mu1)."""
    return "mu1" if axis == "mu_low" else axis.removeprefix("log_")


def _axis(axis):
    return "mu1 - mu2" if axis == "mu_low" else axis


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
    out = lmfit.minimize(
        residual,
        pars,
        method="emcee",
        steps=int(steps),
        nwalkers=walkers,
        burn=int(BURN_FRACTION * steps),
        is_weighted=True,
        progress=False,
        seed=seed,
    )
    chain = out.flatchain
    summary = {}
    for n in vary:
        col = f"log_{n}" if f"log_{n}" in chain else n
        v = np.exp(chain[col].to_numpy()) if col != n else chain[col].to_numpy()
        q16, q50, q84 = np.percentile(v, [16, 50, 84])
        summary[n] = {"median": float(q50), "q16": float(q16), "q84": float(q84)}
    return summary, float(np.mean(out.acceptance_fraction)), out
