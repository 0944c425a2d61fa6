"""scipy backends: one loading segment with ``scipy.integrate.solve_ivp`` ("Radau", "BDF",
"LSODA"), pure-Python right-hand side and the model's analytic Jacobian."""

import functools
import math

import numpy as np
from scipy.integrate import solve_ivp

from .contract import SegmentResult, Status

METHODS = ("Radau", "BDF", "LSODA")


class _BudgetExhausted(ValueError):
    """Raised inside the scipy RHS when the evaluation budget is used up."""


def backend(method):
    """The segment integrator of scipy method ``method`` (one of :data:`METHODS`)."""
    return functools.partial(integrate_segment, method)


def _functions(spec, th, t1, max_steps):
    """solve_ivp's f, jac and events (up-, down-crossing, unphysical state) for one segment."""
    n = spec.n_state
    budget = [20 * max_steps]  # scipy has no step limit: bound the RHS evaluations instead

    def f(t, y):
        budget[0] -= 1
        if budget[0] < 0:
            raise _BudgetExhausted(f"RHS evaluation budget ({20 * max_steps}) exhausted before t={t1:g} s")
        out = np.empty(n)
        spec.rhs(t, y, th, out)
        return out

    def jac(t, y):
        out = np.empty((n, n))
        spec.jac(t, y, th, out)
        return out

    def up(t, y):
        return spec.event(t, y, th)

    def down(t, y):
        return spec.event(t, y, th)

    def unphysical(t, y):
        return 0.5 - spec.guard(t, y, th)

    up.direction, down.direction = 1.0, -1.0
    unphysical.terminal = True
    return f, jac, [up, down, unphysical]


def _peaks(spec, th, sol, t0, crossings):
    """Peak rate over the accepted steps before each down-crossing (NaN for up-crossings)."""
    step_rates = np.array([spec.rate(sol.y[:, k], th) for k in range(sol.t.size)])
    peaks, prev = [], t0
    for tt, d in crossings:
        if d < 0:
            sel = (sol.t >= prev) & (sol.t <= tt)
            peaks.append(float(step_rates[sel].max()) if sel.any() else spec.imposed(th))
        else:
            peaks.append(math.nan)
        prev = tt
    return np.array(peaks, dtype=float)


def integrate_segment(method, spec, th, t0, t1, y0, rtol, t_out, max_steps):
    """One segment [t0, t1] from y0 with scipy's ``method`` as a :class:`SegmentResult`."""
    n = spec.n_state
    f, jac, events = _functions(spec, th, t1, max_steps)
    try:
        sol = solve_ivp(
            f,
            (t0, t1),
            y0,
            method=method,
            rtol=rtol,
            atol=rtol * spec.atol_scale,
            jac=jac,
            events=events,
            dense_output=True,
        )
    except _BudgetExhausted as exc:
        return SegmentResult.failure(y0, f"scipy {method}: {exc}")._replace(status=Status.MAX_STEPS)
    except ValueError as exc:  # e.g. scipy's event root finder on a non-bracketing trial
        return SegmentResult.failure(y0, f"scipy {method} raised: {' '.join(str(exc).split())}")
    stats = {"nsteps": len(sol.t) - 1, "nfev": sol.nfev, "njev": sol.njev, "nlu": sol.nlu}
    found = sorted(
        [(tt, 1.0, tuple(yy)) for tt, yy in zip(sol.t_events[0], sol.y_events[0])]
        + [(tt, -1.0, tuple(yy)) for tt, yy in zip(sol.t_events[1], sol.y_events[1])]
    )
    crossings = np.array([(tt, d) for tt, d, _ in found], dtype=float).reshape(-1, 2)
    states = np.array([yy for _, _, yy in found], dtype=float).reshape(-1, n)
    if t_out is None:
        t, y = sol.t, sol.y.T
    else:
        t = t_out[t_out <= sol.t[-1]]
        y = sol.sol(t).T if len(t) else np.zeros((0, n))
    if sol.t_events[2].size:
        status, message = Status.GUARD, f"at t={sol.t[-1]:.6g} s {spec.guard_message}"
    elif sol.status != 0:
        status, message = Status.STEP_FAILED, sol.message
    else:
        status, message = Status.SUCCESS, "success"
    return SegmentResult(
        t, y, sol.y[:, -1].copy(), crossings, states, _peaks(spec, th, sol, t0, crossings), status, message, stats
    )
