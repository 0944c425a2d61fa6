"""Compiled adaptive Radau IIA (3 stages, order 5) integrator for small stiff systems.

:func:`radau5` integrates y' = f(t, y) for n <= 4 (any small n works; the linear algebra is
dense and unblocked) with the method of Hairer & Wanner, *Solving Ordinary Differential
Equations II* (2nd ed., 1996), §IV.8, as in their code RADAU5:

* Radau IIA collocation at c = ((4 - sqrt 6)/10, (4 + sqrt 6)/10, 1);
* simplified Newton iteration on the system transformed by T (T^-1 A^-1 T block
  diagonal): one real n x n and one complex n x n LU per (h, J), computed by the tiny
  partial-pivoting LU of :mod:`.linalg`; convergence-rate monitoring (theta, eta, kappa-type stopping
  with FNEWT), early step reduction when convergence is predicted too slow; J and the LU
  are reused across steps when Newton converges fast and h changes little;
* embedded error estimate filtered by (I - h gamma0 J)^-1, with the second, re-filtered
  estimate after the first step and after rejected steps;
* Gustafsson's predictive step-size controller, safety factor 0.9, ratio bounds
  0.2 <= h_new / h <= 8, and (our addition) a memory of the step size at which Newton
  last failed, which caps the next steps (NL_SAFE, NL_GROW, NL_STEPS in :mod:`.constants`);
* the collocation polynomial as dense output (for ``t_out``, for events and for the
  Newton starting guess of the next step);
* event location on the dense output by the Illinois method to ~4 ulp in t.

Tolerances are used as given, as scipy's Radau does; the error norm is the RMS of
err_i / (atol_i + rtol |y_i|) with y at the start of the step. RADAU5's mapping to
0.1 rtol^(2/3) is deliberately not applied: on the test problems it flattened the
error-vs-rtol slope to ~0.6 (errors ~10x rtol at 1e-6), without it the slope is ~1 and the
error at a given rtol is close to scipy's, so both methods mean the same by ``rtol``.

Everything runs in nopython mode (no Python objects), model-agnostic: the model is an
integer id dispatched by :mod:`.dispatch`. Compiled code is cached on disk
(``cache=True``); :mod:`stzlab.jitcache` drops the cache when any source feeding it changed.
Forward integration only (t_end > t0). The pieces of a step are in :mod:`.steps`, the
constants in :mod:`.constants`.
"""

import math

import numpy as np
from numba import njit

from .constants import (
    EPS,
    EVENT_LIMIT,
    FAIL_NEWTON,
    FAIL_NONE,
    FAIL_NONFINITE,
    GUARD,
    INVALID_INPUT,
    LAST_STRETCH,
    MAX_STEPS,
    N_STATS,
    NACCEPT,
    NFEV,
    NJEV,
    NL_GROW,
    NL_SAFE,
    NL_STEPS,
    NONFINITE,
    NREJECT,
    NSTEPS,
    QUOT1,
    QUOT2,
    SUCCESS,
    THET,
)
from .dispatch import event, guard, jac, rhs
from .interface import Options, Result, options, pack_result, start_outputs, valid_arguments  # noqa: F401  (re-exported)
from .linalg import all_finite
from .steps import (
    append_event,
    append_step,
    collocate,
    crossing,
    error_norm,
    factorize,
    fill_output,
    floor_status,
    initial_step,
    newton,
    predict,
    proposed_step,
    retry,
)


@njit(cache=True, error_model="numpy")
def radau5(model, th, t0, y0, t_end, t_out, opts):
    """Integrate y' = rhs(model, t, y, th) from (t0, y0) to t_end with Radau IIA (order 5).

    Parameters
    ----------
    model : int
        Model id dispatched by :mod:`.dispatch` (rhs, analytic jac, event, guard).
    th : float64[:]
        Parameter vector handed unchanged to the model functions.
    t0, t_end : float
        Start and end time, t_end > t0 (model time unit; SI seconds for the physical models).
    y0 : float64[n]
        Initial state (not modified).
    t_out : float64[:]
        Non-decreasing output times in [t0, t_end] (may be empty), filled from the dense
        output (exact step state where a t_out coincides with a step point, y0 at t0).
    opts : .interface.Options
        Tolerances and limits, see :func:`.interface.options`.

    Returns
    -------
    .interface.Result
        - status : int, a status code of :mod:`.constants` (SUCCESS, EVENT_LIMIT, or < 0 for
          failure); message in STATUS_MESSAGES.
        - t_last, y_last : where the integration stopped: t_end on SUCCESS, the event time
          on EVENT_LIMIT, otherwise the last accepted, finite, guard-passing state
          (never a rejected or unphysical one).
        - y_out : float64[len(t_out), n], rows ``n_out:`` are NaN (not reached).
        - n_out : int, number of t_out reached (all on SUCCESS).
        - t_steps, y_steps : float64[m], float64[m, n]; empty unless record_steps.
        - ev_t, ev_y, ev_dir : event times, states there, and directions (+1: g goes from
          negative to positive, -1: positive to negative). A crossing is detected when g
          changes sign between two accepted steps (so an even number of crossings inside
          one step is missed) or lands exactly on 0 at a step point (counted once);
          g(t0) itself is never an event.
        - stats : int64[6] = (nsteps attempted, naccept, nreject (error test and Newton
          failures), nfev, njev, nlu (each real + complex factor pair counts once)).

    Failure handling: a non-finite RHS at a Newton stage, a diverging or too slow Newton
    iteration and a singular iteration matrix reject the step and retry with a smaller h
    (these trial states may be unphysical: ``guard`` is applied to accepted states only).
    When h falls below 10 ulp of t the run stops with NONFINITE / NEWTON_FAIL /
    STEP_TOO_SMALL after the cause of the last rejection. A non-finite RHS, Jacobian or event
    value at an accepted state, or a guard hit, stops at once (NONFINITE, GUARD).
    """
    n = y0.shape[0]
    y_out = np.full((t_out.shape[0], n), np.nan)
    stats = np.zeros(N_STATS, np.int64)
    cap_s = 64 if opts.record_steps else 0
    t_steps, y_steps, n_st = np.empty(cap_s), np.empty((cap_s, n)), 0
    cap_e = min(opts.max_events, 64) if opts.max_events > 0 else 8
    ev_t, ev_y, ev_dir, n_ev = np.empty(cap_e), np.empty((cap_e, n)), np.empty(cap_e, np.int64), 0
    y = y0.copy()
    t = t0
    n_out = 0
    g_old = 0.0
    use_events = opts.max_events != 0
    ok = valid_arguments(t0, y0, t_end, t_out, opts)
    rtol = opts.rtol if ok else 1.0
    atol = opts.atol if ok else np.ones(n)
    status = SUCCESS if ok else INVALID_INPUT

    # work arrays: stage derivatives fa, increments z = Y_i - y and w = T^-1 z, Newton residuals
    # r1 (real) and r2 (complex), iteration matrices e1, e2 and their pivots, Jacobian jm, dense
    # output coefficients cont of the last accepted step
    f0, ytmp, ftmp, errv, ezv, scal, y_old = (
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
    )
    fa, z, w, cont = np.empty((3, n)), np.zeros((3, n)), np.zeros((3, n)), np.zeros((4, n))
    r1, r2 = np.empty(n), np.empty(n, np.complex128)
    e1, e2, jm = np.empty((n, n)), np.empty((n, n), np.complex128), np.empty((n, n))
    piv1, piv2 = np.empty(n, np.int64), np.empty(n, np.int64)
    fnewt = max(10.0 * EPS / rtol, min(0.03, math.sqrt(rtol)))
    span = t_end - t0

    if status == SUCCESS:
        status, g_old, n_out = start_outputs(
            model, th, t, y, f0, t_out, y_out, opts.record_steps, t_steps, y_steps, use_events, stats
        )
        n_st = 1 if opts.record_steps and status == SUCCESS else 0
    h = opts.first_step
    if status == SUCCESS and h == 0.0:
        h, nf = initial_step(model, th, t, y, f0, atol, opts.rtol, span, ytmp, ftmp)
        stats[NFEV] += nf
    h = min(h, opts.max_step, span)
    last = False
    if t + LAST_STRETCH * h >= t_end and t_end - t <= opts.max_step:
        h, last = t_end - t, True
    for i in range(n):
        scal[i] = atol[i] + rtol * abs(y[i])

    first, reject, caljac, need_jac, need_lu = True, False, False, True, True
    fail = FAIL_NONE
    faccon, theta = 1.0, THET
    h_old, h_acc, err_acc = h, h, 1e-2
    h_nl, n_nl = np.inf, 0  # step size of the latest Newton failure, accepted steps since then
    fac1 = alphn = betan = 0.0

    while status == SUCCESS:
        if h <= 10.0 * EPS * max(abs(t), 1e-3 * span):
            status = floor_status(fail)
            break
        if stats[NSTEPS] >= opts.max_steps:
            status = MAX_STEPS
            break
        if need_jac:
            jac(model, t, y, th, jm)
            stats[NJEV] += 1
            if not all_finite(jm):
                status = NONFINITE
                break
            caljac, need_jac, need_lu = True, False, True
        if need_lu:
            fac1, alphn, betan, singular = factorize(jm, h, e1, e2, piv1, piv2, stats)
            need_lu = False
            if singular:
                fail = FAIL_NEWTON
                h, reject, last, need_lu, need_jac = retry(0.5 * h, caljac)
                continue
        stats[NSTEPS] += 1

        predict(first, h, h_old, cont, z, w)
        nstate, newt, theta, faccon, hhfac = newton(
            model,
            th,
            t,
            y,
            h,
            fac1,
            alphn,
            betan,
            fnewt,
            faccon,
            e1,
            piv1,
            e2,
            piv2,
            z,
            w,
            fa,
            r1,
            r2,
            ytmp,
            ftmp,
            scal,
            stats,
        )
        if nstate != 0:  # Newton diverged, was too slow, or met a non-finite value
            h_nl, n_nl = h, 0
            stats[NREJECT] += 1
            fail = FAIL_NONFINITE if nstate == 3 else FAIL_NEWTON
            h, reject, last, need_lu, need_jac = retry(h * (hhfac if nstate == 2 else 0.5), caljac)
            continue

        err = error_norm(model, th, t, y, h, z, f0, e1, piv1, first or reject, errv, ezv, ytmp, ftmp, scal, stats)
        hnew = proposed_step(h, err, newt, stats[NACCEPT], h_acc, err_acc)
        if err >= 1.0:  # rejected by the error test
            stats[NREJECT] += 1
            fail = FAIL_NONE
            h, reject, last, need_lu, need_jac = retry(0.1 * h if first else hnew, caljac)
            continue
        h_acc, err_acc = h, max(1e-2, err)

        t_new = t_end if last else t + h
        collocate(y, z, cont, ytmp)
        if not all_finite(ytmp):
            status = NONFINITE
            break
        if guard(model, t_new, ytmp, th) != 0:
            status = GUARD
            break
        g_new = event(model, t_new, ytmp, th) if use_events else 0.0
        if not math.isfinite(g_new):
            status = NONFINITE
            break
        stats[NACCEPT] += 1
        first = False
        t_prev, t, h_old = t, t_new, h
        for i in range(n):
            y_old[i] = y[i]
            y[i] = ytmp[i]

        t_stop = t
        if use_events:
            t_ev, found = crossing(model, th, t_prev, g_old, t, g_new, h_old, cont, ftmp)
            if not found:  # g became non-finite inside the step: stop at its start
                status, t = NONFINITE, t_prev
                for i in range(n):
                    y[i] = y_old[i]
                break
            if math.isfinite(t_ev):
                ev_t, ev_y, ev_dir = append_event(
                    ev_t, ev_y, ev_dir, n_ev, t_ev, 1 if g_old < 0.0 else -1, t, y, h_old, cont, ftmp
                )
                n_ev += 1
                if opts.max_events > 0 and n_ev >= opts.max_events:
                    status, t_stop = EVENT_LIMIT, t_ev
            g_old = g_new
        n_out = fill_output(t_out, y_out, n_out, t_stop, t, y, h_old, cont, ftmp)
        if status == EVENT_LIMIT:
            t = t_stop
            for i in range(n):
                y[i] = ev_y[n_ev - 1, i]
        if opts.record_steps:
            t_steps, y_steps = append_step(t_steps, y_steps, n_st, t, y)
            n_st += 1
        if status != SUCCESS or last:
            break

        # ---- prepare the next step
        rhs(model, t, y, th, f0)
        stats[NFEV] += 1
        if not all_finite(f0):
            status = NONFINITE
            break
        for i in range(n):
            scal[i] = atol[i] + rtol * abs(y[i])
        hnew = min(hnew, opts.max_step, max(h, NL_SAFE * h_nl))
        n_nl += 1
        h_nl = np.inf if n_nl >= NL_STEPS else h_nl * NL_GROW
        if reject:
            hnew = min(hnew, h)
        reject, fail, caljac = False, FAIL_NONE, False
        if t + LAST_STRETCH * hnew >= t_end and t_end - t <= opts.max_step:
            h, last = t_end - t, True
        elif theta <= THET and QUOT1 <= hnew / h <= QUOT2:
            continue  # keep h, J and the factorisations
        else:
            h = hnew
        need_lu = True  # refactorise for the new h, with J from the previous point when Newton was fast
        need_jac = not theta <= THET
    return pack_result(status, t, y, y_out, n_out, t_steps, y_steps, n_st, ev_t, ev_y, ev_dir, n_ev, stats)
