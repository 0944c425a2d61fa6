"""Does the rate-and-state model describe a step? (docs/rsf.md §5 "Misfit"). A step fit can
converge, with small standard errors, to a curve that does not follow the data (p655's
229 → 20.4 µm/s step: residual rms ten times the record's scatter), or to a stick-slip record
that is no steady sliding at all. Both are doubts, one line each, and such a step's sign of
a − b is not determined.

- Noise of the record at the step, model-free: the rms of friction about its NOISE_WIDTH
  (1 s) means in the pre-step part of the fit window (``events.signal.binned_scatter``: the
  scatter a smooth fit can leave on a record sampled faster than its transducer), at least
  the white noise of first differences (robust scale / √2), the floor when bins are sparse.
- Misfit: the primary route's residual rms over the whole fit window above K_MISFIT (3) ×
  that noise.
- Correlated residuals: the lag-1 autocorrelation of the residual's NOISE_WIDTH bin means
  above MAX_LAG1 (0.9) while the residual rms is above K_CORRELATED (2) × the noise; white
  scatter about a right model gives bin means with autocorrelation ~0 ± 1/√n, a missed
  transient gives runs of one sign (near 1). The rms condition keeps the slow wander of a lab
  record that a good fit leaves within its noise from counting.
- Slip events: ``events.detect`` on the whole record (its own thresholds), counted in the fit
  window; any event is a doubt (rate-and-state step fits assume steady sliding).
"""

import math
from dataclasses import dataclass

import numpy as np

#: residual rms over the record's noise beyond which the model does not describe the step
K_MISFIT = 3.0
#: lag-1 autocorrelation of the residual's bin means beyond which the residual is a run of misfit
MAX_LAG1 = 0.9
#: residual rms over noise from which correlated residuals count (below: within the noise)
K_CORRELATED = 2.0
#: width [s] of the bins of the noise (scatter about bin means) and of the residual's bin means
NOISE_WIDTH = 1.0
#: fewest residual bin means for an autocorrelation
MIN_BINS = 8


@dataclass(frozen=True)
class Misfit:
    """How a step's fit meets its data: residual ``rms`` and the record's ``noise`` (friction,
    dimensionless), the lag-1 autocorrelation ``lag1`` of the residual's bin means (NaN with
    fewer than MIN_BINS), and ``events``, the slip events found in the window (None: not
    looked for)."""

    rms: float
    noise: float
    lag1: float
    events: int = None

    @property
    def ratio(self):
        """Residual rms over noise (inf without a noise)."""
        return self.rms / self.noise if self.noise > 0 else math.inf

    def doubts(self):
        """The misfit lines ([] when the model describes the step)."""
        out = []
        if self.ratio > K_MISFIT:
            out.append(
                f"the rate-and-state model does not describe this step: residual rms {self.rms:.2g} against "
                f"noise {self.noise:.2g} (more than {K_MISFIT:g}×, docs/rsf.md §5)"
            )
        elif self.ratio > K_CORRELATED and self.lag1 > MAX_LAG1:
            out.append(
                f"the rate-and-state model does not follow this step: its residuals run in long stretches of "
                f"one sign (lag-1 autocorrelation of {NOISE_WIDTH:g} s means {self.lag1:.2f} > {MAX_LAG1:g}; "
                f"residual rms {self.rms:.2g} against noise {self.noise:.2g}, docs/rsf.md §5)"
            )
        if self.events:
            out.append(
                f"the window holds {self.events} slip event{'s' if self.events > 1 else ''}: "
                "rate-and-state step fits assume steady sliding"
            )
        return out

    def to_json(self):
        return {"residual_rms": self.rms, "noise": self.noise, "lag1": self.lag1, "slip_events": self.events}


def noise(t, mu):
    """The record's noise in friction over ``t`` [s], ``mu`` (module docstring): the scatter
    about NOISE_WIDTH means, at least the robust white noise of first differences."""
    from ..events.signal import binned_scatter

    mu = np.asarray(mu, dtype=float)
    if len(mu) < 3:
        return math.nan
    d = np.diff(mu)
    white = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(2.0)
    scatter = binned_scatter(t, mu, NOISE_WIDTH)
    return max(white, scatter) if math.isfinite(scatter) else white


def bin_lag1(t, r, width=NOISE_WIDTH):
    """Lag-1 autocorrelation of the means of ``r`` in consecutive ``width`` [s] bins of ``t``
    (bins without samples skipped); NaN with fewer than MIN_BINS bins."""
    t, r = np.asarray(t, dtype=float), np.asarray(r, dtype=float)
    idx = np.floor((t - t[0]) / width).astype(int)
    counts = np.bincount(idx)
    sums = np.bincount(idx, weights=r)
    means = sums[counts > 0] / counts[counts > 0]
    if len(means) < MIN_BINS:
        return math.nan
    m = means - means.mean()
    den = float(np.sum(m * m))
    return float(np.sum(m[1:] * m[:-1]) / den) if den > 0 else math.nan


def slip_onsets(table):
    """Onset times [s] of the slip events ``events.detect`` finds in ``table`` (time [s], mu or
    shear_stress [MPa], optional normal_stress [MPa]; friction alone is read as the stress at
    its normal stress, or at 1 MPa), with the detector's defaults from the record itself; an
    empty array when the table cannot be searched. Run it on the whole record: on one step's
    window the record-derived thresholds are those of a short stretch, and a velocity step's
    own transient can pass them (p655, docs/rsf.md §5)."""
    import warnings

    import pandas as pd

    from ..events import detect

    cols = {"time": table["time"].to_numpy(float)}
    sn = table["normal_stress"].to_numpy(float) if "normal_stress" in table else None
    if "shear_stress" in table:
        cols["shear_stress"] = table["shear_stress"].to_numpy(float)
    else:
        cols["shear_stress"] = table["mu"].to_numpy(float) * (sn if sn is not None else 1.0)
    if sn is not None:
        cols["normal_stress"] = sn
    for name in ("mu", "lp_disp"):
        if name in table:
            cols[name] = table[name].to_numpy(float)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return detect(pd.DataFrame(cols))["t_onset"].to_numpy(float)
    except Exception:  # noqa: BLE001 - a record the detector cannot read has no events to report
        return np.array([])


def slip_events(onsets, window):
    """Number of ``onsets`` [s] inside ``window`` (t0, t1) [s]; None without onsets looked for."""
    if onsets is None:
        return None
    onsets = np.asarray(onsets, dtype=float)
    return int(np.count_nonzero((onsets >= window[0]) & (onsets <= window[1])))


def misfit(result, events=None):
    """The :class:`Misfit` of an RSF FitResult's first window (its pre-step part gives the
    noise); ``events``: the number of slip events in the window, if looked for."""
    c = result.curves()[0]
    w = result.details.windows[0]
    t, r = c["time"].to_numpy(float), c["residual"].to_numpy(float)
    before = t < w.change_times[0]
    rms = float(np.sqrt(np.mean(r**2)))
    return Misfit(rms, noise(t[before], w.mu[before]), bin_lag1(t, r), events)
