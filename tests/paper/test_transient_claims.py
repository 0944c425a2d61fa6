"""Figs 2 and 3 with rho as the one declared addition (preset table1-rho; docs/reproduction.md)."""

import math

import pytest

from stzlab import paper
from stzlab.model import mapping
from stzlab.model.presets import load_params
from stzlab.model.ranges import identifiable_changes
from stzlab.paper import claims as K
from stzlab.paper import transient_claims as T
from stzlab.paper.base_rates import DIRECT_EFFECT_BAND, calibrated_on

P, V = 8e6, 5e-6  # 8 MPa, 5 µm/s [SI]
#: the rule for rho (preset description): the smallest one-significant-figure rho whose eq (11)
#: A/p at 8 MPa, 5 µm/s reaches the low end of the lab range of a (reports/p655_rsf_fits.md)
A_LOW = DIRECT_EFFECT_BAND[0]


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
        t, mu = run.table.time.to_numpy(), run.table.mu.to_numpy()
        first = (t > cfg["durations"][0]) & (t <= cfg["durations"][0] + 1.0)  # the first second after the step
        hold = paper.slide_hold(preset, 8.0, [3.0, 30.0, 100.0], hs["slide"], 5.0, hs["dt"])
        heal = paper.healing(hold, [3.0, 30.0, 100.0], hs["slide"])
        out[preset] = (steps.iloc[0], mu[first].max() - steps.mu_before.iloc[0], heal)
    s, rise, heal = out["table1-rho"]
    assert 0.002 < rise < 0.004  # the referee's independent solver: about +0.003 on 5 -> 50 µm/s (set by rho)
    d = (s.mu_ss_after - s.mu_ss_before) / math.log(10.0)
    assert d == pytest.approx(-0.0060, rel=0.1)  # the referee: -0.0060 per ln v over 5 -> 50 µm/s
    assert list(heal.healing) == sorted(heal.healing) and heal.healing.iloc[-1] == pytest.approx(2.8e-4, rel=0.15)
    assert (heal.hold_dilation > 0).all()  # dilatant in the hold (labs compact)
    assert heal.relaxation.iloc[-1] == pytest.approx(0.09, rel=0.15)
    assert paper.healing_rate(heal) > 0
    s0, rise0, heal0 = out["table1"]
    # at steady state before the step, so the failure is not a leftover transient
    assert abs(s0.mu_before - s0.mu_ss_before) < 1e-6
    # without rho friction does not rise at the step: eq (11)'s A/p ln 10 ~ 1e-7, below a 1e-6 bar that
    # a leftover transient (1e-5 and more) or rho's 0.003 would clear
    assert rise0 < 1e-6
    assert heal0.healing.max() < T.HEALING_RESOLUTION


def _steps(mu_ss_5, mu_ss_50, direct=0.003):
    import pandas as pd

    row = dict(step=1, t_step=200.0, v_before=5.0, v_after=50.0, mu_before=mu_ss_5, mu_direct=mu_ss_5 + direct)
    return pd.DataFrame([{**row, "mu_end": mu_ss_50, "mu_ss_before": mu_ss_5, "mu_ss_after": mu_ss_50}])


class _NoEvents:
    t_onset = t_end = ()

    def __len__(self):
        return 0


def _run(preset):
    """A stand-in run without slip events (what the claims read of a run besides ``steps``)."""
    from types import SimpleNamespace

    import numpy as np

    sim = SimpleNamespace(events=_NoEvents(), loading=SimpleNamespace(boundaries=np.array([0.0, 200.0, 260.0])))
    return SimpleNamespace(preset=preset, normal_stress=8.0, sim=sim)


@pytest.mark.parametrize("drop, ok", [(2e-4, True), (0.5e-4, False), (-1e-3, False)])
def test_fig2_evolution_prediction_has_a_resolution(drop, ok):
    """The counted Fig 2 prediction: mu_ss at 50 µm/s below mu_ss at 5 µm/s by more than 1e-4
    (the resolution of Fig 3's healing); a threshold raised tenfold turns the 2e-4 case red."""
    rows = T.velocity_step_claims("2", _run("table1-rho"), _steps(0.54, 0.54 - drop))
    (ev,) = [c for c in rows if c.claim.startswith("evolution to a lower steady state")]
    assert ev.counts and ev.role == K.PREDICTION and (ev.verdict == K.PASS) is ok


def test_the_direct_effects_size_is_table1_rhos_target_and_its_sign_a_prediction():
    """rho was set so that eq (11)'s A/p lies in the lab range of a: that size is an input (a
    target of table1-rho, information for table1); the full model's jump at each step is a
    prediction for both."""
    assert T.DIRECT_EFFECT_TARGET in calibrated_on("table1-rho")
    steps = _steps(0.54, 0.53)
    for preset, role in (("table1-rho", K.TARGET), ("table1", K.PREDICTION)):
        (direct,) = [c for c in T.velocity_step_claims("2", _run(preset), steps) if "direct" in c.claim]
        assert direct.role == K.PREDICTION
        assert direct.counts if preset == "table1" else direct.base_rate is not None  # table1-rho's: its box rate
        size = T._direct_effect_size("2", "src", _run(preset), {"A": 0.005}, 5.0)
        assert size.role == role and not size.counts and size.verdict == K.PASS
        assert K.as_shown(size).role == (K.TARGET if preset == "table1-rho" else K.INFORMATION)
    lo, hi = DIRECT_EFFECT_BAND
    for a, ok in ((0.99 * lo, False), (lo, True), (hi, True), (1.01 * hi, False)):
        assert (T._direct_effect_size("2", "src", _run("table1-rho"), {"A": a}, 5.0).verdict == K.PASS) is ok


def test_the_direct_effect_band_ends_where_rhos_plausible_range_ends():
    """The band's top (0.01) lies between eq (11)'s A/p at the top of rho's plausible range (3e-9)
    and at 4e-9: a band raised or lowered past that moves the working range of rho."""
    assert _a_over_p(3e-9) <= DIRECT_EFFECT_BAND[1] < _a_over_p(4e-9)


def test_a_over_p_is_proportional_to_rho():
    """The referee: A/p = 3e-4, 3e-3, 9e-3 at rho = 1e-10, 1e-9, 3e-9 (so rho sets the size)."""
    for rho, want in ((1e-10, 3e-4), (1e-9, 3e-3), (3e-9, 9e-3)):
        assert _a_over_p(rho) == pytest.approx(want, rel=0.05)


def test_eq11_a_falls_with_rate_and_eq12_is_strengthening_at_5_um_s():
    """The referee's reading of eqs (11)-(12) with rho = 1e-9 at 8 MPa: A/p 3.0e-3, 1.4e-3,
    1.8e-4 at 5, 10, 50 µm/s (the direct effect is viscous, not a logarithmic a); (A - B)/p =
    +0.0020 at 5 µm/s (velocity strengthening) though the 5 -> 50 µm/s step weakens."""
    par = load_params("table1-rho")
    for v, want in ((5e-6, 3.0e-3), (10e-6, 1.4e-3), (50e-6, 1.8e-4)):
        assert mapping.stz_to_rsf(par, P, v).A / P == pytest.approx(want, rel=0.05)
    m = mapping.stz_to_rsf(par, P, V)
    assert (m.A - m.B) / P == pytest.approx(0.0020, rel=0.05)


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


@pytest.mark.parametrize("rate, counted", [(0.89, True), (0.9, False), (None, False)])
def test_fig2_and_3_predictions_of_table1_rho_count_only_below_the_implied_rate(monkeypatch, rate, counted):
    """A prediction that the box's target-meeting sets pass at least IMPLIED of the time (or an
    unknown rate) is shown, not counted; targets and information rows keep their roles."""
    rates = {} if rate is None else {"fig2: p": rate}
    monkeypatch.setattr(T, "box_rates", lambda preset: (rates, 40))
    monkeypatch.setattr(T, "box_off_rates", lambda preset: {"fig2: p": 0.97})
    rows = [
        K.Claim("2", "s", "p", "s", "m", K.PASS),
        K.Claim("2", "s", "t", "s", "m", K.PASS, False, K.TARGET),
        K.Claim("2", "s", "p", "s", "m", K.PASS, False),  # a row shown for information: no rate, never counts
    ]
    p, t, info = T.with_box_rates("2", "table1-rho", rows)
    assert p.counts is counted and p.base_rate == rate and p.base_pool == 40 and p.base_off == 0.97
    if rate is not None:  # the table's words give the off-target share beside the rate
        assert K.rate_note(p).endswith(
            "of 40 sets; 0.97 of the sets that miss the targets" + (")" if not counted else "")
        )
    assert t == rows[1] and info == rows[2]
    assert T.with_box_rates("2", "table1", rows) == rows  # a preset without a box log: as it was


def _box_log():
    import gzip
    import json

    from stzlab.paper.base_rates import BOX_LOGS
    from stzlab.paper.protocols import repository_path

    path = repository_path("reports", "calibration", BOX_LOGS["table1-rho"])
    return [json.loads(s) for s in gzip.open(path, "rt", encoding="utf-8")]


def _box_script():
    import sys

    from stzlab.paper.protocols import repository_path

    sys.path.insert(0, str(repository_path("benchmarks")))
    import table1_rho_box

    return table1_rho_box


def test_the_box_log_was_made_with_todays_protocol_and_thresholds():
    """The header records the scenes' settings and the claims' thresholds (HEALING_RESOLUTION,
    STEADY_RESOLUTION, the direct-effect band): change one and the log is stale until rerun."""
    import json

    header = _box_log()[0]
    assert header["kind"] == "header" and header["preset"] == "table1-rho"
    assert json.loads(json.dumps(_box_script().protocol())) == header["protocol"]


def test_each_figures_predictions_take_their_own_rows_of_the_box_log():
    """Fig 2's counted predictions carry the log's 'fig2: ' shares and Fig 3's its 'fig3: '
    shares (both figures have an 'outside the stick-slip regime' row, with different rates)."""
    import pandas as pd

    from stzlab.paper.base_rates import box_rates

    rates, pool = box_rates("table1-rho")
    heal = pd.DataFrame({"hold": [3.0, 10.0], "healing": [2e-4, 3e-4], "relaxation": [0.01, 0.02]})
    heal["hold_dilation"] = [0.2, 0.3]
    fig3 = T.slide_hold_claims("3", _run("table1-rho"), heal)
    fig2 = T.velocity_step_claims("2", _run("table1-rho"), _steps(0.54, 0.53))
    for figure, rows in (("fig2", fig2), ("fig3", fig3)):
        preds = [c for c in rows if c.role == K.PREDICTION and c.base_rate is not None]
        assert preds and all(c.base_rate == rates[f"{figure}: {c.claim}"] and c.base_pool == pool for c in preds)
    regime = "outside the stick-slip regime"
    assert rates[f"fig2: {regime}"] != rates[f"fig3: {regime}"]


def _rerun_pool(pool):
    script = _box_script()
    for d in pool:
        verdicts, a_over_p = script.claims_of(d["x"])
        assert a_over_p == pytest.approx(d["a_over_p"], rel=1e-9)
        assert verdicts == d["claims"]


def test_the_box_log_holds_what_the_claims_give_today():
    """The logged verdicts of the first target-meeting sets, rerun through the figures' own
    protocols and claim functions (benchmarks/table1_rho_box.py), are what the code gives now: a
    claim whose wording or measurement changed makes the log stale, and this fails."""
    from stzlab.paper.base_rates import meets_direct_effect

    pool = [d for d in _box_log()[1:] if "claims" in d and meets_direct_effect(d["a_over_p"])]
    assert len(pool) >= 100
    _rerun_pool(pool[:3])


@pytest.mark.slow
def test_the_whole_box_pool_holds_what_the_claims_give_today():
    """Every target-meeting set of the box log rerun (about a minute)."""
    from stzlab.paper.base_rates import meets_direct_effect

    _rerun_pool([d for d in _box_log()[1:] if "claims" in d and meets_direct_effect(d["a_over_p"])])


@pytest.mark.parametrize("shortest, ok", [(2e-4, True), (0.5e-4, False)])
def test_fig3_healing_after_every_hold_has_a_resolution(shortest, ok):
    """Fig 3's "peak friction on re-sliding after a hold": healing above 1e-4 (HEALING_RESOLUTION,
    about a biaxial record's friction noise) after every hold. Healing 2e-4, 3e-4, 5e-4 after
    3, 30, 100 s passes; 0.5e-4 after the shortest fails it. A resolution of 1e-3 or 1e-5 turns
    one around (the growth with hold time passes in both)."""
    import pandas as pd

    heal = pd.DataFrame(
        {"hold": [3.0, 30.0, 100.0], "healing": [shortest, 3e-4, 5e-4], "relaxation": 1e-3, "hold_dilation": -0.1}
    )
    rows = T.slide_hold_claims("3", _run("table1-rho"), heal)
    (peak,) = [c for c in rows if c.claim == "peak friction on re-sliding after a hold"]
    (grows,) = [c for c in rows if c.claim == "healing grows with hold time"]
    assert (peak.verdict == K.PASS) is ok and grows.verdict == K.PASS
