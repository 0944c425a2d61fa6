"""Parameters of the STZ model and of the apparatus, as frozen, validated dataclasses.

Every default names its source: ``Table 1`` and equation numbers refer to Lieou et al.
(2017, JGR); ``model.md §N`` refers to our own documented decisions in ``docs/model.md``.
Values are SI (Pa, m, s, kg) except the dimensionless ratios G0/p and G1/p, which are
stored as Table 1 lists them.
"""

import dataclasses
import json
import math
import pathlib
from dataclasses import dataclass, field, fields

from ..errors import ParameterError

PRESET_DIR = pathlib.Path(__file__).resolve().parents[1] / "presets"

#: allowed values of the ingredient switches (string-valued parameters)
INGREDIENTS = {
    "mu0_law": ("eq3", "constant"),
    "G_law": ("eq7", "constant"),
    "xi_law": ("eq10", "off"),
    "chihat_law": ("appC", "constant"),
}


def _p(default, unit, source, description):
    return field(default=default, metadata={"unit": unit, "source": source, "description": description})


@dataclass(frozen=True)
class STZParams:
    """STZ constitutive parameters, apparatus ratio, geometry, ingredients and initial state.

    Symbols follow the paper (Table 1, eqs (2)-(10), (18), Appendices A and C).

    Parameters
    ----------
    **fields
        One keyword per symbol, SI units; each field's metadata holds its unit, source and
        description (``dataclasses.fields(STZParams)``), the defaults are Table 1 as
        printed. All bad values are reported at once (ParameterError).
    """

    # eq (3): chi-dependent minimum flow stress mu0 = mu1 + mu2 tanh(B (chi - chi2))
    mu1: float = _p(0.35, "", "Table 1", "yield stress parameter, eq (3)")
    mu2: float = _p(0.2, "", "Table 1", "yield stress parameter, eq (3)")
    B: float = _p(25.0, "", "Table 1", "yield stress parameter, eq (3)")
    chi2: float = _p(0.2, "", "Table 1", "yield stress parameter, eq (3)")
    mu0: float = _p(0.35, "", "model.md §3 (= mu1)", "constant mu0, used only with mu0_law=constant")
    # inertial time tau = a sqrt(rho_g / p), eq (2)
    a: float = _p(1.0e-4, "m", "Table 1", "grain size")
    rho_g: float = _p(2600.0, "kg/m^3", "Table 1", "grain material density")
    R0: float = _p(1.0, "", "Table 1", "characteristic STZ transition rate, eq (2)")
    # eq (10): xi = xi0 tanh((tau_f gdot_pl)^2), xi0 = p1/p, tau_f = r0 sqrt(p)
    p1: float = _p(2.0e3, "Pa", "Table 1", "reference pressure of the frictional noise strength xi0 = p1/p")
    r0: float = _p(1.55e-4, "s^2 m^1/2 kg^-1/2", "Table 1", "frictional time-scale parameter, tau_f = r0 sqrt(p)")
    # eq (7): G/p = G0 - G1 min(chi, chi4)
    G0: float = _p(21.6475, "", "Table 1", "aggregate shear modulus parameter G0/p, eq (7)")
    G1: float = _p(90.0, "", "Table 1", "aggregate shear modulus parameter G1/p, eq (7)")
    chi4: float = _p(0.21, "", "Table 1", "aggregate shear modulus parameter, eq (7)")
    # Appendix C: steady-state compactivity chi_hat(q)
    chihat0: float = _p(0.3, "", "Table 1, eq (C2)", "steady-state compactivity as q -> 0")
    chihat1: float = _p(0.02, "", "Appendix C", "eq (C2) coefficient")
    chihatA: float = _p(0.33, "", "Appendix C", "eq (C2) coefficient")
    A: float = _p(2.0, "", "Appendix C", "eq (C1) Vogel-Fulcher coefficient")
    q0: float = _p(2.0, "", "Appendix C", "critical dimensionless shear rate of eq (C1)")
    # eq (2), (9)
    eps0: float = _p(1.5, "", "Table 1", "plastic core volume per STZ, in grain volumes")
    epsZ: float = _p(0.5, "", "Table 1", "excess volume per STZ, in grain volumes")
    eps1: float = _p(0.3, "", "Table 1", "effective volume expansion coefficient, eq (9)")
    rho: float = _p(
        0.0,
        "",
        "eq (A10); 0 = eq (A11), paper",
        "rate of STZ relocation without shear, per STZ time scale; plausible 1e-10 to 3e-9 "
        "(gives Figs 2-3, preset table1-rho; docs/reproduction.md)",
    )
    # apparatus and geometry
    r: float = _p(1.0, "", "model.md §2", "stiffness ratio r = k_G / k, eqs (5)-(6)")
    h: float = _p(500.0e-6, "m", "Section 4 text", "shear-zone thickness, gdot = v / h")
    h0: float = _p(4.79e-3, "m", "eq (18) text", "layer thickness at chi = 0, h = h0 + h1 chi")
    h1: float = _p(1.0e-3, "m", "eq (18) text", "layer thickness per unit compactivity")
    # initial state
    mu_init: float = _p(0.001, "", "Section 4 text", "initial friction coefficient")
    chi_init: float = _p(0.18, "", "Section 4 text", "initial compactivity")
    # ingredient switches: the model computes only what these select
    mu0_law: str = _p("eq3", "", "model.md §3", "mu0: 'eq3' (chi-dependent) or 'constant' (= mu0)")
    G_law: str = _p("eq7", "", "model.md §3", "G: 'eq7' (chi-dependent) or 'constant' (G/p = G0)")
    xi_law: str = _p("eq10", "", "model.md §3", "frictional noise: 'eq10' or 'off'")
    chihat_law: str = _p(
        "appC", "", "model.md §3", "chi_hat: 'appC' (Appendix C, rate-dependent) or 'constant' (= chihat0)"
    )

    def __post_init__(self):
        problems = validate(self)
        if problems:
            raise ParameterError("invalid STZ parameters: " + "; ".join(problems))

    def replace(self, **changes):
        """A copy with some fields changed (validated)."""
        unknown = sorted(set(changes) - set(names()))
        if unknown:
            raise ParameterError(_unknown_message(unknown))
        return dataclasses.replace(self, **{k: _coerce(k, v) for k, v in changes.items()})

    def to_dict(self):
        """{symbol: value} in SI, loadable again by :func:`load_params`."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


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


def names():
    """All parameter symbols, in Table order."""
    return [f.name for f in fields(STZParams)]


def info():
    """[(symbol, default, unit, source, description)] for every parameter."""
    return [
        (f.name, f.default, f.metadata["unit"], f.metadata["source"], f.metadata["description"])
        for f in fields(STZParams)
    ]


_POSITIVE = ("a", "rho_g", "R0", "eps0", "epsZ", "eps1", "h", "chihat0", "chihat1", "A", "q0", "chi_init", "chi4")
_NONNEGATIVE = ("r", "p1", "r0", "rho", "B", "h1")


def validate(p):
    """List of every problem with a parameter set (empty when it is physical)."""
    problems = []
    for name in INGREDIENTS:
        value = getattr(p, name)
        if value not in INGREDIENTS[name]:
            problems.append(f"{name}={value!r} is not one of {', '.join(INGREDIENTS[name])}")
    for f in fields(p):
        if f.name in INGREDIENTS:
            continue
        value = getattr(p, f.name)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            problems.append(f"{f.name}={value!r} must be a finite number")
    if problems:
        return problems
    problems += [f"{n}={getattr(p, n)} must be > 0" for n in _POSITIVE if not getattr(p, n) > 0]
    problems += [f"{n}={getattr(p, n)} must be >= 0" for n in _NONNEGATIVE if not getattr(p, n) >= 0]
    if not p.chihatA > p.chihat0:
        problems.append(f"chihatA={p.chihatA} must exceed chihat0={p.chihat0} (eq (C2))")
    if p.mu0_law == "eq3" and not p.mu1 - abs(p.mu2) > 0:
        problems.append(f"mu1 - |mu2| = {p.mu1 - abs(p.mu2):g} must be > 0 so that mu0(chi) > 0 (eq (3))")
    if p.mu0_law == "constant" and not p.mu0 > 0:
        problems.append(f"mu0={p.mu0} must be > 0")
    if p.G_law == "eq7" and not min(p.G0, p.G0 - p.G1 * p.chi4) > 0:
        problems.append(f"G0 - G1*chi4 = {p.G0 - p.G1 * p.chi4:g} must be > 0 so that G(chi) > 0 (eq (7))")
    if p.G_law == "constant" and not p.G0 > 0:
        problems.append(f"G0={p.G0} must be > 0")
    if not abs(p.mu_init) < 10:
        problems.append(f"mu_init={p.mu_init} is unphysical (|mu_init| must be < 10)")
    return problems


def _unknown_message(unknown):
    return f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(names())}"


def _coerce(name, value):
    """Parse a CLI/JSON value for parameter ``name`` (numbers for numeric fields)."""
    if name in INGREDIENTS:
        return str(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            raise ParameterError(f"parameter {name}={value!r} is not a number") from None
    if isinstance(value, bool):
        raise ParameterError(f"parameter {name}={value!r} is not a number")
    return float(value) if isinstance(value, (int, float)) else value


def presets():
    """Names of the bundled parameter presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.json"))


def is_preset(spec):
    """True when ``spec`` names a preset (``stzlab/presets/<spec>.json``); a preset name wins
    over a file of the same name, in :func:`load_params` and at the CLI."""
    return isinstance(spec, str) and "/" not in spec and (PRESET_DIR / f"{spec}.json").is_file()


def load_params(spec=None, overrides=None):
    """STZ parameters from a preset name or a JSON file of {symbol: value} (SI), plus overrides.

    Parameters
    ----------
    spec : str or path, optional
        A preset name (``presets()``: files in ``stzlab/presets``) or a JSON file. None
        means Table 1 as printed (the dataclass defaults). Keys starting with ``_`` in a
        JSON file are comments.
    overrides : dict, optional
        {symbol: value} (SI) applied on top.

    Returns
    -------
    STZParams
        The validated parameters.

    Raises
    ------
    ParameterError
        No such preset or file, unknown symbols (all listed at once) or invalid values.
    """
    values = {}
    if spec is not None:
        path = PRESET_DIR / f"{spec}.json"
        if not is_preset(spec):
            path = pathlib.Path(spec)
            if not path.exists():
                raise ParameterError(f"no preset or file {spec!r}; presets: {', '.join(presets())}")
        try:
            values = json.loads(path.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            raise ParameterError(
                f"{path}: not a parameter file (not UTF-8 text); expected JSON {{symbol: value}}"
            ) from None
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        if not isinstance(values, dict):
            raise ParameterError(f"{path}: expected a JSON object {{symbol: value}}")
        values = {k: v for k, v in values.items() if not k.startswith("_")}
    values.update(overrides or {})
    unknown = sorted(set(values) - set(names()))
    if unknown:
        raise ParameterError(_unknown_message(unknown))
    return STZParams(**{k: _coerce(k, v) for k, v in values.items()})


def parse_assignments(items, option="--param", example="r0=1.55e-3", unique=False):
    """['NAME=VALUE', ...] -> {NAME: VALUE} (values parsed later against the field type).

    option, example: how messages name the option; unique: a NAME given twice is an error
    (otherwise the last one wins)."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"{option} {item!r}: expected NAME=VALUE, e.g. {option} {example}")
        if unique and name.strip() in out:
            raise ParameterError(f"{option} {name.strip()} is given twice; give all its values in one {option}")
        out[name.strip()] = value.strip()
    return out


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
