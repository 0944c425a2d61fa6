"""``stzlab.errors``: misuse of the Python API raises the StzlabError family with what was expected (issue 21: raw Python errors from the API)."""

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import StzlabError


# --------------------------------------------------------------------------- detect API
def sawtooth(n_events=5, period=10.0, drop=0.5, dt=1e-3):
    """Stick-slip saw-tooth with known onsets: load at drop/period MPa/s from 4.5 MPa, drop
    ``drop`` MPa in 3 ms at t = period, 2 period, ... (normal stress 8 MPa)."""
    t = np.arange(0.0, period * (n_events + 0.5), dt)
    phase = np.mod(t, period)
    tau = 4.5 + drop * phase / period
    falling = phase < 3e-3
    tau[falling & (t > 1)] = 4.5 + drop * (1 - phase[falling & (t > 1)] / 3e-3)
    rng = np.random.default_rng(0)
    return pd.DataFrame(
        {
            "time": t,
            "shear_stress": tau + rng.normal(0, 1e-3, t.size),
            "normal_stress": 8.0 + rng.normal(0, 1e-3, t.size),
        }
    )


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
