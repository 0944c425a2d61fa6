"""How a claim row is shown (``stzlab.paper.claims.as_shown``): a row no verdict counts and the
targets do not imply (Fig 4's calibration claims of paper-calibrated) reads "information", so
the page's "a figure's verdict counts its predictions only" holds for every row it marks
"prediction"; base rates come from the real calibration logs of paper-calibrated."""

from stzlab.paper import base_rates
from stzlab.paper import claims as K
from stzlab.paper.index import claims_html

PRESET = "paper-calibrated"


def _row(target, counts):
    claim = K.Claim("4", f"{PRESET} (calibration claim)", target, "s", "m", K.FAIL, counts)
    return K.as_shown(K.with_role(claim, PRESET, target))


def test_a_row_shown_for_context_is_information_whatever_its_base_rate():
    rates, _ = base_rates.base_rates(PRESET)
    name = K.TARGETS["record_recurrence"]
    assert rates.get(name) is not None and rates[name] < base_rates.IMPLIED  # a rate the page used to show
    shown = _row(name, counts=False)
    assert shown.role == K.INFORMATION and shown.base_rate is None and not shown.counts
    counted = _row(name, counts=True)
    assert counted.role == K.PREDICTION and counted.counts and counted.base_rate == rates[name]


def test_every_row_the_page_marks_prediction_and_not_counted_is_implied_by_the_targets():
    rows = [_row(n, c) for n in K.TARGETS.values() for c in (False, True)]
    for r in rows:
        if r.role == K.PREDICTION and not r.counts:
            assert r.base_rate is not None and r.base_rate >= base_rates.IMPLIED, r
    html = claims_html({"verdict": K.figure_verdict(rows), "figure": "Fig 4", "claims": [r.__dict__ for r in rows]})
    info_cells = html.count('<td class="information">information</td>')
    assert info_cells == sum(r.role == K.INFORMATION for r in rows) > 0
