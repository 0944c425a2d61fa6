"""Small dense linear algebra and array helpers of the compiled Radau IIA integrator.

Tiny n (n <= 4 in practice): plain loops beat LAPACK calls and numba slice assignment here.
"""

import math

import numpy as np
from numba import njit

from .constants import C1M1, C2M1


@njit(cache=True, error_model="numpy")
def lu_factor(a, piv):
    """In-place LU with partial pivoting (P a = L U), real or complex ``a`` (n x n).

    Rows are swapped whole (LAPACK convention); ``piv[k]`` is the row swapped with k.
    Returns 0, or k + 1 when the pivot of column k is exactly zero (singular).
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        amax = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > amax:
                amax = v
                p = i
        piv[k] = p
        if amax == 0.0:
            return k + 1
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return 0


@njit(cache=True, error_model="numpy")
def lu_solve(a, piv, b):
    """Solve (L U) x = P b in place in ``b`` with the factors of :func:`lu_factor`."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(cache=True, error_model="numpy")
def all_finite(v):
    """True when every entry of v (any shape) is finite."""
    for x in v.flat:
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True, error_model="numpy")
def rms_scaled(v, scal):
    """RMS of v_i / scal_i (the error norm of the step-size controller)."""
    s = 0.0
    for i in range(v.shape[0]):
        q = v[i] / scal[i]
        s += q * q
    return math.sqrt(s / v.shape[0])


@njit(cache=True, error_model="numpy")
def dense(t, t_new, h_old, cont, out):
    """Collocation polynomial of the last accepted step [t_new - h_old, t_new] at t."""
    s = (t - t_new) / h_old
    for i in range(out.shape[0]):
        out[i] = cont[0, i] + s * (cont[1, i] + (s - C2M1) * (cont[2, i] + (s - C1M1) * cont[3, i]))


@njit(cache=True, error_model="numpy")
def set_row(a, k, v):
    """a[k, :] = v as a plain loop (slice assignment compiles far slower in numba)."""
    for i in range(v.shape[0]):
        a[k, i] = v[i]


@njit(cache=True, error_model="numpy")
def resized(a, rows, cap):
    """New 1-D buffer of length ``cap`` (dtype of ``a``) holding the first ``rows`` entries of a."""
    out = np.empty(cap, a.dtype)
    for k in range(rows):
        out[k] = a[k]
    return out


@njit(cache=True, error_model="numpy")
def resized_rows(y, rows, cap):
    """New (cap, n) buffer holding the first ``rows`` rows of y."""
    out = np.empty((cap, y.shape[1]))
    for k in range(rows):
        for i in range(y.shape[1]):
            out[k, i] = y[k, i]
    return out
