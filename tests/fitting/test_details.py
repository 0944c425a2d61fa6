"""How an STZ fit's details read (``stzlab.fitting.details``): the numbers a doubt or the
event statistics print beside a standard error carry enough digits to show their difference,
and the report heads its identifiability flags by what they mean."""

import re

import pytest

from stzlab.fitting import details

NUMBER = r"[-+]?\d+\.?\d*(?:e[-+]?\d+)?"


def _statistics(model, record, stderr):
    return {"mu_drop": {"record": record, "stderr": stderr, "model": model, "unit": ""}}


@pytest.mark.parametrize(
    ("record", "stderr"), [(0.1255977, 2.9e-6), (0.1255977, 3.1e-3), (12.34567, 2e-5), (9.66e-7, 1.3e-12)]
)
def test_a_doubt_prints_model_and_record_apart_by_their_standard_errors(record, stderr):
    """The printed model and record, read back, lie the printed number of standard errors
    apart (to the rounding of z): identical printed numbers would read 0."""
    model = record + 5.1 * stderr
    d = details.STZDetails(statistics=_statistics(model, record, stderr))
    (line,) = d.doubts(None)
    m = re.search(rf"({NUMBER}) against ({NUMBER}) ± ({NUMBER}) .*\(({NUMBER}) standard errors\)", line)
    assert m, line
    shown_model, shown_record, shown_sigma, z = map(float, m.groups())
    assert z == pytest.approx(5.1, abs=0.05)
    assert (shown_model - shown_record) / shown_sigma == pytest.approx(z, rel=0.05), line


def test_the_event_statistics_lines_show_the_difference_too():
    d = details.STZDetails(statistics=_statistics(0.1255977 + 5.1 * 2.9e-6, 0.1255977, 2.9e-6))
    line = next(x for x in d.report_sections(None) if "mu_drop:" in x)
    m = re.search(rf"({NUMBER}) ± ({NUMBER}), model ({NUMBER})", line)
    shown_record, shown_sigma, shown_model = map(float, m.groups())
    assert (shown_model - shown_record) / shown_sigma == pytest.approx(5.1, rel=0.05), line
