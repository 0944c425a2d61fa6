"""stzlab.events.stats: the initial loading slope (docs/events.md, ``loading_slopes``) is fitted
over the first 20 % of the time to the first onset (INITIAL_SLOPE_FRACTION). Truth: a record
loaded at a known elastic 0.2 MPa/s after a 0.5 s seating toe (flat: the piston taking up
the play), bending over to 0.05 MPa/s at 15 s, with its first event at 50 s."""

import numpy as np
import pandas as pd
import pytest

from stzlab.events import stats


def test_the_initial_loading_slope_is_the_elastic_one_over_the_first_fifth():
    """Over 0-10 s the line through the loading is the elastic 0.2 MPa/s (the toe tilts it by
    1 %); over the first 2 % (0-1 s) half of it is the toe (0.1 MPa/s), over twice the time to
    the onset the bent-over and post-event stress (0.07 MPa/s): a rule of 0.02 or 2 misreads it."""
    t = np.arange(6000) / 100.0
    elastic = np.where(t < 0.5, 0.5, 0.5 + 0.2 * (t - 0.5))
    s = np.where(t < 15.0, elastic, 0.5 + 0.2 * 14.5 + 0.05 * (t - 15.0))
    cat = pd.DataFrame({"t_onset": [50.0], "t_end": [50.1]})
    initial, stick = stats.loading_slopes(t, s, cat)
    assert initial == pytest.approx(0.2, rel=0.03)
    assert np.isnan(stick)  # one event: no stick phase between two
