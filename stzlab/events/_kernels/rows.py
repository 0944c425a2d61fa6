"""Compiled row checks of the streaming detector's chunks (numba), behind
``store.check_rows``: one pass over a window that finds the first bad row of its core
(non-finite, absurd, time not increasing), the valid rows around the core, the time gaps
and the normal stresses <= 0, with the comparisons of the numpy checks it replaced
(tests/events/test_kernels.py compares them, tests/events/events_rows_reference.py). Units are
those of the inputs (s, MPa).

Caching: see the package (:mod:`stzlab.events._kernels`).
"""

import math
from collections import namedtuple

import numba

from .common import _JIT

#: what :func:`window_rows` returns (numba builds and returns named tuples): (first, count)
#: of the core's non-finite times, non-finite stresses and stresses outside [low, high];
#: the first row whose time does not increase; the valid span lo..hi-1; the long gaps
#: (count, first j); the core's rows with normal stress not > 0 (first, count)
WindowRows = namedtuple(
    "WindowRows",
    [
        "t_first",
        "t_count",
        "y_first",
        "y_count",
        "o_first",
        "o_count",
        "step_first",
        "lo",
        "hi",
        "gap_count",
        "gap_first",
        "sn_first",
        "sn_count",
    ],
)


@numba.njit(**_JIT)
def _rows_clean(t, tau, sn, has_sn, j0, j1, low, high, gap):
    """(rows j0..j1-1 (j0 >= 1) all pass :func:`window_rows`' core checks, the number of
    steps t[j] - t[j-1] > gap into them): no branch per row, so the loop is vectorised."""
    bad = 0
    long = 0
    if has_sn:
        for j in range(j0, j1):
            tj, v = t[j], tau[j]
            d = tj - t[j - 1]
            bad += not ((d > 0.0) & (v >= low) & (v <= high) & (tj - tj == 0.0) & (v - v == 0.0) & (sn[j] > 0.0))
            long += d > gap
    else:
        for j in range(j0, j1):
            tj, v = t[j], tau[j]
            d = tj - t[j - 1]
            bad += not ((d > 0.0) & (v >= low) & (v <= high) & (tj - tj == 0.0) & (v - v == 0.0))
            long += d > gap
    return bad == 0, long


@numba.njit(**_JIT)
def _all_good(t, tau, i0, i1, k):
    """Rows i0..i1-1 are finite and row i+k's time exceeds row i+k-1's (branch-free)."""
    bad = 0
    for i in range(i0, i1):
        bad += not ((t[i] - t[i] == 0.0) & (tau[i] - tau[i] == 0.0) & (t[i + k] - t[i + k - 1] > 0.0))
    return bad == 0


_SPAN_BLOCK = 16384  # rows tested at once while looking for the window's first invalid row


@numba.njit(**_JIT)
def _valid_span(t, tau, a, b):
    """(lo, hi) of :func:`window_rows`, in blocks of _SPAN_BLOCK rows tested branch-free."""
    lo = 0
    e = a
    while e > 0 and lo == 0:
        s = max(e - _SPAN_BLOCK, 0)
        if not _all_good(t, tau, s, e, 1):
            for i in range(e - 1, s - 1, -1):
                if not (math.isfinite(t[i]) and math.isfinite(tau[i]) and t[i + 1] - t[i] > 0.0):
                    lo = i + 1
                    break
        e = s
    n = t.size
    hi = n
    s = b  # >= 1: the core is not empty
    while s < n and hi == n:
        e = min(s + _SPAN_BLOCK, n)
        if not _all_good(t, tau, s, e, 0):
            for j in range(s, e):
                if not (math.isfinite(t[j]) and math.isfinite(tau[j]) and t[j] - t[j - 1] > 0.0):
                    hi = j
                    break
        s = e
    return lo, hi


@numba.njit(**_JIT)
def window_rows(t, tau, sn, a, b, low, high, gap):
    """One pass over a chunk's window (time t [s], stress tau [MPa], normal stress sn [MPa]
    or an empty array) with core rows a..b-1, for ``store.check_rows``: a :data:`WindowRows`,
    (first, count) of
    the core's non-finite times, of its non-finite stresses, of its stresses outside
    [low, high] (NaN never is), the first core row whose time is <= the row before's (-1:
    none), (lo, hi): the widest rows lo..hi-1 around the core that are finite with rising
    time, (count, first j) of the intervals t[j+1] - t[j] > gap for j = max(a-1, lo) ..
    b-2, and (first, count) of the core's rows with not sn > 0 (0 without sn). The
    comparisons of the numpy checks, row by row (an index is -1 when the count is 0); a
    clean core (the usual case) is recognised by a vectorised test first."""
    n = t.size
    has_sn = sn.size == n
    lo, hi = _valid_span(t, tau, a, b)
    j0 = max(a, 1)
    clean, long = _rows_clean(t, tau, sn, has_sn, j0, b, low, high, gap)
    t_first, t_count, y_first, y_count, o_first, o_count, step_first = -1, 0, -1, 0, -1, 0, -1
    s_first, s_count = -1, 0
    for j in range(a, j0 if clean else b):  # row 0 (no step to test), or every row of a flawed core
        tj = t[j]
        v = tau[j]
        if not math.isfinite(tj):
            if t_count == 0:
                t_first = j
            t_count += 1
        if not math.isfinite(v):
            if y_count == 0:
                y_first = j
            y_count += 1
        if v < low or v > high:
            if o_count == 0:
                o_first = j
            o_count += 1
        if step_first < 0 and j >= 1 and tj - t[j - 1] <= 0.0:
            step_first = j
        if has_sn and not sn[j] > 0.0:
            if s_count == 0:
                s_first = j
            s_count += 1
    g0 = max(a - 1, lo)  # intervals g0 -> g0+1 .. b-2 -> b-1
    if clean:
        g_count = long - (1 if g0 + 1 > j0 and j0 < b and t[j0] - t[j0 - 1] > gap else 0)
    else:
        g_count = 0
        for j in range(g0, b - 1):
            g_count += t[j + 1] - t[j] > gap
    g_first = -1
    if g_count:
        for j in range(g0, b - 1):
            if t[j + 1] - t[j] > gap:
                g_first = j
                break
    return WindowRows(
        t_first, t_count, y_first, y_count, o_first, o_count, step_first, lo, hi, g_count, g_first, s_first, s_count
    )
