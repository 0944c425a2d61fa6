"""The detector's scanning passes as they were in numpy, before the compiled kernels
(stzlab/events/scan.py and signal.Integral at commit f0a0d26, verbatim): the reference
tests/events/test_kernels.py compares the compiled passes with. Not collected by pytest.
"""

import functools
import math

import numpy as np

from stzlab.events.scan import Defaults

MAD = 1.4826


class Integral:
    """Exact time integral of the piecewise-linear interpolant of samples (t, y).

    ``mean(a, b)`` is the time average over [a, b] (clipped to the record), vectorised
    over arrays a, b; an interval of zero length gives the interpolated value.
    """

    def __init__(self, t, y):
        self.t = t
        self.ref = float(np.mean(y)) if len(y) else 0.0  # keeps the running sum small
        self.y = y - self.ref
        dt = np.diff(t)
        self.slope = np.diff(self.y) / dt
        self.cum = np.concatenate(([0.0], np.cumsum(0.5 * (self.y[1:] + self.y[:-1]) * dt)))

    def at(self, x):
        """(integral from t[0] to x, value at x minus ``ref``) for x inside [t[0], t[-1]]."""
        k = np.clip(np.searchsorted(self.t, x, side="right") - 1, 0, len(self.t) - 2)
        dx = x - self.t[k]
        value = self.y[k] + self.slope[k] * dx
        return self.cum[k] + (self.y[k] + 0.5 * self.slope[k] * dx) * dx, value

    _at = at

    def mean(self, a, b):
        a = np.clip(a, self.t[0], self.t[-1])
        b = np.clip(b, self.t[0], self.t[-1])
        ia, va = self._at(a)
        ib, _ = self._at(b)
        width = b - a
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(width > 0, (ib - ia) / np.where(width > 0, width, 1.0), va)
        return out + self.ref


def runs(mask):
    """First and last index (inclusive) of each run of True in a boolean array."""
    edges = np.diff(mask.astype(np.int8), prepend=0, append=0)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


BLOCKS = 64  # record-level statistics use up to 64 blocks ...
BLOCK_ROWS = 4096  # ... of 4096 consecutive rows at evenly spaced positions
FINE_QUANTILE = 0.05  # finest sustained interval = 5th percentile of the intervals
MIN_SCALE_SAMPLES = 2  # finest rate scale = 2 finest intervals
MAX_SCALE = 4.0  # s; coarsest rate scale (drops up to ~2 s are resolved at scale <= 4 s)
RATE_SIGMAS = 5.0  # a seed: the stress falls faster than 5 x the rate noise at that scale ...
LOAD_FRACTION = 0.5  # ... and faster than half the stick loading rate
HYSTERESIS_SIGMAS = 6.0  # peak/trough search stops once the stress is 6 sigma past the extreme
EXTENT_SCALES = 4.0  # ... or after 4 x MAX_SCALE s
DROP_SIGMAS = 10.0  # default min_drop = max(10 sigma, ...
DROP_FRACTION = 0.01  # ... 1 % of the record's stress range)
MAX_DURATION = 2 * MAX_SCALE  # s; default max_duration: a slip lasts less than twice the coarsest scale
FIT_LENGTHS = (1, 2, 3, 5, 8, 13, 21, 34, 55, 89)  # half-widths of the level smoothing [samples]
FIT_MAX = FIT_LENGTHS[-1]
FIT_CONFIDENCE = 0.999  # chi-square quantile of the smoothing's fit test ...
FIT_Z = 3.0902  # ... its standard-normal quantile
LOCATE_SIGMAS = 1.0  # onset/end: the sample nearest the fall within 1 smoothed sigma of the level
NEAR_SIGMAS = 1.5  # ... then the last raw sample within 1.5 sigma of it ...
LEAVE_SIGMAS = 4.0  # ... before the first raw sample 4 sigma past it
STEEP_SIGMAS = 20.0  # a fall whose first sample is 20 sigma down is abrupt (a corner) ...
CORNER_SIGMAS = 3.0  # ... and its onset the last sample within 3 sigma before it
_SG_CENTRE_GAIN = {0: 1.0, 1: 1.0}  # noise variance gain of a smoothed value (else ~3/(2k+1))
GLITCH_WINDOW = 2.0  # s
GLITCH_FRACTION = 0.5
GLITCH_LOADING = 5.0  # a glitch rise is faster than 5 x the stick loading rate ...
GLITCH_RATE_FRACTION = 0.1  # ... and than 10 % of the event's mean fall rate
SG_ORDER = 3  # polynomial order of the level smoothing (cubic: asymmetric extremes)
ABSURD_SPANS = 10.0  # a sample beyond 10 record spans outside the record is refused


def sample_blocks(n, blocks=BLOCKS, rows=BLOCK_ROWS):
    """(start, stop) row ranges of the blocks sampled from a record of n rows: all rows
    when n <= blocks x rows, else ``blocks`` blocks of ``rows`` rows at evenly spaced
    starts (first block at row 0, last ending at row n)."""
    if n <= blocks * rows:
        return [(0, n)]
    starts = np.linspace(0, n - rows, blocks).round().astype(np.int64)
    return [(int(s), int(s) + rows) for s in starts]


def _second_difference_noise(t, y):
    """Per-sample noise sigma from residuals against the line through both neighbours."""
    if t.size < 3:
        return np.empty(0)
    h1, h2 = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    a, b = h2 / (h1 + h2), h1 / (h1 + h2)
    return (y[1:-1] - a * y[:-2] - b * y[2:]) / np.sqrt(1 + a * a + b * b)


def _block_rate(t, y, w):
    """Stress rate at scale w [s] inside one block (difference of w-long window means)."""
    ig = Integral(t, y)
    lo, hi = t + 0.0, t + w
    ok = hi <= t[-1]
    if not ok.any():
        return np.empty(0), np.empty(0)
    lo, hi = lo[ok], hi[ok]
    back = ig.mean(lo - w, lo)
    fwd = ig.mean(lo, hi)
    keep = lo - w >= t[0]
    return (fwd - back)[keep] / w, np.ones(int(keep.sum()))


def record_defaults(blocks):
    """:class:`Defaults` from the sampled blocks [(t [s], tau [MPa]), ...] (see
    :func:`sample_blocks`): sigma = 1.4826 x median |second-difference residual|; fine
    interval = 5th percentile of the intervals; loading rate = the largest median stress
    rate over the scales 2, 4, 8, ... finest intervals up to 1 s (or a quarter of the
    shortest block): short scales see the stick rate, scales that straddle events see less;
    rate spread = MAD of the rate at that scale less its noise (in quadrature)."""
    res = np.concatenate([_second_difference_noise(t, y) for t, y in blocks])
    dts = np.concatenate([np.diff(t) for t, _ in blocks])
    sigma = MAD * float(np.median(np.abs(res))) if res.size else 0.0
    if sigma == 0.0 and res.size:
        sigma = float(np.std(res))
    scale_y = max(float(np.max(np.abs(y))) for _, y in blocks)
    sigma = max(sigma, 1e-9 * scale_y, np.finfo(float).tiny)
    fine = float(np.quantile(dts, FINE_QUANTILE))
    span = min(float(t[-1] - t[0]) for t, _ in blocks)
    loading, spread, ref = -np.inf, 0.0, 2 * fine
    w = 2 * fine
    while w <= max(min(1.0, span / 4), 2 * fine):  # the scale where the stick rate shows best
        rates = np.concatenate([_block_rate(t, y, w)[0] for t, y in blocks])
        if rates.size:
            med = float(np.median(rates))
            if med > loading:
                noise = sigma * math.sqrt(2.0 / max(w / fine, 1.0)) / w  # rate noise at w
                mad = MAD * float(np.median(np.abs(rates - med)))
                loading, ref, spread = med, w, math.sqrt(max(mad**2 - noise**2, 0.0))
        w *= 2
    loading = max(loading, 0.0)
    smin = MIN_SCALE_SAMPLES * fine
    n_scales = max(1, int(math.floor(math.log2(max(MAX_SCALE / smin, 1.0)))) + 1)
    scales = tuple(float(smin * 2**j) for j in range(n_scales))
    extent = EXTENT_SCALES * scales[-1]
    reach = 2 * scales[-1] + extent + GLITCH_WINDOW + FIT_MAX * float(np.max(dts))
    lo_hi = np.percentile(np.concatenate([y for _, y in blocks]), [0.5, 99.5])
    level = float(lo_hi[1] - lo_hi[0])
    return Defaults(
        noise=sigma,
        fine_interval=fine,
        loading_rate=loading,
        rate_spread=spread,
        ref_scale=ref,
        scales=scales,
        hysteresis=HYSTERESIS_SIGMAS * sigma,
        reach=reach,
        stress_level=level,
        floor=0.5 * DROP_SIGMAS * sigma,
    )


def scale_rate(t, ig, w):
    """Stress rate [MPa/s] at every sample at scale w: (mean over [t, t+w] - mean over
    [t-w, t]) / w, clipped at the record ends; and its white-noise sigma factor
    sqrt(2/n)/w with n = max(w/dt, 1) samples of local interval dt per window."""
    lo = np.maximum(t - w, t[0])
    hi = np.minimum(t + w, t[-1])
    here = ig.cum
    i_lo, v_lo = ig.at(lo)
    i_hi, v_hi = ig.at(hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        back = np.where(t > lo, (here - i_lo) / (t - lo), v_lo)
        fwd = np.where(hi > t, (i_hi - here) / (hi - t), v_hi)
        rate = (fwd - back) / ((hi - lo) / 2)
    dt = np.empty_like(t)
    d = np.diff(t)
    dt[1:-1] = 0.5 * (d[1:] + d[:-1])
    dt[0], dt[-1] = d[0], d[-1]
    n = np.maximum(w / dt, 1.0)
    return rate, np.sqrt(2.0 / n) / np.maximum(w, dt)


def seeds(t, tau, cfg):
    """Sample indices where the stress falls fast at some scale: for each scale, the
    sample of steepest fall in each run of rate < -max(RATE_SIGMAS x rate noise,
    LOAD_FRACTION x loading rate). Sorted, unique."""
    ig = Integral(t, tau)
    out = []
    for w in cfg.scales:
        if w > 0.5 * (t[-1] - t[0]):
            break
        rate, noise = scale_rate(t, ig, w)
        thr = np.maximum(RATE_SIGMAS * cfg.noise * noise, LOAD_FRACTION * cfg.loading_rate)
        starts, ends = runs(rate < -thr)
        for a, b in zip(starts, ends):
            out.append(a + int(np.argmin(rate[a : b + 1])))
    return np.unique(np.asarray(out, dtype=np.int64))


def extend(t, tau, c, h, extent):
    """(peak, trough) sample indices around seed c: the maximum of tau going back from c
    until tau is h below the running maximum (or ``extent`` s), the minimum going forward
    until tau is h above the running minimum. -1 when the record's edge is hit first."""
    lo = int(np.searchsorted(t, t[c] - extent, side="left"))
    back = tau[lo : c + 1][::-1]
    run = np.maximum.accumulate(back)
    past = np.flatnonzero(back < run - h)
    if past.size:
        p = c - int(np.argmax(back[: past[0]]))
    else:
        p = -1 if lo == 0 else c - int(np.argmax(back))
    hi = int(np.searchsorted(t, t[c] + extent, side="right"))
    fwd = tau[c:hi]
    run = np.minimum.accumulate(fwd)
    past = np.flatnonzero(fwd > run + h)
    if past.size:
        q = c + int(np.argmin(fwd[: past[0]]))
    else:
        q = -1 if hi >= t.size else c + int(np.argmin(fwd))
    return p, q


@functools.cache
def _chi2_limit(dof):
    """FIT_CONFIDENCE quantile of chi-square with ``dof`` degrees of freedom
    (Wilson-Hilferty; within 3 % for dof >= 1 at the 99.9 % quantile used here)."""
    z = FIT_Z
    a = 2.0 / (9.0 * dof)
    return dof * (1.0 - a + z * math.sqrt(a)) ** 3


@functools.cache
def _sg_coeffs(k):
    from scipy.signal import savgol_coeffs

    return savgol_coeffs(2 * k + 1, min(SG_ORDER, 2 * k))


def _smooth(y, k):
    """Savitzky-Golay smoothing (order SG_ORDER) over 2k+1 samples; the k samples at each
    end keep their raw values (k = 0: unchanged)."""
    if k == 0 or y.size < 2 * k + 1:
        return y.astype(float)
    out = y.astype(float)
    out[k:-k] = np.convolve(y, _sg_coeffs(k)[::-1], mode="valid")
    return out


def extreme(tau, lo, hi, side, sigma, anchor):
    """(level [MPa], sample index) of the peak (side = -1) or trough (side = +1) of the
    record within samples lo..hi (inclusive); the fall lies toward ``anchor``.

    The record is smoothed by a cubic (SG_ORDER) Savitzky-Golay filter over 2k+1 samples,
    with the largest k in FIT_LENGTHS whose fit at the extreme stays within the noise
    (chi-square test at FIT_CONFIDENCE for noise sigma): long where the record is straight
    or gently curved, short at a sharp corner. The level is the extreme of the smoothed
    record, made less extreme by the quiet-side line where that is (:func:`_corrected`).
    The index is the sample nearest the fall still within LOCATE_SIGMAS smoothed-noise
    sigmas of that level (on a flat top seen through noise: where the fall begins, not
    wherever the noise put the maximum); then raw samples are followed toward the fall
    while they stay within NEAR_SIGMAS (CORNER_SIGMAS before an abrupt fall) of the level,
    up to the first one LEAVE_SIGMAS past it."""
    y = tau[lo : hi + 1]
    best = (0, y)
    for k in FIT_LENGTHS:
        if 2 * k + 1 > y.size:
            break
        sm = _smooth(y, k)
        j = int(np.argmax(sm) if side < 0 else np.argmin(sm))
        a, b = max(j - k, 0), min(j + k, y.size - 1)
        resid = y[a : b + 1] - sm[a : b + 1]
        dof = max(b - a + 1 - SG_ORDER - 1, 1)
        if float(resid @ resid) > sigma**2 * _chi2_limit(dof):
            break
        best = (k, sm)
    k, sm = best
    sign = 1.0 if side < 0 else -1.0
    top = float(np.max(sm) if side < 0 else np.min(sm))
    tol = LOCATE_SIGMAS * sigma * math.sqrt(_SG_CENTRE_GAIN.get(k, 3.0 / (2 * k + 1)))
    near = np.flatnonzero(sign * (sm - top) >= -tol)
    j = int(near[-1] if anchor > lo else near[0]) if near.size else int(np.argmax(sign * sm))
    top_sm = top
    top = _corrected(tau, lo + j, side, sigma, lo, hi, top_sm)
    # a corner rounded off by the smoothing: follow the raw samples toward the fall while
    # they stay near the level, up to the last one before the first clearly in the fall
    step = 1 if anchor > lo else -1
    seg = sign * (y[j::step] - top)
    fall = np.flatnonzero(seg < -LEAVE_SIGMAS * sigma)
    # an abrupt fall (its first sample far past the level): any sample before it within 3
    # sigma is still the stick; a gradual one: only those within NEAR_SIGMAS
    steep = fall.size and seg[fall[0]] < -STEEP_SIGMAS * sigma
    near_tol = (CORNER_SIGMAS if steep else NEAR_SIGMAS) * sigma
    close = np.flatnonzero(seg[: int(fall[0]) if fall.size else seg.size] >= -near_tol)
    if close.size and close[-1] > 0:
        j += step * int(close[-1])
        top = _corrected(tau, lo + j, side, sigma, lo, hi, top_sm)
    return top, lo + j


def _corrected(tau, i, side, sigma, lo, hi, smoothed):
    """The smoothed extreme level, lowered (peak) or raised (trough) to the quiet-side line
    at sample i when that is less extreme: a smoothed corner is lifted by the noise."""
    line = _quiet_line(tau, i, -1 if side < 0 else 1, sigma, lo, hi)
    if line is None:
        return smoothed
    return min(smoothed, line) if side < 0 else max(smoothed, line)


def _quiet_line(tau, i, side, sigma, lo, hi):
    """Value at sample i of a straight line fitted to the samples on the quiet side of an
    extreme (side -1: i-m..i-1, +1: i+1..i+m, within lo..hi; i itself is left out), for the
    longest m in FIT_LENGTHS (>= 2) passing the chi-square test; None if none does."""
    value = None
    for m in FIT_LENGTHS[1:]:
        a, b = (i - m, i - 1) if side < 0 else (i + 1, i + m)
        if a < lo or b > hi:
            break
        x = np.arange(a, b + 1) - i
        coef = np.polyfit(x, tau[a : b + 1], 1)
        resid = tau[a : b + 1] - np.polyval(coef, x)
        if float(resid @ resid) > sigma**2 * _chi2_limit(max(m - 2, 1)):
            break
        value = float(coef[1])
    return value


def glitch_rise(t, tau, lo, hi, fast):
    """Largest stress gain [MPa] of one contiguous rise faster than ``fast`` [MPa/s]
    within [lo, hi] s, from the sample-to-sample rate smoothed over 3 samples."""
    a = int(np.searchsorted(t, lo, side="left"))
    b = int(np.searchsorted(t, hi, side="right"))
    if b - a < 3:
        return 0.0
    tt, yy = t[a:b], tau[a:b]
    d = np.diff(yy)
    dt = np.diff(tt)
    r = np.convolve(d, np.ones(3), "same") / np.convolve(dt, np.ones(3), "same")
    starts, ends = runs(r > fast)
    if starts.size == 0:
        return 0.0
    gain = np.concatenate(([0.0], np.cumsum(d)))
    return float(np.max(gain[ends + 1] - gain[starts]))


def candidates(t, tau, cfg):
    """Candidate events: (peak, trough) index pairs and a seed inside each. Each seed is
    extended to its peak and trough (:func:`extend`); overlapping spans are one candidate
    (higher peak, lower trough); spans cut by the record's edges are left out."""
    extent = EXTENT_SCALES * cfg.scales[-1]
    spans = {}
    for c in seeds(t, tau, cfg):
        p, q = extend(t, tau, int(c), cfg.hysteresis, extent)
        if p > 0 and 0 < q < t.size - 1 and q > p:
            spans.setdefault((p, q), int(c))
    merged, at = [], []
    for (p, q), c in sorted(spans.items()):
        if merged and p < merged[-1][1]:
            p0, q0 = merged[-1]
            merged[-1] = (p0 if tau[p0] >= tau[p] else p, q0 if tau[q0] <= tau[q] else q)
            if not merged[-1][0] < at[-1] < merged[-1][1]:
                at[-1] = c
        else:
            merged.append((p, q))
            at.append(c)
    return merged, at


def measure(t, tau, spans, seeds_at, cfg):
    """Onset, end [sample indices] and peak, trough levels [MPa] of candidate spans
    (:func:`extreme`). The peak is sought from the candidate's peak sample back at most
    half-way to the previous trough (and FIT_MAX samples) up to its seed; the trough from
    the seed to at most half-way to the next peak."""
    n = len(spans)
    peak, trough = np.empty(n), np.empty(n)
    on, end = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    for k, (p, q) in enumerate(spans):
        c = seeds_at[k]
        prev_q = spans[k - 1][1] if k else 0
        next_p = spans[k + 1][0] if k + 1 < n else t.size - 1
        lo = max(p - min((p - prev_q) // 2, 2 * FIT_MAX), 0)
        peak[k], on[k] = extreme(tau, lo, c, -1, cfg.noise, c)
        hi = min(q + min((next_p - q) // 2, 2 * FIT_MAX), t.size - 1)
        trough[k], end[k] = extreme(tau, c, hi, +1, cfg.noise, c)
    return on, end, peak, trough


def check_absurd(t, tau):
    """Raise ValueError (row, value) for a sample absurdly far from the rest of the record:
    beyond 10 x the 0.1-99.9 percentile span outside that span (a 1e3 MPa sample in a
    5 MPa record), which no glitch test can place. Returns None when there is none."""
    lo, hi = np.percentile(tau, [0.1, 99.9])
    span = max(hi - lo, 1e-9 * max(abs(lo), abs(hi), 1.0))
    bad = np.flatnonzero((tau < lo - ABSURD_SPANS * span) | (tau > hi + ABSURD_SPANS * span))
    return (int(bad[0]), float(tau[bad[0]]), int(bad.size), float(lo), float(hi)) if bad.size else None


def find(t, tau, cfg, fast_rise, glitch_window=GLITCH_WINDOW):
    """Candidate events of record (t [s], tau [MPa]) with record defaults ``cfg``:
    arrays (onset, end) sample indices, (peak, trough) levels [MPa], and the largest
    glitch rise [MPa] before the onset and after the end (``fast_rise(drop, duration)`` =
    the rate [MPa/s] above which a rise counts). Nothing here depends on the user
    thresholds, so thresholds only select among these candidates."""
    spans, at = candidates(t, tau, cfg)
    keep = [k for k, (p, q) in enumerate(spans) if tau[p] - tau[q] >= cfg.floor]
    spans, at = [spans[k] for k in keep], [at[k] for k in keep]
    on, end, peak, trough = measure(t, tau, spans, at, cfg)
    rise = np.zeros(len(spans))
    for k in range(len(spans)):
        drop, dur = peak[k] - trough[k], t[end[k]] - t[on[k]]
        fast = fast_rise(drop, dur)
        before = glitch_rise(t, tau, t[on[k]] - glitch_window, t[on[k]], fast)
        after = glitch_rise(t, tau, t[end[k]], t[end[k]] + glitch_window, fast)
        rise[k] = max(before, after)
    return on, end, peak, trough, rise
