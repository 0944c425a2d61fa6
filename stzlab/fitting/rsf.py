"""Fitting friction models to velocity-step data with lmfit.

A :class:`StepWindow` is one stretch of a reduced table (time [s], lp_disp [µm], mu) with
its load-point history (piecewise-constant velocities and the times they change). The
residual of a window is ``model - data`` where the model is the rate-and-state
spring-slider integrated by :func:`stzlab.solve.simulate` exactly at the data times, plus
an optional linear trend in load-point displacement. :func:`fit_rsf` fits one or several
windows at once with shared a, b, Dc (and k) and a per-window mu0 and trend.

Fit parameters live in lab units (Dc [µm], k [1/µm], trend [1/µm]) so that they are all
of order 1e-3..1e2 for the optimiser; they are converted to SI only when the model is
built. docs/rsf.md §5 describes the objective and §6 the JSON schema.
"""

import math
from dataclasses import dataclass, field

import lmfit
import numpy as np
import pandas as pd

from .. import units
from ..errors import FitError, LoadingError, ParameterError
from ..model.rsf import LAWS, RSFParams
from ..solve import simulate
from .steps import locate_velocity_steps, window_from_table

#: bounds of the shared parameters, lab units (docs/rsf.md §5)
BOUNDS = {"a": (1e-5, 0.2), "b": (-0.2, 0.2), "Dc": (1e-3, 1e4), "k": (1e-6, 10.0),
          "b2": (-0.2, 0.2), "Dc2": (1e-3, 1e5)}
#: units of the fit parameters (lab units; the rest are dimensionless)
UNITS = {"Dc": "µm", "Dc2": "µm", "k": "1/µm", "trend": "1/µm"}
#: residual given to data points the model could not reach (the integration failed there)
FAILED_RESIDUAL = 1.0
#: lmfit method and options: scipy's trust-region least_squares (bounds handled natively,
#: converges onto a bound, where leastsq's bound transform crawls); finite-difference step
#: 1e-4 relative, far above the solver noise at FIT_RTOL (docs/rsf.md §5). For "leastsq"
#: the equivalent option is epsfcn=1e-8.
FIT_METHOD = "least_squares"
FIT_KWS = {"leastsq": {"epsfcn": 1e-8}, "least_squares": {"diff_step": 1e-4, "x_scale": "jac"}}
#: solver tolerance of the model inside the fit
FIT_RTOL = 1e-10


# --- windows and velocity detection ----------------------------------------------------


# --- parameters ------------------------------------------------------------------------
def _suffix(i, n):
    return "" if n == 1 else f"_{i}"


def initial_guess(window):
    """Rough a, b, Dc [µm], k [1/µm], mu0 from the first step of a window (docs/rsf.md §5)."""
    t, mu, lp = window.t, window.mu, window.lp_disp
    ts = window.change_times[0]
    v1, v2 = window.velocities[0], window.velocities[1]
    pre = t < ts
    mu0 = float(np.mean(mu[pre][-max(1, pre.sum() // 3):])) if pre.any() else float(mu[0])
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
    tail = m[-max(2, len(m) // 5):]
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
        a=values["a"], b=values["b"], Dc=units.um_to_m(values["Dc"]), k=values["k"] / units.um_to_m(1.0),
        mu0=values[f"mu0{s}"], v0=units.um_per_s_to_m_per_s(window.velocities[0]), law=law,
        b2=values.get("b2", 0.0), Dc2=units.um_to_m(values.get("Dc2", 0.0)),
    )


def model_friction(values, window, law, index=0, n_windows=1, method=None, rtol=FIT_RTOL):
    """Model friction at the window's data times and whether the integration succeeded."""
    try:
        p = rsf_params_from(values, window, law, index, n_windows)
    except ParameterError:
        return np.full(len(window.t), np.nan), False
    t_eval = window.t - window.t[0]
    try:
        sim = simulate(p, window.loading(), method=method, rtol=rtol, t_eval=t_eval)
    except ValueError:  # scipy's event root finder on a degenerate step (docs/rsf.md §5): retry
        sim = simulate(p, window.loading(), method="Radau", rtol=rtol, t_eval=t_eval)
    out = np.full(len(window.t), np.nan)
    out[:len(sim.t)] = sim.y[:, 0]
    s = _suffix(index, n_windows)
    out += values.get(f"trend{s}", 0.0) * (window.lp_disp - window.lp_disp[0])
    return out, sim.ok


def residuals(pars, windows, law, method=None, rtol=FIT_RTOL, sigma=None):
    """Stacked (model - data)/sigma of every window; points the model could not reach get
    FAILED_RESIDUAL so that the optimiser backs away from runaway parameters."""
    values = pars.valuesdict() if hasattr(pars, "valuesdict") else dict(pars)
    parts = []
    for i, w in enumerate(windows):
        m, _ = model_friction(values, w, law, i, len(windows), method, rtol)
        r = m - w.mu
        r[~np.isfinite(r)] = FAILED_RESIDUAL
        parts.append(r)
    r = np.concatenate(parts)
    return r if sigma is None else r / sigma


# --- the fit and its result --------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """Outcome of a fit. values/stderr in lab units (Dc, Dc2 [µm], k, trend [1/µm]);
    stderr None when not available (then ``why_no_uncertainties`` says why); correl
    {name: {other: r}}; chisqr, redchi from lmfit (residuals in friction units unless
    sigma was given); vary: {name: fitted?}; ``lmfit`` the raw MinimizerResult."""

    law: str
    values: dict
    stderr: dict
    correl: dict
    vary: dict
    chisqr: float
    redchi: float
    ndata: int
    nvarys: int
    nfev: int
    success: bool
    message: str
    why_no_uncertainties: str
    windows: tuple
    method: str = None
    lmfit: object = field(default=None, repr=False, compare=False)

    def params_json(self, names=("mu0", "a", "b", "Dc", "k")):
        """{name: {"value", "stderr"}} for the CLI JSON (mu0 of the first window)."""
        out = {}
        for name in names:
            key = name if name in self.values else f"{name}_0"
            out[name] = {"value": self.values[key], "stderr": self.stderr.get(key)}
        return out

    def to_json(self, extra=()):
        """The CLI JSON object (docs/rsf.md §6); ``extra`` names of further parameters."""
        params = self.params_json(("mu0", "a", "b", "Dc", "k") + tuple(extra))
        return {"law": self.law, "params": params, "chisqr": self.chisqr, "redchi": self.redchi,
                "success": self.success}

    def report(self):
        """lmfit's fit_report plus the windows and, if any, why uncertainties are missing."""
        units_text = ", ".join(f"{n} {u}" for n, u in UNITS.items() if any(v.startswith(n) for v in self.values))
        lines = [f"[[Rate-and-state fit]] law = {self.law}, {len(self.windows)} window(s), units: {units_text}"]
        for w in self.windows:
            vel = ", ".join(f"{v:.4g}" for v in w.velocities)
            ct = ", ".join(f"{c:.6g}" for c in w.change_times)
            lines.append(f"    {w.label}: {len(w.t)} points, velocities {vel} µm/s, changes at {ct} s")
        lines.append(lmfit.fit_report(self.lmfit))
        if self.why_no_uncertainties:
            lines.append(f"[[Uncertainties]]\n    not available: {self.why_no_uncertainties}")
        return "\n".join(lines)

    def curves(self):
        """Data, model and residuals of each window: list of DataFrames with columns time [s],
        lp_disp [µm], mu, mu_model, residual."""
        out = []
        for i, w in enumerate(self.windows):
            m, _ = model_friction(self.values, w, self.law, i, len(self.windows), self.method)
            out.append(pd.DataFrame({"time": w.t, "lp_disp": w.lp_disp, "mu": w.mu, "mu_model": m,
                                     "residual": w.mu - m}))
        return out


def _at_bounds(pars):
    hits = []
    for name, p in pars.items():
        if not p.vary:
            continue
        for side, bound in (("min", p.min), ("max", p.max)):
            if math.isfinite(bound) and abs(p.value - bound) <= 1e-6 * max(abs(bound), 1e-12) + 1e-12:
                hits.append(f"{name} at its bound {side}={bound:g}")
    return hits


def _degenerate_pairs(pars, limit=1 - 1e-6):
    """(name, other, correlation) of varied parameters correlated to within 1e-6 of +-1."""
    return [(n, m, r) for n, p in pars.items() if p.vary for m, r in (p.correl or {}).items()
            if n < m and abs(r) > limit]


def _null_direction(out, windows, law, method, sigma):
    """Names dominating the least-constrained direction of the Jacobian at the best fit."""
    names = [n for n, p in out.params.items() if p.vary]
    x0 = np.array([out.params[n].value for n in names])
    cols = []
    for j, n in enumerate(names):
        h = 1e-4 * max(abs(x0[j]), 1e-6)
        rs = []
        for sgn in (1, -1):
            pars = out.params.copy()
            pars[n].set(value=x0[j] + sgn * h, min=-np.inf, max=np.inf)
            rs.append(residuals(pars, windows, law, method, sigma=sigma))
        cols.append((rs[0] - rs[1]) / (2 * h) * max(abs(x0[j]), 1e-6))
    J = np.array(cols).T
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    v = vt[-1]
    big = [names[i] for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.3]
    cond = s[0] / s[-1] if s[-1] > 0 else math.inf
    return big, cond


def _why_no_uncertainties(out, windows, law, method, sigma):
    hits = _at_bounds(out.params)
    if hits:
        return "; ".join(hits) + ": the covariance is undefined at a bound (widen the bound or fix the parameter)"
    if not out.success:
        return f"the fit did not converge ({out.message})"
    if out.errorbars:
        pairs = _degenerate_pairs(out.params)
        if not pairs:
            return ""
        a, b, r = pairs[0]
        return (f"singular covariance: {a} and {b} are perfectly correlated (C = {r:+.6f}), the data constrain "
                "only a combination of them; fix one of them or add data")
    if out.covar is None:
        names, cond = _null_direction(out, windows, law, method, sigma)
        return (f"singular covariance: the data do not constrain {', '.join(names)} independently "
                f"(Jacobian condition number {cond:.3g}); fix one of them or add data")
    return "the covariance matrix is not positive definite"


def fit_rsf(windows, law="aging", stiffness=None, guess=None, trend=False, two_states=False,
            params=None, method=None, sigma=None, max_nfev=None):
    """Fit the rate-and-state spring-slider to one or several StepWindows.

    law: 'aging', 'slip' or 'prz'; stiffness: k [1/µm] fixed, or None to fit it; guess:
    initial values (lab units); trend: fit a linear trend in lp_disp per window;
    two_states: add b2, Dc2; params: an lmfit.Parameters to use instead of
    :func:`make_parameters` (set bounds, expressions, fixed values there); method: solver
    method for simulate; sigma: data uncertainty (scales residuals); max_nfev: evaluation
    budget. Returns a :class:`FitResult` (success False when the optimiser failed).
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
        out = lmfit.minimize(residuals, pars, args=(windows, law, method), kws={"sigma": sigma},
                             method=FIT_METHOD, max_nfev=max_nfev, **FIT_KWS[FIT_METHOD])
    except (LoadingError, ParameterError) as exc:
        raise FitError(f"fit could not be set up: {exc}") from None
    values = {n: float(p.value) for n, p in out.params.items()}
    why = _why_no_uncertainties(out, windows, law, method, sigma)
    usable = not why
    stderr = {n: (float(p.stderr) if (p.stderr is not None and usable and math.isfinite(p.stderr)) else None)
              for n, p in out.params.items() if p.vary or p.expr}
    for n, p in out.params.items():
        if not p.vary and not p.expr:
            stderr[n] = None
    correl = {n: dict(p.correl or {}) for n, p in out.params.items() if p.vary}
    final = residuals(out.params, windows, law, method, sigma=sigma)
    reached = bool(np.all(final != FAILED_RESIDUAL))
    success = bool(out.success) and reached
    message = out.message if reached else out.message + "; the model fails (runs away) at the best parameters"
    return FitResult(law=law, values=values, stderr=stderr, correl=correl,
                     vary={n: bool(p.vary) for n, p in out.params.items()},
                     chisqr=float(out.chisqr), redchi=float(out.redchi), ndata=int(out.ndata),
                     nvarys=int(out.nvarys), nfev=int(out.nfev), success=success, message=message,
                     why_no_uncertainties=why, windows=windows, method=method, lmfit=out)


def fit_rsf_free_k(windows, law="aging", trend=False, seed=None, **kw):
    """Fit with k free from several starts and keep the lowest chi-square: the automatic
    guess, and the solutions of fits with k fixed (``seed``, a FitResult, or by default k
    fixed at 1, 4 and 16 times the automatic estimate, which tends to be low), each then
    freed. The a-k-Dc valley of a velocity step has several minima (one p655 fit started
    from the guess alone ends at Dc = 460 µm, k = 0.034 /µm with 1.6x the chi-square of
    the best solution, Dc = 9.4 µm, k = 0.0043 /µm)."""
    best = fit_rsf(windows, law=law, stiffness=None, trend=trend, **kw)
    if seed is not None:
        seeds = [seed]
    else:
        k0 = initial_guess(windows[0])["k"]
        seeds = [fit_rsf(windows, law=law, stiffness=f * k0, trend=trend, **kw) for f in (1.0, 4.0, 16.0)]
    for s in seeds:
        guess = {n: v for n, v in s.values.items() if n != "a_minus_b"}
        res = fit_rsf(windows, law=law, stiffness=None, trend=trend, guess=guess, **kw)
        if res.success and (res.chisqr < best.chisqr or not best.success):
            best = res
    return best


def fit_velocity_steps(table, windows, law="aging", stiffness=None, source="table", **kw):
    """Fit several windows of one reduced table; ``windows`` a list of dicts with keys
    rows=(start, end) or time=(start, end) and optional velocities [µm/s]. Returns FitResult."""
    wins = [window_from_table(table, source=source, **w) for w in windows]
    return fit_rsf(wins, law=law, stiffness=stiffness, **kw)


def noise_level(t, mu, width=1.0):
    """Noise of a friction record [-]: rms of mu about its means in consecutive time bins of
    ``width`` [s] (bins of fewer than 3 points skipped), i.e. the scatter on time scales
    below ``width`` whatever the sampling rate. NaN when no bin qualifies."""
    t, mu = np.asarray(t, dtype=float), np.asarray(mu, dtype=float)
    if len(t) < 3:
        return math.nan
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + width, width))
    dev = [mu[s:e] - mu[s:e].mean() for s, e in zip(edges[:-1], edges[1:]) if e - s >= 3]
    if not dev:
        return math.nan
    dev = np.concatenate(dev)
    return float(np.sqrt(np.mean(dev ** 2)))


def fit_step_catalogue(table, pairs, laws=("aging", "slip"), stiffnesses=(None,), post_slip=1000.0, pre=20.0,
                       trend=True, two_states=False, source="table"):
    """Fit every velocity step of ``table`` from ~v_before to ~v_after for each (v_before,
    v_after) in ``pairs`` [µm/s], with each law and each stiffness (1/µm, None = fitted).

    Windows come from :func:`locate_velocity_steps` (``pre`` [s] before the step, at most
    ``post_slip`` [µm] of load-point displacement after it). Fits with a fitted k use
    :func:`fit_rsf_free_k` seeded with the best fixed-k solution. ``two_states``: for each fixed k also
    fit two state variables (b2, Dc2), started from the one-state solution. Returns a list of
    (info, FitResult) with info = dict(v_before, v_after, rows, t_step, normal_stress [MPa]
    if the table has it, noise: :func:`noise_level` of the pre-step part, law, k).
    """
    out = []
    for vb, va in pairs:
        for step in locate_velocity_steps(table, vb, va, pre=pre, post=post_slip / va):
            w = window_from_table(table, rows=step["rows"], velocities=None, source=source)
            before = w.t < w.change_times[0]
            info = dict(v_before=vb, v_after=va, rows=step["rows"], t_step=w.change_times[0],
                        velocities=w.velocities, noise=noise_level(w.t[before], w.mu[before]))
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


