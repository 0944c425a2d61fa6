"""Appendix C inversion chi_hat(q): round trips, limits, derivative, never throws."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stzlab.model.chihat import inverse_chihat, q_of_chihat

C = dict(chihat0=0.3, chihat1=0.02, chihatA=0.33, A=2.0, q0=2.0)


def inv(log_q):
    return inverse_chihat(log_q, C["chihat0"], C["chihat1"], C["chihatA"], C["A"], C["q0"])


@pytest.mark.parametrize("chi", [0.3 + 1e-4, 0.3005, 0.301, 0.305, 0.31, 0.33, 0.4, 1.0, 10.0, 1e4])
def test_round_trip_through_eq_C1(chi):
    q = q_of_chihat(chi, **C)
    assert 0 < q < 2.0
    ic, _ = inv(math.log(q))
    assert 1.0 / ic == pytest.approx(chi, rel=1e-12)


def test_limits():
    assert inv(-math.inf) == (1 / 0.3, 0.0)  # q = 0: chi_hat = chihat0
    assert inv(math.log(2.0)) == (0.0, 0.0)  # q = q0: chi_hat infinite
    assert inv(math.log(50.0)) == (0.0, 0.0)
    ic, d = inv(-700.0)  # q ~ 1e-304: chi_hat just above chihat0
    assert 0.3 < 1 / ic < 0.30004 and d <= 0


@pytest.mark.parametrize("log_q", [-300.0, -40.0, -18.0, -8.0, -6.5, -3.0, -0.5, math.log(1.999)])
def test_derivative_matches_finite_difference(log_q):
    h = 1e-6 * max(1.0, abs(log_q))
    ic, d = inv(log_q)
    fd = (inv(log_q + h)[0] - inv(log_q - h)[0]) / (2 * h)
    assert d == pytest.approx(fd, rel=1e-5, abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=0.0, max_value=1e6, allow_nan=False))
def test_never_throws_and_is_monotone_for_any_q(q):
    log_q = math.log(q) if q > 0 else -math.inf
    ic, d = inv(log_q)
    assert 0.0 <= ic <= 1 / 0.3 + 1e-15 and math.isfinite(d) and d <= 0.0
    ic2, _ = inv(log_q + 1e-3) if q > 0 else inv(-745.0)
    assert ic2 <= ic + 1e-15


def test_typical_stick_and_slip_values():
    # q = tau gdot at 8 MPa: stick ~1.8e-8 -> chi_hat barely above 0.3; slip rates move it up
    tau = 1e-4 * math.sqrt(2600 / 8e6)
    stick = 1 / inv(math.log(tau * 1e-2))[0]
    slip = 1 / inv(math.log(tau * 1e3))[0]
    assert 0.3 < stick < 0.302 < slip < 0.33
