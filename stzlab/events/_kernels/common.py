"""Shared pieces of the detector's compiled passes: the compile options, the read-only
float64 view every kernel takes, forward and bisection searches of sorted times, and the
running integral's value on an interval (``signal.Integral`` arithmetic)."""

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, error_model="numpy")


def readonly(values):
    """``values`` as a C-contiguous float64 array flagged read-only (a view, no copy when
    it already is float64 and contiguous): the kernels see one array type for the
    caller's data, writable (numpy) or not (pandas' copy-on-write), so each compiles once."""
    out = np.ascontiguousarray(values, dtype=float).view()
    out.flags.writeable = False
    return out


@numba.njit(**_JIT)
def _count_le(t, x, p):
    """Number of t[j] <= x (t sorted), searching forward from the count ``p`` known to be
    <= the answer: ``np.searchsorted(t, x, side="right")`` for non-decreasing queries."""
    n = t.size
    if p + 16 < n and t[p + 16] <= x:  # far behind (after skipped samples): bisect the rest
        return p + 16 + _bisect_le(t[p + 16 :], x)
    while p < n and t[p] <= x:
        p += 1
    return p


@numba.njit(**_JIT)
def _bisect(t, x, right):
    """``np.searchsorted(t, x, side="right" if right else "left")`` by bisection."""
    lo, hi = 0, t.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if t[mid] < x or (right and t[mid] == x):
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(inline="always", **_JIT)
def _count_lt(t, x):
    """``np.searchsorted(t, x, side="left")``."""
    return _bisect(t, x, False)


@numba.njit(inline="always", **_JIT)
def _bisect_le(t, x):
    """``np.searchsorted(t, x, side="right")``."""
    return _bisect(t, x, True)


@numba.njit(inline="always", **_JIT)
def _at(t, y, ref, cum, k, x):
    """(integral to x, value at x minus ref) on interval k (``Integral.at`` after the index)
    from the raw samples y and ref: y[k] - ref and the slope on interval k computed here,
    with integral_arrays' arithmetic (the same bits)."""
    yk = y[k] - ref
    sk = ((y[k + 1] - ref) - yk) / (t[k + 1] - t[k])
    dx = x - t[k]
    return cum[k] + (yk + 0.5 * sk * dx) * dx, yk + sk * dx
