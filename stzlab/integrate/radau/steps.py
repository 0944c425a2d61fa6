"""The pieces of one Radau IIA step, compiled into :func:`.core.radau5`.

The helpers marked ``inline="always"`` are inlined by numba into the caller's IR (no call, no
array reference counting at run time): they exist so that the step loop reads as the
algorithm. They return the scalars they change (numba has no mutable scalars by reference);
arrays are updated in place and the int64 ``stats`` vector counts evaluations
(indices in :mod:`.constants`). Equation numbers: Hairer & Wanner II (1996), §IV.8.
"""

import math

import numpy as np
from numba import njit

from .constants import (
    ALPHA,
    BETA,
    C1,
    C1M1,
    C1MC2,
    C2,
    C2M1,
    DD1,
    DD2,
    DD3,
    EPS,
    FACL,
    FACR,
    FAIL_NEWTON,
    FAIL_NONFINITE,
    GAMMA,
    NEWTON_FAIL,
    NFEV,
    NIT,
    NLU,
    NONFINITE,
    SAFE,
    STEP_TOO_SMALL,
    T11,
    T12,
    T13,
    T21,
    T22,
    T23,
    T31,
    THET,
    TI11,
    TI12,
    TI13,
    TI21,
    TI22,
    TI23,
    TI31,
    TI32,
    TI33,
)
from .dispatch import event, rhs
from .linalg import (
    all_finite,
    dense,
    lu_factor,
    lu_solve,
    resized,
    resized_rows,
    rms_scaled,
    set_row,
)

INLINE = dict(inline="always", error_model="numpy")


@njit(cache=True, error_model="numpy")
def locate_event(model, th, ta, ga, tb, gb, t_new, h_old, cont, ytmp):
    """Root of g(t, u(t)) in [ta, tb] (g(ta) g(tb) < 0) by the Illinois method on the dense output.

    Stops when the bracket is 4 ulp wide (or g is exactly 0); returns the bracket end
    with the smaller |g| (or NaN if g became non-finite).
    """
    side = 0
    for _ in range(200):
        if tb - ta <= 4.0 * EPS * max(abs(ta), abs(tb)):
            break
        tc = (ta * gb - tb * ga) / (gb - ga)
        if not (ta < tc < tb):
            tc = 0.5 * (ta + tb)
        dense(tc, t_new, h_old, cont, ytmp)
        gc = event(model, tc, ytmp, th)
        if not math.isfinite(gc):
            return np.nan
        if gc == 0.0:
            return tc
        if (gc > 0.0) == (gb > 0.0):  # signs, not the product (it may underflow)
            tb, gb = tc, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            ta, ga = tc, gc
            if side == 1:
                gb *= 0.5
            side = 1
    return ta if abs(ga) < abs(gb) else tb


@njit(cache=True, error_model="numpy")
def initial_step(model, th, t0, y0, f0, atol, rtol, span, ytmp, ftmp):
    """Starting step from a two-evaluation estimate of the local error (Hairer-Wanner I, §II.4).

    Returns (h, number of rhs evaluations).
    """
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y0[i])
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, span)
    for i in range(n):
        ytmp[i] = y0[i] + h0 * f0[i]
    rhs(model, t0 + h0, ytmp, th, ftmp)
    if not all_finite(ftmp):
        return 1e-3 * h0, 1
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y0[i])
        d2 += ((ftmp[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h0
    dm = max(d1, d2)
    if dm <= 1e-15:
        h1 = max(1e-6, 1e-3 * h0)
    else:
        h1 = (0.01 / dm) ** 0.25  # error estimate is O(h^4)
    return min(100.0 * h0, h1), 1


@njit(**INLINE)
def retry(h_new, caljac):
    """A failed attempt: retry with h_new, refactorise, and re-evaluate J unless it is fresh.

    Returns (h, reject, last, need_lu, need_jac)."""
    return h_new, True, False, True, not caljac


@njit(**INLINE)
def floor_status(fail):
    """Status when h reached its floor: the cause of the latest rejection."""
    if fail == FAIL_NONFINITE:
        return NONFINITE
    if fail == FAIL_NEWTON:
        return NEWTON_FAIL
    return STEP_TOO_SMALL


@njit(**INLINE)
def factorize(jm, h, e1, e2, piv1, piv2, stats):
    """LU of the real (gamma/h - J) and complex ((alpha + i beta)/h - J) iteration matrices.

    Returns (gamma/h, alpha/h, beta/h, singular)."""
    n = jm.shape[0]
    fac1 = GAMMA / h
    alphn = ALPHA / h
    betan = BETA / h
    for i in range(n):
        for j in range(n):
            e1[i, j] = -jm[i, j]
            e2[i, j] = -jm[i, j]
        e1[i, i] += fac1
        e2[i, i] += complex(alphn, betan)
    stats[NLU] += 1
    singular = lu_factor(e1, piv1) != 0 or lu_factor(e2, piv2) != 0
    return fac1, alphn, betan, singular


@njit(**INLINE)
def predict(first, h, h_old, cont, z, w):
    """Newton starting values: the previous step's collocation polynomial extrapolated (zero at the start)."""
    n = z.shape[1]
    if first:
        for k in range(3):
            for i in range(n):
                z[k, i] = 0.0
                w[k, i] = 0.0
        return
    c3q = h / h_old
    c1q = C1 * c3q
    c2q = C2 * c3q
    for i in range(n):
        ak1 = cont[1, i]
        ak2 = cont[2, i]
        ak3 = cont[3, i]
        z1 = c1q * (ak1 + (c1q - C2M1) * (ak2 + (c1q - C1M1) * ak3))
        z2 = c2q * (ak1 + (c2q - C2M1) * (ak2 + (c2q - C1M1) * ak3))
        z3 = c3q * (ak1 + (c3q - C2M1) * (ak2 + (c3q - C1M1) * ak3))
        z[0, i] = z1
        z[1, i] = z2
        z[2, i] = z3
        w[0, i] = TI11 * z1 + TI12 * z2 + TI13 * z3
        w[1, i] = TI21 * z1 + TI22 * z2 + TI23 * z3
        w[2, i] = TI31 * z1 + TI32 * z2 + TI33 * z3


@njit(**INLINE)
def newton(
    model, th, t, y, h, fac1, alphn, betan, fnewt, faccon, e1, piv1, e2, piv2, z, w, fa, r1, r2, ytmp, ftmp, scal, stats
):
    """Simplified Newton iteration on the transformed stage equations (eq. (8.16)).

    e1, piv1, e2, piv2: the factors of :func:`factorize`; z, w hold the starting values and
    receive the solution; fa, r1, r2, ytmp, ftmp: work arrays. Returns (state, iterations,
    theta, faccon, hhfac) with state 0 converged, 1 failed (halve h), 2 too slow
    (h *= hhfac), 3 non-finite.
    """
    n = y.shape[0]
    faccon = max(faccon, EPS) ** 0.8
    theta = THET
    newt = 0
    dynold = 1.0
    thqold = 1.0
    hhfac = 0.5
    while True:
        if newt >= NIT:
            return 1, newt, theta, faccon, hhfac
        for k in range(3):
            ck = C1 if k == 0 else (C2 if k == 1 else 1.0)
            for i in range(n):
                ytmp[i] = y[i] + z[k, i]
            rhs(model, t + ck * h, ytmp, th, ftmp)
            for i in range(n):
                fa[k, i] = ftmp[i]
        stats[NFEV] += 3
        if not all_finite(fa):
            return 3, newt, theta, faccon, hhfac
        for i in range(n):
            a1 = fa[0, i]
            a2 = fa[1, i]
            a3 = fa[2, i]
            g1 = TI11 * a1 + TI12 * a2 + TI13 * a3
            g2 = TI21 * a1 + TI22 * a2 + TI23 * a3
            g3 = TI31 * a1 + TI32 * a2 + TI33 * a3
            r1[i] = g1 - fac1 * w[0, i]
            r2[i] = complex(g2 - alphn * w[1, i] + betan * w[2, i], g3 - betan * w[1, i] - alphn * w[2, i])
        lu_solve(e1, piv1, r1)
        lu_solve(e2, piv2, r2)
        newt += 1
        dyno = 0.0
        for i in range(n):
            q1 = r1[i] / scal[i]
            q2 = r2[i].real / scal[i]
            q3 = r2[i].imag / scal[i]
            dyno += q1 * q1 + q2 * q2 + q3 * q3
        dyno = math.sqrt(dyno / (3 * n))
        if not math.isfinite(dyno):
            return 3, newt, theta, faccon, hhfac
        if newt > 1 and newt < NIT:
            thq = dyno / dynold
            theta = thq if newt == 2 else math.sqrt(thq * thqold)
            thqold = thq
            if not theta < 0.99:  # diverging (or NaN)
                return 1, newt, theta, faccon, hhfac
            faccon = theta / (1.0 - theta)
            dyth = faccon * dyno * theta ** (NIT - 1 - newt) / fnewt
            if dyth >= 1.0:  # convergence predicted too slow: retry with a smaller step
                qnewt = max(1e-4, min(20.0, dyth))
                hhfac = 0.8 * qnewt ** (-1.0 / (4.0 + NIT - 1 - newt))
                return 2, newt, theta, faccon, hhfac
        dynold = max(dyno, EPS)
        for i in range(n):
            w[0, i] += r1[i]
            w[1, i] += r2[i].real
            w[2, i] += r2[i].imag
            w1 = w[0, i]
            w2 = w[1, i]
            w3 = w[2, i]
            z[0, i] = T11 * w1 + T12 * w2 + T13 * w3
            z[1, i] = T21 * w1 + T22 * w2 + T23 * w3
            z[2, i] = T31 * w1 + w2
        if faccon * dyno <= fnewt:
            return 0, newt, theta, faccon, hhfac


@njit(**INLINE)
def error_norm(model, th, t, y, h, z, f0, e1, piv1, refine, errv, ezv, ytmp, ftmp, scal, stats):
    """Embedded error estimate filtered by (gamma/h - J)^-1, re-filtered once when ``refine``
    (first step, after a rejection) and the estimate fails. Returns the scaled RMS norm,
    clamped to [1e-10, 1e10] (1e10 for a non-finite estimate)."""
    n = y.shape[0]
    hee1 = DD1 / h
    hee2 = DD2 / h
    hee3 = DD3 / h
    for i in range(n):
        ezv[i] = hee1 * z[0, i] + hee2 * z[1, i] + hee3 * z[2, i]
        errv[i] = ezv[i] + f0[i]
    lu_solve(e1, piv1, errv)
    err = rms_scaled(errv, scal)
    if err >= 1.0 and refine and math.isfinite(err):
        for i in range(n):
            ytmp[i] = y[i] + errv[i]
        rhs(model, t, ytmp, th, ftmp)
        stats[NFEV] += 1
        if all_finite(ftmp):
            for i in range(n):
                errv[i] = ftmp[i] + ezv[i]
            lu_solve(e1, piv1, errv)
            err = rms_scaled(errv, scal)
    if not math.isfinite(err):
        err = 1e10
    return max(err, 1e-10)


@njit(**INLINE)
def proposed_step(h, err, newt, naccept, h_acc, err_acc):
    """Next step size: the standard controller, and for an accepted step after the first
    Gustafsson's predictive one when it proposes a smaller step; ratio in [1/FACL, 1/FACR]."""
    fac = min(SAFE, SAFE * (1 + 2 * NIT) / (newt + 2 * NIT))
    quot = max(FACR, min(FACL, err**0.25 / fac))
    if err < 1.0 and naccept >= 1:
        facgus = (h_acc / h) * (err * err / err_acc) ** 0.25 / SAFE
        facgus = max(FACR, min(FACL, facgus))
        quot = max(quot, facgus)
    return h / quot


@njit(**INLINE)
def collocate(y, z, cont, ynew):
    """New state ynew = y + z3 and the dense-output coefficients of the accepted step."""
    for i in range(y.shape[0]):
        z1 = z[0, i]
        z2 = z[1, i]
        z3 = z[2, i]
        yi = y[i] + z3
        c1v = (z2 - z3) / C2M1
        ak = (z1 - z2) / C1MC2
        acont3 = (ak - z1 / C1) / C2
        c2v = (ak - c1v) / C1M1
        cont[0, i] = yi
        cont[1, i] = c1v
        cont[2, i] = c2v
        cont[3, i] = c2v - acont3
        ynew[i] = yi


@njit(**INLINE)
def crossing(model, th, t_prev, g_old, t, g_new, h_old, cont, ytmp):
    """Time of a sign change of g in (t_prev, t] (NaN: none), and False when locating it met a
    non-finite g. A zero exactly at t counts; a zero at t_prev was counted in the step before."""
    if (g_old < 0.0 and g_new > 0.0) or (g_old > 0.0 and g_new < 0.0):
        t_ev = locate_event(model, th, t_prev, g_old, t, g_new, t, h_old, cont, ytmp)
        return t_ev, math.isfinite(t_ev)
    if g_new == 0.0 and g_old != 0.0:
        return t, True
    return np.nan, True


@njit(**INLINE)
def append_event(ev_t, ev_y, ev_dir, n_ev, t_ev, direction, t, y, h_old, cont, ytmp):
    """Store an event (time, state from the dense output, direction), growing the buffers.

    Returns the (possibly new) buffers (ev_t, ev_y, ev_dir)."""
    if n_ev == ev_t.shape[0]:
        ev_t = resized(ev_t, n_ev, 2 * n_ev)
        ev_y = resized_rows(ev_y, n_ev, 2 * n_ev)
        ev_dir = resized(ev_dir, n_ev, 2 * n_ev)
    ev_t[n_ev] = t_ev
    if t_ev == t:
        set_row(ev_y, n_ev, y)
    else:
        dense(t_ev, t, h_old, cont, ytmp)
        set_row(ev_y, n_ev, ytmp)
    ev_dir[n_ev] = direction
    return ev_t, ev_y, ev_dir


@njit(**INLINE)
def fill_output(t_out, y_out, n_out, t_stop, t, y, h_old, cont, ytmp):
    """Dense output at the requested times up to t_stop (exact state at t). Returns the new count."""
    while n_out < t_out.shape[0] and t_out[n_out] <= t_stop:
        if t_out[n_out] == t:
            set_row(y_out, n_out, y)
        else:
            dense(t_out[n_out], t, h_old, cont, ytmp)
            set_row(y_out, n_out, ytmp)
        n_out += 1
    return n_out


@njit(**INLINE)
def append_step(t_steps, y_steps, n_st, t, y):
    """Record (t, y) of an accepted step, growing the buffers. Returns (t_steps, y_steps)."""
    if n_st == t_steps.shape[0]:
        t_steps = resized(t_steps, n_st, 2 * n_st)
        y_steps = resized_rows(y_steps, n_st, 2 * n_st)
    t_steps[n_st] = t
    set_row(y_steps, n_st, y)
    return t_steps, y_steps
