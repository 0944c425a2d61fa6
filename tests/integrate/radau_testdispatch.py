"""The dispatch of the integrator's test build: the test problems (ids 90-93), compiled and
cached like the package's own dispatch (``stzlab.integrate.radau.dispatch``, whose
:func:`chains` builds the if/elif ladder).

This file is the ``dispatch`` module of the test build (tests/integrate/radau_testbuild.py copies it
there, next to ``testproblems``); it is not imported from here.
"""

from numba import njit

from stzlab.integrate.radau.dispatch import chains

from .testproblems import KERNELS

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
