"""The grid pass of the seeds (:func:`.seeds.scale_seeds`) on near-uniform sampling: each
scale's rate at a block of samples from the running integral at samples i - m, i, i + m
alone, its rigorous error bound against the fast estimate, the block's threshold bounds,
and the record-wide inputs (value, interval and grid-deviation ranges). Units: s, MPa."""

import math

import numba
import numpy as np

from .common import _JIT

GRID_BLOCK = 512  # samples bounded at a time by the grid pass of scale_seeds


@numba.njit(**_JIT)
def _grid_block(t, cum, a, b, mg, w, iw2, tol, cut, check, out):
    """The rate on the grid at samples a..b-1 into out[0:b-a]: from the running integral
    at samples i - mg, i, i + mg alone, p = ((cum[i+mg] - cum[i]) - (cum[i] - cum[i-mg]))
    / w**2 (no search, no interpolation: a loop the compiler vectorises). With ``check``,
    NaN where a window end t_i -+ w is not within ``tol`` s of its grid sample (without:
    the caller has bounded that for the whole block, :func:`_block_misfit`). Returns the
    number of samples with p >= cut. (Unsigned indices: no negative-index wraparound to
    block the vectoriser; a - mg >= 0.)"""
    nb = 0
    um = np.uint64(mg)
    if not check:
        for r in range(b - a):
            i = np.uint64(a + r)
            here = cum[i]
            p = ((cum[i + um] - here) - (here - cum[i - um])) * iw2
            out[np.uint64(r)] = p
            nb += np.int64(p >= cut)
        return nb
    for r in range(b - a):
        i = np.uint64(a + r)
        ti = t[i]
        fit = (abs((ti - w) - t[i - um]) < tol) & (abs((ti + w) - t[i + um]) < tol)
        here = cum[i]
        p = ((cum[i + um] - here) - (here - cum[i - um])) * iw2
        p = p if fit else math.nan
        out[np.uint64(r)] = p
        nb += np.int64(p >= cut)
    return nb


@numba.njit(**_JIT)
def seed_inputs(t, y, ref, cum):
    """Record-wide inputs of :func:`scale_seeds`, in one pass: y_abs = max |y - ref| [MPa],
    cum_abs = max |cum| [MPa s] (NaN if either holds a NaN), the shortest and longest
    interval h_min, h_max [s], and per block of GRID_BLOCK samples the range [d_lo, d_hi]
    of the local interval d_i = ((t[i+1] - t[i]) + (t[i] - t[i-1])) / 2 [s] that the
    rate-noise threshold uses, and the range [e_lo, e_hi] of the deviation from the mean
    grid (:func:`_grid_deviations`). (Unsigned indices let the compiler vectorise.)"""
    n = t.size
    nblocks = (n + GRID_BLOCK - 1) // GRID_BLOCK
    d_lo, d_hi = np.full(nblocks, np.inf), np.full(nblocks, -np.inf)
    y_abs, cum_abs, nans = 0.0, 0.0, 0
    for j in range(n):
        i = np.uint64(j)
        yc = y[i] - ref
        y_abs = max(y_abs, abs(yc))
        cum_abs = max(cum_abs, abs(cum[i]))
        nans += np.int64(yc != yc) + np.int64(cum[i] != cum[i])
    h_min, h_max = np.inf, -np.inf
    one = np.uint64(1)
    for k in range(nblocks):
        lo, hi = np.inf, -np.inf
        for j in range(max(k * GRID_BLOCK, 1), min((k + 1) * GRID_BLOCK, n - 1)):
            i = np.uint64(j)
            d = 0.5 * ((t[i + one] - t[i]) + (t[i] - t[i - one]))
            lo = min(lo, d)
            hi = max(hi, d)
            h = t[i] - t[i - one]
            h_min = min(h_min, h)
            h_max = max(h_max, h)
        d_lo[k], d_hi[k] = lo, hi
    if n >= 2:
        h = t[n - 1] - t[n - 2]
        h_min, h_max = min(h_min, h), max(h_max, h)
    if nans:
        y_abs = cum_abs = math.nan
    e_lo, e_hi = _grid_deviations(t)
    return y_abs, cum_abs, h_min, h_max, d_lo, d_hi, e_lo, e_hi


@numba.njit(**_JIT)
def _grid_deviations(t):
    """Per block of GRID_BLOCK samples, the range [e_lo, e_hi] [s] of each sample's
    deviation e_i = t_i - (t_0 + i h) from the record's mean grid, h = (t_n-1 - t_0) /
    (n - 1) (computed in floating point: within 6 eps max|t| of the exact deviation)."""
    n = t.size
    nblocks = (n + GRID_BLOCK - 1) // GRID_BLOCK
    e_lo, e_hi = np.full(nblocks, np.inf), np.full(nblocks, -np.inf)
    if n < 2:
        return e_lo, e_hi
    t0 = t[0]
    h = (t[n - 1] - t0) / (n - 1)
    for k in range(nblocks):
        lo, hi = np.inf, -np.inf
        for j in range(k * GRID_BLOCK, min((k + 1) * GRID_BLOCK, n)):
            e = t[np.uint64(j)] - (t0 + j * h)
            lo = min(lo, e)
            hi = max(hi, e)
        e_lo[k], e_hi[k] = lo, hi
    return e_lo, e_hi


@numba.njit(inline="always", **_JIT)
def _block_misfit(a, b, mg, w, h, e_lo, e_hi, t_abs):
    """Bound [s] on |t_i -+ w - t_(i -+ mg)| (t_i -+ w as computed) for every sample i in
    a..b-1 (one block) from the blocks' grid deviations: |mg h - w| plus the spread of the
    deviations between block i's and the blocks of i -+ mg, plus rounding."""
    eps = 2.220446049250313e-16
    k = a // GRID_BLOCK
    spread = 0.0
    for j in ((a - mg) // GRID_BLOCK, (b - 1 - mg) // GRID_BLOCK, (a + mg) // GRID_BLOCK, (b - 1 + mg) // GRID_BLOCK):
        spread = max(spread, e_hi[k] - e_lo[j], e_hi[j] - e_lo[k])
    return abs(mg * h - w) + 2.0 * eps * (mg * abs(h) + w) + spread + 16.0 * eps * t_abs


@numba.njit(inline="always", **_JIT)
def _noise_threshold(noise_coef, w, d):
    """Rate-noise threshold [MPa/s] at local interval d (``_threshold`` in exact arithmetic)."""
    return noise_coef * math.sqrt(2.0 * d / w) / w if d < w else noise_coef * math.sqrt(2.0) / d


@numba.njit(inline="always", **_JIT)
def _block_thresholds(noise_coef, w, load_thr, d_lo, d_hi):
    """(lower, upper) bounds on the threshold at every sample of a block whose local
    intervals lie in [d_lo, d_hi]: the noise threshold rises with d up to d = w, then falls."""
    a_lo, a_hi = _noise_threshold(noise_coef, w, d_lo), _noise_threshold(noise_coef, w, d_hi)
    top = _noise_threshold(noise_coef, w, w) if d_lo <= w <= d_hi else max(a_lo, a_hi)
    return (
        (1.0 - 1e-12) * max(load_thr, (1.0 - 1e-9) * min(a_lo, a_hi)),
        (1.0 + 1e-12) * max(load_thr, (1.0 + 1e-9) * top),
    )


@numba.njit(**_JIT)
def _grid_error(w, mg, tol, dd, y_abs, cum_abs, h_max, t_abs):
    """Bound [MPa/s] on |grid rate - fast estimate| plus the fast estimate's own error
    bound, for window ends within tol of their grid samples: each window end's
    interpolated integral lies on an interval next to its grid sample, within 2 y_abs
    (tol + time rounding) of that sample's cum, plus the sums' rounding."""
    eps = 2.220446049250313e-16
    iw2 = 1.0 / (w * w)
    s_int = 2.02 * y_abs * (2.0 * tol + 16.0 * eps * t_abs) + 64.0 * eps * y_abs * h_max + 8.0 * eps * cum_abs
    x = 2.0 * (y_abs * (w + tol) * (1.0 + 1e-12) + (mg + 2) * eps * cum_abs) * (1.0 + 4.0 * eps)
    mags = (x + s_int) * iw2 * (1.0 + 1e-12)  # bounds (|fwd| + |back|) / w and |rate|
    s = s_int * iw2 + 20.0 * eps * mags
    return (s + 4.0 * dd * (2.0 * mags + s)) * (1.0 + 1e-9) + 16.0 * eps * mags
