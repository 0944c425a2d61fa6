"""Fitting STZ parameters to a stick-slip stress record with lmfit.

The objective is pointwise: the model runs under the record's loading (constant load-point
velocity and normal stress, read off the record), the record is shifted in time so that its
first slip event starts when the model's does (as the paper's Fig 5 shifts the data), and
the residual is the shear-stress difference at the record's times in the fitting window,
divided by the noise level (estimated from the record unless given). Bounds come from the
calibration search box (Table 1 "B" parameters, r, r0, p1).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from . import units
from .calibrate import DEFAULT_BOX
from .errors import FitError, ParameterError
from .loading import constant_rate
from .params import STZParams
from .solve import simulate


@dataclass(frozen=True)
class STZFit:
    """Result of :func:`fit_stz`: best values and standard errors (SI), correlations,
    chi-square, the time shift applied to the record [s], the noise level used [MPa],
    misfit per target, and why uncertainties are missing when they are."""

    params: STZParams
    values: dict
    stderr: dict
    correlations: dict
    chisqr: float
    redchi: float
    nfev: int
    success: bool
    shift: float
    sigma: float
    misfit: dict = field(default_factory=dict)
    why_no_uncertainties: str = ""
    report: str = ""


def loading_of(table):
    """(velocity [m/s], normal stress [Pa]) of a record from its lp_disp slope and median normal stress."""
    for col in ("time", "shear_stress", "lp_disp", "normal_stress"):
        if col not in table:
            raise FitError(f"the record needs a '{col}' column for an STZ fit")
    t, x = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    v = np.polyfit(t, x, 1)[0]
    p = float(np.median(table["normal_stress"]))
    if not (v > 0 and p > 0):
        raise FitError(f"the record's load-point velocity ({v:.3g} µm/s) and normal stress ({p:.3g} MPa) must be positive")
    return units.um_per_s_to_m_per_s(v), units.mpa_to_pa(p)


def first_drop_onset(t, s, fraction=0.25):
    """Time [s] of the peak stress before the first drop larger than ``fraction`` of the range."""
    drop = np.maximum.accumulate(s) - s
    big = np.nonzero(drop > fraction * (s.max() - s.min()))[0]
    if len(big) == 0:
        return None
    return float(t[np.argmax(s[: big[0] + 1])])


def noise_level(s):
    """Load-cell noise [MPa] from the median absolute second difference (robust to slips)."""
    d2 = np.diff(s, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6)) if len(d2) else 0.0


def fit_stz(table, base, vary, *, window=None, sigma=None, rtol=1e-8, max_nfev=200):
    """Fit the parameters named in ``vary`` to a stress record (lab units table).

    table: DataFrame with time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa];
    base: STZParams (start values of varied parameters, fixed values of the rest);
    window: (t0, t1) [s] of the record (after alignment) to fit, default all of it after the
    first event; sigma: noise [MPa] (default: estimated). Returns :class:`STZFit`.
    """
    import lmfit

    bad = [v for v in vary if v not in DEFAULT_BOX]
    if bad:
        raise ParameterError(f"cannot fit {', '.join(bad)}: fittable parameters are {', '.join(DEFAULT_BOX)}")
    velocity, p = loading_of(table)
    t = table["time"].to_numpy(float)
    s = table["shear_stress"].to_numpy(float)
    t_data = first_drop_onset(t, s)
    if t_data is None:
        raise FitError("the record has no slip event to align on (no stress drop > 25 % of its range)")
    sigma = sigma or max(noise_level(s), 1e-6)
    duration = float(t[-1] - t[0]) * 1.5 + 10.0
    pars = lmfit.Parameters()
    for name in vary:
        lo, hi, log = DEFAULT_BOX[name]
        pars.add(name, value=getattr(base, name), min=lo, max=hi)
    state = {}

    def residual(pp):
        try:
            params = base.replace(**{k: pp[k].value for k in vary})
        except ParameterError:
            return np.full(int(sel.sum()), 1e3)
        grid = np.arange(0.0, duration, max(np.min(np.diff(t)), 1e-3))
        res = simulate(params, constant_rate(velocity, p, duration), rtol=rtol, t_eval=grid)
        if not res.ok or len(res.events) == 0:
            return np.full(int(sel.sum()), 1e3)
        shift = float(res.events.t_onset.iloc[0]) - t_data
        model = np.interp(t[sel] + shift, res.t, res.y[:, 0] * units.pa_to_mpa(p))
        state["shift"] = shift
        return (model - s[sel]) / sigma

    lo_t, hi_t = window if window else (t_data - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    out = lmfit.minimize(residual, pars, method="leastsq", max_nfev=max_nfev)
    best = base.replace(**{k: out.params[k].value for k in vary})
    stderr = {k: out.params[k].stderr for k in vary}
    why = ""
    if any(v is None for v in stderr.values()):
        at_bound = [k for k in vary if math.isclose(out.params[k].value, out.params[k].min) or
                    math.isclose(out.params[k].value, out.params[k].max)]
        why = (f"parameter(s) at a bound: {', '.join(at_bound)}" if at_bound else
               "the covariance matrix is singular (parameters not constrained independently by the record)")
    corr = {k: {j: c for j, c in (out.params[k].correl or {}).items()} for k in vary}
    rms = float(np.sqrt(np.mean((out.residual * sigma) ** 2)))
    return STZFit(params=best, values={k: out.params[k].value for k in vary}, stderr=stderr, correlations=corr,
                  chisqr=float(out.chisqr), redchi=float(out.redchi), nfev=int(out.nfev), success=bool(out.success),
                  shift=state.get("shift", math.nan), sigma=sigma, misfit={"shear_stress_rms_MPa": rms},
                  why_no_uncertainties=why, report=lmfit.fit_report(out))
