"""Compiled dispatch on an integer model id: the only way the integrator reaches a model.

The integrator (:func:`.core.radau5`) is model-agnostic; it calls the four functions here,
each switching on ``model`` (an int):

  rhs(model, t, y, th, out)   writes dy/dt into ``out`` (float64[n])
  jac(model, t, y, th, out)   writes the analytic d(dy/dt)/dy into ``out`` (float64[n, n])
  event(model, t, y, th)      float: event function g; its zero crossings are located
  guard(model, t, y, th)      int: 0 = state acceptable, > 0 = unphysical (solver stops, GUARD)

``th`` is the model's float64 parameter vector (its layout is documented by each model).
An unknown id writes NaN (rhs, jac) or returns NaN / 1 (event, guard), so the solver stops
with NONFINITE or GUARD rather than integrating garbage.

:data:`KERNELS` is the one table of ids: each physical model's id is its ``ModelSpec.model_id``
(:data:`SPECS`), the test problems' ids are ``stzlab.model.testproblems.KERNELS``. Each
dispatch function is an if/elif chain built from that table out of ``inline="always"`` links,
so the compiled code is the hand-written ladder it replaces.
"""

import numpy as np
from numba import njit

from ...model import rsf, stz
from ...model import testproblems as tp

#: every physical model the compiled path integrates
SPECS = (stz.SPEC, rsf.SPEC)
#: model id -> (rhs, jac, event, guard)
KERNELS = {spec.model_id: (spec.rhs, spec.jac, spec.event, spec.guard) for spec in SPECS}
if len(KERNELS) != len(SPECS) or set(KERNELS) & set(tp.KERNELS):
    raise ImportError("model ids of the compiled dispatch collide")
KERNELS.update(tp.KERNELS)


@njit(inline="always")
def _unknown_rhs(model, t, y, th, out):
    out[:] = np.nan


@njit(inline="always")
def _unknown_jac(model, t, y, th, out):
    out[:, :] = np.nan


@njit(inline="always")
def _unknown_event(model, t, y, th):
    return np.nan


@njit(inline="always")
def _unknown_guard(model, t, y, th):
    return 1


def _writer_link(model_id, kernel, otherwise):
    @njit(inline="always")
    def link(model, t, y, th, out):
        if model == model_id:
            kernel(t, y, th, out)
        else:
            otherwise(model, t, y, th, out)
    return link


def _value_link(model_id, kernel, otherwise):
    @njit(inline="always")
    def link(model, t, y, th):
        if model == model_id:
            return kernel(t, y, th)
        return otherwise(model, t, y, th)
    return link


def _chain(slot, unknown, make_link):
    """``if model == id_1: kernel_1 elif ...`` over :data:`KERNELS` (in its order), else ``unknown``."""
    chain = unknown
    for model_id, kernels in reversed(KERNELS.items()):
        chain = make_link(model_id, kernels[slot], chain)
    return chain


_rhs = _chain(0, _unknown_rhs, _writer_link)
_jac = _chain(1, _unknown_jac, _writer_link)
_event = _chain(2, _unknown_event, _value_link)
_guard = _chain(3, _unknown_guard, _value_link)


@njit(cache=True)
def rhs(model, t, y, th, out):
    _rhs(model, t, y, th, out)


@njit(cache=True)
def jac(model, t, y, th, out):
    _jac(model, t, y, th, out)


@njit(cache=True)
def event(model, t, y, th):
    return _event(model, t, y, th)


@njit(cache=True)
def guard(model, t, y, th):
    return _guard(model, t, y, th)
