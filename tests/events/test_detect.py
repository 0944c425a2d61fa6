"""``events.detect`` on the tables users hand it (issue 21: time columns the detector could not read, stresses in Pa, a huge number without its row)."""

import warnings

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import StzlabError
from stzlab.recordmeta import meta_of
from tests.helpers import sawtooth

# --------------------------------------------------------------------------- detect API


@pytest.mark.parametrize("kind", ["timedelta", "datetime"])
def test_detect_reads_timedelta_and_datetime_time_as_seconds(kind):
    """pandas turned both into nanoseconds, so no event passed the thresholds in seconds."""
    from stzlab.events import detect

    rec = sawtooth()
    delta = pd.to_timedelta(rec["time"], unit="s")
    rec["time"] = delta if kind == "timedelta" else pd.Timestamp("2021-03-04 05:06:07") + delta
    cat = detect(rec)
    np.testing.assert_allclose(cat["t_onset"], [10.0, 20.0, 30.0, 40.0, 50.0], atol=0.01)


def test_detect_warns_about_stresses_in_pa():
    """The same record in Pa: the drops are 'MPa' drops of 5e5; detect must say so, as
    ``stzlab read`` and ``stzlab events`` do above 2000 MPa."""
    from stzlab.events import detect

    rec = sawtooth()
    rec[["shear_stress", "normal_stress"]] *= 1e6
    with pytest.warns(UserWarning) as caught:
        cat = detect(rec)
    said = [str(w.message) for w in caught]
    for name in ("shear_stress", "normal_stress"):
        assert any(name in w and "outside the plausible" in w for w in said)
        assert any(name in w for w in meta_of(cat).warnings)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        detect(sawtooth())  # in MPa: no warning


def test_detect_names_the_row_and_column_of_a_huge_number():
    """Issue 21: detect names the row and column of a huge number."""
    from stzlab.events import detect

    rec = sawtooth(n_events=2)
    rec.loc[len(rec)] = [1e308, 4.6, 8.0]
    with pytest.raises(StzlabError, match=rf"row {len(rec) - 1}, column 'time': 1e\+308 is too large"):
        detect(rec)
