"""Seeds of the slip-event detector at one rate scale (``scan.seeds``), compiled: the grid
pass where the sampling allows (:mod:`.grid`), else a forward-pointer pass whose rate is
first estimated without divisions under a rigorous rounding bound; the exact rate
(``scan.scale_rate``'s arithmetic) only where neither decides. Units: s, MPa."""

import math
from typing import NamedTuple

import numba
import numpy as np

from .common import _JIT, _at, _bisect_le, _count_le
from .grid import GRID_BLOCK, _block_misfit, _block_thresholds, _grid_block, _grid_error


@numba.njit(inline="always", **_JIT)
def _rate(t, y, ref, cum, i, lo, hi, k_lo, k_hi):
    """``scan.scale_rate``'s rate at sample i (windows [lo, t_i], [t_i, hi] on intervals
    k_lo, k_hi) from the raw samples (:func:`.common._at`)."""
    ti = t[i]
    here = cum[i]
    i_lo, v_lo = _at(t, y, ref, cum, k_lo, lo)
    i_hi, v_hi = _at(t, y, ref, cum, k_hi, hi)
    back = (here - i_lo) / (ti - lo) if ti > lo else v_lo
    fwd = (i_hi - here) / (hi - ti) if hi > ti else v_hi
    return (fwd - back) / ((hi - lo) / 2)


@numba.njit(inline="always", **_JIT)
def _threshold(t, i, w, noise_coef, load_thr):
    """max(noise_coef x sqrt(2/n) / max(w, dt), load_thr), n = max(w/dt, 1), dt the mean
    of the intervals either side of sample i (``scan.seeds``, np.maximum's NaN rule)."""
    n = t.size
    if i == 0:
        dt = t[1] - t[0]
    elif i == n - 1:
        dt = t[n - 1] - t[n - 2]
    else:
        dt = 0.5 * ((t[i + 1] - t[i]) + (t[i] - t[i - 1]))
    cnt = w / dt
    if not cnt >= 1.0:
        cnt = 1.0 if cnt == cnt else cnt
    width = w if w >= dt else dt
    if w != w or dt != dt:
        width = math.nan
    a = noise_coef * (math.sqrt(2.0 / cnt) / width)
    if a != a or load_thr != load_thr:
        return math.nan
    return a if a >= load_thr else load_thr


@numba.njit(**_JIT)
def _exact_interior(t, y, ref, cum, i, w):
    """``scan.scale_rate``'s rate at interior sample i (windows found by bisection)."""
    lo = t[i] - w
    hi = t[i] + w
    return _rate(t, y, ref, cum, i, lo, hi, _bisect_le(t, lo) - 1, _bisect_le(t, hi) - 1)


class SeedSetup(NamedTuple):
    """Constants of :func:`scale_seeds` at one scale w (:func:`_seed_setup`)."""

    ia: int  # interior samples ia..ib-1: t - w > t0, t + w < tn, 0 < i < n - 1
    ib: int
    inv_w: float  # 1 / w [1/s]
    dd: float  # relative error of a divisor of the fast estimate (~ eps t / w)
    k2: float  # noise threshold**2 = k2 dt (dt < w)
    lip: float  # bound on |d rate / dt| [MPa/s**2]
    jump: float  # rounding step of the rate per sample [MPa/s]
    e_glob: float  # bound on any rate's rounding [MPa/s]
    noise_first: bool  # test the noise threshold before the loading one
    mg: int  # the grid pass's offset [samples]: w in mean intervals
    ga: int  # the grid pass's samples ga..gb-1 (ga = gb = n: no grid pass)
    gb: int
    tol: float  # how far a window end may lie from its grid sample [s]
    grid_err: float  # the grid pass's error bound [MPa/s]
    h_mean: float  # the mean interval [s]
    t_abs: float  # the largest clock time [s]


@numba.njit(**_JIT)
def _seed_setup(t, w, noise_coef, load_thr, y_abs, cum_abs, h_min, h_max):
    """A :class:`SeedSetup`, the constants of :func:`scale_seeds` at scale w: the interior
    samples ia..ib-1 (t - w > t0 and t + w < tn, 0 < i < n - 1), the fast estimate's bounds (dd: relative error of a
    divisor ~ eps t / w; lip: bound on |d rate / dt| [MPa/s**2]; jump: rounding step per
    sample; e_glob: bound on any rate's rounding), and the grid pass's samples ga..gb-1,
    offset mg, tolerance tol [s] and error bound grid_err [MPa/s]; the mean interval h_mean [s]
    and the largest clock time t_abs [s]."""
    n = t.size
    t0, tn = t[0], t[n - 1]
    eps = 2.220446049250313e-16
    t_abs = max(abs(t0), abs(tn))
    fast_ok = (
        load_thr >= 0.0
        and noise_coef >= 0.0
        and w > 1e3 * eps * t_abs
        and y_abs == y_abs
        and cum_abs == cum_abs
        and y_abs < np.inf
        and cum_abs < np.inf
    )
    ia, ib = n, n
    if fast_ok:
        ia = 1
        while ia < n - 1 and not t[ia] - w > t0:
            ia += 1
        ib = n - 1
        while ib > ia and not t[ib - 1] + w < tn:
            ib -= 1
    inv_w = 1.0 / w
    dd = 4.0 * eps * (t_abs + w) * inv_w + 8.0 * eps
    k2 = 2.0 * noise_coef * noise_coef * inv_w * inv_w * inv_w  # threshold**2 = k2 dt (dt < w)
    lip = 4.0 * y_abs * inv_w * inv_w
    jump = 32.0 * eps * (cum_abs + y_abs * (tn - t0)) * inv_w * inv_w
    e_glob = 4.0 * (16.0 * dd * y_abs * inv_w + 32.0 * eps * cum_abs * inv_w * inv_w + 16.0 * eps * y_abs * inv_w)
    # test the noise threshold first where it exceeds the loading one at a typical interval
    noise_first = k2 * ((tn - t0) / (n - 1)) > load_thr * load_thr
    mg = int(round(w * (n - 1) / (tn - t0))) if fast_ok and tn > t0 else 0
    ga, gb = max(ia, mg + 1), min(ib, n - 1 - mg)
    if mg < 1 or not h_min > 0.0 or not h_max < np.inf:
        ga, gb = n, n
    # how far a window end may lie from its grid sample: w differs from mg mean intervals
    # (w comes from a percentile of the intervals), and times carry rounding
    h_mean = (tn - t0) / (n - 1)  # the mean grid of _grid_deviations
    tol = min(0.5 * h_min, max(1e-9 * w, 2.0 * abs(mg * h_mean - w) + 128.0 * eps * t_abs))
    grid_err = _grid_error(w, mg, tol, dd, y_abs, cum_abs, h_max, t_abs)
    return SeedSetup(ia, ib, inv_w, dd, k2, lip, jump, e_glob, noise_first, mg, ga, gb, tol, grid_err, h_mean, t_abs)


@numba.njit(inline="always", **_JIT)
def _fast_decision(t, y, ref, cum, i, w, lo, hi, k_lo, k_hi, inv_w, dd, k2, load_thr, noise_first, e_glob):
    """(decided, below, gap) at interior sample i from the rate estimated with 1/w in place
    of the three divisions, with its rigorous rounding bound err; gap > 0 [MPa/s]: the
    margin rate - err + load_thr - 2 e_glob that lets the following samples be skipped."""
    ti = t[i]
    here = cum[i]
    i_lo = _at(t, y, ref, cum, k_lo, lo)[0]
    i_hi = _at(t, y, ref, cum, k_hi, hi)[0]
    back = (here - i_lo) * inv_w
    fwd = (i_hi - here) * inv_w
    rate = (fwd - back) * inv_w
    err = 4.0 * dd * ((abs(fwd) + abs(back)) * inv_w + abs(rate))
    lo_r = rate - err
    if noise_first:  # fine scales: the noise threshold decides most samples
        d = 0.5 * ((t[i + 1] - ti) + (ti - t[i - 1]))
        if d < w:
            a2 = k2 * d
            if lo_r >= 0.0 or lo_r * lo_r < a2 * (1.0 - 1e-12):
                return True, False, -1.0
            if rate + err < -load_thr and (rate + err) * (rate + err) > a2 * (1.0 + 1e-12):
                return True, True, -1.0
    if lo_r >= -load_thr:
        return True, False, rate - err + load_thr - 2.0 * e_glob
    if rate + err < -load_thr:
        d = 0.5 * ((t[i + 1] - ti) + (ti - t[i - 1]))
        if d < w:
            a2 = k2 * d
            if (rate + err) * (rate + err) > a2 * (1.0 + 1e-12):
                return True, True, -1.0
            if (rate - err) * (rate - err) < a2 * (1.0 - 1e-12):
                return True, False, -1.0
    return False, False, -1.0


@numba.njit(inline="always", **_JIT)
def _skip(t, i, gap, lip, jump, ib):
    """First sample after i not proven to have rate >= -load_thr by the margin ``gap``
    [MPa/s] at i: the rate changes by at most lip per second and jump per sample."""
    j = i + 1
    if gap > 0.0 and lip > 0.0:
        stop = t[i] + 0.25 * gap / lip
        quarter = 0.25 * gap
        # the first sample failing any of the three tests; each fails for good once it fails
        # (time rises, jump >= 0), so a galloping search finds it in log steps
        step = 1
        while _skippable(t, i, j + step - 1, ib, stop, jump, quarter):
            j += step
            step *= 2
        while step > 1:  # the answer lies in j .. j + step - 1: bisect
            step //= 2
            if _skippable(t, i, j + step - 1, ib, stop, jump, quarter):
                j += step
    return j


@numba.njit(inline="always", **_JIT)
def _skippable(t, i, j, ib, stop, jump, quarter):
    """Sample j may be skipped after i (:func:`_skip`'s three tests)."""
    return j < ib and t[j] <= stop and (j - i) * jump < quarter


@numba.njit(inline="always", **_JIT)
def _search_sample(t, y, ref, cum, i, w, noise_coef, load_thr, s, p_lo, p_hi):
    """(below, exact rate if below, skip margin gap (> 0: the following samples may be
    skipped; not below), p_lo, p_hi) at sample i by the search path: windows found with
    forward-moving pointers p_lo, p_hi (clipped to the record outside ia..ib-1), the fast
    estimate where it decides, else the exact rate against the exact threshold; ``s``: the
    scale's :class:`SeedSetup`."""
    ia, ib, inv_w, dd, k2, noise_first, e_glob = s.ia, s.ib, s.inv_w, s.dd, s.k2, s.noise_first, s.e_glob
    n = t.size
    ti = t[i]
    decided, below, gap = False, False, -1.0
    if ia <= i < ib:  # interior: no clipping, t[n - 1] stops both pointers
        lo, hi = ti - w, ti + w
        p_lo = _count_le(t, lo, p_lo)
        p_hi = _count_le(t, hi, p_hi)
        k_lo, k_hi = p_lo - 1, p_hi - 1
        decided, below, gap = _fast_decision(
            t, y, ref, cum, i, w, lo, hi, k_lo, k_hi, inv_w, dd, k2, load_thr, noise_first, e_glob
        )
        if not decided or below:
            gap = -1.0
    else:
        lo = max(ti - w, t[0])
        hi = min(ti + w, t[n - 1])
        p_lo = _count_le(t, lo, p_lo)
        p_hi = _count_le(t, hi, p_hi)
        k_lo = min(max(p_lo - 1, 0), n - 2)
        k_hi = min(max(p_hi - 1, 0), n - 2)
    if not decided:
        below = _rate(t, y, ref, cum, i, lo, hi, k_lo, k_hi) < -_threshold(t, i, w, noise_coef, load_thr)
    rate = _rate(t, y, ref, cum, i, lo, hi, k_lo, k_hi) if below else 0.0
    return below, rate, gap, p_lo, p_hi


@numba.njit(inline="always", **_JIT)
def _below_block(grid, size, cut_bl, err):
    """(every grid rate of a block's samples 0..size-1 is below, i.e. < cut_bl; their least
    rate low; its first sample j; how many lie within 2 err of low) for the run logic of
    :func:`scale_seeds`: a count and a minimum, the minimum's first sample, and a count
    (NaN: not below)."""
    below = 0
    low = np.inf
    for q in range(size):
        p = grid[q]
        below += np.int64(p < cut_bl)
        low = min(low, p)
    if below < size:
        return False, low, 0, 0
    j = 0
    while grid[j] != low:
        j += 1
    close = 0
    for q in range(size):
        close += np.int64(grid[q] - err <= low + err)
    return True, low, j, close


# Speed without changing a decision (y_abs = max |y - ref|, cum_abs = max |cum|, h_min,
# h_max: shortest and longest interval [s]; d_lo, d_hi: range of the local interval per
# block; e_lo, e_hi: range of the deviation from the mean grid per block; all from
# :func:`seed_inputs`). On a near-uniform grid the grid pass
# (:func:`_grid_block`) computes the rate of a block of samples without search or
# interpolation, within a rigorous bound (:func:`_grid_error`), and decides most of
# them against the block's threshold bounds: a block wholly above the threshold is
# passed over, and within a run of samples below it only those whose bounds overlap the
# run's minimum so far need the exact rate. Elsewhere the rate is first estimated with
# 1/w in place of the three divisions (:func:`_fast_decision`); only when neither can
# decide is the exact rate computed. Where the rate is far above -load_thr, the
# following samples are skipped (:func:`_skip`).
@numba.njit(**_JIT)
def scale_seeds(t, y, ref, cum, w, noise_coef, load_thr, y_abs, cum_abs, h_min, h_max, d_lo, d_hi, e_lo, e_hi):
    """Seeds at scale w [s] (``scan.seeds`` for one scale): in each run of samples with
    rate < -max(noise_coef x rate-noise factor, load_thr), the first sample of the
    steepest fall; rate and threshold with ``scan.scale_rate``'s arithmetic. How it is fast
    without changing a decision: the comment above."""
    n = t.size
    out = np.empty(n // 2 + 1, dtype=np.int64)
    m = 0
    s = _seed_setup(t, w, noise_coef, load_thr, y_abs, cum_abs, h_min, h_max)
    grid = np.empty(GRID_BLOCK)
    buf_a, buf_b = 0, 0  # samples of the grid block in the buffer
    cut_nb, cut_bl = 0.0, 0.0  # grid rate >= cut_nb: not below; < cut_bl: below
    p_lo, p_hi = 0, 0
    in_run = False
    best_i, b_lo, b_up = 0, 0.0, 0.0  # the run's minimum: sample, bounds on its rate (equal: exact)
    i = 0
    while i < n:
        if s.ga <= i < s.gb:
            if not buf_a <= i < buf_b:
                k = i // GRID_BLOCK
                thr_lo, thr_hi = _block_thresholds(noise_coef, w, load_thr, d_lo[k], d_hi[k])
                cut_nb, cut_bl = s.grid_err - thr_lo, -thr_hi - s.grid_err
                buf_a, buf_b = i, min((k + 1) * GRID_BLOCK, s.gb)
                check = not _block_misfit(buf_a, buf_b, s.mg, w, s.h_mean, e_lo, e_hi, s.t_abs) < s.tol
                nb = _grid_block(t, cum, buf_a, buf_b, s.mg, w, s.inv_w * s.inv_w, s.tol, cut_nb, check, grid)
                if nb == buf_b - buf_a:  # none below: a run ends at the block's first sample
                    if in_run:
                        out[m] = best_i
                        m += 1
                        in_run = False
                    margin = grid[buf_b - 1 - buf_a] - s.grid_err + load_thr - 2.0 * s.e_glob
                    i = _skip(t, buf_b - 1, margin, s.lip, s.jump, s.ib)
                    continue
                # a block wholly below the threshold (a run's body) is decided at once
                all_below, low, j, close = _below_block(grid, buf_b - buf_a, cut_bl, s.grid_err)
                if all_below and in_run and low - s.grid_err > b_up:  # none beats the run's minimum
                    i = buf_b
                    continue
                if all_below and close == 1 and (not in_run or low + s.grid_err < b_lo):  # one new minimum
                    best_i, b_lo, b_up, in_run = buf_a + j, low - s.grid_err, low + s.grid_err, True
                    i = buf_b
                    continue
            r, size = i - buf_a, buf_b - buf_a
            while r < size:  # the block's samples, while the grid rate decides them
                p = grid[r]
                if p >= cut_nb:  # not below: a run ends
                    if in_run:
                        out[m] = best_i
                        m += 1
                        in_run = False
                elif p < cut_bl and (not in_run or p + s.grid_err < b_lo):  # a run starts, or its new minimum
                    best_i, b_lo, b_up, in_run = buf_a + r, p - s.grid_err, p + s.grid_err, True
                elif not (p < cut_bl and p - s.grid_err > b_up):  # unless below and not the minimum
                    break
                r += 1
            i = buf_a + r
            if r == size:
                continue
        below, rate, gap, p_lo, p_hi = _search_sample(t, y, ref, cum, i, w, noise_coef, load_thr, s, p_lo, p_hi)
        if gap > 0.0 and not in_run:
            i = _skip(t, i, gap, s.lip, s.jump, s.ib)
            continue
        if below:
            if not in_run or rate < b_lo:
                best_i, b_lo, b_up = i, rate, rate
            elif rate <= b_up and b_lo < b_up:  # within the bounds of a minimum not yet exact
                b_lo = b_up = _exact_interior(t, y, ref, cum, best_i, w)
                if rate < b_lo:
                    best_i, b_lo, b_up = i, rate, rate
            in_run = True
        elif in_run:
            out[m] = best_i
            m += 1
            in_run = False
        i += 1
    if in_run:
        out[m] = best_i
        m += 1
    return out[:m]
