"""What each kind of fit adds to the shared fields of a :class:`~stzlab.fitting.result.FitResult`,
and how it reads: :class:`RSFDetails` (velocity-step fits, ``fitting.rsf``), :class:`STZDetails`
(stick-slip records, ``fitting.stz``), :class:`XlookDetails` (xlook's ``qi`` fits,
``fitting.xlook_fits``). Each writes the result's JSON (``to_json``) and its report's
header and sections, so the result never branches on the model's name. The result is
handed in as an argument (this module never imports ``result``).
"""

import math
from dataclasses import dataclass, field

from ..errors import FitError
from . import rsf_plausible


class Details:
    """What one kind of fit adds to the shared fields of a :class:`FitResult`; each kind says
    how its result reads in JSON (``to_json``) and in the report (``report_header``,
    ``report_sections``)."""

    kind = None

    def to_json(self, result, extra=()):
        raise NotImplementedError

    def report_header(self, result, units_text):
        raise NotImplementedError

    def report_sections(self, result):
        """Report lines after lmfit's fit_report (none by default)."""
        return []

    def doubts(self, result):
        """Lines saying why this kind of fit should not be trusted (none by default)."""
        return []

    def curves(self, result):
        raise FitError(f"curves() are defined for RSF fits, not {result.model} fits")


@dataclass(frozen=True)
class RSFDetails(Details):
    """A rate-and-state fit of velocity steps (``fitting.rsf``): the friction ``law``, the
    fitted ``windows`` (StepWindow), the solver ``method``, and ``curves_of``, the function
    giving each window's data, model and residuals (handed over by the fit, so this module
    never imports ``rsf``)."""

    law: str = None
    windows: tuple = ()
    method: str = None
    curves_of: object = field(default=None, repr=False, compare=False)

    def to_json(self, result, extra=()):
        """{"law", "params", "chisqr", "redchi", "success", "doubts"} (docs/rsf.md §6)."""
        return {"law": self.law, **result.json_common(extra), "doubts": self.doubts(result)}

    def report_header(self, result, units_text):
        lines = [f"[[Rate-and-state fit]] law = {self.law}, {len(self.windows)} window(s), units: {units_text}"]
        for w in self.windows:
            vel = ", ".join(f"{v:.4g}" for v in w.velocities)
            ct = ", ".join(f"{c:.6g}" for c in w.change_times)
            lines.append(f"    {w.label}: {len(w.t)} points, velocities {vel} µm/s, changes at {ct} s")
        return lines

    def doubts(self, result):
        """Fitted values no lab gouge has (``rsf_plausible``: a, b, Dc outside their ranges, k
        far from the first window's loading slope)."""
        return rsf_plausible.doubts(result.values, self.windows[0] if self.windows else None)

    def curves(self, result):
        if self.curves_of is None:
            return super().curves(result)
        return self.curves_of(result)


#: standard errors between the best set's statistic and the record's beyond which a fit is doubted
MISFIT_DOUBT = 3.0


@dataclass(frozen=True)
class STZDetails(Details):
    """An STZ fit of a stick-slip record (``fitting.stz``): the best ``params`` (STZParams),
    the time ``shift`` [s] applied to the record, the noise ``sigma`` [MPa], ``misfit`` per
    target, ``unconstrained`` {name: why the record does not constrain it}, ``statistics``
    {name: {record, stderr, model, unit}} (the event statistics of the record and of the best
    set), the record's ``loading`` {velocity [µm/s], normal_stress [MPa]} and ``posterior``
    {name: {median, q16, q84}, acceptance_fraction} after an emcee sampling (empty without);
    ``derived`` {name: {value, stderr, unit, from}}: parameters set in closed form after the fit
    (eq (18)'s h1 from the record's thickness drop), empty without. The fit's ``objective``,
    ``n_residuals``, ``n_varied`` (dof = n_residuals - n_varied), the ``out_of_sample`` runs
    [{label, velocity [µm/s], normal_stress [MPa], regime, n_events, recurrence [s], mu_min,
    mu_max}], ``slip_character`` and ``stick_curvature`` {record, model}
    (``fitting.stz_checks``, ``fitting.stz_waveform``), ``checks``: doubts of the fit as a
    whole (residual count, out of sample, slip character), ``evaluations``: model runs in
    all, ``fixed`` {name: why} of the default set; ``segments``: a record with several
    loadings fitted jointly (``fitting.stz_segments.segment_blocks``), empty for one loading."""

    params: object = None
    shift: float = math.nan
    sigma: float = math.nan
    misfit: dict = field(default_factory=dict)
    unconstrained: dict = field(default_factory=dict)
    statistics: dict = field(default_factory=dict)
    loading: dict = field(default_factory=dict)
    posterior: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    objective: str = None
    n_residuals: int = 0
    n_varied: int = 0
    out_of_sample: list = field(default_factory=list)
    slip_character: dict = field(default_factory=dict)
    stick_curvature: dict = field(default_factory=dict)
    checks: list = field(default_factory=list)
    evaluations: int = 0
    fixed: dict = field(default_factory=dict)
    rejected: str = ""
    segments: list = field(default_factory=list)

    def to_json(self, result, extra=()):
        """{"model": "stz", "params", "chisqr", "redchi", "success", "nfev", "evaluations",
        "objective", "n_residuals", "n_varied", "dof", "fixed", "correl", "misfit",
        "why_no_uncertainties", "unconstrained", "statistics", "loading", "out_of_sample",
        "slip_character", "stick_curvature", "model_rejected", "stderr_meaningful"}, "posterior" after a
        sampling and "segments" for several loadings (docs/rsf.md §6). ``rejected``: the words of ``fitting.stz_checks.rejection`` (the
        chi-square is improbable): the standard errors stay in "params", flagged not meaningful."""
        doc = {"model": result.model, **result.json_common(extra)}
        doc.update(
            nfev=result.nfev,
            evaluations=self.evaluations,
            objective=self.objective,
            n_residuals=self.n_residuals,
            n_varied=self.n_varied,
            dof=self.n_residuals - self.n_varied,
            fixed=self.fixed,
            correl=result.correl,
            misfit=self.misfit,
            why_no_uncertainties=result.why_no_uncertainties or None,
            unconstrained=self.unconstrained,
            statistics=self.statistics,
            loading=self.loading,
            out_of_sample=self.out_of_sample,
            slip_character=self.slip_character,
            stick_curvature=self.stick_curvature,
            model_rejected=self.rejected or None,
            stderr_meaningful=not self.rejected and not result.why_no_uncertainties,
        )
        if self.posterior:
            doc["posterior"] = self.posterior
        if self.derived:
            doc["derived"] = self.derived
        if self.segments:
            doc["segments"] = self.segments
        doubts = self.doubts(result)
        if doubts:
            doc["doubts"] = doubts
        return doc

    def doubts(self, result):
        """A statistic of the record the best set does not reproduce: the model has none, or
        it lies more than MISFIT_DOUBT standard errors from the record's (the fit converged to
        a compromise or a local minimum, not to the record); then the fit's ``checks``."""
        out = [self.rejected] if self.rejected else []
        for name, s in self.statistics.items():
            if s["model"] is None:
                out.append(f"the fitted model has no {name} (too few sustained events)")
                continue
            z = (s["model"] - s["record"]) / s["stderr"] if s["stderr"] else math.inf
            if abs(z) > MISFIT_DOUBT:
                spec = digits_for(s["stderr"], s["model"], s["record"])
                out.append(
                    f"the fitted model does not reproduce the record's {name}: {s['model']:{spec}} against "
                    f"{s['record']:{spec}} ± {s['stderr']:.2g} {s['unit']}".rstrip()
                    + f" ({z:+.1f} standard errors)"
                )
        return out + [c for c in self.checks if c not in out]

    def report_header(self, result, units_text):
        shifted = f", record shifted by {self.shift:.6g} s" if math.isfinite(self.shift) else ""
        fit = (
            f", {self.objective} objective, {self.n_varied} varied, dof {self.n_residuals - self.n_varied}"
            if self.objective
            else ""
        )
        head = [f"[[STZ fit]] {result.ndata} residuals{fit}, noise {self.sigma:.4g} MPa{shifted}, units: {units_text}"]
        return head + ([f"[[Model rejected]]\n    {self.rejected} (not printed below)"] if self.rejected else [])

    def report_sections(self, result):
        lines = []
        if self.misfit:
            lines.append("[[Misfit]]")
            lines += [f"    {k}: {v:.4g}" for k, v in self.misfit.items()]
        if self.statistics:
            lines.append("[[Event statistics]] record ± standard error, model")
            for k, s in self.statistics.items():
                spec = digits_for(s["stderr"], s["model"], s["record"])
                lines.append(
                    f"    {k}: {s['record']:{spec}} ± {s['stderr']:.2g}, model {_fmt(s['model'], spec)} {s['unit']}".rstrip()
                )
        if self.posterior:
            lines.append(
                f"[[Posterior]] emcee, acceptance {self.posterior['acceptance_fraction']:.2f}: median (16 %, 84 %)"
            )
            lines += [
                f"    {k}: {q['median']:.4g} ({q['q16']:.4g}, {q['q84']:.4g})"
                for k, q in self.posterior.items()
                if isinstance(q, dict)
            ]
        if self.derived:
            lines.append("[[Derived]] set in closed form after the fit")
            lines += [
                f"    {k}: {q['value']:.4g} ± {q['stderr']:.2g} {q['unit']} ({q['from']})"
                for k, q in self.derived.items()
            ]
        lines += _flag_lines(self.unconstrained)
        if self.fixed:
            lines.append("[[Fixed by default]]")
            lines += [f"    {k}: {why}" for k, why in self.fixed.items()]
        return lines + _checks_lines(self)


def digits_for(sigma, *values, least=4):
    """Format spec (``.Ng``) of ``values`` printed beside their standard error ``sigma``: at
    least ``least`` significant digits, and enough that the digit of sigma's second
    significant figure shows, so two values a few sigma apart never print alike
    (0.1256 ± 2.9e-06 reads 0.1256123 against 0.1255987)."""
    finite = [abs(v) for v in values if v is not None and math.isfinite(v) and v != 0]
    if not finite or not sigma or not math.isfinite(sigma):
        return f".{least}g"
    lead = math.floor(math.log10(max(finite)))
    return f".{max(least, lead - math.floor(math.log10(abs(sigma))) + 2)}g"


def _flag_lines(flags):
    """Report lines of the identifiability flags {name: reasons joined by "; "}, headed by what
    they mean: a parameter with no standard error or one above its value is not constrained
    by the record; one flagged only for a correlation has its own (marginal) σ, which already
    includes the correlation, and the record fixes its combination with the other one."""
    alone = {k: why for k, why in flags.items() if all(r.startswith("correlation") for r in why.split("; "))}
    loose = {k: why for k, why in flags.items() if k not in alone}
    lines = ["[[Not constrained by the record]] no standard error, or one above the value"] if loose else []
    lines += [f"    {k}: {why}" for k, why in loose.items()]
    if alone:
        lines.append(
            "[[Correlated with another varied parameter]] σ above includes the correlation; "
            "the record fixes their combination more tightly than each alone"
        )
        lines += [f"    {k}: {why}" for k, why in alone.items()]
    return lines


def _fmt(v, spec=".4g", bound=False):
    return "none" if v is None else ("<= " if bound else "") + format(v, spec)


def _segment_lines(segments):
    """Report lines of a joint fit's loading segments: chi-square per segment, or why skipped."""
    lines = ["[[Segments]] one set fitted jointly: chi-square / dof of each segment"] if segments else []
    for s in segments:
        where = f"    {s['label']}, {s['t_start']:.4g}-{s['t_end']:.4g} s, {s['n_events']} events: "
        if s["used"]:
            ref = " (reference)" if s["reference"] else ""
            lines.append(where + f"{s['chisqr']:.4g} / {s['dof']:.4g} ({s['n_residuals']} residuals){ref}")
        else:
            lines.append(where + f"skipped: {s['skipped']}")
    return lines


def _checks_lines(d):
    """Report lines of an STZ fit's segments, out-of-sample runs, slip character and stick curvature."""
    lines = _segment_lines(d.segments)
    if d.out_of_sample:
        lines.append("[[Out of sample]] the best set at other loadings: regime, recurrence, friction range")
        lines += [
            f"    {r['label']} ({r['velocity']:.4g} µm/s, {r['normal_stress']:.4g} MPa): {r['regime']}, "
            f"recurrence {_fmt(r['recurrence'])} s, mu {_fmt(r['mu_min'], '.3f')} to {_fmt(r['mu_max'], '.3f')}"
            for r in d.out_of_sample
        ]
    if d.slip_character:
        lines.append("[[Slip character]] median duration, peak slip rate, fall rate, class")
        for side, c in d.slip_character.items():
            if c is not None:
                lines.append(
                    f"    {side}: {_fmt(c['duration'], '.3g', c['duration_upper_bound'])} s, "
                    f"{_fmt(c['peak_slip_rate'], '.3g')} µm/s, {_fmt(c['fall_rate'], '.3g')} MPa/s, "
                    f"{c['class']}"
                )
    if any(v for v in d.stick_curvature.values()):
        lines.append("[[Stick curvature]] stress rate just after a slip / just before the next")
        lines += [
            f"    {side}: {c['early_rate']:.3g} / {c['late_rate']:.3g} MPa/s = {c['ratio']:.3g}"
            for side, c in d.stick_curvature.items()
            if c
        ]
    return lines


@dataclass(frozen=True)
class XlookDetails(Details):
    """One of xlook's ``qi`` fits (``fitting.xlook_fits``): the r-file ``line`` and
    ``command``, the ``law``, the number of ``states``; ``iteration`` "lmfit" (a converged
    lmfit fit) or "xlook" (xlook's own iteration, ``iterations`` steps), ``forward_only`` when
    xlook's lam < 0 asked for the model at the given parameters only, ``failed`` when the
    request could not be fitted (``message`` says why); ``friction`` the model friction over
    the request's rows (None when failed). ``chisqr`` is xlook's: the unweighted sum of squares."""

    line: int = None
    command: str = ""
    law: str = None
    states: int = 1
    iteration: str = "lmfit"
    iterations: int = None
    forward_only: bool = False
    failed: bool = False
    friction: object = field(default=None, repr=False, compare=False)

    def to_json(self, result, extra=()):
        """The request's entry of FITS.json: {"line", "command", "law", "states", "params",
        "chisqr", "success"} and "ndata", "message" (and "iteration", "iterations" for xlook's
        own iteration, "why_no_uncertainties" when missing), or "forward_only"."""
        doc = {"line": self.line, "command": self.command, "law": self.law, "states": self.states}
        if self.failed:
            return {**doc, "params": None, "chisqr": None, "success": False, "message": result.message}
        doc.update(
            params=result.params_json(tuple(result.json_names) + tuple(extra)),
            chisqr=result.chisqr,
            success=result.success,
        )
        if self.forward_only:
            return {**doc, "forward_only": True}
        doc["ndata"] = result.ndata
        if self.iteration == "xlook":
            doc.update(iteration="xlook", iterations=self.iterations)
        doc["message"] = result.message
        if result.why_no_uncertainties:
            doc["why_no_uncertainties"] = result.why_no_uncertainties
        return doc

    def report_header(self, result, units_text):
        how = (
            "forward model only"
            if self.forward_only
            else (f"xlook's iteration, {self.iterations} steps" if self.iteration == "xlook" else "lmfit")
        )
        return [
            f"[[xlook fit]] r-file line {self.line}: {self.command} ({self.law} law, {self.states} state(s), "
            f"{how}), units: {units_text}"
        ]


#: the details of a fit given only its model name (from_minimizer without ``details``)
DETAILS = {"rsf": RSFDetails, "stz": STZDetails, "xlook": XlookDetails}
