"""Fitting friction models to velocity-step data with lmfit.

A :class:`StepWindow` is one stretch of a reduced table (time [s], lp_disp [µm], mu) with
its load-point history (piecewise-constant velocities and the times they change). The
residual of a window is ``model - data`` where the model is the rate-and-state
spring-slider integrated by :func:`stzlab.integrate.simulate` exactly at the data times, plus
an optional linear trend in load-point displacement. :func:`fit_rsf` fits one or several
windows at once with shared a, b, Dc (and k) and a per-window mu0 and trend, and returns a
:class:`stzlab.fitting.result.FitResult`.

Fit parameters live in lab units (Dc [µm], k [1/µm], trend [1/µm]) so that they are all
of order 1e-3..1e2 for the optimiser; they are converted to SI only when the model is
built. docs/rsf.md §5 describes the objective and §6 the JSON schema.
"""

import math

import lmfit
import numpy as np
import pandas as pd

from .. import units
from ..errors import FitError, LoadingError, ParameterError
from ..events.signal import binned_scatter
from ..integrate import simulate
from ..model.rsf import LAWS, RSFParams
from .details import RSFDetails
from .result import RSF_PENALTY, from_minimizer, penalise, why_no_uncertainties
from .steps import locate_velocity_steps, window_from_table

#: bounds of the shared parameters, lab units (docs/rsf.md §5)
BOUNDS = {
    "a": (1e-5, 0.2),
    "b": (-0.2, 0.2),
    "Dc": (1e-3, 1e4),
    "k": (1e-6, 10.0),
    "b2": (-0.2, 0.2),
    "Dc2": (1e-3, 1e5),
}
#: units of the fit parameters (lab units; the rest are dimensionless)
UNITS = {"Dc": "µm", "Dc2": "µm", "k": "1/µm", "trend": "1/µm"}
#: residual given to data points the model could not reach (result.py: failed-residual policy)
FAILED_RESIDUAL = RSF_PENALTY
#: lmfit method and options: scipy's trust-region least_squares (bounds handled natively,
#: converges onto a bound, where leastsq's bound transform crawls); finite-difference step
#: 1e-4 relative, far above the solver noise at FIT_RTOL (docs/rsf.md §5). For "leastsq"
#: the equivalent option is epsfcn=1e-8.
FIT_METHOD = "least_squares"
FIT_KWS = {"leastsq": {"epsfcn": 1e-8}, "least_squares": {"diff_step": 1e-4, "x_scale": "jac"}}
#: solver tolerance of the model inside the fit
FIT_RTOL = 1e-10


# --- parameters ------------------------------------------------------------------------
def _suffix(i, n):
    return "" if n == 1 else f"_{i}"


def initial_guess(window):
    """Rough a, b, Dc [µm], k [1/µm], mu0 from the first step of a window (docs/rsf.md §5)."""
    t, mu, lp = window.t, window.mu, window.lp_disp
    ts = window.change_times[0]
    v1, v2 = window.velocities[0], window.velocities[1]
    pre = t < ts
    mu0 = float(np.mean(mu[pre][-max(1, pre.sum() // 3) :])) if pre.any() else float(mu[0])
    end = window.change_times[1] if len(window.change_times) > 1 else t[-1] + 1
    post = (t >= ts) & (t < end)
    m, x = mu[post], lp[post]
    guess = {"mu0": mu0, "a": 0.005, "b": 0.005, "Dc": 10.0, "k": 1e-3}
    if len(m) < 5 or v2 <= 0:
        return guess
    ln = math.log(v2 / v1)
    sign = 1.0 if v2 > v1 else -1.0
    half = max(2, len(m) // 2)
    ipk = int(np.argmax(sign * m[:half]))
    d_peak = abs(m[ipk] - mu0)
    a = float(np.clip(1.2 * d_peak / abs(ln), 1e-4, 0.05))
    tail = m[-max(2, len(m) // 5) :]
    a_b = (float(np.mean(tail)) - mu0) / ln
    b = float(np.clip(a - a_b, -0.05, 0.1))
    rise = slice(0, max(2, ipk // 3 + 1))
    if ipk >= 2 and np.ptp(x[rise]) > 0:
        k = abs(np.polyfit(x[rise], m[rise], 1)[0])
    else:
        k = 1e-3
    target = m[ipk] + (np.mean(tail) - m[ipk]) * (1 - math.exp(-1))
    after = np.nonzero(sign * (m[ipk:] - target) <= 0)[0]
    Dc = float(x[ipk + after[0]] - x[ipk]) if after.size else 10.0
    guess.update(a=a, b=b, Dc=float(np.clip(Dc, 0.1, 1e3)), k=float(np.clip(k, 1e-5, 1.0)))
    return guess


def make_parameters(windows, stiffness=None, guess=None, trend=False, two_states=False):
    """lmfit.Parameters for a fit of ``windows``.

    Shared: a, b, Dc [µm], k [1/µm] (fixed at ``stiffness`` [1/µm] unless None), optional
    b2, Dc2 [µm]; per window i: mu0 (mu0_i with several windows), trend (fixed at 0 unless
    ``trend``). a_minus_b is the expression 'a - b', so its stderr is propagated.
    ``guess`` {name: value} overrides the automatic initial values.
    """
    g = initial_guess(windows[0])
    g.update(guess or {})
    pars = lmfit.Parameters()
    for name in ("a", "b", "Dc"):
        lo, hi = BOUNDS[name]
        pars.add(name, value=float(np.clip(g[name], lo * 1.01, hi * 0.99)), min=lo, max=hi)
    lo, hi = BOUNDS["k"]
    if stiffness is None:
        pars.add("k", value=float(np.clip(g["k"], lo * 1.01, hi * 0.99)), min=lo, max=hi)
    else:
        if not (isinstance(stiffness, (int, float)) and stiffness > 0 and math.isfinite(stiffness)):
            raise FitError(f"stiffness {stiffness!r} /µm must be a positive number (or 'fit')")
        pars.add("k", value=float(stiffness), vary=False)
    if two_states:
        pars.add("b2", value=g.get("b2", 0.5 * g["b"]), min=BOUNDS["b2"][0], max=BOUNDS["b2"][1])
        pars.add("Dc2", value=g.get("Dc2", 10 * g["Dc"]), min=BOUNDS["Dc2"][0], max=BOUNDS["Dc2"][1])
    n = len(windows)
    for i, w in enumerate(windows):
        s = _suffix(i, n)
        mu0 = g["mu0"] if i == 0 else initial_guess(w)["mu0"]
        pars.add(f"mu0{s}", value=g.get(f"mu0{s}", mu0))
        pars.add(f"trend{s}", value=g.get(f"trend{s}", 0.0), vary=bool(trend))
    pars.add("a_minus_b", expr="a - b")
    return pars


def rsf_params_from(values, window, law, index=0, n_windows=1):
    """RSFParams (SI) of one window from fit values in lab units; v0 = first velocity."""
    s = _suffix(index, n_windows)
    return RSFParams(
        a=values["a"],
        b=values["b"],
        Dc=units.um_to_m(values["Dc"]),
        k=values["k"] / units.um_to_m(1.0),
        mu0=values[f"mu0{s}"],
        v0=units.um_per_s_to_m_per_s(window.velocities[0]),
        law=law,
        b2=values.get("b2", 0.0),
        Dc2=units.um_to_m(values.get("Dc2", 0.0)),
    )


def model_friction(values, window, law, index=0, n_windows=1, method=None, rtol=FIT_RTOL):
    """Model friction at the window's data times (NaN where the model did not reach) and
    whether the integration succeeded. Invalid trial parameters are a failed trial (all
    NaN); a ParameterError or LoadingError of ``simulate`` is a setup error and propagates
    (:func:`fit_rsf` reports it), solver failures come back as ``sim.ok`` False."""
    try:
        p = rsf_params_from(values, window, law, index, n_windows)
    except ParameterError:  # the trial parameters are unphysical
        return np.full(len(window.t), np.nan), False
    sim = simulate(p, window.loading(), method=method, rtol=rtol, t_eval=window.t - window.t[0])
    out = np.full(len(window.t), np.nan)
    out[: len(sim.t)] = sim.y[:, 0]
    s = _suffix(index, n_windows)
    out += values.get(f"trend{s}", 0.0) * (window.lp_disp - window.lp_disp[0])
    return out, sim.ok


def residuals(pars, windows, law, method=None, rtol=FIT_RTOL, sigma=None):
    """Stacked (model - data)/sigma of every window; points the model could not reach get
    FAILED_RESIDUAL (result.py: failed-residual policy) so that the optimiser backs away from
    runaway parameters."""
    values = pars.valuesdict() if hasattr(pars, "valuesdict") else dict(pars)
    parts = []
    for i, w in enumerate(windows):
        m, _ = model_friction(values, w, law, i, len(windows), method, rtol)
        parts.append(penalise(m - w.mu, FAILED_RESIDUAL))
    r = np.concatenate(parts)
    return r if sigma is None else r / sigma


# --- the fit -----------------------------------------------------------------------------
def fit_rsf(
    windows,
    law="aging",
    stiffness=None,
    guess=None,
    trend=False,
    two_states=False,
    params=None,
    method=None,
    sigma=None,
    max_nfev=None,
):
    """Fit the rate-and-state spring-slider to one or several StepWindows.

    Parameters
    ----------
    windows : iterable of StepWindow
        The velocity steps fitted together (lab units: s, µm, µm/s, friction).
    law : str
        The evolution law, a name in ``model.rsf.LAWS`` ('aging', 'slip', 'prz', ...).
    stiffness : float, optional
        k [1/µm] held fixed; None fits it.
    guess : dict, optional
        Initial values (lab units) by parameter name.
    trend : bool
        Also fit a linear trend in lp_disp per window.
    two_states : bool
        Add the second state (b2, Dc2).
    params : lmfit.Parameters, optional
        Used instead of :func:`make_parameters` (set bounds, expressions, fixed values there).
    method : str, optional
        Solver method for ``simulate``.
    sigma : float, optional
        Data uncertainty of the friction (scales the residuals).
    max_nfev : int, optional
        Evaluation budget (default 200 x (number of varied parameters + 1)).

    Returns
    -------
    stzlab.fitting.result.FitResult
        The fit (success False when the optimiser failed or the model fails at the best
        parameters).
    """
    if law not in LAWS:
        raise FitError(f"unknown law {law!r}; use one of {', '.join(LAWS)}")
    windows = tuple(windows)
    if not windows:
        raise FitError("no data windows to fit")
    pars = params if params is not None else make_parameters(windows, stiffness, guess, trend, two_states)
    if max_nfev is None:
        max_nfev = 200 * (sum(p.vary for p in pars.values()) + 1)
    try:
        out = lmfit.minimize(
            residuals,
            pars,
            args=(windows, law, method),
            kws={"sigma": sigma},
            method=FIT_METHOD,
            max_nfev=max_nfev,
            **FIT_KWS[FIT_METHOD],
        )
    except (LoadingError, ParameterError) as exc:  # the windows' loading or t_eval, not a trial
        raise FitError(f"fit could not be set up: {exc}") from None
    why = why_no_uncertainties(out, lambda pp: residuals(pp, windows, law, method, sigma=sigma))
    final = residuals(out.params, windows, law, method, sigma=sigma)
    reached = bool(np.all(final != FAILED_RESIDUAL))
    message = out.message if reached else out.message + "; the model fails (runs away) at the best parameters"
    return from_minimizer(
        out,
        "rsf",
        why,
        UNITS,
        success=bool(out.success) and reached,
        message=message,
        json_names=("mu0", "a", "b", "Dc", "k"),
        details=RSFDetails(law=law, windows=windows, method=method, curves_of=curves),
    )


def curves(result):
    """Data, model and residuals of each window of an RSF FitResult: list of DataFrames with
    columns time [s], lp_disp [µm], mu, mu_model, residual."""
    if result.model != "rsf":
        raise FitError(f"curves() are defined for RSF fits, not {result.model} fits")
    out = []
    d = result.details
    n = len(d.windows)
    for i, w in enumerate(d.windows):
        m, _ = model_friction(result.values, w, d.law, i, n, d.method)
        out.append(pd.DataFrame({"time": w.t, "lp_disp": w.lp_disp, "mu": w.mu, "mu_model": m, "residual": w.mu - m}))
    return out


def fit_rsf_free_k(windows, law="aging", trend=False, seed=None, guess=None, **kw):
    """Fit with k free from several starts and keep the lowest chi-square: the automatic
    guess, and the solutions of fits with k fixed (``seed``, a FitResult, or by default k
    fixed at 1, 4 and 16 times the automatic estimate, which tends to be low), each then
    freed. The a-k-Dc valley of a velocity step has several minima (one p655 fit started
    from the guess alone ends at Dc = 460 µm, k = 0.034 /µm with 1.6x the chi-square of
    the best solution, Dc = 9.4 µm, k = 0.0043 /µm). ``guess`` (lab units) is part of
    every start (e.g. a fixed trend)."""
    base = dict(guess or {})
    best = fit_rsf(windows, law=law, stiffness=None, trend=trend, guess=base, **kw)
    if seed is not None:
        seeds = [seed]
    else:
        k0 = initial_guess(windows[0])["k"]
        seeds = [fit_rsf(windows, law=law, stiffness=f * k0, trend=trend, guess=base, **kw) for f in (1.0, 4.0, 16.0)]
    for s in seeds:
        start = {**base, **{n: v for n, v in s.values.items() if n != "a_minus_b"}}
        res = fit_rsf(windows, law=law, stiffness=None, trend=trend, guess=start, **kw)
        if res.success and (res.chisqr < best.chisqr or not best.success):
            best = res
    return best


def fit_velocity_steps(table, windows, law="aging", stiffness=None, source="table", **kw):
    """Fit several windows of one reduced table; ``windows`` a list of dicts with keys
    rows=(start, end) or time=(start, end) and optional velocities [µm/s]. Returns FitResult."""
    wins = [window_from_table(table, source=source, **w) for w in windows]
    return fit_rsf(wins, law=law, stiffness=stiffness, **kw)


def fit_step_catalogue(
    table,
    pairs,
    laws=("aging", "slip"),
    stiffnesses=(None,),
    post_slip=1000.0,
    pre=20.0,
    trend=True,
    two_states=False,
    source="table",
):
    """Fit every velocity step of ``table`` from ~v_before to ~v_after for each (v_before,
    v_after) in ``pairs`` [µm/s], with each law and each stiffness (1/µm, None = fitted).

    Windows come from :func:`locate_velocity_steps` (``pre`` [s] before the step, at most
    ``post_slip`` [µm] of load-point displacement after it). Fits with a fitted k use
    :func:`fit_rsf_free_k` seeded with the best fixed-k solution. ``two_states``: for each fixed k also
    fit two state variables (b2, Dc2), started from the one-state solution. Returns a list of
    (info, FitResult) with info = dict(v_before, v_after, rows, t_step, normal_stress [MPa]
    if the table has it, noise: :func:`stzlab.events.signal.binned_scatter` of mu before the step, law, k).
    """
    out = []
    for vb, va in pairs:
        for step in locate_velocity_steps(table, vb, va, pre=pre, post=post_slip / va):
            w = window_from_table(table, rows=step["rows"], velocities=None, source=source)
            before = w.t < w.change_times[0]
            info = dict(
                v_before=vb,
                v_after=va,
                rows=step["rows"],
                t_step=w.change_times[0],
                velocities=w.velocities,
                noise=binned_scatter(w.t[before], w.mu[before]),
            )
            if "normal_stress" in table.columns:
                info["normal_stress"] = float(np.median(table["normal_stress"].to_numpy()[slice(*step["rows"])]))
            for law in laws:
                fixed = {}
                for k in sorted(stiffnesses, key=lambda s: s is None):  # fixed k first
                    if k is None:
                        seed = min(fixed.values(), key=lambda r: r.chisqr) if fixed else None
                        res = fit_rsf_free_k([w], law=law, trend=trend, seed=seed)
                    else:
                        res = fixed[k] = fit_rsf([w], law=law, stiffness=k, trend=trend)
                    out.append((dict(info, law=law, k="fitted" if k is None else k, states=1), res))
                    if two_states and k is not None:  # seeded from the one-state solution
                        guess = {n: res.values[n] for n in ("a", "b", "Dc", "mu0", "trend")}
                        guess.update(b2=0.25 * abs(res.values["b"]), Dc2=10 * res.values["Dc"])
                        res2 = fit_rsf([w], law=law, stiffness=k, trend=trend, two_states=True, guess=guess)
                        out.append((dict(info, law=law, k=k, states=2), res2))
    return out
