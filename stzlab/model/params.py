"""Parameters of the STZ model and of the apparatus, as frozen, validated dataclasses.

Every default names its source: ``Table 1`` and equation numbers refer to Lieou et al.
(2017, JGR); ``model.md §N`` refers to our own documented decisions in ``docs/model.md``.
Values are SI (Pa, m, s, kg) except the dimensionless ratios G0/p and G1/p, which are
stored as Table 1 lists them.
"""

import dataclasses
import math
from dataclasses import dataclass, field, fields

from ..errors import ParameterError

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
