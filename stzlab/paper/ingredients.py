"""Model ingredients of the paper's scenes, and the ingredient set each scene runs.

An ingredient is switched to its simplest form at the scene's operating point (the full
model's steady state at 8 MPa and 5 µm/s), so that only the dependence is removed, not
the scale: mu0 constant = mu0(chi_ss) instead of eq (3); G constant = G(chi_ss) instead of
eq (7); xi = 0 instead of eq (10); chi_hat constant = chi_hat(tau gdot) instead of Appendix C;
r = 0 (no machine compliance). ``MINIMAL`` lists, per figure, the ingredients that may be
switched off (the ablation, ``benchmarks/ingredient_ablation.py``, found that every claim of
the figure survives it on the presets it ran); :func:`overrides` turns such a set into
parameter overrides.

Whether a scene may use a reduced set is decided per preset by :func:`choose`: a short
paired run (the first cycles at each of the scene's pressures, full and reduced model)
measures the relative difference of every number the scene reports; a reduced set is used
only where all of them agree with the full model within :data:`TOLERANCE`, otherwise the
scene runs the full model. The :class:`IngredientChoice` keeps the measured differences and
the speed gained, so "model only what a scene needs" is a speed-against-error statement.
"""

import math
import time
from dataclasses import dataclass, field
from itertools import combinations

from .. import events, units
from ..model import steady, stz
from ..model.chihat import inverse_chihat
from ..model.presets import load_params
from .measures import plastic_rate_stats, stick_curvature

#: ingredient -> what its simplest form is
INGREDIENTS = {
    "r": "r = 0 (rigid machine) instead of r = k_G/k",
    "xi": "xi = 0 instead of eq (10) (no frictional noise)",
    "chihat": "chi_hat constant = chi_hat(tau gdot) instead of Appendix C",
    "G": "G/p constant = G(chi_ss)/p instead of eq (7)",
    "mu0": "mu0 constant = mu0(chi_ss) instead of eq (3)",
}
#: short names for the one-line statements
SHORT = {"r": "r = 0", "xi": "ξ = 0", "chihat": "χ̂", "G": "G", "mu0": "μ0"}
#: operating point of the constants [MPa, µm/s]
OPERATING_POINT = (8.0, 5.0)

#: figure -> ingredients that may be switched off in its runs, when :func:`choose` finds the
#: reduced model within TOLERANCE of the full one for the preset. Figs 4-8: stick-slip needs
#: r > 0, xi (rate weakening) and mu0(chi). Figs 2-3 run the full model: their reported numbers
#: (the steady state's rate dependence, B/p of eq (12)) move by > 1 % with chi_hat constant,
#: and each is one short run, so a reduced set would save nothing worth the error.
MINIMAL = {
    "fig2": (),
    "fig3": (),
    "fig4": ("chihat", "G"),
    "fig5": ("chihat", "G"),
    "fig6": ("chihat", "G"),
    "fig7": ("chihat", "G"),
    "fig8": ("chihat", "G"),
}

#: largest relative difference [-] between a reduced and the full model's reported numbers
TOLERANCE = 0.01
#: the paired check runs this fraction of the scene's duration ...
CHECK_FRACTION = 0.5
#: ... or the whole duration when the full model has fewer events than this in it
MIN_EVENTS = 3
#: quantity -> label; every stick-slip scene reports the late-event means, some figures more
LABELS = {
    "recurrence": "recurrence",
    "stress_drop": "stress drop",
    "thickness_drop": "thickness drop",
    "stick_slope": "stick loading slope",
    "stick_curvature": "stick curvature",
    "mu_trough": "trough s/p",
    "mu_drop": "s/p drop",
    "plastic_rate_median": "median stick plastic rate",
    "plastic_rate_peak": "peak plastic rate",
    "sliding_friction": "sliding friction",
    "events": "event count",
}
COMMON = ("recurrence", "stress_drop", "thickness_drop")
EXTRA = {
    "fig4": ("stick_slope", "stick_curvature", "mu_trough", "mu_drop"),
    "fig7": ("plastic_rate_median", "plastic_rate_peak"),
}


def overrides(params, off, operating_point=OPERATING_POINT):
    """Parameter overrides that switch the ingredients ``off`` (names of INGREDIENTS) to
    their simplest form at ``operating_point`` (normal stress [MPa], velocity [µm/s])."""
    unknown = sorted(set(off) - set(INGREDIENTS))
    if unknown:
        raise ValueError(f"unknown ingredient(s) {', '.join(unknown)}; known: {', '.join(INGREDIENTS)}")
    p, v = units.mpa_to_pa(operating_point[0]), units.um_per_s_to_m_per_s(operating_point[1])
    th = stz.pack(params, p, v)
    state = steady.sliding_state(th)
    chi_ss = state[1] if state else params.chi_init
    out = {}
    if "r" in off:
        out["r"] = 0.0
    if "xi" in off:
        out["xi_law"] = "off"
    if "chihat" in off:
        inv, _ = inverse_chihat(
            math.log(th[stz.TAU] * th[stz.GDOT]), params.chihat0, params.chihat1, params.chihatA, params.A, params.q0
        )
        out.update(chihat_law="constant", chihat0=1.0 / inv)
    if "G" in off:
        out.update(G_law="constant", G0=float(stz.shear_modulus_ratio(chi_ss, th)[0]))
    if "mu0" in off:
        out.update(mu0_law="constant", mu0=float(stz.flow_stress_mu0(chi_ss, th)[0]))
    return out


def scene_overrides(figure, preset):
    """Overrides that switch off all of ``figure``'s MINIMAL ingredients for ``preset``
    (unchecked: :func:`choose` decides whether a scene may run them)."""
    return overrides(load_params(preset), MINIMAL.get(figure, ()))


def candidates(figure):
    """Reduced ingredient sets to try for ``figure``: MINIMAL and its non-empty subsets,
    the largest (fastest) first."""
    full = tuple(MINIMAL.get(figure, ()))
    return [c for n in range(len(full), 0, -1) for c in combinations(full, n)]


# --- the paired check ---------------------------------------------------------------------
def reported(figure, run):
    """The numbers ``figure`` reports from ``run`` (a stzlab.paper Run): late-event means of
    recurrence [s], stress drop [MPa] and thickness drop [µm], the figure's extras (Fig 4:
    stick loading slope [MPa/s], stick curvature, trough and drop s/p [-]; Fig 7: median and peak plastic rate / imposed rate), the
    event count and, without events, the final (sliding) friction."""
    cat = run.catalogue
    st = events.late_statistics(cat)
    out = {q: st[q] for q in COMMON if q in st}
    out["events"] = float(len(cat))
    if "stick_slope" in EXTRA.get(figure, ()):
        out["stick_slope"] = events.loading_slopes(run.table.time, run.table.shear_stress, cat)[1]
    if "stick_curvature" in EXTRA.get(figure, ()):
        out.update(stick_curvature=stick_curvature(run), mu_trough=st["mu_trough"], mu_drop=st["mu_drop"])
    if "plastic_rate_median" in EXTRA.get(figure, ()):
        pr = plastic_rate_stats(run)
        out["plastic_rate_median"] = 10.0 ** pr["median_decades"]
        out["plastic_rate_peak"] = pr["peak_ratio"]
    if not len(cat):
        out["sliding_friction"] = float(run.table.mu.iloc[-1])
    return out


def relative_differences(full, reduced):
    """{quantity: |reduced - full| / |full|} over the quantities of ``full``; left out where
    both are missing (NaN), inf where only one is. The event count is compared only as
    present or absent (a window may end just before or after an onset)."""
    out = {}
    for q, a in full.items():
        b = reduced.get(q, math.nan)
        if q == "events":
            out[q] = 0.0 if (a > 0) == (b > 0) else math.inf
        elif not (math.isfinite(a) or math.isfinite(b)):
            continue
        elif not (math.isfinite(a) and math.isfinite(b)):
            out[q] = math.inf
        else:
            out[q] = abs(b - a) / abs(a) if a else (0.0 if b == a else math.inf)
    return out


@dataclass(frozen=True)
class Check:
    """One reduced set against the full model: ingredients off, {quantity: largest relative
    difference over the pressures where both models measure it}, the worst of those
    (quantity, pressure [MPa], difference), the pressures [MPa] where a number is measured in
    one model only (e.g. one stick-slips, the other slides), the wall-time ratio full/reduced
    of the paired runs and whether every number is within the tolerance."""

    off: tuple
    differences: dict
    worst: tuple
    unmatched: tuple
    speedup: float
    passed: bool

    def line(self, used, tolerance):
        """'reduced model (χ̂, G constant): 14 % off (recurrence at 4 MPa) (recurrence 14 %, ...);
        3.1× faster → not used'."""
        diffs = ", ".join(f"{LABELS[q]} {_percent(d)}" for q, d in self.differences.items())
        if self.passed:
            head = f"within {100 * tolerance:g} %"
        else:
            parts = (
                [f"{_percent(self.worst[2])} off ({LABELS[self.worst[0]]} at {self.worst[1]:g} MPa)"]
                if self.worst[0]
                else []
            )
            if self.unmatched:
                parts.append("events in one model only at " + ", ".join(f"{p:g}" for p in self.unmatched) + " MPa")
            head = "; ".join(parts)
        return f"reduced model ({_name(self.off)}): {head} ({diffs}); {self.speedup:.1f}× faster → " + (
            "used" if used else "not used"
        )


@dataclass(frozen=True)
class IngredientChoice:
    """The ingredient set a scene runs for a preset: ``off`` (() = the full model), the
    checks made (in the order tried), the check windows {pressure [MPa]: duration [s]}, the
    check's wall time [s] and the tolerance; ``runs`` {pressure: Run} of the chosen set that
    already cover the scene's whole duration (reused, not rerun)."""

    figure: str
    preset: str
    off: tuple
    checks: tuple
    windows: dict
    check_wall: float
    tolerance: float = TOLERANCE
    overrides: dict = field(default_factory=dict)
    runs: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def reduced(self):
        return bool(self.off)

    def describe(self):
        """One line per check: '<preset>: reduced model (χ̂, G constant) over the first
        100 s at 4, 8 MPa: recurrence within 0.4 %, ..., 1.8× faster → used'."""
        if not self.checks:
            return f"{self.figure}, {self.preset}: full model (no ingredient of this scene may be switched off)"
        spans = {}
        for p, w in self.windows.items():
            spans.setdefault(w, []).append(f"{p:g}")
        span = "; ".join(f"first {w:g} s at {', '.join(ps)} MPa" for w, ps in spans.items())
        lines = [
            f"{self.figure}, {self.preset}: paired check against the full model ({span}; "
            f"check took {self.check_wall:.2f} s):"
        ]
        lines += ["  " + c.line(c.off == self.off, self.tolerance) for c in self.checks]
        if not self.off:
            lines.append("  → full model used")
        return "\n".join(lines)


def _name(off):
    """'χ̂, G constant' for the ingredients ``off``."""
    const = [SHORT[k] for k in off if k in ("chihat", "G", "mu0")]
    return ", ".join([SHORT[k] for k in off if k in ("r", "xi")] + ([", ".join(const) + " constant"] if const else []))


def _percent(d):
    """A relative difference [-] in percent."""
    return f"{100 * d:.2g} %"


def _timed(runner, ov, p, duration):
    t0 = time.perf_counter()
    run = runner(ov, p, duration)
    return run, time.perf_counter() - t0


def choose(figure, preset, runner, pressures, duration, tolerance=TOLERANCE, base=None):
    """The ingredient set ``figure`` runs for ``preset`` at ``pressures`` [MPa] over ``duration``
    [s]: the first of :func:`candidates` whose reported numbers agree with the full model's
    within ``tolerance`` at every pressure over the check window, else the full model.

    ``runner(overrides, pressure, duration)`` runs one simulation and returns a Run. The
    window is CHECK_FRACTION of ``duration``, or all of it where the full model has fewer
    than MIN_EVENTS events in the shorter one; runs that cover the whole duration are kept
    in ``IngredientChoice.runs`` for the chosen set so that the scene does not run them again.
    ``base``: parameter overrides the runner applies to both models (the constants are
    taken from the parameters that run).
    """
    params = load_params(preset, base or {})
    cands = candidates(figure)
    if not cands or not pressures:
        return IngredientChoice(figure, preset, (), (), {}, 0.0, tolerance)
    ovs = {off: overrides(params, off) for off in cands}  # the steady-state solve compiles once: not timed
    runner(None, pressures[0], min(1.0, float(duration)))  # loads the compiled kernels: not timed
    t_start = time.perf_counter()
    full, wall_full, windows = {}, {}, {}
    for p in pressures:
        w = float(duration) * CHECK_FRACTION
        full[p], wall_full[p] = _timed(runner, None, p, w)
        if len(full[p].catalogue) < MIN_EVENTS and w < duration:
            w = float(duration)
            full[p], wall_full[p] = _timed(runner, None, p, w)
        windows[p] = w
    ref = {p: reported(figure, r) for p, r in full.items()}
    checks, chosen, kept = [], (), {}
    for off in cands:
        ov = ovs[off]
        diffs, worst, unmatched, wall, runs = {}, (None, None, -1.0), [], 0.0, {}
        for p in pressures:
            run, dt = _timed(runner, ov, p, windows[p])
            runs[p], wall = run, wall + dt
            for q, d in relative_differences(ref[p], reported(figure, run)).items():
                if not math.isfinite(d):
                    unmatched += [p] if p not in unmatched else []
                elif q != "events":
                    diffs[q] = max(diffs.get(q, 0.0), d)
                    worst = (q, p, d) if d > worst[2] else worst
        passed = not unmatched and max(diffs.values(), default=0.0) <= tolerance
        checks.append(
            Check(tuple(off), diffs, worst, tuple(unmatched), sum(wall_full.values()) / max(wall, 1e-9), passed)
        )
        if passed:
            chosen, kept = tuple(off), runs
            break
    if not chosen:
        kept = full
    kept = {p: r for p, r in kept.items() if windows[p] >= duration}
    return IngredientChoice(
        figure,
        preset,
        chosen,
        tuple(checks),
        windows,
        time.perf_counter() - t_start,
        tolerance,
        ovs.get(chosen, {}),
        kept,
    )


def describe(figure_or_runs):
    """Lines for a notebook: the ingredient set(s) the runs ran with and how far each checked
    reduced set was from the full model; a figure name gives its MINIMAL set (unchecked)."""
    if isinstance(figure_or_runs, str):
        off = MINIMAL.get(figure_or_runs, ())
        if not off:
            return f"{figure_or_runs}: full model"
        return (
            f"{figure_or_runs}: may switch off "
            + "; ".join(INGREDIENTS[k] for k in off)
            + f" where the reduced model is within {100 * TOLERANCE:g} % of the full one (checked per preset)"
        )
    seen = {}
    for c in _choices(figure_or_runs):
        seen.setdefault((c.figure, c.preset), c)
    return "\n".join(c.describe() for c in seen.values()) or "full model"


def _choices(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _choices(v)
    elif getattr(obj, "ingredients", None) is not None:
        yield obj.ingredients
