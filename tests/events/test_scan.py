"""``scan.find(stop=)``: the candidates a chunk measures when only onsets before ``stop``
matter are exactly the full pass's candidates with onset before it (same onsets, ends,
levels and glitch rises), and every candidate left out has its onset at or after it."""

import numpy as np
import pytest

from stzlab.events import scan
from stzlab.events.rules import fast_rise_rule
from stzlab.testing import synthetic


def _record(name="fast"):
    table = synthetic.generate(synthetic.SHAPES[name]).table
    return table["time"].to_numpy(float), table["shear_stress"].to_numpy(float)


@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.5, 0.77, 1.0])
def test_find_with_stop_keeps_every_candidate_with_an_earlier_onset(fraction):
    t, tau = _record()
    cfg = scan.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
    rule = fast_rise_rule(cfg)
    full = scan.find(t, tau, cfg, rule)
    stop = int(fraction * t.size)
    part = scan.find(t, tau, cfg, rule, stop=stop)
    n = part[0].size
    assert full[0].size >= 3  # the record has events on both sides of the stops tried
    assert np.all(full[0][n:] >= stop)  # what was left out could not be a chunk's own event
    assert np.sum(full[0] < stop) <= n <= full[0].size
    for got, want in zip(part, full):
        np.testing.assert_array_equal(got, want[:n])


@pytest.mark.parametrize("name", ["fast", "glass_beads"])
def test_find_with_stop_at_each_onset_keeps_that_event(name):
    """Stops just past and at each onset (glass_beads has an onset a sample before its
    candidate's peak sample: a stop there must keep it)."""
    t, tau = _record(name)
    cfg = scan.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
    rule = fast_rise_rule(cfg)
    full = scan.find(t, tau, cfg, rule)
    for k, on in enumerate(full[0].tolist()):
        for stop in (on, on + 1):
            part = scan.find(t, tau, cfg, rule, stop=stop)
            assert part[0].size >= k + (stop > on)
            for got, want in zip(part, full):
                np.testing.assert_array_equal(got, want[: got.size])
