"""The STZ constitutive law of Lieou et al. (2017) as small pure functions.

State y = (mu, chi, s_pl): friction mu = shear/normal stress [-], compactivity chi [-],
plastic slip across the shear zone s_pl [m] (an integrated state, ds_pl/dt = h gdot_pl).

Equations -> functions (see docs/model.md):
  eq (2)                  plastic_rate            gdot_pl = 4 eps0 R0/tau e^{-1/chi} (T - m_eq)
  T(mu,chi), eq (2)/(A5)  stz_bias                T = tanh(eps0 mu / (epsZ chi))
  eq (A10), (A11)         orientation_gap         T - m_eq, general rho >= 0, stable forms
  eq (3)                  flow_stress_mu0         mu0(chi) = mu1 + mu2 tanh(B (chi - chi2)) or constant
  eq (6), (7)             shear_modulus_ratio     G/p = G0 - G1 min(chi, chi4) or constant
  eq (9), (A9), (B3)      rhs (chi row)           eps1 chidot = mu gdot_pl (1 - chi/chi_hat) - 2 eps0 mu0 e^{-1/chi}/tau xi chi/chi_hat
  eq (10)                 frictional_noise        xi = xi0 tanh((tau_f gdot_pl)^2)
  Appendix C              chihat.inverse_chihat   1/chi_hat(q), q = tau |gdot_pl|
  eq (18)                 layer_thickness         h = h0 + h1 chi

Everything is numba ``register_jitable``: the same source runs as pure Python (scipy
solvers, tests) and compiled inside the fast integrator. All arguments are SI floats; the
per-segment constants travel in a float64 vector ``th`` built by :func:`pack`.
"""

import math

import numpy as np
from numba.extending import register_jitable

from .chihat import inverse_chihat

# --- layout of the parameter vector th ------------------------------------------------
P, GDOT, TAU, TAUF, XI0 = 0, 1, 2, 3, 4
MU1, MU2, BB, CHI2, MU0C = 5, 6, 7, 8, 9
R0, G0, G1, CHI4 = 10, 11, 12, 13
CHIHAT0, CHIHAT1, CHIHATA, AA, Q0 = 14, 15, 16, 17, 18
EPS0, EPSZ, EPS1, RHO, RR, HH = 19, 20, 21, 22, 23, 24
MU0_LAW, G_LAW, XI_LAW, MU_MAX, CHIHAT_LAW = 25, 26, 27, 28, 29
NTH = 30
N_STATE = 3

#: |mu| above which the state is declared unphysical (the layer never yields), model.md §6
MU_LIMIT = 10.0


def pack(params, normal_stress, velocity):
    """The parameter vector ``th`` for one loading segment.

    params: STZParams; normal_stress: p [Pa]; velocity: load-point velocity [m/s].
    Derived per segment: imposed shear rate v/h [1/s], inertial time tau = a sqrt(rho_g/p) [s],
    frictional time tau_f = r0 sqrt(p) [s] and xi0 = p1/p (eq (10)).
    """
    th = np.zeros(NTH)
    p = float(normal_stress)
    th[P] = p
    th[GDOT] = velocity / params.h
    th[TAU] = params.a * math.sqrt(params.rho_g / p)
    th[TAUF] = params.r0 * math.sqrt(p)
    th[XI0] = params.p1 / p
    th[MU1], th[MU2], th[BB], th[CHI2], th[MU0C] = params.mu1, params.mu2, params.B, params.chi2, params.mu0
    th[R0], th[G0], th[G1], th[CHI4] = params.R0, params.G0, params.G1, params.chi4
    th[CHIHAT0], th[CHIHAT1], th[CHIHATA] = params.chihat0, params.chihat1, params.chihatA
    th[AA], th[Q0] = params.A, params.q0
    th[EPS0], th[EPSZ], th[EPS1] = params.eps0, params.epsZ, params.eps1
    th[RHO], th[RR], th[HH] = params.rho, params.r, params.h
    th[MU0_LAW] = 0.0 if params.mu0_law == "eq3" else 1.0
    th[G_LAW] = 0.0 if params.G_law == "eq7" else 1.0
    th[XI_LAW] = 0.0 if params.xi_law == "eq10" else 1.0
    th[MU_MAX] = MU_LIMIT
    th[CHIHAT_LAW] = 0.0 if params.chihat_law == "appC" else 1.0
    return th


# --- stable elementary functions ---------------------------------------------------------
@register_jitable
def stz_density(chi):
    """e^{-1/chi} (half the STZ density Lambda = 2 e^{-1/chi}); 0 for chi <= 0 or on underflow."""
    if chi <= 0.0:
        return 0.0
    x = 1.0 / chi
    if x > 745.0:
        return 0.0
    return math.exp(-x)


@register_jitable
def sech2(z):
    """sech^2(z) without overflow: 4 e^{-2|z|} / (1 + e^{-2|z|})^2."""
    e = math.exp(-2.0 * abs(z))
    return 4.0 * e / ((1.0 + e) * (1.0 + e))


@register_jitable
def tanhc(u):
    """tanh(u)/u, = 1 at u = 0."""
    if abs(u) < 1e-6:
        return 1.0 - u * u / 3.0
    return math.tanh(u) / u


# --- constitutive ingredients ------------------------------------------------------------
@register_jitable
def stz_bias(mu, chi, eps0, epsZ):
    """T = tanh(eps0 mu / (epsZ chi)) and its partials (dT/dmu, dT/dchi), eq (2)."""
    if chi <= 0.0:
        return (1.0 if mu > 0 else (-1.0 if mu < 0 else 0.0)), 0.0, 0.0
    k = eps0 / (epsZ * chi)
    z = k * mu
    s2 = sech2(z)
    return math.tanh(z), s2 * k, -s2 * z / chi


@register_jitable
def flow_stress_mu0(chi, th):
    """mu0 and d mu0/d chi: eq (3) (mu0_law=eq3) or the constant th[MU0C]."""
    if th[MU0_LAW] != 0.0:
        return th[MU0C], 0.0
    u = th[BB] * (chi - th[CHI2])
    return th[MU1] + th[MU2] * math.tanh(u), th[MU2] * th[BB] * sech2(u)


@register_jitable
def shear_modulus_ratio(chi, th):
    """G/p and d(G/p)/d chi: eq (7) (G_law=eq7) or the constant G0."""
    if th[G_LAW] != 0.0:
        return th[G0], 0.0
    if chi < th[CHI4]:
        return th[G0] - th[G1] * chi, -th[G1]
    return th[G0] - th[G1] * th[CHI4], 0.0


@register_jitable
def orientation_gap(mu, T, mu0, rho, R0):
    """D = T - m_eq (eqs (A10)-(A11)) and its partials (dD/dT, dD/dmu, dD/dmu0).

    rho = 0: m_eq = T below the yield surface x = mu T/mu0 < 1 (D = 0), mu0/mu above it.
    rho > 0: m_eq is the small root of the quadratic (A10), written 2T/(b + sqrt(b^2 - 4x))
    with b = 1 + x + rho/(2 R0); D = T (b + sq - 2)/(b + sq), with b + sq - 2 evaluated
    without cancellation. Odd in mu, so negative stresses are handled symmetrically.
    """
    x = mu * T / mu0
    if rho == 0.0:
        if x < 1.0:
            return 0.0, 0.0, 0.0, 0.0
        return T - mu0 / mu, 1.0, mu0 / (mu * mu), -1.0 / mu
    c = rho / (2.0 * R0)
    b = 1.0 + x + c
    sq = math.sqrt((1.0 - x) ** 2 + c * c + 2.0 * c * (1.0 + x))
    w = 1.0 - x - c
    num = 4.0 * c / (sq + w) if w > 0.0 else sq - w  # = b + sq - 2
    den = b + sq
    D = T * num / den
    dm_dT = 2.0 / den
    dm_dx = -2.0 * T * (1.0 + (b - 2.0) / sq) / (den * den)
    x_T, x_mu, x_mu0 = mu / mu0, T / mu0, -x / mu0
    return D, 1.0 - dm_dT - dm_dx * x_T, -dm_dx * x_mu, -dm_dx * x_mu0


@register_jitable
def plastic_rate(mu, chi, th):
    """gdot_pl [1/s] (eq (2)) and its partials, plus the pieces the chi equation reuses.

    Returns (g, g_mu, g_chi, mu0, dmu0_dchi, Lh) with Lh = e^{-1/chi}.
    """
    Lh = stz_density(chi)
    mu0, dmu0 = flow_stress_mu0(chi, th)
    if Lh == 0.0:
        return 0.0, 0.0, 0.0, mu0, dmu0, 0.0
    T, T_mu, T_chi = stz_bias(mu, chi, th[EPS0], th[EPSZ])
    D, D_T, D_mu, D_mu0 = orientation_gap(mu, T, mu0, th[RHO], th[R0])
    k = 4.0 * th[EPS0] * th[R0] / th[TAU] * Lh
    g = k * D
    g_mu = k * (D_T * T_mu + D_mu)
    g_chi = k * (D / (chi * chi) + D_T * T_chi + D_mu0 * dmu0)
    return g, g_mu, g_chi, mu0, dmu0, Lh


@register_jitable
def frictional_noise(g, th):
    """xi (eq (10)), d xi/d gdot_pl, and xi/gdot_pl (finite at gdot_pl = 0)."""
    if th[XI_LAW] != 0.0:
        return 0.0, 0.0, 0.0
    tf = th[TAUF]
    u = (tf * g) ** 2
    xi = th[XI0] * math.tanh(u)
    return xi, th[XI0] * sech2(u) * 2.0 * tf * tf * g, th[XI0] * tf * tf * g * tanhc(u)


@register_jitable
def _inv_chihat_of_rate(g, th):
    """1/chi_hat and d(1/chi_hat)/d ln q: Appendix C (chihat_law=appC) or the constant chihat0."""
    if th[CHIHAT_LAW] != 0.0:
        return 1.0 / th[CHIHAT0], 0.0
    q = th[TAU] * abs(g)
    log_q = math.log(q) if q > 0.0 else -math.inf
    return inverse_chihat(log_q, th[CHIHAT0], th[CHIHAT1], th[CHIHATA], th[AA], th[Q0])


@register_jitable
def rhs(t, y, th, out):
    """dy/dt for y = (mu, chi, s_pl): eqs (6), (9) and ds_pl/dt = h gdot_pl."""
    mu, chi = y[0], y[1]
    g, g_mu, g_chi, mu0, dmu0, Lh = plastic_rate(mu, chi, th)
    Gp, dGp = shear_modulus_ratio(chi, th)
    out[0] = Gp / (1.0 + th[RR]) * (th[GDOT] - g)
    if g == 0.0:
        out[1] = 0.0
    else:
        ic, ic_lq = _inv_chihat_of_rate(g, th)
        xi, xi_g, xi_over_g = frictional_noise(g, th)
        kx = 2.0 * th[EPS0] * mu0 * Lh / th[TAU]
        out[1] = (mu * g * (1.0 - chi * ic) - kx * xi * chi * ic) / th[EPS1]
    out[2] = th[HH] * g


@register_jitable
def jac(t, y, th, out):
    """Analytic Jacobian d(dy/dt)/dy of :func:`rhs` (3 x 3), see docs/model.md §5."""
    mu, chi = y[0], y[1]
    g, g_mu, g_chi, mu0, dmu0, Lh = plastic_rate(mu, chi, th)
    Gp, dGp = shear_modulus_ratio(chi, th)
    s = 1.0 / (1.0 + th[RR])
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    out[0, 0] = -Gp * s * g_mu
    out[0, 1] = dGp * s * (th[GDOT] - g) - Gp * s * g_chi
    out[2, 0] = th[HH] * g_mu
    out[2, 1] = th[HH] * g_chi
    if g == 0.0:
        return
    ic, ic_lq = _inv_chihat_of_rate(g, th)
    xi, xi_g, xi_over_g = frictional_noise(g, th)
    kx = 2.0 * th[EPS0] * mu0 * Lh / th[TAU]
    kx_chi = 2.0 * th[EPS0] / th[TAU] * (dmu0 * Lh + mu0 * Lh / (chi * chi))
    W = mu * g
    # work term mu g (1 - chi ic), with d ic/d g = ic_lq / g folded in to stay finite
    t1_mu = (g + mu * g_mu) * (1.0 - chi * ic) - mu * chi * ic_lq * g_mu
    t1_chi = mu * g_chi * (1.0 - chi * ic) - W * ic - mu * chi * ic_lq * g_chi
    # dissipation term kx xi chi ic
    dxi = xi_g * ic + xi_over_g * ic_lq  # d(xi ic)/d g
    t2_mu = kx * chi * dxi * g_mu
    t2_chi = kx_chi * xi * chi * ic + kx * (xi * ic + chi * dxi * g_chi)
    out[1, 0] = (t1_mu - t2_mu) / th[EPS1]
    out[1, 1] = (t1_chi - t2_chi) / th[EPS1]


@register_jitable
def event(t, y, th):
    """Event function gdot_pl - imposed rate: slip onset at up-crossings, end at down-crossings."""
    g = plastic_rate(y[0], y[1], th)[0]
    return g - th[GDOT]


@register_jitable
def guard(t, y, th):
    """0 if the state is physical; 1 if |mu| exceeds th[MU_MAX]; 2 if chi <= 0 (model.md §6)."""
    if not abs(y[0]) <= th[MU_MAX]:
        return 1
    if not y[1] > 0.0:
        return 2
    return 0


def imposed_rate(th):
    """Imposed shear rate v/h [1/s] of the segment."""
    return th[GDOT]


def gdot_pl(y, th):
    """Plastic shear rate [1/s] at state y."""
    return plastic_rate(y[0], y[1], th)[0]


def initial_state(params, loading=None):
    """(mu_init, chi_init, s_pl = 0)."""
    return np.array([params.mu_init, params.chi_init, 0.0])


def transfer_state(y, p_old, p_new):
    """State after a normal-stress step p_old -> p_new [Pa]: shear stress continuous
    (mu scaled by p_old/p_new), chi and s_pl continuous (model.md §4)."""
    y = np.array(y, dtype=float)
    y[0] *= p_old / p_new
    return y


def table(sim):
    """Canonical output columns {name: array} of an STZ Simulation, lab units."""
    from .. import units

    p = sim.params
    mu, chi, s_pl = sim.y[:, 0], sim.y[:, 1], sim.y[:, 2]
    return {
        "time": sim.t,
        "mu": mu,
        "chi": chi,
        "gdot_pl": sim.rate,
        "shear_stress": units.pa_to_mpa(mu * sim.normal_stress_si),
        "normal_stress": units.pa_to_mpa(sim.normal_stress_si),
        "lp_disp": units.m_to_um(sim.lp_disp_si),
        "layer_thickness": units.m_to_um(layer_thickness(chi, p.h0, p.h1)),
        "slip": units.m_to_um(s_pl),
    }


def layer_thickness(chi, h0, h1):
    """Eq (18): layer thickness h = h0 + h1 chi [m]."""
    return h0 + h1 * chi


def _spec():
    from .spec import ModelSpec

    return ModelSpec(
        name="stz",
        model_id=0,
        state_names=("mu", "chi", "s_pl"),
        pack=pack,
        rhs=rhs,
        jac=jac,
        event=event,
        guard=guard,
        rate=gdot_pl,
        imposed=imposed_rate,
        initial_state=initial_state,
        transfer=transfer_state,
        atol_scale=np.array([1e-3, 1e-3, 1e-9]),
        table=table,
        guard_message="the state left the physical range (|mu| > 10 or chi <= 0): the layer does not yield "
        "(plastic rate ~0); is chi_init too small?",
    )


SPEC = _spec()
