"""The one check of a model's rate dependence against a step's (stzlab.fitting.rsf_steps
.rate_dependence_ratio and its RATE_RATIO_BAND), used by the p655 report (paper/p655.py)."""

import pytest

from stzlab.fitting import rsf_steps


@pytest.mark.parametrize(
    "model, inside",
    [
        (0.0021 * 2.9, True),
        (0.0021 * 3.1, False),  # the factor-3 edge above
        (0.0021 / 2.9, True),
        (0.0021 / 3.1, False),  # and below: a band widened or narrowed turns these red
        (0.0021 * 60, False),  # p655's 60x disagreement of the same sign: a sign check alone passed it
        (-0.0021, False),  # the opposite sign is never a match
    ],
)
def test_ratio_band_is_same_sign_within_a_factor_three(model, inside):
    assert rsf_steps.rate_dependence_ratio(model, 0.0021).within_band is inside


def test_a_number_with_its_interval_reads_like_a_step_fit():
    class Fit:
        a_minus_b, interval = 0.002, (0.0015, 0.0025)

    as_fit = rsf_steps.rate_dependence_ratio(0.003, Fit)
    as_number = rsf_steps.rate_dependence_ratio(0.003, 0.002, interval=(0.0015, 0.0025))
    assert as_fit == as_number and as_fit.ratio == pytest.approx(1.5) and not as_fit.agrees


def test_the_p655_report_uses_the_one_band():
    from stzlab.paper import p655

    assert p655.RATE_RATIO_BAND is rsf_steps.RATE_RATIO_BAND
    assert p655.rate_dependence_ratio is rsf_steps.rate_dependence_ratio
