"""The compiled fast path: one loading segment with :func:`stzlab._radau.radau5`.

Called by :func:`stzlab.solve.simulate` for ``method="radau5"``; returns the same segment
dict as the scipy path (t, y, y_last, crossings, crossing_states, peaks, status,
message, stats) so that both feed one :class:`~stzlab.solve.Simulation`.
"""

import math

import numpy as np
from numba import njit

from . import _radau
from ._kernels import event

#: radau5 status -> our Simulation status (guard hits are -3 as in the scipy path)
_STATUS = {_radau.SUCCESS: 0, _radau.GUARD: -3}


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
    """Integrate one segment [t0, t1] from y0 with the compiled Radau IIA method."""
    atol = rtol * spec.atol_scale
    adaptive = t_out is None
    t_req = np.zeros(0) if adaptive else np.ascontiguousarray(t_out, dtype=float)
    (status, t_last, y_last, y_out, n_out, t_steps, y_steps, ev_t, ev_y, ev_dir, stats) = _radau.radau5(
        spec.model_id, th, float(t0), np.asarray(y0, dtype=float), float(t1), float(rtol), atol, t_req,
        True, 0.0, math.inf, int(max_steps), -1)
    imposed = spec.imposed(th)
    peaks = peak_events(spec.model_id, th, t_steps, y_steps, ev_t, imposed) if len(ev_t) else np.zeros(0)
    out = {
        "stats": {"nsteps": int(stats[1]), "nfev": int(stats[3]), "njev": int(stats[4]), "nlu": int(stats[5]),
                  "nreject": int(stats[2])},
        "crossings": [(float(t), float(d)) for t, d in zip(ev_t, ev_dir)],
        "crossing_states": [tuple(y) for y in ev_y],
        "peaks": [float(max(p, imposed)) if d < 0 else math.nan for p, d in zip(peaks, ev_dir)],
        "y_last": np.array(y_last),
    }
    if adaptive:
        out["t"], out["y"] = t_steps, y_steps
    else:
        out["t"], out["y"] = t_req[:n_out], y_out[:n_out]
    code = _STATUS.get(int(status), -1)
    out["status"] = code
    if code == 0:
        out["message"] = "success"
    elif code == -3:
        out["message"] = f"at t={t_last:.6g} s {spec.guard_message}"
    else:
        out["message"] = f"radau5 status {int(status)}: {_radau.STATUS_MESSAGES.get(int(status), 'failure')}"
    return out
