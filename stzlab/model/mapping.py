"""STZ -> rate-and-state mapping at a steady state: A, A - B and L (eqs (11)-(17)).

Exact values follow the definitions (11)-(13) by numerical derivatives of the STZ kernels
around the algebraic steady state (``model.steady``); approximate values are the paper's
closed forms (14)-(17). All at pressure p [Pa] and imposed shear rate gdot = v/h [1/s].

  (11) A     = p gdot dmu/dgdot_pl |chi=chi_ss        = p dmu/d ln gdot_pl at fixed chi
  (12) A - B = p gdot dmu_ss/dgdot                   = p dmu_ss/d ln gdot
  (13) L     = -gdot / (d chidot/d chi)              [strain]; slip distance Dc = h L

Eq (13)'s derivative is ambiguous (the paper writes "at gdot = gdot_pl, chi = chi_ss"):
we take it at **fixed plastic rate** (mu adjusted with chi so that gdot_pl stays gdot),
which is how a rate-and-state state variable relaxes after the direct effect of a step
(at fixed v, Dc = -v / (d thetadot/d theta) for the linearised aging law); the
fixed-stress variant (the Jacobian entry d chidot/d chi at fixed mu) is returned as
``L_fixed_mu``. docs/rsf.md §4.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import steady, stz
from .chihat import inverse_chihat

#: relative step in ln gdot and in chi for the central differences
_H_LN_RATE = 1e-3
_H_CHI = 1e-4
#: at fixed mu the plastic rate is far more sensitive to chi (near the yield surface)
_H_CHI_FIXED_MU = 1e-8


@dataclass(frozen=True)
class Mapping:
    """Rate-and-state parameters of the STZ model at one steady state.

    p [Pa], v [m/s], gdot [1/s], mu_ss, chi_ss, mu0 = mu0(chi_ss); exact: A, A_minus_B [Pa],
    L [-] (fixed rate, eq (13)), L_fixed_mu [-]; closed forms: A14, A15, A_minus_B16 [Pa],
    L17 [-] (derivatives in (17) at fixed rate), L17_fixed_mu [-] (at fixed mu), L17_T [-]
    ((17) at fixed rate with 1 - mu0/mu replaced by T - mu0/mu, i.e. without T ~ 1); h [m].
    """

    p: float
    v: float
    gdot: float
    mu_ss: float
    chi_ss: float
    mu0: float
    A: float
    A_minus_B: float
    L: float
    L_fixed_mu: float
    A14: float
    A15: float
    A_minus_B16: float
    L17: float
    L17_fixed_mu: float
    L17_T: float
    h: float

    @property
    def B(self):
        """B = A - (A - B) [Pa]."""
        return self.A - self.A_minus_B

    def rsf(self):
        """{a, b, Dc [m]} = A/p, B/p, h L: what an RSF fit of an STZ step should find."""
        return {"a": self.A / self.p, "b": self.B / self.p, "Dc": self.h * self.L}


def _with_rate(th, gdot):
    out = th.copy()
    out[stz.GDOT] = gdot
    return out


def _steady(th):
    """The steady state (mu_ss, chi_ss); the one with the largest chi if several."""
    state = steady.sliding_state(th)
    if state is None:
        raise ValueError(f"no steady sliding state at gdot={th[stz.GDOT]:g} 1/s, p={th[stz.P]:g} Pa")
    return state


def _chidot(mu, chi, th):
    out = np.empty(3)
    stz.rhs(0.0, np.array([mu, chi, 0.0]), th, out)
    return out[1]


def _chidot_fixed_rate(chi, th):
    return _chidot(steady.friction_at_rate(chi, th, th[stz.GDOT]), chi, th)


def _dchihat_dq(q, th):
    """chi_hat(q) and d chi_hat/dq from Appendix C (or the constant chihat0, chihat_law=constant)."""
    if th[stz.CHIHAT_LAW] != 0.0:
        return th[stz.CHIHAT0], 0.0
    inv, dinv_dlq = inverse_chihat(
        math.log(q), th[stz.CHIHAT0], th[stz.CHIHAT1], th[stz.CHIHATA], th[stz.AA], th[stz.Q0]
    )
    chihat = 1.0 / inv
    return chihat, -chihat * chihat * dinv_dlq / q


def closed_forms(mu, chi, th):
    """Eqs (14), (15), (16) [Pa] and (17) [-] (fixed rate, fixed mu, fixed rate without T ~ 1)
    at a steady state (mu, chi)."""
    p, gdot, tau, tau_f = th[stz.P], th[stz.GDOT], th[stz.TAU], th[stz.TAUF]
    eps0, epsZ, eps1, R0 = th[stz.EPS0], th[stz.EPSZ], th[stz.EPS1], th[stz.R0]
    mu0 = stz.flow_stress_mu0(chi, th)[0]
    z = eps0 * mu / (epsZ * chi)
    A14 = p * (math.tanh(z) - mu0 / mu) / (eps0 / (epsZ * chi) * stz.sech2(z) + mu0 / mu**2)
    A15 = p * mu / mu0 * (mu - mu0)
    q = tau * gdot
    chihat, dchihat_dq = _dchihat_dq(q, th)
    xi0 = th[stz.XI0] if th[stz.XI_LAW] == 0.0 else 0.0
    u = (tau_f * gdot) ** 2
    K = 2.0 * eps0 * mu0 * stz.stz_density(chi) / tau
    braces = (
        2.0 * tau_f**2 * gdot * stz.sech2(u) - math.tanh(u) / gdot - tau / (chihat - chi) * dchihat_dq
        if xi0 != 0.0
        else 0.0
    )
    AmB16 = p * xi0 * K * chi / (chihat - chi) * braces if xi0 != 0.0 else 0.0  # xi = 0: chi_ss = chi_hat
    # (17): Gamma = tau mu gdot / (eps0 mu0 Lambda), Lambda = 2 e^{-1/chi}
    Gamma = tau * mu * gdot / (eps0 * mu0 * 2.0 * stz.stz_density(chi))
    xi, xi_g, _ = stz.frictional_noise(gdot, th)
    pref = 2.0 * eps1 * R0 / mu0 * (1.0 - mu0 / mu)
    L17 = pref / ((Gamma + xi) / chihat)  # d xi/d chi = d chi_hat/d chi = 0 at fixed rate
    g_chi = stz.plastic_rate(mu, chi, th)[2]  # fixed mu: xi and chi_hat follow gdot_pl(mu, chi)
    dxi_dchi = xi_g * g_chi
    dchihat_dchi = dchihat_dq * tau * g_chi
    L17mu = pref / (dxi_dchi * chi / chihat + (Gamma + xi) * (1.0 / chihat - chi / chihat**2 * dchihat_dchi))
    # (A9) exactly: Gamma/mu = (2 R0/mu0)(T - m_eq) with m_eq = mu0/mu above yield
    L17T = L17 * (math.tanh(z) - mu0 / mu) / (1.0 - mu0 / mu)
    return A14, A15, AmB16, L17, L17mu, L17T


def stz_to_rsf(params, normal_stress, velocity):
    """Mapping of STZParams at pressure ``normal_stress`` [Pa] and load-point velocity
    ``velocity`` [m/s] (gdot = v/h): exact (11)-(13) and closed forms (14)-(17)."""
    th = stz.pack(params, normal_stress, velocity)
    gdot, p = th[stz.GDOT], th[stz.P]
    mu, chi = _steady(th)
    # (11): d mu / d ln gdot_pl at fixed chi
    e = _H_LN_RATE
    mu_up = steady.friction_at_rate(chi, th, gdot * math.exp(e))
    mu_dn = steady.friction_at_rate(chi, th, gdot * math.exp(-e))
    A = p * (mu_up - mu_dn) / (2 * e)
    # (12): d mu_ss / d ln gdot
    mss_up = _steady(_with_rate(th, gdot * math.exp(e)))[0]
    mss_dn = _steady(_with_rate(th, gdot * math.exp(-e)))[0]
    AmB = p * (mss_up - mss_dn) / (2 * e)
    # (13): d chidot / d chi at fixed rate, and at fixed mu
    hc = _H_CHI * chi
    dfr = (_chidot_fixed_rate(chi + hc, th) - _chidot_fixed_rate(chi - hc, th)) / (2 * hc)
    hm = _H_CHI_FIXED_MU * chi
    dfm = (_chidot(mu, chi + hm, th) - _chidot(mu, chi - hm, th)) / (2 * hm)
    A14, A15, AmB16, L17, L17mu, L17T = closed_forms(mu, chi, th)
    return Mapping(
        p=p,
        v=velocity,
        gdot=gdot,
        mu_ss=mu,
        chi_ss=chi,
        mu0=stz.flow_stress_mu0(chi, th)[0],
        A=A,
        A_minus_B=AmB,
        L=-gdot / dfr,
        L_fixed_mu=-gdot / dfm,
        A14=A14,
        A15=A15,
        A_minus_B16=AmB16,
        L17=L17,
        L17_fixed_mu=L17mu,
        L17_T=L17T,
        h=params.h,
    )


def stz_spring_stiffness(params, chi):
    """The STZ loading stiffness in RSF units, k = (G/p)/((1 + r) h) [1/m] (eq (6):
    dmu/dt = k (v - h gdot_pl)), at compactivity chi."""
    th = stz.pack(params, 1e6, 0.0)
    return stz.shear_modulus_ratio(chi, th)[0] / ((1.0 + params.r) * params.h)


#: a parameter set is screened out (not integrated) by searches and fits when the prediction
#: gives k/k_c above this: clearly stable, away from the stability boundary k/k_c = 1
SCREEN_MARGIN = 1.1


def linear_stability(params, normal_stress, velocity):
    """Rate-and-state linear-stability prediction at a steady state, via the STZ -> RSF
    mapping: with B - A > 0 the quasi-static spring-slider is unstable when its stiffness
    k = (G/p)/((1 + r) h) is below k_c = (B - A)/(p Dc), Dc = h L (Ruina 1983; Rice & Ruina
    1983). Returns (k/k_c, "unstable" | "stable"); k/k_c = inf for velocity strengthening.
    normal_stress [Pa], velocity [m/s]."""
    try:
        m = stz_to_rsf(params, normal_stress, velocity)
    except (ValueError, ZeroDivisionError, TypeError):
        return math.nan, "unknown"
    b_minus_a = -m.A_minus_B / m.p
    if not (math.isfinite(b_minus_a) and math.isfinite(m.L) and m.L > 0):
        return math.nan, "unknown"
    if b_minus_a <= 0:
        return math.inf, "stable"
    k_c = b_minus_a / (m.h * m.L)
    ratio = stz_spring_stiffness(params, m.chi_ss) / k_c
    return ratio, ("unstable" if ratio < 1 else "stable")
