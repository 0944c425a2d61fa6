"""How the steps of a record read (``stzlab fit rsf FILE`` without a window, its figure):
one table row per step, the notes under it, and the value lines drawn in each panel.

Every number is printed as value ± σ with 4 significant digits (σ: 2), the same text in
the terminal and on the figure, so that what a reader copies from either is what the JSON
holds to those digits. Lab units: Dc [µm], k [1/µm], time [s], velocities [µm/s].
"""

import math

from .rsf_steps import DETREND

#: the fitted values of a step in the table and on the figure: (name, label, unit)
SHOWN = (("a", "a", ""), ("b", "b", ""), ("Dc", "Dc", "µm"), ("b2", "b2", ""), ("Dc2", "Dc2", "µm"), ("k", "k", "/µm"))


def pm(value, stderr, sign=False):
    """'value ± σ' (4 and 2 significant digits; '± ?' when σ is unknown, 'n/a' for no value)."""
    if value is None or not math.isfinite(value):
        return "n/a"
    v = f"{value:+.4g}" if sign else f"{value:.4g}"
    return f"{v} ± {stderr:.2g}" if stderr is not None and math.isfinite(stderr) else f"{v} ± ?"


def value_lines(fit):
    """The lines of values of one StepFit: each fitted parameter with σ, then a − b with its
    uncertainty and the two parts of it, and the steady-state cross-check."""
    r = fit.result
    if r is None:
        return [f"no fit: {fit.routes[0].note}"]
    out = []
    for name, label, unit in SHOWN:
        if name in r.values and (r.vary.get(name) or name == "k"):
            out.append(f"{label} = {pm(r.values[name], r.stderr.get(name))} {unit}".rstrip())
    out.append(f"a − b = {pm(fit.a_minus_b, fit.a_minus_b_stderr, sign=True)}")
    sd = fit.a_minus_b_stderr_fit
    out.append(
        f"  (covariance ± {sd:.2g}, spread ± {fit.a_minus_b_spread:.2g})"
        if sd is not None
        else f"  (covariance ± ?, spread ± {fit.a_minus_b_spread:.2g})"
    )
    out.append(f"Δμss/ln(v2/v1) = {fit.steady.a_minus_b_detrended:+.4g} detrended, {fit.steady.a_minus_b_raw:+.4g} raw")
    return out


def _row(fit):
    s, r = fit.step, fit.result
    head = [
        f"{s.number}",
        f"{s.t_step:.6g}",
        f"{s.v_before:.3g} → {s.v_after:.3g}",
        f"{fit.routes[0].window[0]:.6g}–{fit.routes[0].window[1]:.6g}",
    ]
    if r is None:
        return head + ["did not fit: " + fit.routes[0].note]
    vals = [
        pm(r.values[n], r.stderr.get(n)) if n in r.values and (r.vary.get(n) or n == "k") else "–"
        for n in ("a", "b", "Dc", "Dc2", "k")
    ]
    return head + vals + [pm(fit.a_minus_b, fit.a_minus_b_stderr, sign=True)]


COLUMNS = ("step", "t_step [s]", "v1 → v2 [µm/s]", "window [s]", "a", "b", "Dc [µm]", "Dc2 [µm]", "k [/µm]", "a − b")


def steps_report(fits, law):
    """The text of ``fit rsf FILE``: a table of the steps, then per step the detrend and
    windows used, the routes, the steady-state check and, in words, any doubt."""
    rows = [list(COLUMNS)] + [_row(f) for f in fits]
    full = [r for r in rows if len(r) == len(COLUMNS)]  # a step that did not fit has its reason instead
    widths = [max(len(r[i]) for r in full) for i in range(len(COLUMNS))]
    lines = [
        (
            f"[[Velocity steps]] {len(fits)} step(s), {law} law; value ± σ, a − b ± the larger of its "
            "covariance σ and its spread over the detrend choices and windows"
        )
    ]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    for f in fits:
        lines += [""] + step_notes(f)
    return "\n".join(lines)


def step_notes(fit):
    """Lines under the table for one step: detrend, windows, routes, steady state, doubts."""
    p, s = fit.routes[0], fit.step
    out = [
        f"step {s.number} ({s.v_before:.3g} → {s.v_after:.3g} µm/s at {s.t_step:.6g} s): detrend "
        f"{p.detrend} ({DETREND[p.detrend]}, trend {p.trend:.3g} /µm); fit window {p.window[0]:.6g}–"
        f"{p.window[1]:.6g} s; pre-step window lp_disp {p.pre_lp[0]:.6g}–{p.pre_lp[1]:.6g} µm" + _pre_note(fit.pre)
    ]
    q = fit.persistence
    if q is not None:
        out.append(
            f"    trend {q.pre_trend:.3g} ± {q.pre_stderr:.2g} /µm before the step, {q.post_trend:.3g} ± "
            f"{q.post_stderr:.2g} /µm after it: " + _persistence_words(q.persists, p.detrend)
        )
    if fit.undecided:
        out.append(f"    the record cannot decide the detrend ({fit.undecided}): the route assuming least is reported")
    if fit.result is None:
        return out + [f"    not fitted: {p.note}"]
    if p.note:
        out.append(f"    {p.note}")
    lo, hi = fit.interval
    out.append(
        f"    a − b = {pm(fit.a_minus_b, fit.a_minus_b_stderr, sign=True)}, interval {lo:+.2g} to {hi:+.2g} "
        f"(a − b ± 2 stderr, holding every route ± 2σ)"
    )
    for r in fit.routes:
        shown = pm(r.a_minus_b, r.a_minus_b_stderr, sign=True) if r.result is not None else f"not fitted ({r.note})"
        out.append(f"    route {r.detrend:9s} a − b = {shown}")
    st = fit.steady
    out.append(
        f"    steady state (medians): μ {st.mu_before:.5f} → {st.mu_after:.5f}, Δμss/ln(v2/v1) = "
        f"{st.a_minus_b_raw:+.4g} raw, {st.a_minus_b_detrended:+.4g} detrended"
    )
    m = fit.misfit
    if m is not None:
        ev = "not looked for" if m.events is None else f"{m.events}"
        out.append(
            f"    misfit: residual rms {m.rms:.2g} against noise {m.noise:.2g} ({m.ratio:.2g}×), lag-1 autocorrelation "
            f"of 1 s residual means {m.lag1:.2f}, slip events in the window {ev}"
        )
    for note in (fit.sign_words(), fit.k_note, *fit.doubts()):
        if note:
            out.append(f"    {note}")
    if fit.posterior:
        q = fit.posterior["a_minus_b"]
        out.append(
            f"    posterior (emcee, acceptance {fit.posterior['acceptance_fraction']:.2f}): a − b median "
            f"{q['median']:+.4g} (16 %: {q['q16']:+.4g}, 84 %: {q['q84']:+.4g})"
        )
    return out


def _persistence_words(persists, detrend):
    if persists is None:
        return "the record cannot tell a kept trend from an ended one"
    if persists:
        return "a background, " + ("removed" if detrend == "pre" else "kept")
    return "it does not persist (a transient), not removed"


def _pre_note(pre):
    if pre.no_trend:
        return ""
    if not pre.decided:
        return " (too short for its correlated noise to test a trend: all of it is used)"
    if pre.by_rule:
        return " (no stretch passed the no-trend test: the shortest is used)"
    return " (as given; its line leaves a trend near the step)"


def steps_list(steps):
    """The text of ``fit rsf FILE --steps``: one line per step found."""
    lines = [f"{len(steps)} velocity step(s)"]
    lines += [
        f"  {s.number}: t = {s.t_step:.6g} s, {s.v_before:.4g} → {s.v_after:.4g} µm/s, rows {s.first}:{s.end} "
        f"(step at row {s.step})"
        for s in steps
    ]
    return "\n".join(lines)
