"""Base rates of predictions (stzlab.paper.base_rates) and what they do to a claim's count."""

import json

import pytest

from stzlab.paper import base_rates as BR
from stzlab.paper import claims as K

STEADY, REC8 = "steady sliding at 2 MPa and below", "recurrence 10-20 s at 8 MPa"


def _run(n_events, recurrence=float("nan")):
    return {
        "n_events": n_events,
        "recurrence": recurrence,
        "stress_drop": 0.5,
        "mu_drop": 0.05,
        "mu_peak": 0.5,
        "mu_trough": 0.45,
        "loading_rate": 0.1,
        "thickness_drop": 12.0,
        "chi_rise_fraction": 1.0,
        "chi_drop": 0.012,
        "stick_rate_ratio": 0.5,
    }


def _write_log(path, rows):
    with open(path, "w", encoding="utf-8") as fh:
        for i, (n2, rec8) in enumerate(rows):
            runs = {"2.0": _run(n2), "4.0": _run(10, 15.0), "6.0": _run(10, 12.0), "8.0": _run(10, rec8)}
            fh.write(json.dumps({"kind": "eval", "x": {"r0": 1e-3 * (1 + i)}, "per_run": runs}) + "\n")


def test_base_rate_is_the_share_of_target_meeting_sets_that_pass(tmp_path):
    """Synthetic truth: 12 sets slide steadily at 2 MPa, 3 of them recur in 10-20 s at 8 MPa;
    5 sets stick-slip at 2 MPa (all in band at 8 MPa) and are not target-meeting."""
    log = tmp_path / "a_log.jsonl"
    _write_log(log, [(0, 15.0)] * 3 + [(0, 30.0)] * 9 + [(5, 15.0)] * 5)
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12
    assert rates[REC8] == pytest.approx(3 / 12)
    assert rates[STEADY] == 1.0


def test_too_few_target_meeting_sets_give_no_base_rate(tmp_path):
    log = tmp_path / "b_log.jsonl"
    _write_log(log, [(0, 15.0)] * (BR.MIN_SETS - 1))
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == BR.MIN_SETS - 1 and REC8 not in rates


@pytest.mark.parametrize("rate, counted", [(0.89, True), (0.9, False), (1.0, False), (None, False)])
def test_a_prediction_implied_by_the_targets_is_shown_not_counted(monkeypatch, rate, counted):
    monkeypatch.setattr(BR, "base_rates", lambda preset: ({K.TARGETS["slope"]: rate} if rate is not None else {}, 50))
    row = K.with_role(K.Claim("8", "paper-calibrated", "c", "s", "m", K.PASS), "paper-calibrated", K.TARGETS["slope"])
    assert row.role == K.PREDICTION and row.base_rate == rate and row.counts is counted
    assert ("implied by the targets" in K.rate_note(row)) is (rate is not None and rate >= 0.9)


def test_a_reference_calibrated_on_nothing_has_no_base_rate_and_counts():
    row = K.with_role(K.Claim("4", "table1", "c", "s", "m", K.FAIL), "table1", K.TARGETS["slope"])
    assert row.role == K.PREDICTION and row.base_rate is None and row.counts


def test_paper_calibrated_base_rates_match_the_referees_reading():
    """Issue 29 (an independent review): the passing predictions hold for 89-100 % of the logged
    target-meeting sets; the discriminating ones (Δχ spread, peak rate, record values) rarely."""
    rates, n = BR.base_rates("paper-calibrated")
    assert n >= 500
    assert 0.85 <= rates[K.TARGETS["recurrence_other"]] < BR.IMPLIED
    for key in ("slope", "chi_drop", "stick_rate"):
        assert rates[K.TARGETS[key]] >= BR.IMPLIED, key
    assert rates[K.TARGETS["chi_spread"]] < 0.2
    assert rates[K.TARGETS["record_stress_drop"]] < 0.2
    assert rates["peak plastic rate >= 10x imposed"] < 0.5
    assert rates["recurrence ~ 1/v"] < 0.5
