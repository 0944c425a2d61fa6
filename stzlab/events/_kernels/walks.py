"""Compiled passes of the detector over candidates and windows: block rates of the sampled
blocks, peak/trough walks, glitch rises, quiet-side lines, outlier bracketing and the
absurd-sample scan. Units: those of the inputs (s, MPa)."""

import math

import numba
import numpy as np

from .common import _JIT, _at, _bisect_le, _count_le, _count_lt


@numba.njit(**_JIT)
def block_rate(t, y, ref, cum, w):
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
        ia, va = _at(t, y, ref, cum, min(max(pa - 1, 0), n - 2), a)
        ib, vb = _at(t, y, ref, cum, min(max(pb - 1, 0), n - 2), b)
        ic, _ = _at(t, y, ref, cum, min(max(pc - 1, 0), n - 2), c)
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
    """One pass over x for two brackets at once: (number below lo1, values in [lo1, hi1],
    count in it, the same three for [lo2, hi2], number of NaN). At most ``cap`` values of
    a bracket are kept; a count above ``cap`` tells the caller the bracket was too wide."""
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
    return below1, in1[: min(m1, cap)].copy(), m1, below2, in2[: min(m2, cap)].copy(), m2, nans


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
