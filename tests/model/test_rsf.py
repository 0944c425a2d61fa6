"""Rate-and-state spring-slider: analytic limits, Jacobian, conservation, validation."""

import math

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import ParameterError
from stzlab.integrate import simulate
from stzlab.model import rsf
from stzlab.model.rsf import RSFParams

P = 1e6
V1, V2 = 2e-6, 20e-6
P_MPA, V1_UM, V2_UM = 1.0, 2.0, 20.0  # the same in lab units, as the loading constructors take them


def _params(**kw):
    base = dict(a=0.008, b=0.012, Dc=15e-6, k=2e3, mu0=0.6, v0=V1)
    base.update(kw)
    return RSFParams(**base)


@pytest.mark.parametrize("law", rsf.LAWS)
@pytest.mark.parametrize("two_states", [False, True])
def test_jacobian_matches_central_differences(law, two_states):
    extra = dict(b2=0.004, Dc2=80e-6) if two_states else {}
    p = _params(law=law, **extra)
    rng = np.random.default_rng(1)
    for v_lp in (0.0, V2):
        th = rsf.pack(p, P, v_lp)
        for _ in range(5):
            y = np.array([0.6 + rng.uniform(-0.02, 0.02), rng.uniform(-3, 3), rng.uniform(-3, 3), 1e-5])
            J = np.empty((4, 4))
            rsf.jac(0.0, y, th, J)
            fd = np.empty((4, 4))
            for j in range(4):
                h = 1e-6 * max(1.0, abs(y[j]))
                yp, ym = y.copy(), y.copy()
                yp[j] += h
                ym[j] -= h
                fp, fm = np.empty(4), np.empty(4)
                rsf.rhs(0.0, yp, th, fp)
                rsf.rhs(0.0, ym, th, fm)
                fd[:, j] = (fp - fm) / (2 * h)
            scale = np.maximum(np.abs(fd), 1e-12 * np.max(np.abs(fd)))
            assert np.all(np.abs(J - fd) <= 1e-5 * scale + 1e-10 * np.max(np.abs(fd))), (law, y, J, fd)


@pytest.mark.parametrize("law", rsf.LAWS)
def test_late_time_friction_is_the_analytic_steady_state(law):
    """mu_ss = mu0 + (a - b) ln(v/v0); PRZ's theta_ss = 2 Dc/v adds b ln 2."""
    p = _params(law=law)
    res = simulate(
        p,
        L.velocity_steps(velocities=[V1_UM, V2_UM], durations=[5.0, 40.0], normal_stress=P_MPA),
        method="LSODA",
        rtol=1e-10,
        dt=0.5,
    )
    assert res.ok
    expected = p.mu0 + (p.a - p.b) * math.log(V2 / p.v0) + (p.b * math.log(2) if law == "prz" else 0.0)
    assert res.y[-1, 0] == pytest.approx(expected, abs=1e-8)
    assert res.rate[-1] == pytest.approx(V2, rel=1e-6)


@pytest.mark.parametrize("law", rsf.LAWS)
def test_direct_effect_with_a_very_stiff_machine(law):
    """k -> infinity: the slider follows the load point at once, state has no time to evolve,
    so friction jumps by a ln(v2/v1)."""
    p = _params(law=law, k=1e10)  # 1e4 /µm
    res = simulate(
        p,
        L.velocity_steps(velocities=[V1_UM, V2_UM], durations=[1.0, 0.05], normal_stress=P_MPA),
        method="Radau",
        rtol=1e-10,
    )  # solver steps
    assert res.ok
    mu_before = res.y[res.t < 1.0][-1, 0]
    assert mu_before == pytest.approx(rsf.steady_friction(p, V1), abs=1e-12)
    jump = res.y[:, 0].max() - mu_before
    assert jump == pytest.approx(p.a * math.log(V2 / V1), rel=2e-3)


def test_spring_identity_and_slip_is_the_integral_of_the_rate():
    """dmu/dt = k (v_lp - v) integrates to mu - mu_init = k (lp_disp - slip)."""
    p = _params(law="slip", b2=0.003, Dc2=60e-6)
    res = simulate(
        p,
        L.velocity_steps(velocities=[V1_UM, V2_UM, V1_UM], durations=[3.0, 10.0, 20.0], normal_stress=P_MPA),
        method="Radau",
        rtol=1e-10,
    )
    assert res.ok
    mu, slip = res.y[:, 0], res.y[:, 3]
    assert np.max(np.abs(mu - mu[0] - p.k * (res.lp_disp_si - slip))) < 1e-9
    integral = np.concatenate([[0], np.cumsum(np.diff(res.t) * 0.5 * (res.rate[1:] + res.rate[:-1]))])
    assert slip[-1] == pytest.approx(integral[-1], rel=1e-4)


def test_aging_law_heals_linearly_in_time_during_a_stiff_hold():
    """Aging law, v -> 0 in a hold: dtheta/dt = 1 - v theta/Dc -> 1, theta grows by the hold time."""
    p = _params(k=1e9)
    res = simulate(
        p,
        L.slide_hold_slide(velocity=V2_UM, slide=2.0, holds=[100.0], normal_stress=P_MPA),
        method="Radau",
        rtol=1e-10,
        t_eval=[2.0, 102.0],
    )
    theta = res.table()["theta"].to_numpy()
    assert theta[0] == pytest.approx(p.Dc / V2, rel=1e-6)
    assert theta[1] - theta[0] == pytest.approx(100.0, rel=2e-3)


def test_table_has_canonical_columns_in_lab_units():
    p = _params()
    res = simulate(
        p,
        L.velocity_steps(velocities=[V1_UM, V2_UM], durations=[1.0, 1.0], normal_stress=P_MPA),
        method="Radau",
        dt=0.5,
    )
    df = res.table()
    assert list(df.columns) == ["time", "mu", "slip_rate", "theta", "lp_disp", "slip", "normal_stress", "shear_stress"]
    assert df["lp_disp"].iloc[-1] == pytest.approx((V1 + V2) * 1e6)  # µm
    assert df["slip_rate"].iloc[0] == pytest.approx(V1 * 1e6)  # µm/s
    assert df["theta"].iloc[0] == pytest.approx(p.Dc / V1)  # s
    assert np.allclose(df["shear_stress"], df["mu"] * 1.0)  # 1 MPa


def test_runaway_below_critical_stiffness_is_reported():
    """k << (b - a)/Dc: the quasi-static slider accelerates without bound -> status -3."""
    p = _params(a=0.005, b=0.015, Dc=20e-6, k=100.0)
    res = simulate(
        p, L.velocity_steps(velocities=[V1_UM, 10 * V1_UM], durations=[5.0, 100.0], normal_stress=P_MPA), method="Radau"
    )
    assert res.status == -3
    assert "runs away" in res.message and "critical stiffness" in res.message


def test_validation_reports_every_problem_at_once():
    with pytest.raises(ParameterError, match=r"law='dieterich' is not one of aging, slip, prz"):
        RSFParams(law="dieterich")
    with pytest.raises(ParameterError, match=r"a=-0.1 must be > 0.*Dc=0 must be > 0.*k=-1 must be > 0"):
        RSFParams(a=-0.1, Dc=0, k=-1)
    with pytest.raises(ParameterError, match=r"Dc2=0.0 must be > 0 when the second state is used"):
        RSFParams(b2=0.01)
    with pytest.raises(ParameterError, match=r"b=nan must be a finite number"):
        RSFParams(b=float("nan"))
    with pytest.raises(ParameterError, match=r"theta_init=-1 s must be > 0"):
        RSFParams(theta_init=-1)
    with pytest.raises(ParameterError, match=r"unknown rate-and-state parameter\(s\) c"):
        RSFParams().replace(c=1)


def test_hold_at_start_needs_an_explicit_state():
    with pytest.raises(ParameterError, match=r"starts with a hold.*give theta_init, mu_init"):
        simulate(_params(), L.from_table(durations=[1.0], velocities=[0.0], normal_stresses=[P_MPA]))
    res = simulate(
        _params(theta_init=10.0, mu_init=0.6),
        L.from_table(durations=[1.0], velocities=[0.0], normal_stresses=[P_MPA]),
        method="Radau",
    )
    assert res.ok


def test_normal_stress_step_keeps_shear_stress_continuous():
    p = _params()
    load = L.normal_stress_steps(normal_stresses=[1.0, 2.0], durations=[1.0, 1.0], velocity=V1_UM)
    res = simulate(p, load, method="Radau", t_eval=[1.0 - 1e-9, 1.0 + 1e-9])
    tab = res.table()
    assert tab["shear_stress"].iloc[1] == pytest.approx(tab["shear_stress"].iloc[0], rel=1e-6)


def test_kernels_compile_with_numba_and_agree_with_python():
    """The compiled radau5 path calls these kernels through numba: they must compile and
    give the same numbers as the pure-Python run."""
    from numba import njit

    @njit
    def all_kernels(y, th, out, J):
        rsf.rhs(0.0, y, th, out)
        rsf.jac(0.0, y, th, J)
        return rsf.event(0.0, y, th), rsf.guard(0.0, y, th)

    for law in rsf.LAWS:
        th = rsf.pack(_params(law=law, b2=0.003, Dc2=50e-6), P, V2)
        y = np.array([0.61, 0.3, -0.2, 1e-5])
        out_c, J_c, out_p, J_p = np.empty(4), np.empty((4, 4)), np.empty(4), np.empty((4, 4))
        ev_c, g_c = all_kernels(y, th, out_c, J_c)
        rsf.rhs(0.0, y, th, out_p)
        rsf.jac(0.0, y, th, J_p)
        assert np.allclose(out_c, out_p, rtol=1e-13, atol=0) and np.allclose(J_c, J_p, rtol=1e-13, atol=0)
        assert ev_c == pytest.approx(rsf.event(0.0, y, th), rel=1e-13) and g_c == rsf.guard(0.0, y, th) == 0
