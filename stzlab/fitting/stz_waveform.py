"""The stress-time course of a stick-slip cycle, stacked on the slip onsets: what the STZ
fit's waveform objective compares (``fitting.stz``, docs/rsf.md §6).

A record's late events (``events.late`` of its detector catalogue) each start a cycle; the
shear stress of every cycle is read on one grid of times since its onset, from
PRE_FRACTION of a recurrence before the onset (the end of the previous stick, where the
pre-failure softening shows) to the rest of a recurrence after it (the slip and the stick
that follows). Their mean is the cycle; its standard error (the cycle-to-cycle scatter over
sqrt(number of cycles)) says how well each grid point
is known; as a cycle that comes early or late shifts many grid points at once, the
residuals are whitened with the covariance of the mean cycle (:func:`cycle_covariance`: the
cycles' sample covariance over their number, its noise bulk denoised; its Cholesky factor),
so that correlated grid points count once. The sample covariance already holds the noise
(no noise is added to it); with fewer cycles than grid points it is singular, so its
eigenvalues inside the Marchenko-Pastur bulk of pure noise are replaced by their mean
(trace-preserving eigenvalue clipping, Laloux et al. 1999) and the ones above the bulk edge
(the cycle-to-cycle timing and shape) are kept. An onset read on the sample grid leaves each
cycle aligned to within one sampling interval, a phase that drifts slowly from cycle to cycle
(a recurrence is no whole number of samples), so a few cycles can all share one phase and
their scatter misses it: :func:`phase_covariance`, the covariance of the mean cycle shifted
uniformly over one sampling interval, is added to the cycle covariance. Every grid point is a
residual; the chi-square is calibrated (about its degrees of freedom) from
``stz_checks.CALIBRATED_CYCLES`` cycles on (reports/waveform_calibration.md). The model, sampled like the record and catalogued by the same detector, is stacked
on the same grid, so the stick's curvature (the rate just after a slip against the rate
before the next) is something the objective sees point by point.
"""

import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import solve_triangular

from .. import events

#: most points of the cycle grid (fewer when the recurrence spans fewer sampling intervals)
GRID_POINTS = 80
#: fewest grid points: a recurrence of fewer sampling intervals gives a record too coarse
MIN_GRID_POINTS = 10
#: part of a recurrence the grid reaches before the onset
PRE_FRACTION = 0.15
#: fewest stacked cycles on either side
MIN_CYCLES = 3
#: parts of a recurrence after the onset over which the stick's early and late stress rates
#: are measured (the rate just after a slip, and just before the next)
EARLY_STICK = (0.15, 0.35)
LATE_STICK = (0.55, 0.8)


class CycleStack(NamedTuple):
    """The stacked cycle: grid ``tau`` [s since onset], ``mean`` shear stress [MPa],
    cycle-to-cycle ``scatter`` (standard deviation) [MPa] at each grid point, ``n`` cycles,
    and ``cycles`` (n x grid) [MPa] themselves."""

    tau: np.ndarray
    mean: np.ndarray
    scatter: np.ndarray
    n: int
    cycles: np.ndarray = None


class Target(NamedTuple):
    """The record's side of the waveform objective: its stacked cycle, the standard error
    [MPa] of each grid point (scatter floored by the noise, over sqrt(n)) and the lower
    Cholesky factor [MPa] of the mean cycle's covariance (module docstring)."""

    stack: CycleStack
    stderr: np.ndarray
    chol: np.ndarray = None


def cycle_grid(recurrence, dt):
    """The grid [s since onset] of a record with median recurrence [s] and sampling
    interval dt [s]: one recurrence, from PRE_FRACTION of it before the onset, at most
    GRID_POINTS points and at least MIN_GRID_POINTS (but no finer than dt)."""
    n = int(min(GRID_POINTS, max(MIN_GRID_POINTS, math.floor(recurrence / dt))))
    return np.linspace(-PRE_FRACTION * recurrence, (1 - PRE_FRACTION) * recurrence, n, endpoint=False)


def onsets(catalogue, skip=0):
    """Onsets [s] of the late events of a detector catalogue, after the first ``skip`` of them."""
    return events.late(catalogue)["t_onset"].to_numpy(float)[skip:]


def stack(t, s, starts, tau):
    """The :class:`CycleStack` of shear stress s [MPa] sampled at t [s], on the grid tau [s]
    after each onset of ``starts`` [s] whose whole grid lies inside the record; None with
    fewer than MIN_CYCLES such cycles."""
    rows = [np.interp(o + tau, t, s) for o in starts if o + tau[0] >= t[0] and o + tau[-1] <= t[-1]]
    if len(rows) < MIN_CYCLES:
        return None
    a = np.array(rows)
    return CycleStack(tau, a.mean(axis=0), a.std(axis=0, ddof=1), len(rows), a)


def target_of(table, catalogue, recurrence, noise, dt):
    """The record's :class:`Target` (None when it has fewer than MIN_CYCLES whole cycles):
    its late cycles stacked on :func:`cycle_grid`; noise [MPa] floors the scatter."""
    tau = cycle_grid(recurrence, dt)
    st = stack(table["time"].to_numpy(float), table["shear_stress"].to_numpy(float), onsets(catalogue), tau)
    if st is None:
        return None
    cov = (cycle_covariance(st.cycles, noise) + phase_covariance(st.mean, tau, dt)) / st.n
    return Target(st, np.maximum(st.scatter, noise) / math.sqrt(st.n), np.linalg.cholesky(cov))


#: floor of the noise bulk's eigenvalue, in sample-noise variances: a grid point read between two
#: samples, at a uniform place f between them, has the noise variance ((1 - f)^2 + f^2), on average
#: 2/3 of theirs. With few cycles the components kept above the Marchenko-Pastur edge carry much of
#: the noise's trace (their sample eigenvalues hold about m/(n - 1) noise variances each), and the
#: bulk left by trace-preservation falls below the noise (0.5-0.6 on 30-cycle records, less with
#: fewer): the floor keeps the noise at its known variance (reports/waveform_calibration.md)
NOISE_FLOOR = 2 / 3
#: rounds of the bulk-edge iteration of :func:`cycle_covariance` (the edge depends on the bulk's mean)
BULK_ROUNDS = 5


def cycle_covariance(cycles, noise=0.0):
    """The covariance [MPa^2] of one cycle (n cycles x m grid points): the sample covariance
    with the eigenvalues below the Marchenko-Pastur edge bulk (1 + sqrt(m / (n - 1)))^2 of a
    pure-noise sample replaced by their mean ``bulk`` (the trace is kept; module docstring).
    ``bulk`` is floored at NOISE_FLOOR x noise^2 (noise [MPa]: the record's sample noise), so a
    record without scatter (a noise-free synthetic one) still gives a positive definite matrix."""
    n, m = cycles.shape
    s = np.cov(cycles, rowvar=False)
    w, v = np.linalg.eigh(s)
    keep = np.zeros(m, bool)
    floor = max(NOISE_FLOOR * noise**2, np.finfo(float).tiny)
    for _ in range(BULK_ROUNDS):
        bulk = max((float(np.trace(s)) - float(w[keep].sum())) / max(m - int(keep.sum()), 1), floor)
        keep = w > bulk * (1 + math.sqrt(m / max(n - 1, 1))) ** 2
    w = np.where(keep, w, bulk)
    return (v * w) @ v.T


#: shifts over one sampling interval averaged by :func:`phase_covariance`
PHASE_SHIFTS = 21


def phase_covariance(mean, tau, dt):
    """The covariance [MPa^2] of one cycle from its alignment on the sample grid: of the mean
    cycle ``mean`` [MPa] on grid ``tau`` [s], shifted by PHASE_SHIFTS times spread uniformly
    over one sampling interval dt [s] (variance dt^2/12). Known from the sampling alone, it
    holds where a few cycles' scatter cannot: the slip of a 10 Hz record falls within one or
    two samples, and its grid points jump by the stress drop as the phase drifts. Without
    it a 10-cycle record of the true set scored chi-square/dof up to 300 and over."""
    shifts = (np.arange(PHASE_SHIFTS) + 0.5) / PHASE_SHIFTS * dt - dt / 2  # midpoints of equal bins
    shifted = [np.interp(tau + x, tau, mean) for x in shifts]
    return np.cov(np.array(shifted), rowvar=False, bias=True)  # the shifts' own distribution


def model_stack(table, catalogue, target):
    """The model's cycle on the record's grid: its late cycles after the first (the model
    rings in from its initial state), or all late cycles when that leaves too few."""
    t, s = table["time"].to_numpy(float), table["shear_stress"].to_numpy(float)
    tau = target.stack.tau
    return stack(t, s, onsets(catalogue, skip=1), tau) or stack(t, s, onsets(catalogue), tau)


def residuals(model, target):
    """(model - record) mean stress at the grid points, whitened by the mean cycle's
    covariance (``target.chol``; over the standard error per point without it); None when
    the model has no stack."""
    if model is None:
        return None
    diff = model.mean - target.stack.mean
    if target.chol is None:
        return diff / target.stderr
    return solve_triangular(target.chol, diff, lower=True)


def stick_rates(st):
    """(early, late) stick stress rates [MPa/s] of a :class:`CycleStack`: slopes of its
    mean over EARLY_STICK and LATE_STICK parts of the recurrence after the onset (the grid
    spans one recurrence). Their ratio is the stick's curvature (1: a straight ramp)."""
    period = (st.tau[-1] - st.tau[0]) * len(st.tau) / (len(st.tau) - 1)
    out = []
    for lo, hi in (EARLY_STICK, LATE_STICK):
        sel = (st.tau >= lo * period) & (st.tau <= hi * period)
        out.append(float(np.polyfit(st.tau[sel], st.mean[sel], 1)[0]) if sel.sum() >= 3 else math.nan)
    return tuple(out)


def stick_curvature(st):
    """{"early_rate", "late_rate" [MPa/s], "ratio" [-]} of a stacked cycle (None without one)."""
    if st is None:
        return None
    early, late = stick_rates(st)
    ratio = early / late if late and math.isfinite(late) and late > 0 else math.nan
    return {"early_rate": early, "late_rate": late, "ratio": ratio}
