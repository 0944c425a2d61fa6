"""STZ -> RSF mapping: exact definitions against independent analytic derivatives."""

import math

import numpy as np
import pytest

from stzlab.model import mapping, steady, stz
from stzlab.model.presets import load_params

P1 = load_params("table1")


@pytest.fixture(scope="module", params=[(2e6, 5e-6), (8e6, 50e-6)])
def case(request):
    p, v = request.param
    return p, v, mapping.stz_to_rsf(P1, p, v), stz.pack(P1, p, v)


def test_A_equals_rate_over_its_stress_derivative(case):
    """(11): A = p gdot dmu/dgdot_pl = p gdot_pl / (d gdot_pl/d mu) with the analytic partial."""
    p, v, m, th = case
    g, g_mu = stz.plastic_rate(m.mu_ss, m.chi_ss, th)[:2]
    assert g == pytest.approx(m.gdot, rel=1e-8)
    assert m.A == pytest.approx(p * g / g_mu, rel=1e-5)


def test_eq14_is_exact_for_the_unvibrated_model_and_eq15_is_its_T_to_1_limit(case):
    p, v, m, th = case
    assert m.A14 == pytest.approx(m.A, rel=1e-5)
    t = th.copy()
    t[stz.EPSZ] = 1e-6  # z = eps0 mu/(epsZ chi) huge: tanh -> 1, sech^2 -> 0
    A14, A15 = mapping.closed_forms(m.mu_ss, m.chi_ss, t)[:2]
    assert A14 == pytest.approx(A15, rel=1e-9)
    assert m.A15 > m.A  # Table 1: T - mu0/mu << 1 - mu0/mu, so (15) overestimates A


def test_A_minus_B_is_the_secant_of_steady_friction(case):
    """(12) against steady states at 0.9 v and 1.1 v (second-order accurate secant)."""
    p, v, m, th = case
    mus = []
    for f in (0.99, 1.01):
        t = th.copy()
        t[stz.GDOT] *= f
        mus.append(max(steady.steady_states(t), key=lambda r: r[1])[0])
    assert m.A_minus_B == pytest.approx(p * (mus[1] - mus[0]) / math.log(1.01 / 0.99), rel=1e-3)


def test_L_from_the_analytic_jacobian(case):
    """(13) at fixed rate: d chidot/d chi = J11 - J10 g_chi/g_mu (mu follows chi at fixed
    gdot_pl); at fixed mu: J11."""
    p, v, m, th = case
    J = np.empty((3, 3))
    stz.jac(0.0, np.array([m.mu_ss, m.chi_ss, 0.0]), th, J)
    g, g_mu, g_chi = stz.plastic_rate(m.mu_ss, m.chi_ss, th)[:3]
    assert m.L == pytest.approx(-m.gdot / (J[1, 1] - J[1, 0] * g_chi / g_mu), rel=1e-4)
    assert m.L_fixed_mu == pytest.approx(-m.gdot / J[1, 1], rel=1e-4)
    assert m.L > 0


def test_Dc_is_the_evolution_distance_of_a_simulated_velocity_step():
    """Dc = h L (eq 13) against an independent measurement: the slip-law RSF fit (k fixed at
    the STZ loading stiffness of eq (6)) of a simulated STZ step 5 -> 6 µm/s at 4 MPa, small
    enough for the linearised mapping (reports/stz_rsf_mapping.md: within ~1 %), and b
    against B/p, both at the geometric mean rate."""
    from stzlab.fitting import rsf as fit
    from stzlab.fitting.steps import window_from_table
    from stzlab.integrate import simulate
    from stzlab.loading import velocity_steps

    p, v1, v2 = 4e6, 5e-6, 6e-6
    start = mapping.stz_to_rsf(P1, p, v1)
    res = simulate(
        P1.replace(mu_init=start.mu_ss, chi_init=start.chi_ss),
        velocity_steps(velocities=[v1 * 1e6, v2 * 1e6], durations=[10.0, 110.0], normal_stress=p * 1e-6),
        rtol=1e-10,
        dt=0.05,
    )
    assert res.ok
    w = window_from_table(res.table(), rows=(None, None), velocities=[v1 * 1e6, v2 * 1e6])
    pars = fit.make_parameters([w], stiffness=float(mapping.stz_spring_stiffness(P1, start.chi_ss)) * 1e-6)
    pars["a"].set(value=1e-4, min=1e-9)  # the STZ direct effect is tiny (Table 1)
    r = fit.fit_rsf([w], law="slip", params=pars)
    assert r.success
    mapped = mapping.stz_to_rsf(P1, p, math.sqrt(v1 * v2)).rsf()
    assert r.values["Dc"] == pytest.approx(mapped["Dc"] * 1e6, rel=0.02)  # fit in µm, mapping in m
    assert r.values["b"] == pytest.approx(mapped["b"], rel=0.02)


def test_eq17_without_the_T_approximation_tracks_L_at_slow_rates():
    m = mapping.stz_to_rsf(P1, 4e6, 1e-6)
    assert m.L17_T == pytest.approx(m.L, rel=0.05)
    assert abs(m.L17 / m.L - 1) > 10  # with T ~ 1 it is off by orders of magnitude here


def test_spring_stiffness_matches_eq6():
    chi = 0.2
    assert mapping.stz_spring_stiffness(P1, chi) == pytest.approx((P1.G0 - P1.G1 * chi) / (2 * P1.h))
