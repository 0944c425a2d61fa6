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


def _sections(stderr, correl):
    from types import SimpleNamespace

    from stzlab.fitting import stz_search

    values = {"mu1": 0.5, "mu2": 0.2, "r0": 2e-3}
    result = SimpleNamespace(stderr=stderr, values=values, correl=correl)
    flags = stz_search.unconstrained(result, list(values))
    return flags, "\n".join(details.STZDetails(unconstrained=flags).report_sections(None))


def _heading_of(text, name):
    """The [[heading]] the line of ``name`` stands under."""
    heading = None
    for line in text.splitlines():
        if line.startswith("[["):
            heading = line
        elif line.strip().startswith(f"{name}:"):
            return heading
    return None


def test_a_correlated_parameter_with_a_small_sigma_is_not_called_unconstrained():
    """mu1 and mu2 at σ 0.03 % but correlated 0.96 (above the 0.95 flag): listed as correlated,
    not as "Not constrained"; r0 with σ above its value is not constrained; a correlation of
    0.94 flags nothing."""
    r = 0.96
    flags, text = _sections({"mu1": 1.5e-4, "mu2": 6e-5, "r0": 3e-3}, {"mu1": {"mu2": r}, "mu2": {"mu1": r}})
    assert set(flags) == {"mu1", "mu2", "r0"}
    assert _heading_of(text, "mu1").startswith("[[Correlated with another varied parameter]]"), text
    assert _heading_of(text, "mu2").startswith("[[Correlated"), text
    assert _heading_of(text, "r0").startswith("[[Not constrained by the record]]"), text
    flags, text = _sections({"mu1": 1.5e-4, "mu2": 6e-5, "r0": 1e-5}, {"mu1": {"mu2": 0.94}, "mu2": {"mu1": 0.94}})
    assert flags == {} and _heading_of(text, "mu1") is None and "Correlated" not in text
