"""Compiled passes of the slip-event detector (numba), used by :mod:`.scan` and :mod:`.signal`.

Each kernel does the arithmetic of the numpy expression it replaces in the same order
(same operands, same sequential sums, the same clipped ``searchsorted`` indices found with
pointers that only move forward), so seeds, candidate indices and threshold decisions are
those of the array code; see tests/test_events_kernels.py. Units are those of the inputs
(s, MPa).

Caching: every compiled function lives in this one file and calls only functions of this
file, so numba's ``cache=True`` (keyed on this file) is always consistent with the source;
nothing needs the integrator's :mod:`stzlab.integrate.radau.jitcache`. ``error_model =
"numpy"``: a division by zero gives inf/NaN as in numpy instead of raising.
"""

import math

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
    while p < n and t[p] <= x:
        p += 1
    return p


@numba.njit(**_JIT)
def _count_lt(t, x):
    """``np.searchsorted(t, x, side="left")`` by bisection."""
    lo, hi = 0, t.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if t[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(**_JIT)
def _bisect_le(t, x):
    """``np.searchsorted(t, x, side="right")`` by bisection."""
    lo, hi = 0, t.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if t[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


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
def integral_checkpoints(t, y, ref):
    """cum[j x CHECKPOINT] of :func:`integral_arrays` (same sequential sum), j = 0, 1, ..."""
    n = t.size
    out = np.empty((n - 1) // CHECKPOINT + 1)
    out[0] = 0.0
    acc = 0.0
    prev = y[0] - ref
    for i in range(1, n):
        cur = y[i] - ref
        acc += 0.5 * (cur + prev) * (t[i] - t[i - 1])
        prev = cur
        if i % CHECKPOINT == 0:
            out[i // CHECKPOINT] = acc
    return out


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


@numba.njit(inline="always", **_JIT)
def _at(t, yc, slope, cum, k, x):
    """(integral to x, value at x) on interval k (``Integral.at`` after the index)."""
    dx = x - t[k]
    value = yc[k] + slope[k] * dx
    return cum[k] + (yc[k] + 0.5 * slope[k] * dx) * dx, value


@numba.njit(inline="always", **_JIT)
def _rate(t, yc, slope, cum, i, lo, hi, k_lo, k_hi):
    """``scan.scale_rate``'s rate at sample i (windows [lo, t_i], [t_i, hi] on intervals
    k_lo, k_hi), and the two window-integral differences behind it."""
    ti = t[i]
    here = cum[i]
    i_lo, v_lo = _at(t, yc, slope, cum, k_lo, lo)
    i_hi, v_hi = _at(t, yc, slope, cum, k_hi, hi)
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
def scale_seeds(t, yc, slope, cum, w, noise_coef, load_thr, y_abs, cum_abs):
    """Seeds at scale w [s] (``scan.seeds`` for one scale): in each run of samples with
    rate < -max(noise_coef x rate-noise factor, load_thr), the first sample of the
    steepest fall; rate and threshold with ``scan.scale_rate``'s arithmetic.

    Speed without changing a decision: at interior samples (both windows inside the
    record) the rate is first estimated with 1/w in place of the three divisions, with a
    rigorous rounding bound (relative dd ~ eps t/w per divisor); only when the estimate
    cannot decide the comparison (or the sample is in a run, whose minimum needs the exact
    rate) is the exact rate computed. Where the rate is far above -load_thr, the following
    samples are skipped: the rate of the piecewise-linear record changes by at most
    4 y_abs / w**2 per second (y_abs = max |y - ref|; cum_abs = max |cum| bounds the
    rounding of the running integral, a step of at most ``jump`` per sample)."""
    n = t.size
    out = np.empty(n // 2 + 1, dtype=np.int64)
    m = 0
    t0, tn = t[0], t[n - 1]
    eps = 2.220446049250313e-16
    fast_ok = (load_thr >= 0.0 and noise_coef >= 0.0 and w > 1e3 * eps * max(abs(t0), abs(tn))
               and y_abs == y_abs and cum_abs == cum_abs and y_abs < np.inf and cum_abs < np.inf)
    ia, ib = n, n  # interior samples ia..ib-1: t - w > t0 and t + w < tn, 0 < i < n - 1
    if fast_ok:
        ia = 1
        while ia < n - 1 and not t[ia] - w > t0:
            ia += 1
        ib = n - 1
        while ib > ia and not t[ib - 1] + w < tn:
            ib -= 1
    inv_w = 1.0 / w
    dd = 4.0 * eps * (max(abs(t0), abs(tn)) + w) * inv_w + 8.0 * eps  # relative error of a divisor
    k2 = 2.0 * noise_coef * noise_coef * inv_w * inv_w * inv_w  # threshold**2 = k2 dt (dt < w)
    lip = 4.0 * y_abs * inv_w * inv_w  # bound on |d rate / dt| [MPa/s**2]
    jump = 32.0 * eps * (cum_abs + y_abs * (tn - t0)) * inv_w * inv_w
    e_glob = 4.0 * (16.0 * dd * y_abs * inv_w + 32.0 * eps * cum_abs * inv_w * inv_w
                    + 16.0 * eps * y_abs * inv_w)  # bound on any rate's rounding
    # test the noise threshold first where it exceeds the loading one at a typical interval
    noise_first = k2 * ((tn - t0) / (n - 1)) > load_thr * load_thr
    p_lo, p_hi = 0, 0
    in_run = False
    best, best_i = 0.0, 0
    i = 0
    while i < n:
        ti = t[i]
        decided = False
        below = False
        if ia <= i < ib:  # interior: no clipping, t[n - 1] stops both pointers
            lo = ti - w
            hi = ti + w
            while t[p_lo] <= lo:
                p_lo += 1
            while t[p_hi] <= hi:
                p_hi += 1
            k_lo, k_hi = p_lo - 1, p_hi - 1
            here = cum[i]
            dx = lo - t[k_lo]
            i_lo = cum[k_lo] + (yc[k_lo] + 0.5 * slope[k_lo] * dx) * dx
            dx = hi - t[k_hi]
            i_hi = cum[k_hi] + (yc[k_hi] + 0.5 * slope[k_hi] * dx) * dx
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
                        decided = True
                    elif rate + err < -load_thr and (rate + err) * (rate + err) > a2 * (1.0 + 1e-12):
                        decided, below = True, True
            if decided:
                pass
            elif lo_r >= -load_thr:
                decided = True
                gap = rate - err + load_thr - 2.0 * e_glob
                if gap > 0.0 and not in_run and lip > 0.0:
                    stop = ti + 0.25 * gap / lip  # every sample up to here has rate >= -load_thr
                    j = i + 1
                    while j < ib and t[j] <= stop and (j - i) * jump < 0.25 * gap:
                        j += 1
                    i = j
                    continue
            elif rate + err < -load_thr:
                d = 0.5 * ((t[i + 1] - ti) + (ti - t[i - 1]))
                if d < w:
                    a2 = k2 * d
                    if (rate + err) * (rate + err) > a2 * (1.0 + 1e-12):
                        decided, below = True, True
                    elif (rate - err) * (rate - err) < a2 * (1.0 - 1e-12):
                        decided = True
        else:
            lo = max(ti - w, t0)
            hi = min(ti + w, tn)
            p_lo = _count_le(t, lo, p_lo)
            p_hi = _count_le(t, hi, p_hi)
            k_lo = min(max(p_lo - 1, 0), n - 2)
            k_hi = min(max(p_hi - 1, 0), n - 2)
        if not decided:
            below = _rate(t, yc, slope, cum, i, lo, hi, k_lo, k_hi) < -_threshold(t, i, w, noise_coef, load_thr)
        if below:
            rate = _rate(t, yc, slope, cum, i, lo, hi, k_lo, k_hi)
            if not in_run or rate < best:
                best, best_i = rate, i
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


@numba.njit(**_JIT)
def block_rate(t, yc, slope, cum, ref, w):
    """``scan._block_rate`` rates [MPa/s]: (mean over [t, t+w] - mean over [t-w, t]) / w
    at the samples with both windows inside the block (``Integral.mean`` arithmetic)."""
    n = t.size
    out = np.empty(n)
    m = 0
    t0, tn = t[0], t[n - 1]
    pa, pb, pc = 0, 0, 0
    for i in range(n):
        lo = t[i] + 0.0
        hi = t[i] + w
        if not hi <= tn:
            continue
        a = lo - w
        if not a >= t0:
            continue
        # Integral.mean(a, lo) and mean(lo, hi), arguments clipped to the record
        a = min(max(a, t0), tn)
        b = min(max(lo, t0), tn)
        c = min(max(hi, t0), tn)
        pa = _count_le(t, a, pa)
        pb = _count_le(t, b, pb)
        pc = _count_le(t, c, pc)
        ia, va = _at(t, yc, slope, cum, min(max(pa - 1, 0), n - 2), a)
        ib, vb = _at(t, yc, slope, cum, min(max(pb - 1, 0), n - 2), b)
        ic, _ = _at(t, yc, slope, cum, min(max(pc - 1, 0), n - 2), c)
        back = ((ib - ia) / (b - a) if b - a > 0 else va) + ref
        fwd = ((ic - ib) / (c - b) if c - b > 0 else vb) + ref
        out[m] = (fwd - back) / w
        m += 1
    return out[:m]


@numba.njit(**_JIT)
def extend_all(t, tau, seeds, h, extent):
    """(peak, trough) indices of every seed (``scan.extend``), walking only as far as
    the hysteresis test needs."""
    n = t.size
    ps = np.empty(seeds.size, dtype=np.int64)
    qs = np.empty(seeds.size, dtype=np.int64)
    for s in range(seeds.size):
        c = seeds[s]
        lo = _count_lt(t, t[c] - extent)
        run = tau[c]
        arg = c
        p = -2
        for j in range(c, lo - 1, -1):
            v = tau[j]
            if v > run:
                run = v
                arg = j
            if v < run - h:
                p = arg
                break
        if p == -2:
            p = -1 if lo == 0 else arg
        hi = _bisect_le(t, t[c] + extent)
        run = tau[c]
        arg = c
        q = -2
        for j in range(c, hi):
            v = tau[j]
            if v < run:
                run = v
                arg = j
            if v > run + h:
                q = arg
                break
        if q == -2:
            q = -1 if hi >= n else arg
        ps[s], qs[s] = p, q
    return ps, qs


@numba.njit(**_JIT)
def glitch_rises(t, tau, lo, hi, fast):
    """``scan.glitch_rise`` for windows [lo[k], hi[k]] s and rates fast[k] [MPa/s]: the
    largest gain [MPa] of a run of 3-sample-smoothed rate > fast (sums in np.convolve's
    order); NaN for a window of exactly 3 samples (left to the array code)."""
    out = np.zeros(lo.size)
    eps = 2.220446049250313e-16
    for k in range(lo.size):
        a = _count_lt(t, lo[k])
        b = _bisect_le(t, hi[k])
        if b - a < 3:
            continue
        if b - a == 3:  # np.convolve's 'same' output is longer than the 2 differences
            out[k] = math.nan
            continue
        m = b - a - 1  # number of differences
        f = fast[k]
        best = -np.inf
        gain = 0.0  # cumulative sum of d up to (excluding) index j
        start_gain = 0.0
        in_run = False
        dp, hp = 0.0, 0.0  # differences j - 1, j, j + 1 of stress and time
        dc, hc = tau[a + 1] - tau[a], t[a + 1] - t[a]
        dn, hn = tau[a + 2] - tau[a + 1], t[a + 2] - t[a + 1]
        for j in range(m):
            dj = dc
            if j == 0:
                sd, st = dc + dn, hc + hn
            elif j == m - 1:
                sd, st = dp + dc, hp + hc
            else:
                sd, st = (dp + dc) + dn, (hp + hc) + hn
            dp, hp, dc, hc = dc, hc, dn, hn
            if j + 3 < m + 1:
                dn, hn = tau[a + j + 3] - tau[a + j + 2], t[a + j + 3] - t[a + j + 2]
            # sd / st > f, decided without the division when the margin allows
            prod = f * st
            diff = sd - prod
            margin = 4.0 * eps * (abs(sd) + abs(prod)) + 1e-300
            if st > 0.0 and diff > margin and diff < np.inf:
                rises = True
            elif st > 0.0 and diff < -margin and diff > -np.inf:
                rises = False
            else:
                rises = sd / st > f
            if rises:
                if not in_run:
                    start_gain = gain
                    in_run = True
            elif in_run:
                g = gain - start_gain  # run ended at j - 1: gain[j] - gain[start]
                if g > best:
                    best = g
                in_run = False
            gain += dj
        if in_run:
            g = gain - start_gain
            if g > best:
                best = g
        out[k] = best if best > -np.inf else 0.0
    return out


@numba.njit(**_JIT)
def quiet_line(tau, i, side, limit_sigma2, lengths, lo, hi):
    """``scan._quiet_line``: value at sample i of the least-squares line through the
    quiet-side samples, for the longest length in ``lengths`` whose residual sum of
    squares stays within ``limit_sigma2`` (same index); NaN if none passes. Closed-form
    fit in x centred on the window (agrees with np.polyfit to rounding)."""
    value = math.nan
    for r in range(lengths.size):
        m = lengths[r]
        if side < 0:
            a, b = i - m, i - 1
        else:
            a, b = i + 1, i + m
        if a < lo or b > hi:
            break
        xm = 0.5 * ((a - i) + (b - i))
        ym = 0.0
        for j in range(a, b + 1):
            ym += tau[j]
        ym /= m
        sxx = 0.0
        sxy = 0.0
        for j in range(a, b + 1):
            dx = (j - i) - xm
            sxx += dx * dx
            sxy += dx * (tau[j] - ym)
        slope = sxy / sxx
        icpt = ym - slope * xm
        ss = 0.0
        for j in range(a, b + 1):
            e = tau[j] - (slope * (j - i) + icpt)
            ss += e * e
        if ss > limit_sigma2[r]:
            break
        value = icpt
    return value


@numba.njit(**_JIT)
def bracket(x, lo1, hi1, lo2, hi2, cap):
    """One pass over x: (number below lo1, values in [lo1, hi1], number below lo2, values
    in [lo2, hi2], number of NaN); a bracket holding more than ``cap`` values comes back
    empty with its count negated (too wide to be worth it)."""
    n = x.size
    below1, below2, nans = 0, 0, 0
    in1 = np.empty(cap)
    in2 = np.empty(cap)
    m1, m2 = 0, 0
    for i in range(n):
        v = x[i]
        if v != v:
            nans += 1
            continue
        if v < lo1:
            below1 += 1
        elif v <= hi1:
            if m1 < cap:
                in1[m1] = v
            m1 += 1
        if v < lo2:
            below2 += 1
        elif v <= hi2:
            if m2 < cap:
                in2[m2] = v
            m2 += 1
    return below1, in1[:min(m1, cap)].copy(), m1, below2, in2[:min(m2, cap)].copy(), m2, nans


@numba.njit(**_JIT)
def outside(x, lo, hi):
    """(first index, count) of the values below lo or above hi (-1, 0 when none)."""
    first, count = -1, 0
    for i in range(x.size):
        if x[i] < lo or x[i] > hi:
            if first < 0:
                first = i
            count += 1
    return first, count
