"""Plausible ranges and identifiable directions of the STZ parameters: Table 1's class of each
parameter, the one range table searches and fits vary inside (docs/model.md §10), the
directions a fit can identify (r, G0, G1 count only in G/(1+r)), the flags a referee would
raise about a set, and the sampling and fit axes built on the ranges."""

import math
from dataclasses import fields

from ..errors import ParameterError
from .params import STZParams, _unknown_message, names

#: Table 1's "Nature" column: B bounded by experimental measurements, E determined by the
#: experimental set-up, P determined by past experience and not freely adjusted. Parameters
#: Table 1 does not list are "not given" (r, Appendix C's coefficients, eq (18)'s h0 and h1,
#: the initial state and the ingredient switches).
TABLE1_CLASS = {
    "mu1": "B",
    "mu2": "B",
    "B": "B",
    "chi2": "B",
    "p1": "B",
    "G0": "B",
    "G1": "B",
    "chi4": "B",
    "a": "E",
    "rho_g": "E",
    "R0": "P",
    "r0": "P",
    "chihat0": "P",
    "eps0": "P",
    "epsZ": "P",
    "eps1": "P",
}


def table1_class(name):
    """Table 1's class of parameter ``name``: "B", "E", "P" or "not given"."""
    if name not in names():
        raise ParameterError(_unknown_message([name]))
    return TABLE1_CLASS.get(name, "not given")


#: The one table of plausible ranges: name -> (low, high, searched on a log axis?). Searches
#: (``stzlab calibrate``) and fits (``stzlab fit stz``) vary parameters inside these ranges, and
#: ``stzlab params`` flags a set outside them (docs/model.md §10).
#: - r (not given): k_G/k from the apparatus, model.md §2: G/p is 2.75 (chi >= chi4) to 5.4
#:   (chi = 0.18) with Table 1, so r = k_G/k is about 0.6-2.5 over 4-8 MPa; 0.5-2.5 spans that.
#: - r0 (P, the misprint candidate of model.md §9): from below the printed 1.55e-4 to 1e-1.
#: - p1 (B; eq (10), xi0 = p1/p): no measurement bounds it; two decades either side of the printed
#:   2000 Pa, as for the rate scale r0.
#: - other B parameters: about a factor 4-10 around the printed value, inside the admissible range
#:   (mu1 > mu2 > 0 for eq (3), G0 > G1 chi4 for eq (7); chi2, chi4 between the initial 0.18
#:   and chihat0 = 0.3 ± 0.05).
#: - P parameters (not freely adjusted; ranges only for a search that frees them anyway):
#:   a factor ~3 around the printed value; chihat0 below chihatA = 0.33, where eq (C2) degenerates.
PARAMETER_RANGES = {
    "r": (0.5, 2.5, True),
    "r0": (1e-4, 1e-1, True),
    "p1": (100.0, 2e5, True),  # docs/model.md: no measurement bounds xi0 = p1/p; the floor is not lowered for a preset
    "mu1": (0.25, 0.8, False),  # granular friction levels reach 0.7; 0.5 pinned both calibrated presets
    "mu2": (0.02, 0.5, False),  # the glass-bead fits reach 0.25; mu1 - mu2 > 0 bounds it anyway (eq (3))
    "B": (5.0, 100.0, True),
    "chi2": (0.15, 0.3, False),
    "G0": (10.0, 40.0, False),
    "G1": (30.0, 150.0, False),
    "chi4": (0.18, 0.26, False),
    "R0": (0.3, 3.0, True),
    "eps0": (0.5, 5.0, True),
    "epsZ": (0.15, 1.5, True),
    "eps1": (0.1, 1.0, True),
    "chihat0": (0.2, 0.329, False),
}


# --- identifiable directions -------------------------------------------------------------------
#: r enters the model only through G/(1+r) (eq (6); model.md §2): of (r, G0, G1) only the two
#: directions G0/(1+r) and G1/(1+r) are identifiable (docs/model.md §10)
DEGENERATE = ("r", "G0", "G1")


#: P parameters a preset may change without a flag: r0, the misprint candidate (model.md §9)
MISPRINT_CANDIDATES = ("r0",)


_REL = 1e-9


def _differs(a, b):
    return abs(a - b) > _REL * max(abs(b), 1e-300)


def identifiable_changes(params, reference=None):
    """The identifiable directions in which ``params`` differs from ``reference`` (default
    Table 1 with r = 1, model.md §2): a list of (direction, what changed).

    Every parameter outside (r, G0, G1) is one direction (an ingredient switch too: another
    model). r, G0 and G1 are compared in
    (G0/(1+r), G1/(1+r)), the only combinations eq (6) sees: unchanged there is no change (r
    and G0, G1 moved together), a change of one of them, or a pure rescaling of both (r alone),
    is one direction, anything else is two.
    """
    ref = reference if reference is not None else STZParams()
    out = []
    for f in fields(params):
        a, b = getattr(params, f.name), getattr(ref, f.name)
        if f.name in DEGENERATE or (a == b if isinstance(b, str) else not _differs(a, b)):
            continue
        shown = f"{a}" if isinstance(b, str) else f"{a:.4g}"
        out.append((f.name, f"{f.name} = {shown} (Table 1: {b if isinstance(b, str) else f'{b:.4g}'})"))
    g = [getattr(params, n) / (1.0 + params.r) for n in ("G0", "G1")]
    g_ref = [getattr(ref, n) / (1.0 + ref.r) for n in ("G0", "G1")]
    factor = [x / y if y else (1.0 if x == y else math.inf) for x, y in zip(g, g_ref)]
    moved = [abs(f - 1.0) > _REL for f in factor]
    if moved[0] and moved[1] and not _differs(factor[0], factor[1]):
        out.append(("G/(1+r)", f"G0/(1+r) and G1/(1+r) both x {factor[0]:.4g} (one rescaling)"))
    else:
        for name, f, m in zip(("G0/(1+r)", "G1/(1+r)"), factor, moved):
            if m:
                out.append((name, f"{name} x {f:.4g}"))
    return out


def preset_flags(params, reference=None):
    """Why ``params`` is not a parsimonious reading of Table 1: a list of one-line reasons
    (empty when there is none). A set is flagged when it changes an E or P parameter of Table 1
    (r0, the misprint candidate of model.md §9, excepted), leaves a range of PARAMETER_RANGES,
    or moves the degenerate r together with G0 or G1 (only G/(1+r) is identifiable)."""
    ref = reference if reference is not None else STZParams()
    flags = []
    for name, cls in TABLE1_CLASS.items():
        if (
            cls in ("E", "P")
            and name not in MISPRINT_CANDIDATES
            and _differs(getattr(params, name), getattr(ref, name))
        ):
            what = "set by the apparatus" if cls == "E" else "not freely adjusted"
            flags.append(
                f"changes {name} = {getattr(params, name):.4g}, a Table 1 '{cls}' parameter ({what}; "
                f"Table 1: {getattr(ref, name):.4g})"
            )
    for name, (lo, hi, _) in PARAMETER_RANGES.items():
        v = getattr(params, name)
        if not lo <= v <= hi:
            flags.append(f"{name} = {v:.4g} is outside its plausible range [{lo:g}, {hi:g}] (PARAMETER_RANGES)")
    moved_g = [n for n in ("G0", "G1") if _differs(getattr(params, n), getattr(ref, n))]
    if _differs(params.r, ref.r) and moved_g:
        flags.append(
            f"moves r together with {' and '.join(moved_g)}: only G0/(1+r), G1/(1+r) are identifiable "
            "(eq (6)); hold r fixed or change G only"
        )
    return flags


def check_independent(names, what="--vary"):
    """Raise ParameterError when ``names`` (parameters a search or fit varies) move the same
    direction twice: r, G0 and G1 together span only the two directions G0/(1+r), G1/(1+r)."""
    if set(DEGENERATE) <= set(names):
        raise ParameterError(
            f"{what} {', '.join(DEGENERATE)}: r enters eq (6) only through G/(1+r), so these three "
            "span two directions; vary G0 and G1 with r fixed, or r with at most one of them"
        )


def sobol_points(box, n, seed=0):
    """n points ({name: value}) of a scrambled Sobol sequence mapped into ``box`` {name: (low,
    high, log axis?)} (log axes in log space): the global samples of calibration stages and of
    the STZ fit's global stage."""
    from scipy.stats import qmc

    u = qmc.Sobol(d=len(box), scramble=True, seed=seed).random(n)
    return [{name: _from_unit(v, lo, hi, log) for (name, (lo, hi, log)), v in zip(box.items(), row)} for row in u]


def _from_unit(v, lo, hi, log):
    return float(math.exp(math.log(lo) + v * (math.log(hi) - math.log(lo))) if log else lo + v * (hi - lo))


def fit_axes(start, ranges=None):
    """The axes a fit varies, as ``(name, value, vary, min, max, expr)`` tuples for
    ``lmfit.Parameters.add_many`` (this module does not import lmfit): one per parameter of
    ``ranges`` ({name: (lo, hi, log)}, default PARAMETER_RANGES), started at ``start[name]``
    clipped into [lo, hi]. A log-axis parameter is varied as ``log_<name>`` and ``<name>`` is
    the expression ``exp(log_<name>)``, so every parameter reads in its own units and lmfit
    propagates its standard error and correlations to it. Units: those of STZParams."""
    ranges = PARAMETER_RANGES if ranges is None else ranges
    out = []
    for name, (lo, hi, log) in ranges.items():
        v = min(max(start[name], lo), hi)
        if log:
            out.append((f"log_{name}", math.log(v), True, math.log(lo), math.log(hi), None))
            out.append((name, None, False, None, None, f"exp(log_{name})"))
        else:
            out.append((name, v, True, lo, hi, None))
    return out
