"""What goes into and comes out of one :func:`.core.radau5` run: its settings (:class:`Options`,
built by :func:`options` with the types radau5 is compiled for), the check of its arguments,
the outputs at t0 and the :class:`Result` trimmed to what was filled (inlined into the loop)."""

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .constants import (
    EPS,
    GUARD,
    NFEV,
    NONFINITE,
    SUCCESS,
)
from .dispatch import event, guard, rhs
from .linalg import all_finite, resized, resized_rows, set_row
from .steps import (
    INLINE,
)

#: Settings of one :func:`radau5` run (build it with :func:`options`).
Options = namedtuple("Options", "rtol atol record_steps first_step max_step max_steps max_events")


#: What :func:`radau5` returns (see its docstring).
Result = namedtuple("Result", "status t_last y_last y_out n_out t_steps y_steps ev_t ev_y ev_dir stats")


def options(rtol, atol, *, record_steps=False, first_step=0.0, max_step=math.inf, max_steps=1_000_000, max_events=-1):
    """:class:`Options` with the types radau5 is compiled for (one signature, one cache entry).

    rtol: relative tolerance, 10 eps < rtol < 1 (used as given, see module doc). atol:
    absolute tolerance per component, > 0, in the unit of that component. record_steps: also
    return (t, y) at t0 and at every accepted step (the last row is (t_last, y_last)).
    first_step: initial step (0 = automatic estimate). max_step: upper bound on the step
    size (inf allowed), > 0. max_steps: maximum number of step attempts (accepted +
    rejected), >= 1. max_events: < 0 locate all events; 0 do not evaluate the event function;
    k > 0 stop at the k-th event with status EVENT_LIMIT (t_last = its time).
    """
    return Options(
        float(rtol),
        np.ascontiguousarray(atol, dtype=float),
        bool(record_steps),
        float(first_step),
        float(max_step),
        int(max_steps),
        int(max_events),
    )


@njit(**INLINE)
def valid_arguments(t0, y0, t_end, t_out, opts):
    """Consistent arguments (sizes, tolerances, t_end > t0, sorted t_out in [t0, t_end])."""
    n = y0.shape[0]
    ok = n >= 1 and opts.atol.shape[0] == n and t_end > t0 and math.isfinite(t0) and math.isfinite(t_end)
    ok = ok and opts.rtol > 10.0 * EPS and opts.rtol < 1.0 and opts.max_step > 0.0 and opts.first_step >= 0.0
    ok = ok and math.isfinite(opts.first_step) and opts.max_steps >= 1
    if ok:
        for i in range(n):
            if not (opts.atol[i] > 0.0 and math.isfinite(opts.atol[i]) and math.isfinite(y0[i])):
                ok = False
        for k in range(t_out.shape[0]):
            if not (t_out[k] >= t0 and t_out[k] <= t_end) or (k > 0 and t_out[k] < t_out[k - 1]):
                ok = False
    return ok


@njit(**INLINE)
def start_outputs(model, th, t, y, f0, t_out, y_out, record, t_steps, y_steps, use_events, stats):
    """Checks and outputs at t0 (y0 is acceptable, finite f and g). Returns (status, g(t0),
    number of t_out at t0)."""
    if guard(model, t, y, th) != 0:
        return GUARD, 0.0, 0
    rhs(model, t, y, th, f0)
    stats[NFEV] += 1
    if not all_finite(f0):
        return NONFINITE, 0.0, 0
    g0 = 0.0
    if use_events:
        g0 = event(model, t, y, th)
        if not math.isfinite(g0):
            return NONFINITE, g0, 0
    n_out = 0
    while n_out < t_out.shape[0] and t_out[n_out] <= t:
        set_row(y_out, n_out, y)
        n_out += 1
    if record:
        t_steps[0] = t
        set_row(y_steps, 0, y)
    return SUCCESS, g0, n_out


@njit(**INLINE)
def pack_result(status, t, y, y_out, n_out, t_steps, y_steps, n_st, ev_t, ev_y, ev_dir, n_ev, stats):
    """The Result, step and event buffers trimmed to what was filled."""
    return Result(
        status,
        t,
        y,
        y_out,
        n_out,
        resized(t_steps, n_st, n_st),
        resized_rows(y_steps, n_st, n_st),
        resized(ev_t, n_ev, n_ev),
        resized_rows(ev_y, n_ev, n_ev),
        resized(ev_dir, n_ev, n_ev),
        stats,
    )
