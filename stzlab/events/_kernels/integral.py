"""The running (trapezoid) integral of a record, compiled: whole arrays, the integral alone,
checkpoints and values at chosen intervals (``signal.Integral``'s arithmetic, the same
bits), and the trapezoid weights of the samples. Units: those of the inputs (s, MPa)."""

import numba
import numpy as np

from .common import _JIT


@numba.njit(**_JIT)
def integral_arrays(t, y, ref):
    """(y - ref, slope, cumulative trapezoid integral) of :class:`.signal.Integral`:
    ``slope = diff(y - ref) / diff(t)``, ``cum = [0, cumsum(0.5 (y[1:] + y[:-1]) dt)]``
    (sequential sum, as ``np.cumsum``)."""
    n = t.size
    yc = np.empty(n)
    slope = np.empty(max(n - 1, 0))
    cum = np.empty(n)
    if n == 0:
        return yc, slope, cum
    yc[0] = y[0] - ref
    cum[0] = 0.0
    acc = 0.0
    for i in range(1, n):
        yc[i] = y[i] - ref
        dt = t[i] - t[i - 1]
        slope[i - 1] = (yc[i] - yc[i - 1]) / dt
        acc += 0.5 * (yc[i] + yc[i - 1]) * dt
        cum[i] = acc
    return yc, slope, cum


CHECKPOINT = 4096  # samples between stored values of the running integral


@numba.njit(**_JIT)
def running_integral(t, y, ref, every=1):
    """cum[j x every], j = 0, 1, ..., of :func:`integral_arrays` (the same sequential sum,
    the same bits): every = 1 the whole running integral, every = CHECKPOINT its
    checkpoints."""
    n = t.size
    return running_integral_into(t, y, ref, every, np.empty((n - 1) // every + 1 if n else 0))


@numba.njit(**_JIT)
def running_integral_into(t, y, ref, every, out):
    """:func:`running_integral` written into ``out`` (its (n - 1) // every + 1 values; a
    reused array) and returned; ValueError for another size (no bounds checks here)."""
    n = t.size
    if out.size != ((n - 1) // every + 1 if n else 0):
        raise ValueError("running_integral_into: out has the wrong size")
    if n == 0:
        return out
    out[0] = 0.0
    acc = 0.0
    prev = y[0] - ref
    k, j = 0, 0
    for i in range(1, n):
        cur = y[i] - ref
        acc += 0.5 * (cur + prev) * (t[i] - t[i - 1])
        prev = cur
        k += 1
        if k == every:
            j += 1
            out[j] = acc
            k = 0
    return out


def integral_checkpoints(t, y, ref):
    """cum[j x CHECKPOINT] of :func:`integral_arrays`, j = 0, 1, ..."""
    return running_integral(t, y, ref, CHECKPOINT)


@numba.njit(**_JIT)
def integral_points(t, y, ref, ks, checkpoints):
    """(cum[k], y[k] - ref, slope[k]) of :func:`integral_arrays` at intervals ``ks``: the
    running sum continued from the checkpoint below each k (the same additions in the
    same order, so the same bits), at most CHECKPOINT steps per k."""
    m = ks.size
    cum_k = np.empty(m)
    y_k = np.empty(m)
    s_k = np.empty(m)
    for j in range(m):
        k = ks[j]
        i = (k // CHECKPOINT) * CHECKPOINT
        acc = checkpoints[k // CHECKPOINT]
        prev = y[i] - ref
        while i < k:
            cur = y[i + 1] - ref
            acc += 0.5 * (cur + prev) * (t[i + 1] - t[i])
            prev = cur
            i += 1
        cum_k[j] = acc
        y_k[j] = prev
        s_k[j] = ((y[k + 1] - ref) - prev) / (t[k + 1] - t[k])
    return cum_k, y_k, s_k


@numba.njit(**_JIT)
def trapezoid_weights(t):
    """Time span each sample represents [s]: half the intervals on either side."""
    n = t.size
    w = np.empty(n)
    w[0] = (t[1] - t[0]) / 2
    w[n - 1] = (t[n - 1] - t[n - 2]) / 2
    for i in range(1, n - 1):
        w[i] = ((t[i + 1] - t[i]) + (t[i] - t[i - 1])) / 2
    return w
