"""Held-out verdicts (issue 22 §4): every claim carries a role, figure verdicts count predictions."""

import json

from stzlab.explore import calibrate as C
from stzlab.explore.records import RunQuantities
from stzlab.paper import base_rates, lab_claims
from stzlab.paper import claims as K
from stzlab.paper.protocols import repository_path
from stzlab.paper.reproduce import claims_html, role_summary


def _claim(verdict, role, counts=True):
    return K.Claim("4", "p", "c", "s", "m", verdict, counts, role)


def test_figure_verdict_counts_predictions_only():
    assert K.figure_verdict([_claim(K.FAIL, K.TARGET), _claim(K.PASS, K.PREDICTION)]) == K.PASS
    assert K.figure_verdict([_claim(K.PASS, K.TARGET), _claim(K.FAIL, K.PREDICTION)]) == K.FAIL
    assert K.figure_verdict([_claim(K.PASS, K.TARGET)]) == K.UNTESTED  # nothing held out: nothing to judge
    assert K.figure_verdict([_claim(K.FAIL, K.PREDICTION, counts=False), _claim(K.PASS, K.PREDICTION)]) == K.PASS


def test_role_follows_what_the_preset_was_calibrated_on(tmp_path):
    preset = tmp_path / "p.json"
    preset.write_text(json.dumps({"r0": 1e-3, "_calibrated_on": [K.TARGETS["stick_slip"]]}))
    c = _claim(K.PASS, K.PREDICTION)
    assert K.with_role(c, str(preset), K.TARGETS["stick_slip"]).role == K.TARGET
    assert K.with_role(c, str(preset), K.TARGETS["thickness"]).role == K.PREDICTION
    assert K.with_role(c, str(preset), K.TARGETS["stick_slip"]).counts is False  # a target is shown, not counted
    assert K.with_role(c, "table1", K.TARGETS["stick_slip"]).role == K.PREDICTION  # a reference: "_calibrated_on": []
    undeclared = tmp_path / "tuned.json"  # a hand-tuned set that does not say what it was tuned on
    undeclared.write_text(json.dumps({"r0": 1e-3, "p1": 30.0}))
    assert K.with_role(c, str(undeclared), K.TARGETS["recurrence_other"]).role == K.TARGET


def test_claim_tables_name_real_calibration_targets_and_the_preset_its_true_targets():
    claims = C.load_targets(repository_path("data", "paper_claims.toml"))
    names = {t.name for t in claims.targets}
    assert set(K.TARGETS.values()) <= names
    fitted = {t.name for t in claims.targets if t.role == "target"}
    assert base_rates.calibrated_on("paper-calibrated") == fitted
    # the split the issue asks for: Fig 4's regime and the 8 MPa recurrence are targets, the
    # other pressures' recurrence and Figs 6-8 are held out
    assert {K.TARGETS[k] for k in ("stick_slip", "steady", "recurrence_8")} <= fitted
    held = names - fitted
    assert {K.TARGETS[k] for k in ("recurrence_other", "chi_rise", "stick_rate", "slope", "chi_spread")} <= held


def test_scores_count_targets_and_report_predictions():
    claims = C.Claims(
        (8.0,),
        5.0,
        200.0,
        (
            C.Target("a", "recurrence", (8.0,), 10.0, 20.0),
            C.Target("b", "thickness_drop", (8.0,), 9.0, 15.0, role="prediction"),
        ),
    )
    out = C.score({"8.0": RunQuantities(recurrence=12.0, thickness_drop=30.0)}, claims)
    assert out.passed and out.score == 0.0 and out.n_met == 1 and out.predictions_met == 0
    assert out.distances["b"] == 2.5  # 15 µm over, in 6 µm band widths


def test_index_html_shows_both_roles():
    rows = [dict(_claim(K.PASS, K.TARGET).__dict__), dict(_claim(K.FAIL, K.PREDICTION).__dict__)]
    html = claims_html({"figure": "", "verdict": "fail", "claims": rows})
    assert ">target<" in html and ">prediction<" in html and "(not counted)" in html
    assert role_summary(rows) == "predictions: 0 of 1 pass; targets (not counted): 1 of 1 pass"


def test_record_claims_are_counted_predictions_with_distances():
    rows = lab_claims.record_claims("5", "table1")  # Table 1 slides stably: every record value is undefined
    assert len(rows) == 5 and all(r.role == K.PREDICTION and r.counts for r in rows)
    assert all(r.verdict == K.FAIL and "distance –" in r.measured for r in rows)
    assert K.figure_verdict(rows) == K.FAIL


def test_a_generated_preset_that_does_not_say_what_it_was_fitted_to_predicts_nothing(tmp_path):
    preset = tmp_path / "g.json"
    preset.write_text(json.dumps({"r0": 1e-3, "_source": "some fit"}))
    assert K.with_role(_claim(K.PASS, K.PREDICTION), str(preset), K.TARGETS["slope"]).role == K.TARGET
    assert K.with_role(_claim(K.PASS, K.PREDICTION), str(preset), "").role == K.TARGET


def test_claim_table_escapes_markup_in_claims():
    """The jinja2 templates autoescape: text from a notebook cannot inject HTML into the index."""
    rows = [{"source": "<script>", "claim": "a & b", "stated": "<1", "measured": 2, "verdict": "pass"}]
    html = claims_html({"figure": "<b>x</b>", "verdict": "pass", "claims": rows})
    assert "<script>" not in html and "&lt;script&gt;" in html and "a &amp; b" in html
    assert "&lt;b&gt;x&lt;/b&gt;" in html
