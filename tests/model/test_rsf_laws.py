"""A rate-and-state law is one entry of ``model.rsf_laws.LAW_TABLE`` (re-exported by ``model.rsf``) (issue 31: a name in LAWS, a
code, ``law == 1.0`` branches and a string test in ``steady_psi`` were four places)."""

import math

import numpy as np
import pytest

from stzlab.model import rsf


@pytest.mark.parametrize("name", sorted(rsf.LAW_TABLE))
def test_compiled_ladder_picks_each_laws_own_kernel(name):
    """``evolution(code, ...)`` (the compiled ladder) equals the entry's kernel, and its
    partials match central differences of f (independent of the hand-written derivatives)."""
    law = rsf.LAW_TABLE[name]
    v0, dc, psi, v = 1e-6, 1e-5, 0.3, 3e-6
    x = math.log(v / v0)
    got = rsf.evolution(law.code, v, x, psi, dc, v0)
    assert got == law.evolution(v, x, psi, dc, v0)
    f = lambda v_, psi_: law.evolution(v_, math.log(v_ / v0), psi_, dc, v0)[0]  # noqa: E731
    hv, hp = v * 1e-6, 1e-6
    assert got[1] == pytest.approx((f(v + hv, psi) - f(v - hv, psi)) / (2 * hv), rel=1e-6)
    assert got[2] == pytest.approx((f(v, psi + hp) - f(v, psi - hp)) / (2 * hp), rel=1e-6)


@pytest.mark.parametrize("name", sorted(rsf.LAW_TABLE))
def test_steady_state_of_each_law_is_where_its_evolution_stops(name):
    """``steady_psi`` (read from the entry) is the root of the entry's dpsi/dt at v."""
    law = rsf.LAW_TABLE[name]
    v0, dc, v = 1e-6, 1e-5, 7e-6
    psi = rsf.steady_psi(name, v, v0)
    assert law.evolution(v, math.log(v / v0), psi, dc, v0)[0] == pytest.approx(0.0, abs=1e-12 * v / dc)


def test_prz_heals_to_twice_dc_over_v():
    """Perrin-Rice-Zheng's theta_ss = 2 Dc/v (aging and slip: Dc/v), the published steady state."""
    v0, v = 1e-6, 5e-6
    assert math.exp(rsf.steady_psi("prz", v, v0) - rsf.steady_psi("aging", v, v0)) == pytest.approx(2.0, rel=1e-12)


def test_an_unknown_code_gives_nan_so_the_solver_stops():
    assert all(np.isnan(rsf.evolution(9.0, 1e-6, 0.0, 0.0, 1e-5, 1e-6)))


def test_the_law_names_and_the_packed_code_come_from_the_table():
    assert rsf.LAWS == tuple(rsf.LAW_TABLE)
    for name, law in rsf.LAW_TABLE.items():
        th = rsf.pack(rsf.RSFParams(law=name), 8e6, 1e-6)
        assert th[rsf.LAW] == law.code
    assert len({law.code for law in rsf.LAW_TABLE.values()}) == len(rsf.LAW_TABLE)
