"""The STZ fit's objectives and their evaluation (``fitting.stz``, docs/rsf.md §6): one model
run per trial set under the record's loading, catalogued by the record's detector settings,
gives both the catalogue statistics and the stacked cycle (:func:`evaluate_model`); the
residual of a trial is the stacked cycle's (``stz_waveform.residuals``) followed by the
statistics' (:func:`residual_of`), or the statistics' alone when the record has no target.

Workers (:func:`evaluate_chisqr`, :func:`residual_task`) are top-level functions of
picklable tasks, so the global stage, the finite-difference Jacobian (:class:`Jacobian`)
and the out-of-sample runs share one process pool (``stzlab.parallel.worker_pool``).
"""

import math
from typing import NamedTuple

import lmfit
import numpy as np

from .. import events
from ..errors import ParameterError
from ..integrate import DEFAULT_RTOL, simulate
from ..loading import constant_rate
from ..model.ranges import MISPRINT_CANDIDATES, PARAMETER_RANGES, TABLE1_CLASS, check_independent, fit_axes
from . import stz_waveform
from .result import STZ_PENALTY
from .stz_record import MIN_LATE, JointRecord, catalogue_statistics, light, n_residuals  # noqa: F401

#: residual of a trial set that cannot be evaluated (no events, solver failure, invalid):
#: larger than any real residual so the optimizer never prefers it (result.py: failed-residual policy)
FAILED_RESIDUAL = STZ_PENALTY
#: relative finite-difference step (scipy's convention: times max(1, |x|)): the detected
#: statistics and onsets move by whole samples as events shift against the output grid, so
#: the step must change them far more than that jitter
DIFF_STEP = 1e-2
#: a model's stick-slip is sustained when its last event starts within this many recurrences of the run's end
SUSTAINED_WITHIN = 2.5
#: solver tolerance of the trials: the solver's default. At 1e-6 a set near the stability boundary
#: can skip cycles (a 61 s gap among 7.1 s recurrences, mean recurrence 23 % long) or keep
#: decaying cycles alive, so the fit would chase the solver's error
FIT_RTOL = DEFAULT_RTOL


#: what a fit may vary: the plausible ranges, except Table 1's "P" parameters (not freely
#: adjusted; r0, the misprint candidate of docs/model.md §9, excepted)
FITTABLE = {n: r for n, r in PARAMETER_RANGES.items() if TABLE1_CLASS.get(n) != "P" or n in MISPRINT_CANDIDATES}


#: the axis replacing mu1 when mu1 and mu2 are both varied: mu1 - mu2, the lower branch of
#: eq (3) (mu0 = mu1 + mu2 tanh(B (chi - chi2))). mu1 and mu2 themselves correlate by more
#: than 0.95 on a stacked cycle (the record sees the friction levels the branches set), their
#: difference and mu2 by less (docs/rsf.md §6); mu1 is the lmfit expression mu_low + mu2
MU_LOW = "mu_low"
#: smallest mu1 - mu2 (eq (3) needs mu1 - |mu2| > 0)
MU_LOW_MIN = 0.01


def make_parameters(base, vary):
    """lmfit.Parameters of the STZ parameters named in ``vary``, started at their ``base``
    values clipped into PARAMETER_RANGES. A log-axis parameter is varied as log_<name>, and
    <name> is the expression exp(log_<name>): lmfit propagates its stderr and correlations.
    With mu1 and mu2 both varied, mu1 is varied as MU_LOW = mu1 - mu2 (mu1 its expression)."""
    bad = [v for v in vary if v not in FITTABLE]
    if bad:
        raise ParameterError(f"cannot fit {', '.join(bad)}: fittable parameters are {', '.join(FITTABLE)}")
    check_independent(vary)
    pars = lmfit.Parameters()
    pars.add_many(*fit_axes({n: getattr(base, n) for n in vary}, {n: PARAMETER_RANGES[n] for n in vary}))
    if "mu1" in vary and "mu2" in vary:
        hi = PARAMETER_RANGES["mu1"][1]
        low = max(pars["mu1"].value - pars["mu2"].value, MU_LOW_MIN)
        pars.add(MU_LOW, value=low, min=MU_LOW_MIN, max=hi - PARAMETER_RANGES["mu2"][0])
        pars["mu1"].set(expr=f"{MU_LOW} + mu2", min=-np.inf, max=np.inf)
    return pars


def trial(base, pp, vary):
    """The STZParams of the lmfit parameters ``pp``; None when they are invalid or outside
    PARAMETER_RANGES (an expression axis such as mu1 = mu_low + mu2 is not bounded by lmfit):
    a failed trial."""
    values = {k: pp[k].value for k in vary}
    for k, v in values.items():
        lo, hi, _ = PARAMETER_RANGES[k]
        if not lo * (1 - 1e-12) <= v <= hi * (1 + 1e-12):
            return None
    try:
        return base.replace(**values)
    except ParameterError:
        return None


def axis_correlations(out, limit):
    """[(axis, other, r)] of the varied lmfit axes (log_<name>, mu_low, ...) correlated by
    more than ``limit`` in |r|, each pair once: what the record cannot separate."""
    names = [n for n, p in out.params.items() if p.vary]
    return [
        (n, m, float(r))
        for n in names
        for m, r in (out.params[n].correl or {}).items()
        if m in names and n < m and abs(r) > limit
    ]


class ModelRun(NamedTuple):
    """One trial's run under the record's loading: its detector ``catalogue``, the
    catalogue ``stats`` of the record's keys and the ``stack`` on the record's grid (None
    without a target or with too few cycles)."""

    catalogue: object
    stats: dict
    stack: object


def evaluate_model(params, record, rtol=FIT_RTOL):
    """The :class:`ModelRun` of ``params`` run for ``record.span`` s under the record's
    loading, sampled every ``record.dt`` s and catalogued with the record's detector
    settings; None when the run fails or its stick-slip is not sustained."""
    load = constant_rate(velocity=record.velocity, normal_stress=record.p, duration=record.span)
    res = simulate(params, load, rtol=rtol, dt=record.dt, max_steps=200_000)
    if not res.ok or len(res.events) < MIN_LATE + 1:  # the native events are a cheap pre-check
        return None
    table = res.table()
    cat = events.detect(table, record.settings)
    if not sustained(cat, record.span):
        return None
    stack = None if record.target is None else stz_waveform.model_stack(table, cat, record.target)
    return ModelRun(cat, catalogue_statistics(cat, list(record.stats)), stack)


def model_statistics(params, record, rtol=FIT_RTOL):
    """Model side: the statistics of ``record.stats`` from the record's detector on the
    model's table (:func:`evaluate_model`); None when the run has none."""
    run = evaluate_model(params, record._replace(target=None), rtol)
    return None if run is None else run.stats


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


def trial_residual(params, record, rtol=FIT_RTOL):
    """The residual vector of ``params`` (STZParams or None: a failed trial) against the
    record: the stacked cycle's grid points (when the record has a target), then the
    statistics; FAILED_RESIDUAL everywhere when the trial cannot be evaluated. Of a
    :class:`JointRecord`, each segment's residual run at its own loading, concatenated."""
    if isinstance(record, JointRecord):
        parts = []
        for r in record.records:  # a segment that fails fails the set: the others are not run
            parts.append(trial_residual(params, r, rtol))
            if is_failed(parts[-1]):
                return np.full(n_residuals(record), FAILED_RESIDUAL)
        return np.concatenate(parts)
    failed = np.full(n_residuals(record), FAILED_RESIDUAL)
    run = None if params is None else evaluate_model(params, record, rtol)
    if run is None:
        return failed
    r_stats = residual_of(run.stats, record)
    if np.any(r_stats >= FAILED_RESIDUAL):
        return failed
    if record.target is None:
        return r_stats
    r_wave = stz_waveform.residuals(run.stack, record.target)
    return failed if r_wave is None else np.concatenate([r_wave, r_stats])


def chisqr(r):
    return float(np.sum(np.asarray(r, float) ** 2))


def is_failed(r):
    return bool(np.any(np.abs(np.asarray(r, float)) >= FAILED_RESIDUAL))


def evaluate_chisqr(task):
    """Worker of the global stage: chi-square of one (params, record, rtol) (inf when it fails)."""
    r = trial_residual(*task)
    return math.inf if is_failed(r) else chisqr(r)


def residual_task(task):
    """Worker of the Jacobian: the residual vector of one (params, record, rtol)."""
    return trial_residual(*task)


class Budget:
    """The fit's model-evaluation budget (``--max-nfev``): at most ``limit`` trial runs in all
    stages; ``spent`` so far, and ``cut`` once a run was refused for want of budget."""

    def __init__(self, limit):
        self.limit, self.spent, self.cut = int(limit), 0, False

    @property
    def left(self):
        return self.limit - self.spent

    def take(self, k=1):
        """True (and ``k`` runs spent) when ``k`` more runs fit in the budget; else False."""
        if self.spent + k > self.limit:
            self.cut = True
            return False
        self.spent += k
        return True


def objective(base, vary, record, rtol, progress, cache, budget):
    """Residual function of lmfit parameters (:func:`trial_residual`); counts each
    evaluation on ``progress``, keeps every (values: residual) and the last in ``cache`` (a
    point asked again, as lmfit asks for its result, costs no run), and runs a new point only
    while ``budget`` allows: past it, the point is a failed trial (the step is rejected)."""

    def residual(pp):
        key = _key(pp)
        r = cache.get(key)
        if r is None:
            if not budget.take():
                return np.full(n_residuals(record), FAILED_RESIDUAL)
            r = cache[key] = trial_residual(trial(base, pp, vary), record, rtol)
            progress.count(math.inf if is_failed(r) else chisqr(r))
        cache["last"] = (key, r)
        return r

    return residual


def _key(pp):
    return tuple(float(p.value) for p in pp.values() if p.vary)


class Jacobian:
    """Forward-difference Jacobian of :func:`objective` in lmfit's varied variables (log
    axes in log), its perturbed runs mapped on ``mapper`` (a function (worker, tasks) ->
    results: the fit's process pool). Step DIFF_STEP x max(1, |x|), backwards at an upper
    bound or when the forward trial fails. When ``budget`` cannot pay for its runs it is zero
    (the least-squares stops there: a zero gradient)."""

    def __init__(self, base, vary, record, rtol, progress, cache, mapper, budget):
        self.base, self.vary, self.record, self.rtol = base, vary, record, rtol
        self.progress, self.cache, self.mapper, self.budget = progress, cache, mapper, budget
        self.light = light(record)

    def __call__(self, pars, *args, **kws):
        names = [n for n, p in pars.items() if p.vary]
        zero = np.zeros((n_residuals(self.record), len(names)))
        f0 = self.cache.get(_key(pars))
        if f0 is None:
            if not self.budget.take():
                return zero
            f0 = self.cache[_key(pars)] = trial_residual(trial(self.base, pars, self.vary), self.record, self.rtol)
            self.progress.count(math.inf if is_failed(f0) else chisqr(f0))
        if not self.budget.take(len(names)):
            return zero
        steps = []
        for n in names:
            x, hi = pars[n].value, pars[n].max
            h = DIFF_STEP * max(1.0, abs(x))
            steps.append(-h if x + h > hi else h)
        cols = self._columns(pars, names, steps)
        for j, c in enumerate(cols):
            if is_failed(c) and self.budget.take():  # the other side
                steps[j] = -steps[j]
                cols[j] = self._columns(pars, [names[j]], [steps[j]])[0]
        return np.column_stack([np.zeros_like(f0) if is_failed(c) else (c - f0) / h for c, h in zip(cols, steps)])

    def _columns(self, pars, names, steps):
        tasks = []
        for n, h in zip(names, steps):
            pp = pars.copy()
            pp[n].value = pars[n].value + h
            pp.update_constraints()
            tasks.append((trial(self.base, pp, self.vary), self.light, self.rtol))
        cols = list(self.mapper(residual_task, tasks))
        for c in cols:
            self.progress.count(math.inf if is_failed(c) else chisqr(c))
        return cols


def pointwise_objective(base, vary, record, sel, duration, rtol, state):
    """Residual function of lmfit parameters (with delta_t [s]): (model - record) shear stress
    over sigma at the selected record times, the record shifted so that its first event starts
    at the model's first onset + delta_t; the shift used [s] is kept in ``state["shift"]``."""
    load = constant_rate(velocity=record.velocity, normal_stress=record.p, duration=duration)

    def residual(pp):
        failed = np.full(int(sel.sum()), FAILED_RESIDUAL)
        params = trial(base, pp, vary)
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
    derived = {
        "h1": {
            "value": h1,
            "stderr": h1 * record.errors["thickness_drop"] / target,
            "unit": "m",
            "from": "eq (18), the record's thickness drop",
        }
    }
    return params.replace(h1=h1), derived, {**model, "thickness_drop": target}
