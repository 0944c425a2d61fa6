"""A fitted velocity step as a typed record (``fitting.rsf_steps`` makes it): its routes, the
a − b of the primary route with its one-story uncertainty, whether the sign is determined and,
in words, every doubt (docs/rsf.md §5). Lab units: Dc [µm], k and trend [1/µm], velocities
[µm/s], time [s].

The sign of a − b is determined when the interval a − b ± INTERVAL_SIGMAS × stderr excludes 0
**and** the rate-and-state model describes the step (``fitting.rsf_misfit``: residual within
K_MISFIT noise, no run of misfit, no slip event in the window); otherwise ``sign_words`` says
which of the two fails, with the interval.
"""

import math
from dataclasses import dataclass, field

from .rsf_posterior import step_posterior

#: the routes and what they mean (the first is the primary one)
DETREND = {
    "pre": "linear in slip fitted before the step",
    "none": "no trend",
    "fit": "linear in slip fitted with the step",
    "pre-half": "linear in slip fitted on the half of the pre-step window next to the step",
    "near": "no trend, on the pre-step stretch next to the step over "
    "which the pre-step trend stays within the scatter (the trend does not persist through the step)",
}
#: half-width of the a − b interval in uncertainties
INTERVAL_SIGMAS = 2.0
#: fitted-k relative standard error beyond which the record does not determine k
K_UNDETERMINED = 1.0


@dataclass(frozen=True)
class Route:
    """One fit of a step: ``detrend`` (a key of DETREND), the fit ``window`` (time [s]) and its
    pre-step part (``pre_lp``, lp_disp [µm]), the ``trend`` [1/µm] used (fitted for 'fit'),
    a − b with its covariance standard error (None when unavailable), and the FitResult
    (None when the fit failed; ``note`` says why)."""

    detrend: str
    window: tuple
    pre_lp: tuple
    trend: float
    a_minus_b: float
    a_minus_b_stderr: float
    result: object = field(default=None, repr=False, compare=False)
    note: str = ""


@dataclass(frozen=True)
class StepFit:
    """A step of a record with its routes (``routes[0]`` the primary), the pre-step window
    (:class:`~stzlab.fitting.detrend.PreWindow`, rows relative to ``step.first``), the
    steady-state cross-check, and a − b: value, covariance stderr, spread over the routes,
    the uncertainty (the larger) and whether its sign is determined (the interval excludes 0
    and ``misfit``, :class:`~stzlab.fitting.rsf_misfit.Misfit`, has no doubt)."""

    step: object
    law: str
    pre: object
    routes: tuple
    steady: object
    a_minus_b: float
    a_minus_b_stderr_fit: float
    a_minus_b_spread: float
    a_minus_b_stderr: float
    sign_determined: bool
    interval: tuple
    k_note: str = ""
    posterior: dict = None
    persistence: object = None
    undecided: str = ""
    misfit: object = None

    @property
    def result(self):
        """The primary route's FitResult (None when it failed)."""
        return self.routes[0].result

    def sign_words(self):
        """'' when the sign is determined, else the sentence saying it is not and why: the
        interval holds 0 (with the routes' values), or the model does not describe the step."""
        if self.sign_determined or self.result is None:
            return ""
        lo, hi = self.interval
        if lo <= 0 <= hi:
            vals = [f"{r.a_minus_b:+.2g} ({DETREND[r.detrend]})" for r in self.routes if r.result is not None]
            return (
                f"the sign of a − b is not determined by this step: its interval {lo:+.2g} to {hi:+.2g} "
                f"(a − b ± {INTERVAL_SIGMAS:g} stderr over every route) holds 0; routes {', '.join(vals)}"
            )
        return (
            f"the sign of a − b is not determined by this step: its interval {lo:+.2g} to {hi:+.2g} excludes 0, "
            "but the rate-and-state model does not describe the step (below)"
        )

    def doubts(self):
        """The misfit doubts of the step (``rsf_misfit``) and the plausibility doubts of the
        primary route's values (``rsf_plausible``), one line each."""
        if self.result is None:
            return []
        misfit = self.misfit.doubts() if self.misfit is not None else []
        return misfit + self.result.details.doubts(self.result)  # the model's misfit first: it voids the rest

    def to_json(self):
        """The step's JSON object (docs/rsf.md §6)."""
        s, r = self.step, self.result
        head = {
            "step": s.number,
            "t_step": s.t_step,
            "v_before": s.v_before,
            "v_after": s.v_after,
            "law": self.law,
            "detrend": self.routes[0].detrend,
            "detrend_means": DETREND[self.routes[0].detrend],
            "window": {
                "time": list(self.routes[0].window),
                "pre_step_lp_disp": list(self.pre_lp),
                "pre_step_time": list(self.pre.time_span),
                "pre_step_no_trend": self.pre.no_trend,
            },
            "trend": self.routes[0].trend,
            "trend_persistence": self.persistence.to_json() if self.persistence is not None else None,
            "undecided": self.undecided or None,
        }
        if r is None:
            return {**head, "params": None, "success": False, "note": self.routes[0].note}
        lo, hi = self.interval
        names = tuple(n for n in ("mu0", "a", "b", "Dc", "k", "b2", "Dc2") if n in r.values)
        return {
            **head,
            "params": r.params_json(names),
            "chisqr": r.chisqr,
            "redchi": r.redchi,
            "success": r.success,
            "a_minus_b": self.a_minus_b,
            "a_minus_b_stderr": self.a_minus_b_stderr,
            "a_minus_b_stderr_fit": self.a_minus_b_stderr_fit,
            "a_minus_b_spread": self.a_minus_b_spread,
            "a_minus_b_interval": [lo, hi],
            "sign_determined": self.sign_determined,
            "sign_note": self.sign_words() or None,
            "routes": [
                {
                    "detrend": q.detrend,
                    "window": list(q.window),
                    "pre_step_lp_disp": list(q.pre_lp),
                    "trend": q.trend,
                    "a_minus_b": q.a_minus_b,
                    "a_minus_b_stderr": q.a_minus_b_stderr,
                    "note": q.note,
                }
                for q in self.routes
            ],
            "steady_state": self.steady.to_json(),
            "k_note": self.k_note or None,
            "misfit": self.misfit.to_json() if self.misfit is not None else None,
            "doubts": self.doubts(),
            **({"posterior": {k: v for k, v in self.posterior.items() if k != "chain"}} if self.posterior else {}),
        }

    @property
    def pre_lp(self):
        return self.routes[0].pre_lp


def combine(step, law, pre, routes, steady, stiffness, emcee_steps=None, misfit=None):
    """The StepFit of the routes: a − b of the primary, its uncertainty, the k note; the sign
    is determined when the interval excludes 0 and ``misfit`` (``rsf_misfit.Misfit``) has no doubt."""
    p = routes[0]
    if p.result is None:
        return StepFit(
            step, law, pre, tuple(routes), steady, math.nan, None, math.nan, math.nan, False, (math.nan, math.nan)
        )
    done = [r for r in routes if r.result is not None]
    spread = max(abs(r.a_minus_b - p.a_minus_b) for r in done)
    sd_fit = p.a_minus_b_stderr
    lo, hi = _interval(done)
    half = max(p.a_minus_b - lo, hi - p.a_minus_b)  # symmetric: a − b ± INTERVAL_SIGMAS stderr
    u, (lo, hi) = half / INTERVAL_SIGMAS, (p.a_minus_b - half, p.a_minus_b + half)
    k_note = _k_note(p.result) if stiffness is None else ""
    post = step_posterior(p, emcee_steps) if emcee_steps else None
    return StepFit(
        step,
        law,
        pre,
        tuple(routes),
        steady,
        p.a_minus_b,
        sd_fit,
        spread,
        u,
        bool(lo > 0 or hi < 0) and not (misfit is not None and misfit.doubts()),
        (lo, hi),
        k_note,
        post,
        misfit=misfit,
    )


def _interval(routes):
    """The union of every route's a − b ± INTERVAL_SIGMAS covariance standard errors (a route
    without a standard error makes it unbounded)."""
    z = INTERVAL_SIGMAS
    sd = [r.a_minus_b_stderr if r.a_minus_b_stderr is not None else math.inf for r in routes]
    return (min(r.a_minus_b - z * e for r, e in zip(routes, sd)), max(r.a_minus_b + z * e for r, e in zip(routes, sd)))


def _k_note(result):
    """A sentence when the fit does not determine the fitted k ('' when it does)."""
    k, sk = result.values["k"], result.stderr.get("k")
    if sk is not None and abs(sk) <= K_UNDETERMINED * abs(k):
        return ""
    shown = f"{k:.3g} ± {sk:.3g}" if sk is not None else f"{k:.3g} (no uncertainty)"
    return (
        f"the record does not determine the machine stiffness at this step (k = {shown} /µm); "
        "give --stiffness K [1/µm] if it is known"
    )
