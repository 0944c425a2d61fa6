"""Compiled adaptive Radau IIA (3 stages, order 5) integrator for small stiff systems.

:func:`radau5` integrates y' = f(t, y) for n <= 4 (any small n works; the linear algebra is
dense and unblocked) with the method of Hairer & Wanner, *Solving Ordinary Differential
Equations II* (2nd ed., 1996), §IV.8, as in their code RADAU5:

* Radau IIA collocation at c = ((4 - sqrt 6)/10, (4 + sqrt 6)/10, 1);
* simplified Newton iteration on the system transformed by T (T^-1 A^-1 T block
  diagonal): one real n x n and one complex n x n LU per (h, J), computed by the tiny
  partial-pivoting LU below; convergence-rate monitoring (theta, eta, kappa-type stopping
  with FNEWT), early step reduction when convergence is predicted too slow; J and the LU
  are reused across steps when Newton converges fast and h changes little;
* embedded error estimate filtered by (I - h gamma0 J)^-1, with the second, re-filtered
  estimate after the first step and after rejected steps;
* Gustafsson's predictive step-size controller, safety factor 0.9, ratio bounds
  0.2 <= h_new / h <= 8, and (our addition) a memory of the step size at which Newton
  last failed, which caps the next steps (NL_SAFE, NL_GROW, NL_STEPS below);
* the collocation polynomial as dense output (for ``t_out``, for events and for the
  Newton starting guess of the next step);
* event location on the dense output by the Illinois method to ~4 ulp in t.

Tolerances are used as given, as scipy's Radau does; the error norm is the RMS of
err_i / (atol_i + rtol |y_i|) with y at the start of the step. RADAU5's mapping to
0.1 rtol^(2/3) is deliberately not applied: on the test problems it flattened the
error-vs-rtol slope to ~0.6 (errors ~10x rtol at 1e-6), without it the slope is ~1 and the
error at a given rtol is close to scipy's, so both methods mean the same by ``rtol``.

Everything runs in nopython mode (no Python objects), model-agnostic: the model is an
integer id dispatched by :mod:`stzlab._kernels`. Compiled code is cached on disk
(``cache=True``); :mod:`stzlab._jitcache` drops the cache when any source feeding it
changed. Forward integration only (t_end > t0).
"""

import math

import numpy as np
from numba import njit

from . import _jitcache

_jitcache.ensure_fresh()  # must run before numba loads the on-disk cache

from ._kernels import event, guard, jac, rhs  # noqa: E402

# ------------------------------------------------------------------ status codes
SUCCESS = 0          #: reached t_end
EVENT_LIMIT = 1      #: stopped at the max_events-th event (a successful, terminal stop)
MAX_STEPS = -1       #: max_steps step attempts used before t_end
STEP_TOO_SMALL = -2  #: step size fell below 10 ulp of t (error test keeps failing)
GUARD = -3           #: guard() flagged the state after a step as unphysical
NEWTON_FAIL = -4     #: Newton kept failing (divergence, singular matrix) down to the minimal step
NONFINITE = -5       #: rhs, Jacobian or event function gave NaN/inf at an accepted state, or
                     #: at every trial state down to the minimal step
INVALID_INPUT = -6   #: inconsistent arguments (sizes, tolerances, t_out order/range, ...)

STATUS_MESSAGES = {
    SUCCESS: "integration reached t_end",
    EVENT_LIMIT: "integration stopped at the last allowed event (max_events reached)",
    MAX_STEPS: "maximum number of steps reached before t_end",
    STEP_TOO_SMALL: "step size became too small (below 10 ulp of t)",
    GUARD: "the model's guard flagged the state as unphysical; t_last/y_last are the last acceptable state",
    NEWTON_FAIL: "Newton iteration failed repeatedly down to the minimal step size",
    NONFINITE: "the right-hand side, Jacobian or event function returned a non-finite value",
    INVALID_INPUT: "invalid arguments (check sizes, tolerances, t_end > t0, sorted t_out in [t0, t_end])",
}

# ------------------------------------------------------------------ method coefficients
EPS = np.finfo(np.float64).eps
SQ6 = math.sqrt(6.0)
C1 = (4.0 - SQ6) / 10.0
C2 = (4.0 + SQ6) / 10.0
C1M1 = C1 - 1.0
C2M1 = C2 - 1.0
C1MC2 = C1 - C2
# embedded error estimate: err = (gamma/h - J)^-1 (f(t0, y0) + sum_i DD_i z_i / h)
DD1 = -(13.0 + 7.0 * SQ6) / 3.0
DD2 = (-13.0 + 7.0 * SQ6) / 3.0
DD3 = -1.0 / 3.0
# eigenvalues of A^-1: gamma (real), alpha +- i beta
_C81, _C9 = 81.0 ** (1.0 / 3.0), 9.0 ** (1.0 / 3.0)
_U1 = (6.0 + _C81 - _C9) / 30.0
_AL = (12.0 - _C81 + _C9) / 60.0
_BE = (_C81 + _C9) * math.sqrt(3.0) / 60.0
GAMMA = 1.0 / _U1
ALPHA = _AL / (_AL * _AL + _BE * _BE)
BETA = _BE / (_AL * _AL + _BE * _BE)
# T with T^-1 A^-1 T = [[gamma, 0, 0], [0, alpha, -beta], [0, beta, alpha]] (T32 = 1, T33 = 0)
T11 = 9.1232394870892942792e-02
T12 = -0.14125529502095420843
T13 = -3.0029194105147424492e-02
T21 = 0.24171793270710701896
T22 = 0.20412935229379993199
T23 = 0.38294211275726193779
T31 = 0.96604818261509293619
TI11 = 4.3255798900631553510
TI12 = 0.33919925181580986954
TI13 = 0.54177053993587487119
TI21 = -4.1787185915519047273
TI22 = -0.32768282076106238708
TI23 = 0.47662355450055045196
TI31 = -0.50287263494578687595
TI32 = 2.5719269498556054292
TI33 = -0.59603920482822492497

# ------------------------------------------------------------------ controller constants
NIT = 7            # max Newton iterations per step
THET = 0.001       # recompute J after a step unless Newton's rate theta <= THET
SAFE = 0.9         # safety factor of the step-size controller
FACL = 5.0         # h_new >= h / FACL
FACR = 0.125       # h_new <= h / FACR
QUOT1 = 1.0        # keep h (and J, LU) when h_new / h in [QUOT1, QUOT2] and theta <= THET
QUOT2 = 1.2
LAST_STRETCH = 1.0001  # take t_end in one step when t + LAST_STRETCH h_new >= t_end
# Newton-limited step memory (our addition to RADAU5): after a Newton failure at step h_f,
# later steps are capped at NL_SAFE h_f, the cap relaxing by NL_GROW per accepted step and
# lifted after NL_STEPS accepted steps without Newton failure. On strongly nonlinear
# problems (the STZ law) the error estimate alone keeps proposing steps that Newton cannot
# solve (fail, halve, grow x8, fail, ...); the cap cut the RHS evaluations of 100 s of STZ
# stick-slip by ~25 % and removed spurious events at rtol 1e-6, while problems whose step
# must grow by decades (Robertson) are freed after NL_STEPS steps.
NL_SAFE = 0.8
NL_GROW = 1.1
NL_STEPS = 10

_FAIL_NONE = 0
_FAIL_NEWTON = 1
_FAIL_NONFINITE = 2


# ------------------------------------------------------------------ small dense linear algebra
@njit(cache=True, error_model="numpy")
def lu_factor(a, piv):
    """In-place LU with partial pivoting (P a = L U), real or complex ``a`` (n x n).

    Rows are swapped whole (LAPACK convention); ``piv[k]`` is the row swapped with k.
    Returns 0, or k + 1 when the pivot of column k is exactly zero (singular).
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        amax = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > amax:
                amax = v
                p = i
        piv[k] = p
        if amax == 0.0:
            return k + 1
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return 0


@njit(cache=True, error_model="numpy")
def lu_solve(a, piv, b):
    """Solve (L U) x = P b in place in ``b`` with the factors of :func:`lu_factor`."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(cache=True, error_model="numpy")
def _all_finite(v):
    for x in v.flat:
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _rms_scaled(v, scal):
    s = 0.0
    for i in range(v.shape[0]):
        q = v[i] / scal[i]
        s += q * q
    return math.sqrt(s / v.shape[0])


@njit(cache=True, error_model="numpy")
def _dense(t, t_new, h_old, cont, out):
    """Collocation polynomial of the last accepted step [t_new - h_old, t_new] at t."""
    s = (t - t_new) / h_old
    for i in range(out.shape[0]):
        out[i] = cont[0, i] + s * (cont[1, i] + (s - C2M1) * (cont[2, i] + (s - C1M1) * cont[3, i]))


@njit(cache=True, error_model="numpy")
def _set_row(a, k, v):
    """a[k, :] = v as a plain loop (slice assignment compiles far slower in numba)."""
    for i in range(v.shape[0]):
        a[k, i] = v[i]


@njit(cache=True, error_model="numpy")
def _resized(t, y, d, rows, cap):
    """New buffers (t[cap], y[cap, n], d[cap] int64) holding the first ``rows`` rows of t, y, d."""
    t2 = np.empty(cap)
    y2 = np.empty((cap, y.shape[1]))
    d2 = np.empty(cap, np.int64)
    for k in range(rows):
        t2[k] = t[k]
        d2[k] = d[k]
        for i in range(y.shape[1]):
            y2[k, i] = y[k, i]
    return t2, y2, d2


@njit(cache=True, error_model="numpy")
def _locate_event(model, th, ta, ga, tb, gb, t_new, h_old, cont, ytmp):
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
        _dense(tc, t_new, h_old, cont, ytmp)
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
def _initial_step(model, th, t0, y0, f0, atol, rtol, span, ytmp, ftmp):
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
    if not _all_finite(ftmp):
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


# ------------------------------------------------------------------ the integrator
@njit(cache=True, error_model="numpy")
def radau5(model, th, t0, y0, t_end, rtol, atol, t_out, record_steps, first_step, max_step,
           max_steps, max_events):
    """Integrate y' = rhs(model, t, y, th) from (t0, y0) to t_end with Radau IIA (order 5).

    Parameters
    ----------
    model : int
        Model id dispatched by :mod:`stzlab._kernels` (rhs, analytic jac, event, guard).
    th : float64[:]
        Parameter vector handed unchanged to the model functions.
    t0, t_end : float
        Start and end time, t_end > t0 (model time unit; SI seconds for the physical models).
    y0 : float64[n]
        Initial state (not modified).
    rtol : float
        Relative tolerance, 10 eps < rtol < 1 (used as given, see module doc).
    atol : float64[n]
        Absolute tolerance per component, > 0, in the unit of that component.
    t_out : float64[:]
        Non-decreasing output times in [t0, t_end] (may be empty), filled from the dense
        output (exact step state where a t_out coincides with a step point, y0 at t0).
    record_steps : bool
        Also return (t, y) at t0 and at every accepted step; the last row is (t_last, y_last).
    first_step : float
        Initial step (0 = automatic estimate).
    max_step : float
        Upper bound on the step size (np.inf allowed), > 0.
    max_steps : int
        Maximum number of step attempts (accepted + rejected), >= 1.
    max_events : int
        < 0: locate all events; 0: do not evaluate the event function at all;
        k > 0: stop at the k-th event with status EVENT_LIMIT (t_last = its time).

    Returns
    -------
    tuple
        ``(status, t_last, y_last, y_out, n_out, t_steps, y_steps, ev_t, ev_y, ev_dir, stats)``:

        - status : int, a module status code (SUCCESS, EVENT_LIMIT, or < 0 for failure);
          message in STATUS_MESSAGES.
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

    The step loop is deliberately one function: splitting the Newton iteration and the
    error estimate into compiled helpers (even inlined) made it 1.3-1.7x slower on cheap
    right-hand sides (per-call array reference counting), for a JIT time gain of ~8 s.
    """
    n = y0.shape[0]
    n_tout = t_out.shape[0]
    y_out = np.empty((n_tout, n))
    for k in range(n_tout):
        for i in range(n):
            y_out[k, i] = np.nan
    n_out = 0
    stats = np.zeros(6, np.int64)
    nsteps = 0
    naccept = 0
    nreject = 0
    nfev = 0
    njev = 0
    nlu = 0

    cap_s = 64 if record_steps else 0
    t_steps = np.empty(cap_s)
    y_steps = np.empty((cap_s, n))
    d_steps = np.empty(cap_s, np.int64)  # unused companion of the step buffers (shared grow code)
    n_st = 0
    cap_e = 8
    if max_events > 0:
        cap_e = min(max_events, 64)
    ev_t = np.empty(cap_e)
    ev_y = np.empty((cap_e, n))
    ev_dir = np.empty(cap_e, np.int64)
    n_ev = 0

    y = np.empty(n)
    for i in range(n):
        y[i] = y0[i]
    t = t0
    status = SUCCESS

    # ---- validate
    ok = n >= 1 and atol.shape[0] == n and t_end > t0 and math.isfinite(t0) and math.isfinite(t_end)
    ok = ok and rtol > 10.0 * EPS and rtol < 1.0 and max_step > 0.0 and first_step >= 0.0
    ok = ok and math.isfinite(first_step) and max_steps >= 1
    if ok:
        for i in range(n):
            if not (atol[i] > 0.0 and math.isfinite(atol[i]) and math.isfinite(y[i])):
                ok = False
        for k in range(n_tout):
            if not (t_out[k] >= t0 and t_out[k] <= t_end) or (k > 0 and t_out[k] < t_out[k - 1]):
                ok = False
    if not ok:
        status = INVALID_INPUT

    # ---- work arrays
    f0 = np.empty(n)
    fa = np.empty((3, n))           # stage derivatives
    z = np.zeros((3, n))            # stage increments Y_i - y
    w = np.zeros((3, n))            # transformed increments T^-1 z
    r1 = np.empty(n)
    r2 = np.empty(n, np.complex128)
    e1 = np.empty((n, n))
    e2 = np.empty((n, n), np.complex128)
    piv1 = np.empty(n, np.int64)
    piv2 = np.empty(n, np.int64)
    jm = np.empty((n, n))
    cont = np.zeros((4, n))         # dense-output coefficients of the last accepted step
    ytmp = np.empty(n)
    ftmp = np.empty(n)
    errv = np.empty(n)
    ezv = np.empty(n)
    scal = np.empty(n)
    y_old = np.empty(n)

    rtol_i = rtol if ok else 1.0
    atol_i = np.ones(n)
    if ok:
        for i in range(n):
            atol_i[i] = atol[i]
    fnewt = max(10.0 * EPS / rtol_i, min(0.03, math.sqrt(rtol_i)))
    span = t_end - t0
    use_events = max_events != 0
    g_old = 0.0

    if status == SUCCESS:
        if guard(model, t, y, th) != 0:
            status = GUARD
    if status == SUCCESS:
        rhs(model, t, y, th, f0)
        nfev += 1
        if not _all_finite(f0):
            status = NONFINITE
    if status == SUCCESS and use_events:
        g_old = event(model, t, y, th)
        if not math.isfinite(g_old):
            status = NONFINITE
    if status == SUCCESS:
        while n_out < n_tout and t_out[n_out] <= t0:
            _set_row(y_out, n_out, y)
            n_out += 1
        if record_steps:
            t_steps[0] = t
            _set_row(y_steps, 0, y)
            n_st = 1

    # ---- step-size initialisation
    h = first_step
    if status == SUCCESS and h == 0.0:
        h, nf = _initial_step(model, th, t, y, f0, atol, rtol, span, ytmp, ftmp)
        nfev += nf
    h = min(h, max_step, span)
    last = False
    if t + LAST_STRETCH * h >= t_end and t_end - t <= max_step:
        h = t_end - t
        last = True
    for i in range(n):
        scal[i] = atol_i[i] + rtol_i * abs(y[i])

    first = True
    reject = False
    caljac = False
    need_jac = True
    need_lu = True
    fail = _FAIL_NONE
    faccon = 1.0
    theta = THET
    h_old = h
    h_acc = h
    err_acc = 1e-2
    h_nl = np.inf  # step size of the latest Newton failure (relaxed by NL_GROW per accepted step)
    n_nl = 0       # accepted steps since then
    fac1 = 0.0
    alphn = 0.0
    betan = 0.0

    while status == SUCCESS:
        # ---- step-size floor
        if h <= 10.0 * EPS * max(abs(t), 1e-3 * span):
            if fail == _FAIL_NONFINITE:
                status = NONFINITE
            elif fail == _FAIL_NEWTON:
                status = NEWTON_FAIL
            else:
                status = STEP_TOO_SMALL
            break
        if nsteps >= max_steps:
            status = MAX_STEPS
            break
        # ---- Jacobian and factorisations
        if need_jac:
            jac(model, t, y, th, jm)
            njev += 1
            if not _all_finite(jm):
                status = NONFINITE
                break
            caljac = True
            need_jac = False
            need_lu = True
        if need_lu:
            fac1 = GAMMA / h
            alphn = ALPHA / h
            betan = BETA / h
            for i in range(n):
                for j in range(n):
                    e1[i, j] = -jm[i, j]
                    e2[i, j] = -jm[i, j]
                e1[i, i] += fac1
                e2[i, i] += complex(alphn, betan)
            nlu += 1
            need_lu = False
            if lu_factor(e1, piv1) != 0 or lu_factor(e2, piv2) != 0:
                fail = _FAIL_NEWTON
                h *= 0.5
                reject = True
                last = False
                need_lu = True
                need_jac = not caljac
                continue
        nsteps += 1

        # ---- Newton starting values: extrapolated collocation polynomial
        if first:
            for k in range(3):
                for i in range(n):
                    z[k, i] = 0.0
                    w[k, i] = 0.0
        else:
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

        # ---- simplified Newton iteration
        faccon = max(faccon, EPS) ** 0.8
        theta = THET
        newt = 0
        dynold = 1.0
        thqold = 1.0
        nstate = 0  # 0 converged, 1 failed (halve h), 2 too slow (h *= hhfac), 3 non-finite
        hhfac = 0.5
        while True:
            if newt >= NIT:
                nstate = 1
                break
            for k in range(3):
                ck = C1 if k == 0 else (C2 if k == 1 else 1.0)
                for i in range(n):
                    ytmp[i] = y[i] + z[k, i]
                rhs(model, t + ck * h, ytmp, th, ftmp)
                for i in range(n):
                    fa[k, i] = ftmp[i]
            nfev += 3
            if not _all_finite(fa):
                nstate = 3
                break
            for i in range(n):
                a1 = fa[0, i]
                a2 = fa[1, i]
                a3 = fa[2, i]
                g1 = TI11 * a1 + TI12 * a2 + TI13 * a3
                g2 = TI21 * a1 + TI22 * a2 + TI23 * a3
                g3 = TI31 * a1 + TI32 * a2 + TI33 * a3
                r1[i] = g1 - fac1 * w[0, i]
                r2[i] = complex(g2 - alphn * w[1, i] + betan * w[2, i],
                                g3 - betan * w[1, i] - alphn * w[2, i])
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
                nstate = 3
                break
            if newt > 1 and newt < NIT:
                thq = dyno / dynold
                if newt == 2:
                    theta = thq
                else:
                    theta = math.sqrt(thq * thqold)
                thqold = thq
                if theta < 0.99:
                    faccon = theta / (1.0 - theta)
                    dyth = faccon * dyno * theta ** (NIT - 1 - newt) / fnewt
                    if dyth >= 1.0:
                        qnewt = max(1e-4, min(20.0, dyth))
                        hhfac = 0.8 * qnewt ** (-1.0 / (4.0 + NIT - 1 - newt))
                        nstate = 2
                        break
                else:
                    nstate = 1
                    break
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
                break

        if nstate != 0:
            # unexpected rejection: Newton diverged, was too slow, or met a non-finite value
            h_nl = h
            n_nl = 0
            nreject += 1
            if nstate == 2:
                h *= hhfac
                fail = _FAIL_NEWTON
            else:
                h *= 0.5
                fail = _FAIL_NONFINITE if nstate == 3 else _FAIL_NEWTON
            reject = True
            last = False
            need_lu = True
            need_jac = not caljac
            continue

        # ---- error estimate
        hee1 = DD1 / h
        hee2 = DD2 / h
        hee3 = DD3 / h
        for i in range(n):
            ezv[i] = hee1 * z[0, i] + hee2 * z[1, i] + hee3 * z[2, i]
            errv[i] = ezv[i] + f0[i]
        lu_solve(e1, piv1, errv)
        err = _rms_scaled(errv, scal)
        if err >= 1.0 and (first or reject) and math.isfinite(err):
            for i in range(n):
                ytmp[i] = y[i] + errv[i]
            rhs(model, t, ytmp, th, ftmp)
            nfev += 1
            if _all_finite(ftmp):
                for i in range(n):
                    errv[i] = ftmp[i] + ezv[i]
                lu_solve(e1, piv1, errv)
                err = _rms_scaled(errv, scal)
        if not math.isfinite(err):
            err = 1e10
        err = max(err, 1e-10)
        fac = min(SAFE, SAFE * (1 + 2 * NIT) / (newt + 2 * NIT))
        quot = max(FACR, min(FACL, err ** 0.25 / fac))
        hnew = h / quot

        if err >= 1.0:
            # ---- rejected by the error test
            nreject += 1
            fail = _FAIL_NONE
            reject = True
            last = False
            if first:
                h *= 0.1
            else:
                h = hnew
            need_lu = True
            need_jac = not caljac
            continue

        # ---- accepted: Gustafsson's predictive controller
        if naccept >= 1:
            facgus = (h_acc / h) * (err * err / err_acc) ** 0.25 / SAFE
            facgus = max(FACR, min(FACL, facgus))
            quot = max(quot, facgus)
            hnew = h / quot
        h_acc = h
        err_acc = max(1e-2, err)

        t_new = t_end if last else t + h
        for i in range(n):
            z1 = z[0, i]
            z2 = z[1, i]
            z3 = z[2, i]
            ynew = y[i] + z3
            c1v = (z2 - z3) / C2M1
            ak = (z1 - z2) / C1MC2
            acont3 = (ak - z1 / C1) / C2
            c2v = (ak - c1v) / C1M1
            cont[0, i] = ynew
            cont[1, i] = c1v
            cont[2, i] = c2v
            cont[3, i] = c2v - acont3
            ytmp[i] = ynew
        if not _all_finite(ytmp):
            status = NONFINITE
            break
        if guard(model, t_new, ytmp, th) != 0:
            status = GUARD
            break
        g_new = 0.0
        if use_events:
            g_new = event(model, t_new, ytmp, th)
            if not math.isfinite(g_new):
                status = NONFINITE
                break
        # commit the step
        naccept += 1
        first = False
        t_prev = t
        for i in range(n):
            y_old[i] = y[i]
            y[i] = ytmp[i]
        t = t_new
        h_old = h

        # ---- events in (t_prev, t]
        t_stop = t
        if use_events:
            t_ev = np.nan
            if (g_old < 0.0 and g_new > 0.0) or (g_old > 0.0 and g_new < 0.0):
                t_ev = _locate_event(model, th, t_prev, g_old, t, g_new, t, h_old, cont, ftmp)
                if not math.isfinite(t_ev):
                    status = NONFINITE
                    t = t_prev
                    for i in range(n):
                        y[i] = y_old[i]
                    break
            elif g_new == 0.0 and g_old != 0.0:
                t_ev = t
            if math.isfinite(t_ev):
                if n_ev == ev_t.shape[0]:
                    ev_t, ev_y, ev_dir = _resized(ev_t, ev_y, ev_dir, n_ev, 2 * n_ev)
                ev_t[n_ev] = t_ev
                if t_ev == t:
                    _set_row(ev_y, n_ev, y)
                else:
                    _dense(t_ev, t, h_old, cont, ftmp)
                    _set_row(ev_y, n_ev, ftmp)
                ev_dir[n_ev] = 1 if g_old < 0.0 else -1
                n_ev += 1
                if max_events > 0 and n_ev >= max_events:
                    status = EVENT_LIMIT
                    t_stop = t_ev
            g_old = g_new

        # ---- dense output at t_out in (t_prev, t_stop]
        while n_out < n_tout and t_out[n_out] <= t_stop:
            if t_out[n_out] == t:
                _set_row(y_out, n_out, y)
            else:
                _dense(t_out[n_out], t, h_old, cont, ftmp)
                _set_row(y_out, n_out, ftmp)
            n_out += 1
        if status == EVENT_LIMIT:
            t = t_stop
            for i in range(n):
                y[i] = ev_y[n_ev - 1, i]
        if record_steps:
            if n_st == t_steps.shape[0]:
                t_steps, y_steps, d_steps = _resized(t_steps, y_steps, d_steps, n_st, 2 * n_st)
            t_steps[n_st] = t
            _set_row(y_steps, n_st, y)
            n_st += 1
        if status != SUCCESS or last:
            break

        # ---- prepare the next step
        rhs(model, t, y, th, f0)
        nfev += 1
        if not _all_finite(f0):
            status = NONFINITE
            break
        for i in range(n):
            scal[i] = atol_i[i] + rtol_i * abs(y[i])
        hnew = min(hnew, max_step, max(h, NL_SAFE * h_nl))
        n_nl += 1
        h_nl = np.inf if n_nl >= NL_STEPS else h_nl * NL_GROW
        if reject:
            hnew = min(hnew, h)
        reject = False
        fail = _FAIL_NONE
        caljac = False
        if t + LAST_STRETCH * hnew >= t_end and t_end - t <= max_step:
            h = t_end - t
            last = True
        else:
            qt = hnew / h
            if theta <= THET and qt >= QUOT1 and qt <= QUOT2:
                continue  # keep h, J and the factorisations
            h = hnew
        if theta <= THET:
            need_lu = True  # keep J from the previous point, refactor for the new h
        else:
            need_jac = True
            need_lu = True

    stats[0] = nsteps
    stats[1] = naccept
    stats[2] = nreject
    stats[3] = nfev
    stats[4] = njev
    stats[5] = nlu
    t_steps, y_steps, d_steps = _resized(t_steps, y_steps, d_steps, n_st, n_st)
    ev_t, ev_y, ev_dir = _resized(ev_t, ev_y, ev_dir, n_ev, n_ev)
    return (status, t, y, y_out, n_out, t_steps, y_steps, ev_t, ev_y, ev_dir, stats)
