"""stzlab.fitting.stz_search: which fitted STZ parameters the record does not constrain
(docs/rsf.md: a standard error above the value, SIGMA_LIMIT = 1). Truth: fit results written
by hand with known standard errors."""

from types import SimpleNamespace

import pytest

from stzlab.fitting import stz_search


@pytest.mark.parametrize("relative, flagged", [(0.5, False), (2.0, True)])
def test_a_parameter_with_a_standard_error_above_its_value_is_unconstrained(relative, flagged):
    """G0 = 0.7 with a standard error of half its value is constrained; twice its value is
    not ("standard error 1.4 > |value| 0.7"). A limit of 10 or 0.1 turns one around."""
    result = SimpleNamespace(values={"G0": 0.7}, stderr={"G0": relative * 0.7}, correl={})
    flags = stz_search.unconstrained(result, ["G0"])
    assert ("G0" in flags) is flagged
    if flagged:
        assert flags["G0"] == "standard error 1.4 > |value| 0.7"
