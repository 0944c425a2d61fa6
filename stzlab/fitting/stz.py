"""Fitting STZ parameters to a stick-slip stress record with lmfit.

Two objectives, used in this order by default (``objective="both"``):

* ``events``: the record and the model (run under the record's loading: constant load-point
  velocity and normal stress read off the record, sampled like the record) are both
  catalogued by ``stzlab.events.detect``; the residuals are the differences of mean
  recurrence, peak and trough friction and thickness drop, each over its standard error
  across the record's events (with floors). This is smooth in the parameters and finds the
  basin.
* ``pointwise``: the record is shifted in time so that its first slip event starts when the
  model's does (as the paper's Fig 5 shifts the data), and the residual is the shear-stress
  difference at the record's times, over the noise level. The reported uncertainties are
  this stage's.

Bounds come from the calibration search box (Table 1 "B" parameters, r, r0, p1).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from .. import events, units
from ..errors import FitError, ParameterError
from ..loading import constant_rate
from ..model.params import PARAMETER_RANGES, STZParams
from ..solve import simulate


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


#: residual of a trial set that cannot be evaluated (no events, solver failure, invalid):
#: larger than any real residual so the optimizer never prefers it
FAILED_RESIDUAL = 1e8
#: relative finite-difference step: large enough that the change of the statistics is far
#: above the integration noise of the event times (~1e-6 s, docs/model.md §7)
DIFF_STEP = 1e-3


#: catalogue statistic (events.late_statistics key) behind each fitted statistic
STATISTICS = {"recurrence_mean": "recurrence", "mu_peak_mean": "mu_peak", "mu_trough_mean": "mu_trough",
              "thickness_drop_mean": "thickness_drop"}


def event_statistics(cat, table, noise):
    """Record side: means and standard errors of recurrence [s], peak and trough friction and
    thickness drop [µm] over the late events (:func:`stzlab.events.late`) of the record's
    ``stzlab.events.detect`` catalogue ``cat``.

    Standard errors are the event-to-event scatter over sqrt(n), floored by the record's
    resolution: 2 sampling intervals for the recurrence; for the friction extrema the larger of
    2 noise levels (in friction) and the loading rate times 10 sampling intervals (the detector's
    smoothing shifts the extrema by about that much); 0.5 µm for the thickness drop.
    """
    late = events.late(cat)
    if len(late) < 2:
        return None, None
    st = events.late_statistics(cat)
    dt = float(np.median(np.diff(table["time"].to_numpy(float))))
    p = float(np.median(table["normal_stress"]))
    # the detector's resolution: its smoothing window (~10 samples) shifts a friction extremum by
    # about the stick-phase loading rate times the window
    slope = st["mu_drop"] / st["recurrence"] if math.isfinite(st["recurrence"]) else 0.0
    mu_floor = max(2 * noise / p, 10 * dt * abs(slope))
    floors = {"recurrence_mean": 2 * dt, "mu_peak_mean": mu_floor, "mu_trough_mean": mu_floor,
              "thickness_drop_mean": 0.5}
    per_event = {"recurrence_mean": late["recurrence"], "mu_peak_mean": late["mu_peak"],
                 "mu_trough_mean": late["mu_peak"] - late["mu_drop"], "thickness_drop_mean": late["thickness_drop"]}
    means, errs = {}, {}
    for k, column in STATISTICS.items():
        v = per_event[k].to_numpy(float)
        v = v[np.isfinite(v)]
        if len(v):
            means[k] = st[column]
            errs[k] = max(float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0, floors[k])
    return means, errs


def model_statistics(sim):
    """Model side: the same statistics from the model-native catalogue (exact extrema and
    onsets, smooth in the parameters; eq (18) for the thickness drop); None for fewer than
    two late events."""
    cat = events.native_catalogue(sim)
    if len(events.late(cat)) < 2:
        return None
    st = events.late_statistics(cat)
    return {k: st[column] for k, column in STATISTICS.items()}


def fit_stz(table, base, vary, *, objective="events", window=None, sigma=None, rtol=None, max_nfev=200):
    """Fit the parameters named in ``vary`` to a stress record (lab units table).

    table: DataFrame with time [s], shear_stress [MPa], lp_disp [µm], normal_stress [MPa];
    base: STZParams (start values of varied parameters, fixed values of the rest);
    window: (t0, t1) [s] of the record (after alignment) to fit, default all of it after the
    first event; sigma: noise [MPa] (default: estimated). Returns :class:`STZFit`.
    """
    import lmfit

    from ..solve import DEFAULT_RTOL

    rtol = rtol or DEFAULT_RTOL
    bad = [v for v in vary if v not in PARAMETER_RANGES]
    if bad:
        raise ParameterError(f"cannot fit {', '.join(bad)}: fittable parameters are {', '.join(PARAMETER_RANGES)}")
    velocity, p = loading_of(table)
    t = table["time"].to_numpy(float)
    s = table["shear_stress"].to_numpy(float)
    catalogue = events.detect(table)  # the record's events: alignment and event statistics
    if len(catalogue) == 0:
        raise FitError("the record has no slip event to align on (stzlab.events.detect finds none)")
    t_data = float(catalogue.t_onset.iloc[0])
    sigma = sigma or max(events.noise_level(t, s), 1e-6)
    duration = float(t[-1] - t[0]) * 1.5 + 10.0
    # log-scale parameters (r, r0, p1, B) are fitted as their logarithm (lmfit name log_<name>)
    pars = lmfit.Parameters()
    for name in vary:
        lo, hi, log = PARAMETER_RANGES[name]
        v = min(max(getattr(base, name), lo), hi)
        if log:
            pars.add(f"log_{name}", value=math.log(v), min=math.log(lo), max=math.log(hi))
        else:
            pars.add(name, value=v, min=lo, max=hi)
    state = {}

    def values(pp):
        return {k: (math.exp(pp[f"log_{k}"].value) if PARAMETER_RANGES[k][2] else pp[k].value) for k in vary}

    def residual(pp):
        try:
            params = base.replace(**values(pp))
        except ParameterError:
            return np.full(int(sel.sum()), FAILED_RESIDUAL)
        load = constant_rate(velocity, p, duration)
        first = simulate(params, load, rtol=rtol, t_eval=[duration])  # locates the model's first event
        if not first.ok or len(first.events) == 0:
            return np.full(int(sel.sum()), FAILED_RESIDUAL)
        shift = float(first.events.t_onset.iloc[0]) - t_data + pp["delta_t"].value
        times = t[sel] + shift
        if times[0] < 0 or times[-1] > duration:
            return np.full(int(sel.sum()), FAILED_RESIDUAL)
        res = simulate(params, load, rtol=rtol, t_eval=times)  # the model exactly at the shifted record times
        if not res.ok:
            return np.full(int(sel.sum()), FAILED_RESIDUAL)
        model = res.y[:, 0] * units.pa_to_mpa(p)
        state["shift"] = shift
        return (model - s[sel]) / sigma

    lo_t, hi_t = window if window else (t_data - 0.5, t[-1])
    sel = (t >= lo_t) & (t <= hi_t)
    if sel.sum() < len(vary) + 2:
        raise FitError(f"only {int(sel.sum())} samples in the fitting window; need more than {len(vary) + 1}")
    if objective not in ("events", "pointwise", "both"):
        raise ParameterError(f"objective {objective!r}: use events, pointwise or both")
    misfit = {}
    if objective in ("events", "both"):
        data_stats, data_err = event_statistics(catalogue, table, sigma)
        if data_stats is None:
            raise FitError("the record has fewer than 3 slip events: event statistics cannot be fitted")
        keys = sorted(data_stats)
        # long enough for >= 5 model events even when the trial recurrence is twice the record's
        span = max(float(t[-1] - t[0]), 10.0 * data_stats.get("recurrence_mean", 10.0)) + 5.0

        def stat_residual(pp):
            try:
                params = base.replace(**values(pp))
            except ParameterError:
                return np.full(len(keys), FAILED_RESIDUAL)
            res = simulate(params, constant_rate(velocity, p, span), rtol=rtol, t_eval=[span])
            model_stats = model_statistics(res) if res.ok else None
            if model_stats is None:
                return np.full(len(keys), FAILED_RESIDUAL)
            return np.array([(model_stats[k] - data_stats[k]) / data_err[k] for k in keys])

        # Nelder-Mead finds the basin (robust to trial sets without stick-slip), then
        # least squares polishes and gives the covariance
        coarse = lmfit.minimize(stat_residual, pars, method="nelder", max_nfev=max_nfev)
        stage1 = lmfit.minimize(stat_residual, coarse.params, method="least_squares", max_nfev=max_nfev, scale_covar=False,
                                x_scale="jac", diff_step=DIFF_STEP)
        pars = stage1.params
        misfit.update({f"{k} (in standard errors)": float(v) for k, v in zip(keys, stage1.residual)})
        if objective == "events":
            out = stage1
    if objective in ("pointwise", "both"):
        # the alignment itself is fitted: a time offset on top of first-event alignment [s]
        pars.add("delta_t", value=0.0, min=-1.0, max=1.0)
        out = lmfit.minimize(residual, pars, method="least_squares", max_nfev=max_nfev, x_scale="jac", scale_covar=False)
    best_values = values(out.params)
    best = base.replace(**best_values)
    stderr, corr = {}, {}
    for k in vary:
        par = out.params[f"log_{k}" if PARAMETER_RANGES[k][2] else k]
        # a log parameter's standard error maps to the value's by d exp(u) = exp(u) du
        stderr[k] = None if par.stderr is None else (par.stderr * best_values[k] if PARAMETER_RANGES[k][2] else par.stderr)
        corr[k] = {j.removeprefix("log_"): c for j, c in (par.correl or {}).items()}
    why = ""
    if any(v is None for v in stderr.values()):
        at_bound = [k for k in vary if any(math.isclose(out.params[n].value, b, rel_tol=1e-9, abs_tol=1e-12)
                                         for n in (f"log_{k}", k) if n in out.params
                                         for b in (out.params[n].min, out.params[n].max))]
        why = (f"parameter(s) at a bound: {', '.join(at_bound)}" if at_bound else
               "the covariance matrix is singular (parameters not constrained independently by the record)")
    if objective != "events":
        misfit["shear_stress_rms_MPa"] = float(np.sqrt(np.mean((out.residual * sigma) ** 2)))
    return STZFit(params=best, values=best_values, stderr=stderr, correlations=corr,
                  chisqr=float(out.chisqr), redchi=float(out.redchi), nfev=int(out.nfev), success=bool(out.success),
                  shift=state.get("shift", math.nan), sigma=sigma, misfit=misfit,
                  why_no_uncertainties=why, report=lmfit.fit_report(out))
