"""Candidate slip events of a record (the scanning passes of the detector): record-level
defaults, multi-scale seeds, peak and trough search, levels, glitch test (docs/events.md).

Streaming contract. (a) Every record-level default (noise, finest interval, stick loading
rate, rate spread) is computed by :func:`record_defaults` from a deterministic sample of
the record: :func:`sample_blocks` blocks of BLOCK_ROWS rows at evenly spaced row
positions, which a streaming reader can extract without holding the record. (b) Given
those settings, every decision about an event uses only samples within
``Defaults.reach`` seconds of it, so a chunk with that overlap decides identically.
"""

import dataclasses
import functools
import math

import numpy as np

from .. import reuse
from . import _kernels
from .absurd import ABSURD_SPANS, absurd_bounds, absurd_limits, absurd_rows  # noqa: F401 (their home is .absurd)
from .signal import MAD, Integral, grouped_mad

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


@dataclasses.dataclass(frozen=True)
class Defaults:
    """Record-level values behind the defaults: noise [MPa] (per-sample sigma), fine
    interval [s], loading rate [MPa/s] (median stick-phase stress rate), rate spread
    [MPa/s] (MAD of the stress rate at ``ref_scale``), ref_scale [s], scales [s] (rate
    scales of the seeds), hysteresis [MPa], reach [s] (the farthest any decision about an
    event looks)."""

    noise: float
    fine_interval: float
    loading_rate: float
    rate_spread: float
    ref_scale: float
    scales: tuple
    hysteresis: float
    reach: float
    stress_level: float
    floor: float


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


def _block_rate(t, y, w, ig=None):
    """Stress rates [MPa/s] at scale w [s] inside one block: the difference of the w-long
    window means after and before each sample whose two windows lie inside the block
    (``ig``: the block's :class:`Integral`, built when not given)."""
    ig = Integral(t, y) if ig is None else ig
    return _kernels.block_rate(_kernels.readonly(t), _kernels.readonly(y), ig.ref, ig.cum, float(w))


def record_defaults(blocks, pieces=None):
    """:class:`Defaults` from the sampled blocks [(t [s], tau [MPa]), ...] (:func:`sample_blocks`)
    and their ``pieces`` [(t, tau, loading number), ...] cut at loading steps
    (``plan.loading_pieces``; None: one loading): sigma = 1.4826 x median |second-difference
    residual|; fine interval = 5th percentile of the intervals; loading rate = the largest median stress
    rate over the scales 2, 4, 8, ... finest intervals up to 1 s (or a quarter of the
    shortest block): short scales see the stick rate, scales that straddle events see less;
    rate spread = MAD of the rate at that scale about each loading's median (a change of
    loading rate is no spread) less its noise (in quadrature)."""
    res = np.concatenate([_second_difference_noise(t, y) for t, y in blocks])
    dts = np.concatenate([np.diff(t) for t, _ in blocks])
    sigma = MAD * float(np.median(np.abs(res))) if res.size else 0.0
    if sigma == 0.0 and res.size:
        sigma = float(np.std(res))
    scale_y = max(float(np.max(np.abs(y))) for _, y in blocks)
    sigma = max(sigma, 1e-9 * scale_y, np.finfo(float).tiny)
    fine = float(np.quantile(dts, FINE_QUANTILE))
    span = min(float(t[-1] - t[0]) for t, _ in blocks)
    loading, spread, ref, w = -np.inf, 0.0, 2 * fine, 2 * fine
    pieces = pieces or [(t, y, 0) for t, y in blocks]
    integrals = [Integral(_kernels.readonly(t), y) for t, y, _ in pieces]
    while w <= max(min(1.0, span / 4), 2 * fine):  # the scale where the stick rate shows best
        rates = np.concatenate(parts := [_block_rate(t, y, w, ig) for (t, y, _), ig in zip(pieces, integrals)])
        if rates.size:
            med = float(np.median(rates))
            if med > loading:
                noise = sigma * math.sqrt(2.0 / max(w / fine, 1.0)) / w  # rate noise at w
                mad = grouped_mad(rates, np.concatenate([np.full(r.size, p[2]) for r, p in zip(parts, pieces)]))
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


def seeds(t, tau, cfg):
    """Sample indices where the stress falls fast at some scale: for each scale w, the
    sample of steepest fall in each run of rate < -max(RATE_SIGMAS x rate noise,
    LOAD_FRACTION x loading rate), with rate = (mean over [t, t+w] - mean over [t-w, t]) /
    w (windows clipped at the record ends, divided by half the clipped span) and rate
    noise sigma sqrt(2/n) / max(w, dt), n = max(w/dt, 1) samples of local interval dt per
    window (compiled: :func:`._kernels.scale_seeds`). Sorted, unique."""
    t, tau = _kernels.readonly(t), _kernels.readonly(tau)
    ref = Integral(t, tau).ref  # its rule for the reference level (no arrays built)
    cum = _kernels.running_integral_into(t, tau, ref, 1, reuse.take("running integral", t.size))
    inputs = _kernels.seed_inputs(t, tau, ref, cum)
    out = []
    for w in cfg.scales:
        if w > 0.5 * (t[-1] - t[0]):
            break
        out.append(
            _kernels.scale_seeds(
                t, tau, ref, cum, float(w), RATE_SIGMAS * cfg.noise, LOAD_FRACTION * cfg.loading_rate, *inputs
            )
        )
    return np.unique(np.concatenate(out)) if out else np.empty(0, dtype=np.int64)


def extend(t, tau, c, h, extent):
    """(peak, trough) sample indices around seed c: the maximum of tau going back from c
    until tau is h below the running maximum (or ``extent`` s), the minimum going forward
    until tau is h above the running minimum. -1 when the record's edge is hit first
    (compiled: :func:`._kernels.extend_all`)."""
    p, q = _kernels.extend_all(
        _kernels.readonly(t), _kernels.readonly(tau), np.array([c], dtype=np.int64), float(h), float(extent)
    )
    return int(p[0]), int(q[0])


@functools.cache
def _chi2_limit(dof):
    """FIT_CONFIDENCE quantile of chi-square with ``dof`` degrees of freedom
    (Wilson-Hilferty; within 3 % for dof >= 1 at the 99.9 % quantile used here)."""
    z = FIT_Z
    a = 2.0 / (9.0 * dof)
    return dof * (1.0 - a + z * math.sqrt(a)) ** 3


@functools.cache
def _sg_coeffs(k):
    """Savitzky-Golay coefficients over 2k+1 samples (order min(SG_ORDER, 2k)), in
    convolution order: the centre value of the least-squares polynomial, solved as
    ``scipy.signal.savgol_coeffs(2k+1, order)`` solves it (LAPACK's gelsd, the same
    design matrix, right-hand side and cutoff, so the same numbers; tested against it)
    without importing scipy.signal (most of a second)."""
    order = min(SG_ORDER, 2 * k)
    x = np.arange(-k, k + 1, dtype=np.float64)[::-1]
    design = x ** np.arange(order + 1, dtype=np.float64).reshape(-1, 1)
    rhs = np.zeros(order + 1)
    rhs[0] = 1.0
    return np.linalg.lstsq(design, rhs, rcond=np.finfo(float).eps * max(design.shape))[0]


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


@functools.cache
def _quiet_limits(sigma):
    """sigma**2 x the chi-square limits of the quiet-side line fits, per length in
    FIT_LENGTHS[1:]."""
    return np.array([sigma**2 * _chi2_limit(max(m - 2, 1)) for m in FIT_LENGTHS[1:]])


_QUIET_LENGTHS = np.array(FIT_LENGTHS[1:], dtype=np.int64)


def _quiet_line(tau, i, side, sigma, lo, hi):
    """Value at sample i of a straight line fitted to the samples on the quiet side of an
    extreme (side -1: i-m..i-1, +1: i+1..i+m, within lo..hi; i itself is left out), for the
    longest m in FIT_LENGTHS (>= 2) passing the chi-square test; None if none does
    (compiled: :func:`._kernels.quiet_line`)."""
    value = _kernels.quiet_line(
        _kernels.readonly(tau), int(i), int(side), _quiet_limits(float(sigma)), _QUIET_LENGTHS, int(lo), int(hi)
    )
    return None if math.isnan(value) else float(value)


def glitch_rise(t, tau, lo, hi, fast):
    """Largest stress gain [MPa] of one contiguous rise faster than ``fast`` [MPa/s]
    within [lo, hi] s, from the sample-to-sample rate smoothed over 3 samples."""
    return float(
        glitch_rises(t, tau, np.array([lo], dtype=float), np.array([hi], dtype=float), np.array([fast], dtype=float))[0]
    )


def glitch_rises(t, tau, lo, hi, fast):
    """:func:`glitch_rise` of windows [lo[k], hi[k]] s at rates fast[k] [MPa/s] (compiled:
    :func:`._kernels.glitch_rises`; a window of exactly 3 samples through the array code)."""
    t = _kernels.readonly(t)
    tau = _kernels.readonly(tau)
    out = _kernels.glitch_rises(t, tau, lo, hi, fast)
    for k in np.flatnonzero(np.isnan(out)):
        out[k] = _glitch_rise_short(t, tau, lo[k], hi[k], fast[k])
    return out


def _glitch_rise_short(t, tau, lo, hi, fast):
    """:func:`glitch_rise` with numpy's convolution (the compiled pass leaves windows of
    exactly 3 samples, where np.convolve's 'same' output is longer than the differences)."""
    a = int(np.searchsorted(t, lo, side="left"))
    b = int(np.searchsorted(t, hi, side="right"))
    tt, yy = t[a:b], tau[a:b]
    d = np.diff(yy)
    # 'same' centred on each difference: for 2 differences np.convolve's 'same' has 3 values
    r = np.convolve(d, np.ones(3))[1 : 1 + d.size] / np.convolve(np.diff(tt), np.ones(3))[1 : 1 + d.size]
    edges = np.diff((r > fast).astype(np.int8), prepend=0, append=0)
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    if starts.size == 0:
        return 0.0
    gain = np.concatenate(([0.0], np.cumsum(d)))
    return float(np.max(gain[ends + 1] - gain[starts]))


def candidates(t, tau, cfg):
    """Candidate events: (peak, trough) index pairs and a seed inside each. Each seed is
    extended to its peak and trough (:func:`extend`); overlapping spans are one candidate
    (higher peak, lower trough); spans cut by the record's edges are left out."""
    extent = EXTENT_SCALES * cfg.scales[-1]
    t = _kernels.readonly(t)
    tau = _kernels.readonly(tau)
    found = seeds(t, tau, cfg)
    spans = {}
    for c, p, q in zip(
        found.tolist(), *(a.tolist() for a in _kernels.extend_all(t, tau, found, float(cfg.hysteresis), float(extent)))
    ):
        if p > 0 and 0 < q < t.size - 1 and q > p:
            spans.setdefault((p, q), c)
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


def measure(t, tau, spans, seeds_at, cfg, count=None):
    """Onset, end [sample indices] and peak, trough levels [MPa] of the first ``count``
    candidate spans (default all; :func:`extreme`). The peak is sought from the candidate's
    peak sample back at most half-way to the previous trough (and 2 FIT_MAX samples) up to
    its seed; the trough from the seed to at most half-way to the next peak."""
    n = len(spans) if count is None else count
    peak, trough = np.empty(n), np.empty(n)
    on, end = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    for k, (p, q) in enumerate(spans[:n]):
        prev_q = spans[k - 1][1] if k else 0
        next_p = spans[k + 1][0] if k + 1 < len(spans) else t.size - 1
        lo = max(p - min((p - prev_q) // 2, 2 * FIT_MAX), 0)
        hi = min(q + min((next_p - q) // 2, 2 * FIT_MAX), t.size - 1)
        c = min(max(seeds_at[k], lo), hi)  # a merged span's seed may lie beyond its search: the nearest end
        peak[k], on[k] = extreme(tau, lo, c, -1, cfg.noise, c)
        trough[k], end[k] = extreme(tau, c, hi, +1, cfg.noise, c)
    return on, end, peak, trough


def find(t, tau, cfg, fast_rise, glitch_window=GLITCH_WINDOW, stop=None):
    """Candidate events of record (t [s], tau [MPa]) with record defaults ``cfg``:
    arrays (onset, end) sample indices, (peak, trough) levels [MPa], and the largest
    glitch rise [MPa] before the onset and after the end (``fast_rise(drop, duration)`` =
    the rate [MPa/s] above which a rise counts). Nothing here depends on the user
    thresholds, so thresholds only select among these candidates. With ``stop`` (a sample
    index), the candidates whose onset cannot lie before it (peak 2 FIT_MAX samples past
    it or more: :func:`measure`) are left out, each other one measured as without it."""
    spans, at = candidates(t, tau, cfg)
    keep = [k for k, (p, q) in enumerate(spans) if tau[p] - tau[q] >= cfg.floor]
    spans, at = [spans[k] for k in keep], [at[k] for k in keep]
    count = len(spans) if stop is None else sum(p - 2 * FIT_MAX < stop for p, _ in spans)  # spans sorted by p
    on, end, peak, trough = measure(t, tau, spans, at, cfg, count)
    fast = np.array([fast_rise(peak[k] - trough[k], t[end[k]] - t[on[k]]) for k in range(count)], dtype=float)
    t_on, t_end = t[on].astype(float), t[end].astype(float)
    before = glitch_rises(t, tau, t_on - glitch_window, t_on, fast)
    after = glitch_rises(t, tau, t_end, t_end + glitch_window, fast)
    rise = np.maximum(before, after)
    return on, end, peak, trough, rise
