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
(:data:`SPECS`). Each dispatch function is an if/elif chain built from that table out of
``inline="always"`` links (:func:`chains`), so the compiled code is the hand-written ladder it
replaces. Only the models are compiled in: the integrator's tests build their own dispatch
from :func:`chains` over their test problems, in a separate compiled copy of this package
(tests/integrate/radau_testbuild.py).
"""

import numpy as np
from numba import njit

from ...model import rsf, stz

#: every physical model the compiled path integrates
SPECS = (stz.SPEC, rsf.SPEC)
#: model id -> (rhs, jac, event, guard)
KERNELS = {spec.model_id: (spec.rhs, spec.jac, spec.event, spec.guard) for spec in SPECS}
if len(KERNELS) != len(SPECS):
    raise ImportError("model ids of the compiled dispatch collide")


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


def _chain(kernels, slot, unknown, make_link):
    """``if model == id_1: kernel_1 elif ...`` over ``kernels`` (in its order), else ``unknown``."""
    chain = unknown
    for model_id, row in reversed(kernels.items()):
        chain = make_link(model_id, row[slot], chain)
    return chain


def chains(kernels):
    """(rhs, jac, event, guard) chains, ``inline="always"``, over the table ``kernels``
    (model id -> (rhs, jac, event, guard) kernels); an unknown id gets NaN or 1."""
    return (
        _chain(kernels, 0, _unknown_rhs, _writer_link),
        _chain(kernels, 1, _unknown_jac, _writer_link),
        _chain(kernels, 2, _unknown_event, _value_link),
        _chain(kernels, 3, _unknown_guard, _value_link),
    )


_rhs, _jac, _event, _guard = chains(KERNELS)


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
