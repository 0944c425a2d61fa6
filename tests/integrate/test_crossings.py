"""stzlab.integrate.crossings: which rate-crossing pairs of a simulation are slip events
(docs/model.md §8). Truth: crossing tables written by hand, each pair's peak rate ratio and
friction drop known."""

import numpy as np
import pytest

from stzlab.integrate.crossings import pair_crossings


@pytest.mark.parametrize("mu_drop, event", [(3e-4, True), (3e-5, False)])
def test_a_rate_excursion_is_an_event_only_with_a_friction_drop_of_1e_4(mu_drop, event):
    """A pair of crossings (up at 10 s, down at 10.2 s, peak 50 × the imposed rate) is a slip
    event when friction drops by at least 1e-4 (MIN_MU_DROP) between them: 3e-4 is a (small)
    stress drop, 3e-5 the size of the integration noise's spikes near the yield surface
    (Δmu ~ 1e-5 at loose tolerances). A floor of 1e-3 or 1e-5 turns one around."""
    crossings = [(10.0, 1), (10.2, -1)]
    states = np.array([[0.6, 1.0], [0.6 - mu_drop, 1.0]])
    ev = pair_crossings(crossings, [np.nan, 50.0], states, ("mu", "chi"))
    assert len(ev) == (1 if event else 0)
    if event:
        assert ev["t_onset"].iloc[0] == 10.0 and ev["mu_end"].iloc[0] == pytest.approx(0.6 - mu_drop)


@pytest.mark.parametrize("peak, event", [(5.0, True), (1.5, False)])
def test_a_rate_excursion_is_an_event_only_past_twice_the_imposed_rate(peak, event):
    """SLIP_FACTOR (2, docs/model.md §8): the same pair with a friction drop of 3e-4 is a slip
    event when its peak rate reaches twice the imposed rate: 5 × is, 1.5 × is a creep
    oscillation about the imposed rate. A factor of 20 or 0.2 turns one around."""
    states = np.array([[0.6, 1.0], [0.6 - 3e-4, 1.0]])
    ev = pair_crossings([(10.0, 1), (10.2, -1)], [np.nan, peak], states, ("mu", "chi"))
    assert len(ev) == (1 if event else 0)
