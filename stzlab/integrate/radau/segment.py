"""The compiled backend: one loading segment with :func:`.core.radau5` as a :class:`SegmentResult`."""

import math

import numpy as np
from numba import njit

from ...jitcache import signals_deferred
from ..contract import SegmentResult, Status
from .constants import NACCEPT, NFEV, NJEV, NLU, NREJECT, STATUS_MESSAGES
from .core import radau5
from .dispatch import event
from .interface import options


@njit(cache=True)
def peak_events(model, th, t_steps, y_steps, ev_t, imposed):
    """Peak rate (event value + imposed) over the accepted steps between consecutive
    crossings, for each crossing (the peak preceding it)."""
    n_ev = ev_t.shape[0]
    peaks = np.full(n_ev, -np.inf)
    k = 0
    for i in range(t_steps.shape[0]):
        while k < n_ev and t_steps[i] > ev_t[k]:
            k += 1
        if k == n_ev:
            break
        g = event(model, t_steps[i], y_steps[i], th) + imposed
        if g > peaks[k]:
            peaks[k] = g
    return peaks


@njit(cache=True)
def rates(model, th, imposed, Y):
    """The model's rate indicator (event + imposed) at every row of Y."""
    out = np.empty(Y.shape[0])
    for i in range(Y.shape[0]):
        out[i] = event(model, 0.0, Y[i], th) + imposed
    return out


def integrate_segment(spec, th, t0, t1, y0, rtol, t_out, max_steps):
    """Integrate one segment [t0, t1] from y0 with the compiled Radau IIA method (backend "radau5")."""
    adaptive = t_out is None
    t_req = np.zeros(0) if adaptive else np.ascontiguousarray(t_out, dtype=float)
    opts = options(rtol, rtol * spec.atol_scale, record_steps=True, max_steps=max_steps)
    imposed = spec.imposed(th)
    with signals_deferred():  # a Ctrl-C raised while numba boxes the result crashed the process
        r = radau5(spec.model_id, th, float(t0), np.asarray(y0, dtype=float), float(t1), t_req, opts)
        peaks = peak_events(spec.model_id, th, r.t_steps, r.y_steps, r.ev_t, imposed) if len(r.ev_t) else np.zeros(0)
    down = r.ev_dir < 0
    peaks = np.where(down, np.maximum(peaks, imposed), math.nan)
    code = Status(int(r.status))  # radau5's codes are the Status values
    if code == Status.SUCCESS:
        message = "success"
    elif code == Status.GUARD:
        message = f"at t={r.t_last:.6g} s {spec.guard_message}"
    else:
        message = f"radau5 status {int(r.status)}: {STATUS_MESSAGES.get(int(r.status), 'failure')}"
    stats = {
        "nsteps": int(r.stats[NACCEPT]),
        "nfev": int(r.stats[NFEV]),
        "njev": int(r.stats[NJEV]),
        "nlu": int(r.stats[NLU]),
        "nreject": int(r.stats[NREJECT]),
    }
    t, y = (r.t_steps, r.y_steps) if adaptive else (t_req[: r.n_out], r.y_out[: r.n_out])
    crossings = np.column_stack([r.ev_t, r.ev_dir.astype(float)])
    return SegmentResult(t, y, np.array(r.y_last), crossings, r.ev_y, peaks, code, message, stats)
