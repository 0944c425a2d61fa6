"""Every velocity step of a record fitted, each with a − b and its real uncertainty
(``stzlab fit rsf FILE`` without a window; docs/rsf.md §5 "Steps of a record").

For each step (:func:`stzlab.fitting.steps.find_steps`) the pre-step window is chosen by
the rule of :mod:`stzlab.fitting.detrend` and the step is fitted along several routes:

- ``pre`` (the primary route, the xlook / ``steadystate`` practice): a line in slip fitted
  to the pre-step window and held fixed through the step;
- ``none``: no trend;
- ``fit``: the trend fitted with the step;
- ``pre-half``: as ``pre`` on the half of the pre-step window nearest the step (a window choice);
- ``near``: no trend, on the stretch next to the step over which the pre-step line moves
  friction by less than the record's scatter (``detrend.near_start``).

The primary route (``detrend="auto"``, the rule of :mod:`stzlab.fitting.detrend`) is ``pre``
when the pre-step trend persists through the step (``detrend.trend_persistence``: a
background), ``near`` when it does not (the tail of a transient, which a line held through the
step would misread), and ``none`` (the route assuming least) when the record cannot decide
(too few independent bin means for its correlated noise, or a trend within its errors of
zero); ``undecided`` says which. ``near`` is fitted only when it is the primary route.
a − b is the primary route's. Its uncertainty is one story: the interval is the primary
a − b ± INTERVAL_SIGMAS × ``a_minus_b_stderr``, as wide as needed to hold every route's
a − b ± INTERVAL_SIGMAS of its own covariance standard errors (lmfit's propagation through
the covariance, corr(a, b) included, plus a held trend's standard error); so the stderr is at
least the covariance σ and at least half the spread (largest distance of another route's
a − b from the primary), both also reported. The sign is determined when the interval
excludes 0.

Lab units throughout: Dc [µm], k and trend [1/µm], velocities [µm/s], time [s].
"""

import math
from dataclasses import replace

import numpy as np

from ..errors import FitError
from . import rsf, rsf_misfit
from .detrend import (
    POST_STEADY_SHARE,
    binned_slope,
    line_fit,
    near_start,
    pre_step_window,
    steady_state,
    trend_persistence,
)
from .rate_ratio import RATE_RATIO_BAND, RateDependenceRatio, rate_dependence_ratio  # noqa: F401 (their home before)
from .rsf_stepfit import DETREND, INTERVAL_SIGMAS, K_UNDETERMINED, Route, StepFit, combine  # noqa: F401 (their home before)
from .steps import find_steps, window_from_table

#: most rows of a step's fit (every n-th row beyond)
FIT_ROWS = 3000
FOUND = "the velocities found"  # how messages name the step finder's velocities


def _window(table, start, end, step, source, fit_rows=FIT_ROWS):
    """StepWindow of rows [start, end) of ``table`` thinned to at most ``fit_rows`` rows (None: all)."""
    stride = max(1, -(-(end - start) // fit_rows)) if fit_rows else 1
    rows = table.iloc[start:end:stride].reset_index(drop=True)
    label = f"{source} rows {start}:{end}" + (f" (every {stride})" if stride > 1 else "")
    return window_from_table(
        rows, rows=(0, len(rows)), velocities=(step.v_before, step.v_after), source=label, given_by=FOUND
    )


def _route(detrend, w, pre_lp, trend, law, stiffness, guess, max_nfev, trend_stderr=0.0):
    """Fit one route; the primary ('pre' without a guess) starts from several k (fit_rsf_free_k).
    A held trend's standard error [1/µm] is carried into a − b's: σ_trend × the slip from the
    step to the middle of the post-step steady stretch / ln(v2/v1), in quadrature."""
    kw = {"law": law, "max_nfev": max_nfev}
    g = dict(guess or {})
    free = detrend == "fit"  # the trend fitted (started from the pre-step line), else held
    g["trend"] = 0.0 if detrend == "none" else trend
    try:
        if stiffness is None and guess is None:
            res = rsf.fit_rsf_free_k([w], trend=free, guess=g, **kw)
        else:
            res = rsf.fit_rsf([w], stiffness=stiffness, trend=free, guess=g, **kw)
    except FitError as exc:
        return Route(detrend, (w.t[0], w.t[-1]), pre_lp, trend, math.nan, None, None, str(exc))
    if not res.success:
        return Route(
            detrend,
            (w.t[0], w.t[-1]),
            pre_lp,
            trend,
            math.nan,
            None,
            None,
            f"did not converge after {res.nfev} evaluations ({res.message}); raise --max-nfev or start closer",
        )
    sd = res.stderr.get("a_minus_b")
    if sd is not None and trend_stderr and detrend != "fit":
        x_step = float(np.interp(w.change_times[0], w.t, w.lp_disp))
        lever = (
            (w.lp_disp[-1] - x_step) * (1 - POST_STEADY_SHARE / 2) / abs(math.log(w.velocities[1] / w.velocities[0]))
        )
        sd = math.hypot(sd, trend_stderr * lever)
    return Route(
        detrend,
        (float(w.t[0]), float(w.t[-1])),
        pre_lp,
        float(res.values.get("trend", trend)),
        res.values["a_minus_b"],
        sd,
        res,
    )


def fit_step(
    table,
    step,
    law="aging",
    stiffness=None,
    max_nfev=None,
    source="record",
    emcee_steps=None,
    detrend="auto",
    rule=True,
    fit_rows=FIT_ROWS,
    onsets=None,
):
    """:class:`StepFit` of one :class:`~stzlab.fitting.steps.VelocityStep` of ``table``
    (time [s], lp_disp [µm], mu): the pre-step window (by the rule of ``fitting.detrend``, or
    with ``rule`` False all rows from ``step.first``, and no 'pre-half' route; at most
    ``fit_rows`` rows fitted, None: all), the routes with ``detrend`` the primary one ('auto':
    'pre' or 'near' by the persistence test, module docstring), a − b and its uncertainty.
    ``stiffness`` [1/µm] fixed, or None to fit k. ``onsets``: the slip-event onsets [s] of the
    whole record (``rsf_misfit.slip_onsets``; None: detected on ``table``), for the misfit test."""
    if detrend not in DETREND and detrend != "auto":
        raise FitError(f"unknown detrend {detrend!r}; use one of auto, {', '.join(DETREND)}")
    sl = slice(step.first, step.end)
    t, x, mu = (table[c].to_numpy(float)[sl] for c in ("time", "lp_disp", "mu"))
    i_step = step.step - step.first
    pre = pre_step_window(t, x, mu, i_step, whole=not rule)
    persistence = trend_persistence(x, mu, pre, i_step) if rule else None
    why = ""
    if detrend == "auto":
        detrend, why = _auto_route(pre, persistence)
    half = pre.start + (pre.end - pre.start) // 2
    near = near_start(t, x, mu, pre, i_step)
    lines = {
        "pre": (
            pre.start,
            pre.lp_span,
            pre.trend,
            _honest_stderr(pre.trend_stderr, x[pre.start : i_step], mu[pre.start : i_step]),
        ),
        "none": (pre.start, pre.lp_span, 0.0, 0.0),
        "fit": (pre.start, pre.lp_span, pre.trend, 0.0),
        "pre-half": (half, *_half_line(x, mu, half, i_step)),
        "near": (near, (float(x[near]), float(x[i_step - 1])), 0.0, 0.0),
    }
    # a window the user chose is one window: its other routes are the detrend choices alone
    order = [detrend] + (["none"] if detrend == "near" else [])
    order += [d for d in DETREND if d not in (*order, "near") and (rule or d != "pre-half")]
    routes, guess, skipped = [], None, ""
    for d in order:
        start, lp, trend, trend_sd = lines[d]
        try:
            w = _window(table, step.first + start, step.end, step, source, fit_rows)
            route = _route(d, w, lp, trend, law, stiffness, guess, max_nfev, trend_sd)
        except FitError as exc:
            route = Route(d, (math.nan, math.nan), lp, trend, math.nan, None, None, str(exc))
        if d == "near" and route.result is None:
            skipped = route.note  # too short a stretch (a step right after another): 'none' is the primary
            continue
        routes.append(route)
        if routes[0].result is None:
            break  # without the primary fit there is nothing to compare
        guess = {n: v for n, v in routes[0].result.values.items() if n != "a_minus_b"}
    if skipped:
        routes[0] = replace(routes[0], note=f"the stretch next to the step could not be fitted: {skipped}")
    steady = steady_state(x, mu, pre, i_step, step.v_before, step.v_after)
    fit = combine(
        step,
        law,
        pre,
        routes,
        steady,
        stiffness,
        emcee_steps,
        _misfit(routes[0], rsf_misfit.slip_onsets(table) if onsets is None else onsets),
    )
    return replace(fit, persistence=persistence, undecided=why)


def _misfit(primary, onsets):
    """The primary route's :class:`~stzlab.fitting.rsf_misfit.Misfit` with the slip events
    (``onsets`` [s] in the record) inside its window (None without a fit)."""
    if primary.result is None:
        return None
    return rsf_misfit.misfit(primary.result, rsf_misfit.slip_events(onsets, primary.window))


def _auto_route(pre, persistence):
    """(the primary route, '' or why the record cannot decide): 'pre' when the pre-step trend
    persists through the step (a background), 'near' when it does not (a transient), 'none'
    (the route assuming least) when the no-trend or the persistence test cannot decide
    (``detrend``: too few independent bin means, or no power)."""
    if persistence is None:
        return "pre", ""
    if not pre.decided:
        return "none", "the pre-step record is too short for its correlated noise to test a trend"
    if persistence.persists is None:
        return "none", (
            "a kept and an ended pre-step trend fit the record after the step alike "
            "(too few independent bin means, or a trend within its errors of zero)"
        )
    return ("pre" if persistence.persists else "near"), ""


def _half_line(x, mu, start, i_step):
    """(lp_disp span [µm], trend [1/µm], its standard error) of the line fitted to rows [start, i_step)."""
    xs, ms = x[start:i_step], mu[start:i_step]
    slope, _, se = line_fit(xs - x[i_step], ms)
    return (float(xs[0]), float(xs[-1])), slope, _honest_stderr(se, xs, mu[start:i_step])


def _honest_stderr(se, xs, ms):
    """A pre-step line's trend standard error [1/µm]: the larger of the row-wise one and the one
    through bin means as wide as the residual's correlation (``detrend.binned_slope``), since
    the rows of a lab record are not independent."""
    binned = binned_slope(xs, ms).stderr
    return max(se, binned) if math.isfinite(binned) else se


def fit_steps(
    table, law="aging", stiffness=None, max_nfev=None, source="record", emcee_steps=None, detrend="auto", max_steps=None
):
    """A :class:`StepFit` for every step of ``table`` (``find_steps``; the first ``max_steps``
    when given), in time order; the slip events of the record are detected once
    (``rsf_misfit.slip_onsets``)."""
    steps = find_steps(table)[:max_steps]
    onsets = rsf_misfit.slip_onsets(table) if steps else None
    return [fit_step(table, s, law, stiffness, max_nfev, source, emcee_steps, detrend, onsets=onsets) for s in steps]
