"""Rate-and-state friction (RSF) on a quasi-static spring-slider, as small pure functions.

Friction (Dieterich-Ruina form, one or two state variables)::

    mu = mu0 + a ln(v/v0) + b ln(v0 theta/Dc) + b2 ln(v0 theta2/Dc2)

Evolution laws for each state variable (Dc -> Dc2 for the second one):
  aging (Dieterich)        dtheta/dt = 1 - v theta/Dc
  slip (Ruina)             dtheta/dt = -(v theta/Dc) ln(v theta/Dc)
  prz (Perrin-Rice-Zheng)  dtheta/dt = 1 - (v theta/(2 Dc))^2
Spring (quasi-static): dmu/dt = k (v_lp - v), k [1/m] = friction per metre of load-point
displacement. Slip delta is integrated: ddelta/dt = v.

State y = (mu, psi, psi2, delta) with psi = ln(v0 theta/Dc) (docs/rsf.md §2: psi is O(1)
whatever theta does, theta > 0 is automatic, and v = v0 exp((mu - mu0 - b psi - b2 psi2)/a)
is the exponential of a linear form of the state, so the right-hand side is smooth and the
Jacobian well scaled). With b2 = 0 the second state is frozen (dpsi2/dt = 0).

Kernels are numba ``register_jitable`` scalar functions over the float64 vector ``th``
built by :func:`pack` (same contract as ``model.stz``).
"""

import dataclasses
import math
from dataclasses import dataclass, field, fields

import numpy as np
from numba.extending import register_jitable

from ..errors import ParameterError
from .rsf_laws import LAW_TABLE, LAWS, Law, evolution  # noqa: F401  (rsf.LAW_TABLE, rsf.Law ...)
from .stz import transfer_state

# --- layout of the parameter vector th ------------------------------------------------
A, B, DC, B2, DC2, K, MU0, V0, VLP, LAW, P, XMAX = range(12)
NTH = 12
N_STATE = 4

#: slip rate [m/s] above which the state is unphysical: the quasi-static slider runs away
#: (k below the critical stiffness (b - a)/Dc) and inertia would matter, docs/rsf.md §3
RATE_LIMIT = 10.0
#: the event level sits this fraction above v_lp: a slider relaxed onto v_lp to rounding
#: precision would otherwise flicker across the level and break scipy's event root
#: finder (brentq sign check on the dense output), docs/rsf.md §3
EVENT_OFFSET = 1e-9
#: exponent cap inside the kernels so that exp never overflows before the guard stops
_EXP_CAP = 700.0


def _p(default, unit, description):
    return field(default=default, metadata={"unit": unit, "description": description})


@dataclass(frozen=True)
class RSFParams:
    """Rate-and-state parameters of a spring-slider, SI units.

    Parameters
    ----------
    a, b : float
        Direct and evolution effects [-].
    Dc : float
        Critical slip distance [m].
    k : float
        Stiffness, friction per metre of load-point displacement [1/m] (lab: /µm at the
        CLI/JSON edge).
    mu0 : float
        Friction at steady sliding at v0 [-].
    v0 : float
        Reference velocity [m/s].
    law : {'aging', 'slip', 'prz'}
        State evolution law, a name in ``LAW_TABLE``.
    b2, Dc2 : float
        Second state variable (b2 = 0 disables it) [-], [m].
    mu_init, theta_init, theta2_init : float or None
        Initial state [-], [s], [s] (None: steady sliding at the first segment's load-point
        velocity).
    """

    a: float = _p(0.01, "", "direct effect")
    b: float = _p(0.015, "", "evolution effect")
    Dc: float = _p(10e-6, "m", "critical slip distance")
    k: float = _p(1.6e3, "1/m", "stiffness, friction per metre of load-point displacement (1.6e-3 /µm)")
    mu0: float = _p(0.6, "", "steady-state friction at v0")
    v0: float = _p(1e-6, "m/s", "reference velocity")
    law: str = _p("aging", "", "state evolution law: aging, slip or prz")
    b2: float = _p(0.0, "", "evolution effect of the second state variable (0 = one state)")
    Dc2: float = _p(0.0, "m", "critical slip distance of the second state variable")
    mu_init: float = _p(None, "", "initial friction (None: from the initial state at the first velocity)")
    theta_init: float = _p(None, "s", "initial state theta (None: steady state at the first velocity)")
    theta2_init: float = _p(None, "s", "initial second state (None: steady state at the first velocity)")

    def __post_init__(self):
        problems = validate(self)
        if problems:
            raise ParameterError("invalid rate-and-state parameters: " + "; ".join(problems))

    def replace(self, **changes):
        """A copy with some fields changed (validated)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ParameterError(
                f"unknown rate-and-state parameter(s) {', '.join(unknown)}; "
                f"known: {', '.join(f.name for f in fields(self))}"
            )
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        """{name: value} in SI."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


_OPTIONAL = ("mu_init", "theta_init", "theta2_init")


def validate(p):
    """List of every problem with an RSF parameter set (empty when it is usable)."""
    problems = []
    if p.law not in LAWS:
        problems.append(f"law={p.law!r} is not one of {', '.join(LAWS)}")
    for f in fields(p):
        if f.name == "law":
            continue
        value = getattr(p, f.name)
        if value is None and f.name in _OPTIONAL:
            continue
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            problems.append(f"{f.name}={value!r} must be a finite number")
    if problems:
        return problems
    problems += [f"{n}={getattr(p, n)} must be > 0" for n in ("a", "Dc", "k", "v0") if not getattr(p, n) > 0]
    if p.b2 != 0 and not p.Dc2 > 0:
        problems.append(f"Dc2={p.Dc2} must be > 0 when the second state is used (b2={p.b2})")
    for n in ("theta_init", "theta2_init"):
        if getattr(p, n) is not None and not getattr(p, n) > 0:
            problems.append(f"{n}={getattr(p, n)} s must be > 0")
    return problems


def pack(params, normal_stress, velocity):
    """The parameter vector ``th`` for one loading segment.

    params: RSFParams; normal_stress [Pa] (only reported, RSF friction does not depend on
    it here); velocity: load-point velocity v_lp [m/s].
    """
    th = np.zeros(NTH)
    th[A], th[B], th[DC] = params.a, params.b, params.Dc
    th[B2] = params.b2
    th[DC2] = params.Dc2 if params.b2 != 0 else params.Dc
    th[K], th[MU0], th[V0] = params.k, params.mu0, params.v0
    th[VLP] = velocity
    th[LAW] = LAW_TABLE[params.law].code
    th[P] = normal_stress
    th[XMAX] = math.log(RATE_LIMIT / params.v0)
    return th


# --- kernels ---------------------------------------------------------------------------
@register_jitable
def log_rate(y, th):
    """x = ln(v/v0) = (mu - mu0 - b psi - b2 psi2)/a."""
    return (y[0] - th[MU0] - th[B] * y[1] - th[B2] * y[2]) / th[A]


@register_jitable
def _rate(x, th):
    return th[V0] * math.exp(min(x, _EXP_CAP))


@register_jitable
def rhs(t, y, th, out):
    """dy/dt for y = (mu, psi, psi2, delta)."""
    x = log_rate(y, th)
    v = _rate(x, th)
    out[0] = th[K] * (th[VLP] - v)
    out[1] = evolution(th[LAW], v, x, y[1], th[DC], th[V0])[0]
    out[2] = evolution(th[LAW], v, x, y[2], th[DC2], th[V0])[0] if th[B2] != 0.0 else 0.0
    out[3] = v


@register_jitable
def jac(t, y, th, out):
    """Analytic Jacobian d(dy/dt)/dy of :func:`rhs` (4 x 4); docs/rsf.md §3."""
    x = log_rate(y, th)
    v = _rate(x, th)
    for i in range(4):
        for j in range(4):
            out[i, j] = 0.0
    # dv/d(mu, psi, psi2)
    v_mu = v / th[A]
    v_z0, v_z1, v_z2 = v_mu, -th[B] * v_mu, -th[B2] * v_mu
    out[0, 0], out[0, 1], out[0, 2] = -th[K] * v_z0, -th[K] * v_z1, -th[K] * v_z2
    out[3, 0], out[3, 1], out[3, 2] = v_z0, v_z1, v_z2
    f, f_v, f_psi = evolution(th[LAW], v, x, y[1], th[DC], th[V0])
    out[1, 0], out[1, 1], out[1, 2] = f_v * v_z0, f_v * v_z1 + f_psi, f_v * v_z2
    if th[B2] != 0.0:
        f, f_v, f_psi = evolution(th[LAW], v, x, y[2], th[DC2], th[V0])
        out[2, 0], out[2, 1], out[2, 2] = f_v * v_z0, f_v * v_z1, f_v * v_z2 + f_psi


@register_jitable
def event(t, y, th):
    """Slip rate minus the load-point velocity [m/s] (level raised by EVENT_OFFSET)."""
    return _rate(log_rate(y, th), th) - th[VLP] * (1.0 + EVENT_OFFSET)


@register_jitable
def guard(t, y, th):
    """0 if physical; 1 if v exceeds RATE_LIMIT (ln(v/v0) > th[XMAX]: runaway) or the state is not finite."""
    x = log_rate(y, th)
    if not x <= th[XMAX]:
        return 1
    return 0


# --- Python-side helpers -----------------------------------------------------------------
def slip_rate(y, th):
    """Slip rate v [m/s] at state y."""
    return float(_rate(log_rate(y, th), th))


def imposed_velocity(th):
    """Load-point velocity v_lp [m/s] of the segment."""
    return th[VLP]


def steady_psi(law, v, v0):
    """psi = ln(v0 theta_ss/Dc) at steady sliding at v [m/s]: theta_ss = Dc/v (aging, slip),
    2 Dc/v (prz)."""
    return math.log(v0 / v) + LAW_TABLE[law].steady_log_theta


def steady_friction(params, v):
    """Steady-state friction at slip rate v [m/s]: mu0 + (a - b - b2) ln(v/v0) (+ (b + b2) ln 2
    for prz, whose theta_ss is 2 Dc/v)."""
    psi = steady_psi(params.law, v, params.v0)
    return params.mu0 + params.a * math.log(v / params.v0) + (params.b + params.b2) * psi


def initial_state(params, loading):
    """(mu, psi, psi2, delta = 0): given values, or steady sliding at the first velocity."""
    v1 = loading.segments[0].velocity_si
    missing = [
        n for n in ("theta_init", "theta2_init") if getattr(params, n) is None and (n == "theta_init" or params.b2 != 0)
    ]
    if params.mu_init is None:
        missing.append("mu_init")
    if v1 <= 0 and missing:
        raise ParameterError(
            f"the loading starts with a hold (v = 0): give {', '.join(missing)} explicitly "
            "(steady sliding is undefined at v = 0)"
        )

    def psi_of(theta, dc):
        return steady_psi(params.law, v1, params.v0) if theta is None else math.log(params.v0 * theta / dc)

    psi = psi_of(params.theta_init, params.Dc)
    psi2 = psi_of(params.theta2_init, params.Dc2) if params.b2 != 0 else 0.0
    if params.mu_init is None:
        mu = params.mu0 + params.a * math.log(v1 / params.v0) + params.b * psi + params.b2 * psi2
    else:
        mu = params.mu_init
    return np.array([mu, psi, psi2, 0.0])


def table(sim):
    """Canonical output columns {name: array} of an RSF Simulation, lab units (``theta2``
    [s] only with a second state variable)."""
    from .. import units

    p = sim.params
    y = sim.y
    cols = {
        "time": sim.t,
        "mu": y[:, 0],
        "slip_rate": units.m_per_s_to_um_per_s(sim.rate),
        "theta": p.Dc / p.v0 * np.exp(y[:, 1]),
        "lp_disp": units.m_to_um(sim.lp_disp_si),
        "slip": units.m_to_um(y[:, 3]),
        "normal_stress": units.pa_to_mpa(sim.normal_stress_si),
        "shear_stress": units.pa_to_mpa(y[:, 0] * sim.normal_stress_si),
    }
    if p.b2 != 0:
        cols["theta2"] = p.Dc2 / p.v0 * np.exp(y[:, 2])
    return cols


def _spec():
    from .spec import ModelSpec

    return ModelSpec(
        name="rsf",
        model_id=1,
        state_names=("mu", "psi", "psi2", "delta"),
        pack=pack,
        rhs=rhs,
        jac=jac,
        event=event,
        guard=guard,
        rate=slip_rate,
        imposed=imposed_velocity,
        initial_state=initial_state,
        transfer=transfer_state,
        atol_scale=np.array([1e-4, 1e-3, 1e-3, 1e-9]),
        table=table,
        guard_message=f"the slip rate exceeds {RATE_LIMIT:g} m/s: the quasi-static slider runs away "
        "(is k below the critical stiffness (b - a)/Dc?)",
    )


SPEC = _spec()
