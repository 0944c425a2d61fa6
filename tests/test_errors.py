"""``stzlab.errors``: misuse of the Python API raises the StzlabError family with what was expected (issue 21: raw Python errors from the API)."""

import pytest

from stzlab.errors import StzlabError
from tests.helpers import sawtooth

# --------------------------------------------------------------------------- detect API


# ------------------------------------------------------------------------ API errors
def _misuse(case, tmp_path):
    from stzlab import data, events

    rec = sawtooth(n_events=2)
    return {
        "summarize a record": lambda: events.summarize(rec),
        "write a list": lambda: data.write([1, 2], tmp_path / "x.csv"),
        "a string threshold": lambda: events.detect(rec, min_drop="0.1"),
        "a number as path": lambda: data.read(3),
    }[case]


@pytest.mark.parametrize(
    "case, says",
    [
        ("summarize a record", "needs an event catalogue.*run stzlab.events.detect"),
        ("write a list", "needs a pandas DataFrame, got list"),
        ("a string threshold", "min_drop = '0.1': must be a number"),
        ("a number as path", "must be a file name"),
    ],
)
def test_api_misuse_raises_stzlab_errors_that_say_what_was_expected(tmp_path, case, says):
    """These raised raw KeyError, AttributeError and TypeError."""
    with pytest.raises(StzlabError, match=says):
        _misuse(case, tmp_path)()
    assert not (tmp_path / "x.csv").exists()
