"""One result type for every stzlab fit: :class:`FitResult` wraps lmfit's MinimizerResult
for the rate-and-state fits of velocity steps (``fitting.rsf``), the STZ fits of
stick-slip records (``fitting.stz``) and xlook's ``qi`` fits (``fitting.xlook_fits``), with
one naming (values, stderr, correl), one report, one JSON and one failed-residual policy;
what each kind of fit adds is its ``details`` (``fitting.details``: RSFDetails, STZDetails,
XlookDetails), which also say how it reads in JSON and in the report.

Units at this edge: RSF values are in lab units (Dc, Dc2 [µm], k, trend [1/µm], the rest
dimensionless); STZ values are in the units of :class:`stzlab.STZParams` (the units of
``--param`` and of preset files: p1 [Pa], r0 [s² m^½ kg^-½], the fittable rest
dimensionless); ``units`` of the result names them. docs/rsf.md §5-6.

Failed-residual policy (both fits): a residual the model cannot produce (the trial
parameters are invalid, the integration failed or ran away before that point, the model
run has no events to align on or to take statistics of) is replaced by a fixed penalty far
above every residual of a computable trial, in the objective's own units, so that the
optimiser backs away from such trials and never prefers one. RSF residuals are friction
differences (|Δμ| < 1 wherever the model is computed): penalty :data:`RSF_PENALTY` = 1 at
each point the model did not reach. STZ residuals are in standard errors or noise levels
(~1e-3 MPa): penalty :data:`STZ_PENALTY` = 1e8 at every residual of a failed trial (the
alignment and the statistics need the whole run).
"""

import math
from dataclasses import dataclass, field

import lmfit
import numpy as np
import uncertainties

from .details import DETAILS, Details

#: penalty of an RSF residual the model did not reach [friction]
RSF_PENALTY = 1.0
#: penalty of every residual of a failed STZ trial [standard errors or noise levels]
STZ_PENALTY = 1e8


def penalise(residual, penalty):
    """``residual`` with every non-finite entry (a point the model did not produce) set to ``penalty``."""
    r = np.array(residual, dtype=float)
    r[~np.isfinite(r)] = penalty
    return r


@dataclass(frozen=True)
class FitResult:
    """Outcome of a fit, in lab units at the edge (module docstring), the same for every kind.

    model: 'rsf', 'stz' or 'xlook'; values {name: value}; stderr {name: standard error} (None
    for fixed parameters and whenever ``why_no_uncertainties`` says why they are not
    available); correl {name: {other: r}}; vary {name: varied by the optimiser? (False for
    fixed parameters and for expressions such as a_minus_b = a - b or p1 = exp(log_p1))};
    units {name: unit}; chisqr, redchi, ndata, nvarys, nfev, success, message from lmfit
    (success also False when the model fails at the best parameters); json_names: the
    parameters the JSON reports. ``details`` is what the kind of fit adds (``fitting.details``:
    RSFDetails, STZDetails, XlookDetails) and how it reads in JSON and in the report.
    ``lmfit`` is the raw MinimizerResult (None for xlook's own iteration).
    """

    model: str
    values: dict
    stderr: dict
    correl: dict
    vary: dict
    units: dict
    chisqr: float
    redchi: float
    ndata: int
    nvarys: int
    nfev: int
    success: bool
    message: str
    why_no_uncertainties: str
    json_names: tuple = ()
    details: Details = None
    lmfit: object = field(default=None, repr=False, compare=False)

    def params_json(self, names=None):
        """{name: {"value", "stderr"}} of ``names`` (default ``json_names``); a name that is
        only present per window (mu0 of several windows) gives the first window's."""
        out = {}
        for name in names or self.json_names:
            key = name if name in self.values else f"{name}_0"
            out[name] = {"value": self.values[key], "stderr": self.stderr[key] if key in self.stderr else None}
        return out

    def json_common(self, extra=()):
        """The fields every kind's JSON shares: {"params", "chisqr", "redchi", "success"}."""
        return dict(
            params=self.params_json(tuple(self.json_names) + tuple(extra)),
            chisqr=self.chisqr,
            redchi=self.redchi,
            success=self.success,
        )

    def to_json(self, extra=()):
        """The JSON object of the fit (``stzlab fit rsf|stz --json``, docs/rsf.md §6; an xlook
        fit's FITS.json entry), as its ``details`` writes it; ``extra`` names further
        parameters."""
        return self.details.to_json(self, extra)

    def report(self):
        """A header (model, units, data), lmfit's fit_report, what the kind of fit adds (misfit,
        statistics, ...) and, if any, why uncertainties are missing."""
        used = {n: u for n, u in self.units.items() if any(v.startswith(n) for v in self.values)}  # trend_0 too
        units_text = ", ".join(f"{n} {u}" for n, u in used.items()) or "dimensionless"
        lines = self.details.report_header(self, units_text)
        if self.lmfit is not None:
            lines.append(lmfit.fit_report(self.lmfit))
        lines += self.details.report_sections(self)
        if self.why_no_uncertainties:
            lines.append(f"[[Uncertainties]]\n    not available: {self.why_no_uncertainties}")
        undetermined = self.doubts(uncertainties=False)  # the missing uncertainties have their own section
        if undetermined:
            lines.append("[[Doubts]]")
            lines += [f"    {d}" for d in undetermined]
        return "\n".join(lines)

    def doubts(self, uncertainties=True):
        """Lines saying why the fitted values should not be trusted (empty when none): no
        uncertainties (a parameter at its bound, a singular covariance; left out with
        ``uncertainties=False``), a varied parameter whose standard error exceeds its value
        (more than 100 %: the data do not determine it), and the doubts of the fit's kind
        (``details.doubts``). A fit that converged can still be one of these; the CLI prints
        them as warnings."""
        missing = uncertainties and self.why_no_uncertainties
        out = [f"uncertainties not available: {self.why_no_uncertainties}"] if missing else []
        for name, value in self.values.items():
            err = self.stderr[name] if name in self.stderr else None
            if name in self.vary and self.vary[name] and err is not None and abs(err) > abs(value):
                share = f"{100 * abs(err / value):.3g} %" if value else "of a zero value"
                out.append(f"{name} = {value:.4g} ± {err:.3g} ({share}): the data do not determine it")
        return out + (self.details.doubts(self) if self.details is not None else [])

    def curves(self):
        """RSF fits: data, model and residuals of each window (``fitting.rsf.curves``, which the
        fit hands over in its details as ``curves_of``, so this module need not import the fit's)."""
        return self.details.curves(self)


def from_minimizer(out, model, why, units, names=None, correl_names=None, details=None, **fields):
    """A :class:`FitResult` of the lmfit MinimizerResult ``out``.

    names: the parameters to report (default all); correl_names: those whose correlations
    are reported (default the varied ones); stderr of every reported varied or expression
    parameter when ``why`` is empty (lmfit propagates them through expressions), else None;
    ``details`` what the kind of fit adds (default the empty details of ``model``);
    ``fields`` further shared fields (json_names; success, message override lmfit's).
    """
    pars = out.params
    names = list(pars) if names is None else list(names)
    usable = not why
    stderr = {}
    for n in names:
        p = pars[n]
        ok = (p.vary or p.expr) and usable and p.stderr is not None and math.isfinite(p.stderr)
        stderr[n] = float(p.stderr) if ok else None
    correl_names = [n for n in pars if pars[n].vary] if correl_names is None else list(correl_names)
    fields.setdefault("success", bool(out.success))
    fields.setdefault("message", out.message)
    return FitResult(
        model=model,
        values={n: float(pars[n].value) for n in names},
        stderr=stderr,
        correl=correlations(out, correl_names),
        vary={n: bool(pars[n].vary) for n in names},
        units=dict(units),
        chisqr=float(out.chisqr),
        redchi=float(out.redchi),
        ndata=int(out.ndata),
        nvarys=int(out.nvarys),
        nfev=int(out.nfev),
        why_no_uncertainties=why,
        lmfit=out,
        details=DETAILS[model]() if details is None else details,
        **fields,
    )


def correlations(out, names):
    """{name: {other: r}} among ``names``: lmfit's correlations between varied parameters,
    and for expression parameters those of lmfit's propagated uncertainties (``uvars``);
    empty where lmfit has none."""
    pars = out.params
    corr = {n: {} for n in names}
    uvars = getattr(out, "uvars", None)
    for n in names:
        for m in names:
            if m == n:
                continue
            if pars[n].vary and pars[m].vary:
                r = (pars[n].correl or {}).get(m)
            elif uvars and n in uvars and m in uvars and uvars[n].std_dev > 0 and uvars[m].std_dev > 0:
                r = float(uncertainties.correlation_matrix([uvars[n], uvars[m]])[0, 1])
            else:
                r = None
            if r is not None:
                corr[n][m] = float(r)
    return corr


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
    return [
        (n, m, r) for n, p in pars.items() if p.vary for m, r in (p.correl or {}).items() if n < m and abs(r) > limit
    ]


def null_direction(out, residual):
    """Names dominating the least-constrained direction of the Jacobian of ``residual``
    (a function of lmfit.Parameters) at the best fit, and its condition number."""
    names = [n for n, p in out.params.items() if p.vary]
    x0 = np.array([out.params[n].value for n in names])
    cols = []
    for j, n in enumerate(names):
        h = 1e-4 * max(abs(x0[j]), 1e-6)
        rs = []
        for sgn in (1, -1):
            pars = out.params.copy()
            pars[n].set(value=x0[j] + sgn * h, min=-np.inf, max=np.inf)
            rs.append(residual(pars))
        cols.append((rs[0] - rs[1]) / (2 * h) * max(abs(x0[j]), 1e-6))
    J = np.array(cols).T
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    v = vt[-1]
    big = [names[i] for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.3]
    cond = s[0] / s[-1] if s[-1] > 0 else math.inf
    return big, cond


SINGULAR_CONDITION = 1e8  # Jacobian condition number beyond which a direction is unconstrained


def why_no_uncertainties(out, residual):
    """Why the covariance of ``out`` is not usable ('' when it is): a varied parameter at a
    bound, no convergence, two parameters correlated to within 1e-6 of ±1, or no covariance
    (then the parameters of the least-constrained direction of the Jacobian of
    ``residual(params)`` are named)."""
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
        return (
            f"singular covariance: {a} and {b} are perfectly correlated (C = {r:+.6f}), the data constrain "
            "only a combination of them; fix one of them or add data"
        )
    names, cond = null_direction(out, residual)
    if out.covar is None or cond > SINGULAR_CONDITION:  # lmfit may return a covariance with negative variances
        return (
            f"singular covariance: the data do not constrain {', '.join(names)} independently "
            f"(Jacobian condition number {cond:.3g}); fix one of them or add data"
        )
    return "the covariance matrix is not positive definite"
