"""Fig 4's calibration-claim rows (``stzlab.paper.lab_claims.calibration_claims``): shown for
context, so no row reads "prediction" (the page says a figure's verdict counts its
predictions only); the rows the preset's file says it was calibrated on read "target"."""

from stzlab.paper import base_rates, lab_claims
from stzlab.paper import claims as K


def test_calibration_claims_are_targets_or_information_never_counted():
    preset = "paper-calibrated"
    rows = [K.as_shown(c) for c in lab_claims.calibration_claims("4", preset)]
    calibrated = set(base_rates.calibrated_on(preset))
    assert {r.claim for r in rows if r.role == K.TARGET} == calibrated & {r.claim for r in rows}
    others = [r for r in rows if r.claim not in calibrated]
    assert others and all(r.role == K.INFORMATION and r.base_rate is None for r in others)
    assert not any(r.counts for r in rows)
    assert K.figure_verdict(rows) == K.UNTESTED  # nothing here can decide Fig 4's verdict
