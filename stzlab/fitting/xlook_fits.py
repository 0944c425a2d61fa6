"""xlook's rate-and-state fits (``qi``, ``qi_tool`` and their ``.r``/``.d`` laws) on
stzlab's RSF solver and lmfit.

xlook's conventions (qi_look.c; docs/xlook.md §fits), kept here:

- displacement is the independent variable: the load point moves at the nominal v0 up to
  the velocity-step row and at v1 after it, so the model time between two rows is
  |dx| / v (the record's own time column is not used);
- before the step the model is steady sliding at mu0 (+ the linear term c (x - x_vs));
- k [1/µm] is fixed; mu0, a, b1, Dc1 (and b2, Dc2 with two state variables) are fitted;
- weights: wc > 0 weights the rows from the one before vs_row to the last by
  (n/j)^wc, j = 1..n; wc < 0 weights rows weight_row..end_weight_row by -wc; wc = 0 none;
- the standard errors come from the unweighted residuals at the best fit, scaled by
  chisq / (ndata - nvarys).

:func:`fit` returns a :class:`~stzlab.fitting.result.FitResult` (model "xlook") whose
details (:class:`~stzlab.fitting.result.XlookDetails`) carry the r-file line and command and
the model friction, which goes into the fit's output column; its ``to_json`` is the request's
entry of FITS.json (the shape of ``stzlab fit rsf --json`` plus the line and command).

``iteration="xlook"`` replaces lmfit by xlook's own Levenberg-Marquardt iteration on the
same model (:func:`xlook_iteration`); it stops where xlook stops and so reproduces the
numbers xlook printed (docs/xlook.md, parity).
"""

import dataclasses
import math

import numpy as np

from ..errors import FitError
from .details import XlookDetails
from .result import FitResult
from .rsf import UNITS, fit_rsf, make_parameters, model_friction
from .steps import StepWindow


def window(req, x, mu):
    """StepWindow of a qi request: model time from displacement at the nominal velocities."""
    i_vs = req.vs - req.first
    if not 0 < i_vs < len(x) - 1:
        raise FitError(
            f"line {req.line}: vs_row {req.vs} must lie strictly between the first "
            f"({req.first}) and last ({req.last}) rows"
        )
    dx = np.diff(x)
    if np.any(dx <= 0):
        bad = req.first + 1 + int(np.flatnonzero(dx <= 0)[0])
        raise FitError(
            f"line {req.line}: displacement (column {req.disp[1:]}) does not increase "
            f"at row {bad}; xlook's qi fails there too (its model steps in "
            f"displacement): run 'order' on that column first"
        )
    if not (req.v0 > 0 and req.v1 > 0):
        raise FitError(f"line {req.line}: v_initial {req.v0} and v_final {req.v1} µm/s must be > 0")
    rel = x - x[i_vs]
    t = np.where(np.arange(len(x)) <= i_vs, rel / req.v0, rel / req.v1)
    return StepWindow(t, mu, x, (req.v0, req.v1), (0.0,), label=f"r-file line {req.line}")


def weights(req, n):
    """xlook's weighting vector over the n fitted rows (see module docstring)."""
    w = np.ones(n)
    if req.wc > 0:
        start = max(req.vs - 1 - req.first, 0)
        j = np.arange(1, n - start + 1, dtype=float)
        w[start:] = (float(req.last - req.vs + 2) / j) ** req.wc
    elif req.wc < 0:
        lo, hi = req.weight_row - req.first, req.end_weight_row - req.first
        w[max(lo, 0) : max(hi + 1, 0)] = -req.wc
    return w


def _parameters(req, win):
    x0, xvs = win.lp_disp[0], win.lp_disp[req.vs - req.first]
    guess = {"mu0": req.mu0 + req.lin_term * (x0 - xvs), "a": req.a, "b": req.b1, "Dc": req.dc1}
    if req.states == 2:
        guess.update(b2=req.b2, Dc2=req.dc2)
    pars = make_parameters([win], stiffness=req.k, guess=guess, two_states=req.states == 2)
    pars["trend"].set(value=req.lin_term, vary=False)
    return pars


def _unweighted_stderr(res, win, mu):
    """Standard errors from the unweighted Jacobian at the best fit (xlook's final step)."""
    names = [n for n, v in res.vary.items() if v]
    base = dict(res.values)
    cols = []
    for n in names:
        h = 1e-4 * max(abs(base[n]), 1e-8)
        up, down = dict(base, **{n: base[n] + h}), dict(base, **{n: base[n] - h})
        cols.append(
            (model_friction(up, win, res.details.law)[0] - model_friction(down, win, res.details.law)[0]) / (2 * h)
        )
    J = np.array(cols).T
    r = model_friction(base, win, res.details.law)[0] - mu
    chisq = float(r @ r)
    try:
        cov = np.linalg.inv(J.T @ J) * chisq / (len(mu) - len(names))
    except np.linalg.LinAlgError:
        return {n: None for n in names}, chisq
    return {n: float(math.sqrt(cov[i, i])) if cov[i, i] >= 0 else None for i, n in enumerate(names)}, chisq


def _values(p, req):
    values = {"mu0": p[0], "a": p[1], "b": p[2], "Dc": float(np.exp(p[3])), "k": req.k, "trend": req.lin_term}
    if len(p) == 6:
        values.update(b2=p[4], Dc2=float(np.exp(p[5])))
    return values


def _normalised_solve(J, rhs, lam, tol, weights):
    """xlook's step: columns of J normalised (unweighted norms), normal matrix Jn' W Jn with
    lam added to the diagonal, small singular values (< tol x largest) zeroed; returns
    (solution, covariance of the unnormalised problem)."""
    norm = np.sqrt((J**2).sum(axis=0))
    norm[norm == 0] = 1.0
    Jn = J / norm
    U, s, Vt = np.linalg.svd(Jn.T @ (weights[:, None] * Jn) + lam * np.eye(J.shape[1]))
    w_inv = np.where(s < tol * s.max(), 0.0, 1.0 / s)
    step = (Vt.T @ (w_inv * (U.T @ (Jn.T @ (weights * rhs))))) / norm
    cov = (Vt.T * w_inv) @ Vt / np.outer(norm, norm)
    return step, cov


def xlook_iteration(req, win, mu, w, max_iter=1000):
    """xlook's Levenberg-Marquardt iteration (qi_look.c exec_qi/msvdfit) on stzlab's model.

    Parameters mu0, a, b1, ln Dc1 (and b2, ln Dc2); forward-difference Jacobian with steps of
    1 % of the last correction (the first corrections are 10 x the parameters, Dc itself for
    ln Dc); columns normalised; lambda added to the normalised normal matrix, times 10 after
    a rejected step and otherwise constant (msvdfit's counter of accepted steps is an
    uninitialised local, so its "divide by 10 after three good steps" never acts; xlook's
    log prints lambda 0.1 after 28, 74 and 90 iterations of p655's fits). Stops at the second
    accepted step lowering the weighted chi2 by less than ``tol`` (relative). Standard
    errors: one undamped, unweighted step at the end, covariance x chi2/(n - m); for Dc the
    upper error exp(ln Dc + s) - Dc, as xlook prints first. Returns a dict.
    """

    def model(p):
        return model_friction(_values(p, req), win, req.law)[0]

    def chi2(p, weights):
        r = mu - model(p)
        return float(weights @ (r * r)) if np.all(np.isfinite(r)) else math.inf

    start = [
        req.mu0 + req.lin_term * (win.lp_disp[0] - win.lp_disp[req.vs - req.first]),
        req.a,
        req.b1,
        math.log(req.dc1),
    ]
    corr0 = [10 * start[0], 10 * req.a, 10 * req.b1, 10 * req.dc1]
    if req.states == 2:
        start += [req.b2, math.log(req.dc2)]
        corr0 += [10 * req.b2, 10 * req.dc2]
    p, corr = np.array(start), np.array(corr0)
    lam, chisq, negligible, it = req.lam, chi2(p, w), 0, 0

    def jacobian(p, corr):
        da = np.where(np.abs(corr * 0.01) < 1e-10, 1e-10, corr * 0.01)
        m0 = model(p)
        eye = np.eye(len(p))
        return np.column_stack([(model(p + da[j] * eye[j]) - m0) / da[j] for j in range(len(p))]), m0

    while negligible < 2:
        if lam > 5000 or it > max_iter:  # xlook gives up (interactive mode, the default)
            return {
                "p": p,
                "chisq": chisq,
                "iterations": it,
                "success": False,
                "message": f"L-M lambda {lam:g} or {it} iterations: xlook gives up here",
            }
        J, m0 = jacobian(p, corr)
        step, _ = _normalised_solve(J, mu - m0, lam, 1e-5, w)
        trial = chi2(p + step, w)
        if trial < chisq:
            if 1 - trial / chisq < req.tol:
                negligible += 1
            p, chisq, corr = p + step, trial, step
        else:
            lam *= 10
        it += 1
    J, m0 = jacobian(p, corr)
    _, cov = _normalised_solve(J, mu - m0, 0.0, 1e-5, np.ones(len(mu)))
    r = mu - model(p)
    chisq = float(r @ r)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None) * chisq / (len(mu) - len(p)))
    return {
        "p": p,
        "sd": sd,
        "chisq": chisq,
        "iterations": it,
        "success": True,
        "message": f"xlook's iteration converged after {it} steps",
    }


def _names(req):
    """The parameters a qi fit reports."""
    return ("mu0", "a", "b", "Dc", "k") + (("b2", "Dc2") if req.states == 2 else ())


def _result(req, values, stderr, chisqr, ndata, success, message, details, vary=(), nfev=0, why="", lmfit=None):
    """The FitResult of one qi request (model "xlook"): shared fields, xlook's details."""
    names = _names(req)
    vary = {n: n in vary for n in values}
    return FitResult(
        model="xlook",
        values=dict(values),
        stderr=dict(stderr),
        correl={},
        vary=vary,
        units=dict(UNITS),
        chisqr=chisqr,
        redchi=math.nan,
        ndata=ndata,
        nvarys=sum(vary.values()),
        nfev=nfev,
        success=success,
        message=message,
        why_no_uncertainties=why,
        json_names=names,
        details=details,
        lmfit=lmfit,
    )


def _details(req, **fields):
    return XlookDetails(line=req.line, command=req.command, law=req.law, states=req.states, **fields)


def _xlook_result(req, win, mu, w):
    out = xlook_iteration(req, win, mu, w)
    values = {n: float(v) for n, v in _values(out["p"], req).items()}
    fitted = ("mu0", "a", "b", "Dc") + (("b2", "Dc2") if req.states == 2 else ())
    sd = dict(zip(fitted, out["sd"])) if "sd" in out else {}
    for n in ("Dc", "Dc2"):
        if n in sd:
            sd[n] = float(values[n] * math.expm1(sd[n]))
    stderr = {n: float(sd[n]) if n in sd and sd[n] is not None else None for n in _names(req)}
    friction = model_friction(values, win, req.law)[0]
    return _result(
        req,
        values,
        stderr,
        out["chisq"],
        len(mu),
        out["success"],
        out["message"],
        _details(req, iteration="xlook", iterations=out["iterations"], friction=friction),
        vary=fitted,
        nfev=out["iterations"],
    )


def fit(table, req, iteration="lmfit"):
    """Run one qi request on ``table``; returns a FitResult (model "xlook"; ``to_json()`` is
    the FITS.json entry, ``details.friction`` the model friction over rows first..last or None
    when the request failed). ``iteration``: "lmfit" (converged fit) or "xlook" (xlook's own
    iteration and stopping rule, :func:`xlook_iteration`)."""
    rows = slice(req.first, req.last + 1)
    x = table[req.disp].to_numpy(dtype=np.float64)[rows]
    mu = table[req.mu].to_numpy(dtype=np.float64)[rows]
    try:
        win = window(req, x, mu)
        pars = _parameters(req, win)
        if req.lam < 0:  # xlook: forward model for the given parameters, no inversion
            values = {n: p.value for n, p in pars.items()}
            model, ok = model_friction(values, win, req.law)
            r = model - mu
            return _result(
                req,
                {n: values[n] for n in _names(req)},
                {n: None for n in _names(req)},
                float(r @ r),
                len(mu),
                bool(ok),
                "",
                _details(req, forward_only=True, friction=model),
            )
        w = weights(req, len(mu))
        if iteration == "xlook":
            return _xlook_result(req, win, mu, w)
        weighted = not np.all(w == 1.0)
        res = fit_rsf([win], law=req.law, params=pars, sigma=1.0 / np.sqrt(w) if weighted else None)
    except FitError as exc:
        return _result(req, {}, {}, math.nan, len(mu), False, str(exc), _details(req, failed=True))
    stderr, chisq = dict(res.stderr), res.chisqr
    if weighted:
        unweighted, chisq = _unweighted_stderr(res, win, mu)
        stderr.update(unweighted)
    model, _ = model_friction(res.values, win, req.law)
    return dataclasses.replace(
        res,
        model="xlook",
        stderr=stderr,
        chisqr=float(chisq),
        success=bool(res.success),
        json_names=_names(req),
        details=_details(req, friction=model),
    )
