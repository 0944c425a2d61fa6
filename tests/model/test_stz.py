"""STZ constitutive law: analytic Jacobian vs finite differences, limits, stable forms."""

import math

import numpy as np
import pytest

from stzlab.model import stz
from stzlab.model.presets import load_params


def _rhs(y, th):
    out = np.empty(3)
    stz.rhs(0.0, np.asarray(y, float), th, out)
    return out


def _fd_jacobian(y, th, rel=1e-6):
    J = np.zeros((3, 3))
    for j in range(2):
        h = rel * max(abs(y[j]), 1e-3)
        yp, ym = np.array(y, float), np.array(y, float)
        yp[j] += h
        ym[j] -= h
        J[:, j] = (_rhs(yp, th) - _rhs(ym, th)) / (2 * h)
    return J


def _yield_mu(chi, th):
    """mu on the yield surface mu T(mu, chi) = mu0(chi) (rho = 0), by bisection."""
    mu0 = stz.flow_stress_mu0(chi, th)[0]
    lo, hi = 1e-6, 5.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        T = stz.stz_bias(mid, chi, th[stz.EPS0], th[stz.EPSZ])[0]
        lo, hi = (mid, hi) if mid * T < mu0 else (lo, mid)
    return 0.5 * (lo + hi)


INGREDIENT_SETS = [
    dict(),
    dict(rho=0.3),
    dict(mu0_law="constant", mu0=0.4),
    dict(G_law="constant"),
    dict(xi_law="off"),
    dict(chihat_law="constant"),
    dict(rho=2.0, mu0_law="constant", G_law="constant", xi_law="off", chihat_law="constant"),
]


@pytest.mark.parametrize(
    "changes", INGREDIENT_SETS, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "table1"
)
@pytest.mark.parametrize("pressure", [0.5e6, 8e6, 50e6])
def test_jacobian_matches_central_differences(changes, pressure):
    params = load_params("table1-r0x10", changes)
    th = stz.pack(params, pressure, 5e-6)
    checked = 0
    for chi in (0.12, 0.18, 0.205, 0.215, 0.26, 0.31):
        mu_y = _yield_mu(chi, th)
        # both sides of the yield surface (rho = 0), and far above it
        for mu in (0.5 * mu_y, 0.97 * mu_y, 1.03 * mu_y, 1.3 * mu_y, 2.0 * mu_y, -1.3 * mu_y):
            y = np.array([mu, chi, 1e-4])
            J = np.zeros((3, 3))
            stz.jac(0.0, y, th, J)
            F = _fd_jacobian(y, th)
            scale = np.abs(F).max(axis=1, keepdims=True) + 1e-300
            assert np.allclose(J, F, rtol=1e-6, atol=0) or np.all(np.abs(J - F) <= 1e-6 * scale), (mu, chi, J, F)
            checked += 1
    assert checked == 36


def test_plastic_rate_vanishes_below_yield_and_is_continuous_across_it():
    th = stz.pack(load_params(), 8e6, 5e-6)
    chi = 0.2
    mu_y = _yield_mu(chi, th)
    assert stz.plastic_rate(0.999 * mu_y, chi, th)[0] == 0.0
    above = stz.plastic_rate(1.0 + 1e-9 + mu_y, chi, th)[0]
    assert 0 < stz.plastic_rate(mu_y * (1 + 1e-6), chi, th)[0] < 1e-3 * stz.plastic_rate(1.1 * mu_y, chi, th)[0]
    assert above > 0


@pytest.mark.parametrize("mu", [0.05, 0.3, 0.55, 0.9, 2.0])
@pytest.mark.parametrize("chi", [0.15, 0.2, 0.3])
def test_general_meq_tends_to_A11_as_rho_vanishes(mu, chi):
    """Eq (A10) general root -> eq (A11) piecewise form when rho -> 0."""
    T = stz.stz_bias(mu, chi, 1.5, 0.5)[0]
    mu0 = 0.45
    exact = stz.orientation_gap(mu, T, mu0, 0.0, 1.0)[0]
    near = stz.orientation_gap(mu, T, mu0, 1e-10, 1.0)[0]
    assert near == pytest.approx(exact, abs=1e-8)


@pytest.mark.parametrize("rho", [1e-6, 0.1, 1.0, 30.0])
@pytest.mark.parametrize("mu", [-0.8, 0.01, 0.3, 0.6, 1.5])
def test_general_meq_solves_the_quadratic_A10(rho, mu):
    chi, mu0, R0 = 0.2, 0.45, 1.0
    T = stz.stz_bias(mu, chi, 1.5, 0.5)[0]
    D = stz.orientation_gap(mu, T, mu0, rho, R0)[0]
    m = T - D
    residual = 2 * R0 * (T - m) * (1 - m * mu / mu0) - m * rho
    assert abs(residual) < 1e-12 * max(1.0, rho)
    assert abs(m) <= 1.0  # the physical root is a bias in [-1, 1]


def test_stable_forms_do_not_overflow_or_underflow_badly():
    assert stz.stz_density(1e-3) == 0.0 and stz.stz_density(-0.1) == 0.0 and stz.stz_density(0.0) == 0.0
    assert stz.stz_density(0.0014) == pytest.approx(math.exp(-1 / 0.0014), rel=1e-12, abs=1e-300)
    assert stz.sech2(1e4) == 0.0 and stz.sech2(0.0) == 1.0
    assert stz.sech2(30.0) == pytest.approx(1 / math.cosh(30.0) ** 2, rel=1e-12)
    # huge tanh argument (tiny chi) and huge (tau_f gdot)^2 stay finite
    th = stz.pack(load_params(), 8e6, 5e-6)
    for y in ([0.9, 1e-4, 0.0], [5.0, 0.5, 0.0], [0.9, 3.0, 0.0]):
        out = np.empty(3)
        J = np.empty((3, 3))
        stz.rhs(0.0, np.array(y), th, out)
        stz.jac(0.0, np.array(y), th, J)
        assert np.all(np.isfinite(out)) and np.all(np.isfinite(J))


def test_ingredients_switch_what_is_computed():
    base = load_params()
    th = stz.pack(base, 8e6, 5e-6)
    chi = 0.17
    assert stz.flow_stress_mu0(chi, th)[0] == pytest.approx(0.35 + 0.2 * math.tanh(25 * (chi - 0.2)))
    assert stz.shear_modulus_ratio(chi, th)[0] == pytest.approx(21.6475 - 90 * chi)
    assert stz.shear_modulus_ratio(0.25, th)[0] == pytest.approx(21.6475 - 90 * 0.21)
    th_c = stz.pack(base.replace(mu0_law="constant", mu0=0.41, G_law="constant", xi_law="off"), 8e6, 5e-6)
    assert stz.flow_stress_mu0(chi, th_c) == (0.41, 0.0)
    assert stz.shear_modulus_ratio(chi, th_c) == (21.6475, 0.0)
    assert stz.frictional_noise(100.0, th_c) == (0.0, 0.0, 0.0)
    xi = stz.frictional_noise(3.0, th)[0]
    assert xi == pytest.approx(2e3 / 8e6 * math.tanh((1.55e-4 * math.sqrt(8e6) * 3.0) ** 2))


def test_pack_derives_the_segment_constants():
    p = load_params()
    th = stz.pack(p, 4e6, 5e-6)
    assert th[stz.TAU] == pytest.approx(1e-4 * math.sqrt(2600 / 4e6))
    assert th[stz.TAUF] == pytest.approx(1.55e-4 * 2000.0)
    assert th[stz.GDOT] == pytest.approx(1e-2)  # 5 µm/s over h = 500 µm: the paper's 1e-2 /s
    assert th[stz.XI0] == pytest.approx(5e-4)


def test_constant_chihat_steady_state_is_chihat0_without_noise():
    """With xi off eq (9) vanishes at chi = chi_hat; with chi_hat constant that is chihat0
    exactly, whatever the rate (with Appendix C it is chi_hat(tau gdot), which moves with the rate)."""
    from stzlab.model import steady

    base = load_params("table1").replace(xi_law="off", chihat_law="constant", chihat0=0.27)
    for p in (2e6, 8e6):
        ((mu, chi),) = steady.steady_states(stz.pack(base, p, 5e-6))
        assert chi == pytest.approx(0.27, rel=1e-9)
    appc = load_params("table1").replace(xi_law="off")
    chis = [steady.steady_states(stz.pack(appc, 8e6, v))[0][1] for v in (5e-6, 5e-3)]
    assert abs(chis[0] - chis[1]) > 1e-3 and all(abs(c - 0.27) > 1e-3 for c in chis)
