"""Figs 2 and 3 with rho as the one declared addition (preset table1-rho; docs/reproduction.md)."""

import math

import pytest

from stzlab import paper
from stzlab.model import mapping
from stzlab.model.presets import load_params
from stzlab.model.ranges import identifiable_changes
from stzlab.paper import transient_claims as T

P, V = 8e6, 5e-6  # 8 MPa, 5 µm/s [SI]
#: the rule for rho (preset description): the smallest one-significant-figure rho whose eq (11)
#: A/p at 8 MPa, 5 µm/s reaches the low end of p655's fitted a (reports/p655_rsf_fits.md)
A_LOW = 0.003


def _a_over_p(rho):
    return mapping.stz_to_rsf(load_params("table1", {"rho": rho}), P, V).A / P


def test_table1_rho_is_table1_plus_rho_alone():
    changes = identifiable_changes(load_params("table1-rho"))
    assert [name for name, _ in changes] == ["rho"]
    assert 1e-10 <= load_params("table1-rho").rho <= 3e-9  # the working range


def test_rho_follows_its_documented_rule():
    rho = load_params("table1-rho").rho
    assert _a_over_p(rho) >= A_LOW
    assert _a_over_p(round(rho * 0.9, 20)) < A_LOW  # the next smaller one-figure value falls short


def test_without_rho_the_direct_effect_is_zero_for_a_lab():
    """eq (A11) (rho = 0): A/p is of the order q e^{1/chi}/(4 eps0 R0) ~ 1e-7, q = tau gdot."""
    par = load_params("table1")
    m = mapping.stz_to_rsf(par, P, V)
    q = par.a * math.sqrt(par.rho_g / P) * V / par.h
    formula = q * math.exp(1 / m.chi_ss) / (4 * par.eps0 * par.R0)
    assert m.A / P < 1e-6
    assert formula / 3 < m.A / P < formula * 3


@pytest.mark.slow
def test_fig2_direct_effect_and_fig3_healing_with_rho_and_not_without():
    cfg = paper.settings("velocity_step", True)
    hs = paper.settings("slide_hold_slide", True)
    out = {}
    for preset in ("table1-rho", "table1"):
        run = paper.velocity_step(preset, 8.0, cfg["velocities"], cfg["durations"], cfg["dt"])
        steps = paper.velocity_step_measures(run, cfg["velocities"], cfg["durations"])
        hold = paper.slide_hold(preset, 8.0, [3.0, 30.0, 100.0], hs["slide"], 5.0, hs["dt"])
        heal = paper.healing(hold, [3.0, 30.0, 100.0], hs["slide"])
        out[preset] = (steps.mu_direct.iloc[0] - steps.mu_before.iloc[0], heal)
    direct, heal = out["table1-rho"]
    assert 0.002 < direct < 0.004  # the referee's independent solver: about +0.003 on 5 -> 50 µm/s
    assert list(heal.healing) == sorted(heal.healing) and heal.healing.iloc[-1] == pytest.approx(2.8e-4, rel=0.15)
    assert (heal.hold_dilation > 0).all()  # dilatant in the hold (labs compact)
    assert heal.relaxation.iloc[-1] == pytest.approx(0.09, rel=0.15)
    assert paper.healing_rate(heal) > 0
    direct0, heal0 = out["table1"]
    assert direct0 < 1e-5  # without rho friction does not first rise with the velocity (A/p ~ 5e-8)
    assert heal0.healing.max() < T.HEALING_RESOLUTION


def test_healing_rate_is_the_slope_per_decade():
    import pandas as pd

    heal = pd.DataFrame({"hold": [1.0, 10.0, 100.0], "healing": [1e-4, 3e-4, 5e-4]})
    assert paper.healing_rate(heal) == pytest.approx(2e-4)


def test_figs_4_to_8_keep_their_regime_with_rho():
    """paper-calibrated + rho = 1e-9: steady at 2 MPa, stick-slip at 4-8 MPa, recurrence 10-20 s
    at 8 MPa (docs/reproduction.md: the regimes do not depend on rho in its working range)."""
    from stzlab.explore import calibrate
    from stzlab.paper.protocols import repository_path

    claims = calibrate.load_targets(repository_path("data", "paper_claims.toml"))
    res = calibrate.evaluate(load_params("paper-calibrated", {"rho": 1e-9}), claims)
    for name in ("stick-slip at 4-8 MPa", "steady sliding at 2 MPa and below", "recurrence 10-20 s at 8 MPa"):
        assert res.misfits[name] == 0, name
