"""Model registry of the compiled fast path: numba-callable dispatch on an integer model id.

The integrator (:func:`stzlab._radau.radau5`) is model-agnostic; it reaches a model only
through the four functions here, each switching on ``model`` (an int):

  rhs(model, t, y, th, out)   writes dy/dt into ``out`` (float64[n])
  jac(model, t, y, th, out)   writes the analytic d(dy/dt)/dy into ``out`` (float64[n, n])
  event(model, t, y, th)      float: event function g; its zero crossings are located
  guard(model, t, y, th)      int: 0 = state acceptable, > 0 = unphysical (solver stops, GUARD)

``th`` is the model's float64 parameter vector (its layout is documented by each model).
An unknown id writes NaN (rhs, jac) or returns NaN / 1 (event, guard), so the solver stops
with NONFINITE or GUARD rather than integrating garbage.

Ids: 0 STZ and 1 RSF (added by the lead), 90-93 test problems (``stzlab.model.testproblems``).
After editing any kernel file, the compiled cache is refreshed by ``stzlab._jitcache``.
"""

import numpy as np
from numba import njit

from . import _jitcache

_jitcache.ensure_fresh()  # before any cached kernel is loaded

from .model import testproblems as tp  # noqa: E402

from .model import rsf, stz  # noqa: E402


@njit(cache=True)
def rhs(model, t, y, th, out):
    if model == 0:
        stz.rhs(t, y, th, out)
    elif model == 1:
        rsf.rhs(t, y, th, out)
    elif model == 90:
        tp.vdp_rhs(t, y, th, out)
    elif model == 91:
        tp.robertson_rhs(t, y, th, out)
    elif model == 92:
        tp.linear_rhs(t, y, th, out)
    elif model == 93:
        tp.faulty_rhs(t, y, th, out)
    else:
        out[:] = np.nan


@njit(cache=True)
def jac(model, t, y, th, out):
    if model == 0:
        stz.jac(t, y, th, out)
    elif model == 1:
        rsf.jac(t, y, th, out)
    elif model == 90:
        tp.vdp_jac(t, y, th, out)
    elif model == 91:
        tp.robertson_jac(t, y, th, out)
    elif model == 92:
        tp.linear_jac(t, y, th, out)
    elif model == 93:
        tp.faulty_jac(t, y, th, out)
    else:
        out[:, :] = np.nan


@njit(cache=True)
def event(model, t, y, th):
    if model == 0:
        return stz.event(t, y, th)
    elif model == 1:
        return rsf.event(t, y, th)
    elif model == 90:
        return tp.vdp_event(t, y, th)
    elif model == 91:
        return tp.robertson_event(t, y, th)
    elif model == 92:
        return tp.linear_event(t, y, th)
    elif model == 93:
        return tp.faulty_event(t, y, th)
    return np.nan


@njit(cache=True)
def guard(model, t, y, th):
    if model == 0:
        return stz.guard(t, y, th)
    elif model == 1:
        return rsf.guard(t, y, th)
    elif model == 90:
        return tp.vdp_guard(t, y, th)
    elif model == 91:
        return tp.robertson_guard(t, y, th)
    elif model == 92:
        return tp.linear_guard(t, y, th)
    elif model == 93:
        return tp.faulty_guard(t, y, th)
    return 1
