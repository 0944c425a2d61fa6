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


def _sawtooth_with_small_drops(small, at=(35.0, 75.0), noise=1e-4, seed=0):
    """time [s] and shear stress [MPa] at 100 Hz over 120 s: loading at 0.05 MPa/s from 1.5 to
    2.0 MPa, then a 0.5 MPa drop over 0.05 s, every ~10 s; plus a drop of ``small[k]`` MPa over
    0.02 s at ``at[k]`` s, kept until the next large drop; and ``noise`` MPa."""
    t = np.arange(12000) / 100.0
    tau, s, fall = np.empty(t.size), 1.5, 0
    for i in range(t.size):
        s, fall = (s - 0.1, fall - 1) if fall else (s + 0.05 / 100.0, 0)
        if not fall and s >= 2.0:
            fall = 5
        tau[i] = s
    large = t[1:][np.diff(tau) < -0.05]
    for size, t0 in zip(small, at):
        until = large[large > t0][0]
        tau -= size * np.clip((t - t0) / 0.02, 0.0, 1.0) * (t < until)
    return t, tau + np.random.default_rng(seed).normal(0.0, noise, t.size)


def test_the_default_least_drop_is_a_hundredth_of_the_stress_range():
    """docs/events.md: the default min_drop is max(10 σ, 1 % of the record's stress range)
    (DROP_FRACTION). On a 0.5 MPa sawtooth with 1e-4 MPa of noise (10 σ = 0.001 MPa) the
    percent (0.005 MPa) decides: a sudden drop within a stick of 0.02 MPa (0.019 measured, the
    loading goes on) is an event, one of 0.004 (0.003 measured, still 30 σ) is not. A fraction
    of 10 % would lose the first, one of 0.1 % (10 σ then deciding) keep the second."""
    import pandas as pd

    from stzlab import events

    t, tau = _sawtooth_with_small_drops((0.02, 0.004))
    onsets = events.detect(pd.DataFrame({"time": t, "shear_stress": tau}))["t_onset"].to_numpy()
    assert len(onsets) == 12  # eleven large drops and the 0.02 MPa one
    assert np.min(np.abs(onsets - 35.0)) < 0.05 and np.min(np.abs(onsets - 75.0)) > 1.0


def _bump(t, t0, rise_s, size, fall_s=1.0):
    """Stress [MPa] rising by ``size`` over ``rise_s`` s from ``t0`` s, then falling back over ``fall_s`` s."""
    return size * (np.clip((t - t0) / rise_s, 0.0, 1.0) - np.clip((t - t0 - rise_s) / fall_s, 0.0, 1.0))


def test_a_glitch_rises_faster_than_five_times_the_stick_loading():
    """docs/events.md step 5: a rise before a drop is a glitch's (the drop is no event) when
    faster than 5 × the stick loading rate (GLITCH_LOADING) and than 10 % of the drop's fall
    rate (here 0.03 MPa/s, the loading rule decides). On the 0.05 MPa/s sawtooth, 0.3 MPa up
    and back over 1 s: up in 0.5 s (12 × the loading) is a spike, up in 2 s (3 ×) loading
    before a slow slip, which stays. A factor of 50 would keep the spike, one of 0.5 drop
    the slow slip."""
    import pandas as pd

    from stzlab import events

    t, tau = _sawtooth_with_small_drops(())
    tau = tau + _bump(t, 34.0, 0.5, 0.3) + _bump(t, 73.0, 2.0, 0.3)
    onsets = events.detect(pd.DataFrame({"time": t, "shear_stress": tau}))["t_onset"].to_numpy()
    assert np.min(np.abs(onsets - 34.5)) > 1.0  # the spike's fall
    assert np.min(np.abs(onsets - 75.0)) < 0.05  # the slow slip's
    assert len(onsets) == 12


def test_a_seed_outside_its_merged_span_is_read_at_the_spans_nearest_end():
    """Merging overlapping candidate spans can leave a span's seed beyond its search window (a
    raw-count record read as MPa did): the peak and trough are then sought from the window's
    nearest end, as for a seed there, instead of failing on an empty window."""
    from types import SimpleNamespace

    from stzlab.events import scan

    t = np.arange(0.0, 10.0, 0.01)
    tau = np.where(t < 5.0, 1.0 + 0.1 * t, 1.0 + 0.1 * t - 0.5)  # a 0.5 MPa drop at 5 s
    tau = tau + np.random.default_rng(0).normal(0.0, 1e-3, t.size)
    cfg = SimpleNamespace(noise=1e-3)
    spans = [(490, 510)]
    at_end = scan.measure(t, tau, spans, [t.size - 1], cfg)  # the window ends with the record
    outside = scan.measure(t, tau, spans, [700], cfg)
    for a, b in zip(at_end, outside):
        np.testing.assert_array_equal(a, b)
    assert 0 <= at_end[0][0] <= 510 and at_end[0][0] <= at_end[1][0] < t.size  # onset, end inside the record


def test_grouped_mad_is_the_spread_within_groups_not_between_their_levels():
    from stzlab.events.signal import MAD, grouped_mad

    rng = np.random.default_rng(11)
    values = rng.normal(0.0, 2.0, 4001)
    one = grouped_mad(values, np.zeros(values.size, dtype=np.int64))
    assert one == MAD * float(np.median(np.abs(values - np.median(values))))
    assert one == pytest.approx(2.0, rel=0.1)
    levels = np.where(np.arange(values.size) < 2000, 0, 1)  # two loadings, levels 100 apart
    assert grouped_mad(values + 100.0 * levels, levels) == pytest.approx(one, rel=0.05)
    assert grouped_mad(values + 100.0 * levels, np.zeros(values.size)) > 5 * one  # the levels read as spread


def test_seeds_on_a_reused_running_integral_array_are_the_numpy_rates_seeds():
    """scan.seeds writes its running integral into this thread's kept array
    (``stzlab.reuse``): poisoned with NaN beforehand, every value must be overwritten, so
    the seeds equal the numpy rates' (tests/events/events_scan_reference.py)."""
    from stzlab import reuse

    from .test_kernels import _scale_seeds_both

    rng = np.random.default_rng(12)
    n = reuse.MIN_ROWS + 5_000
    t = 50.0 + np.arange(n) * 1e-3
    tau = 5.0 + 0.02 * (t - t[0]) - 0.3 * np.floor((t - t[0]) / rng.uniform(9.0, 11.0)) + rng.normal(0, 1e-4, n)
    cfg = scan.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
    poisoned = reuse.take("running integral", n)
    poisoned[:] = np.nan
    address = poisoned.__array_interface__["data"][0]
    del poisoned
    got = scan.seeds(t, tau, cfg)
    again = reuse.take("running integral", n)
    assert again.__array_interface__["data"][0] == address  # seeds used (and let go of) the kept array
    del again
    want = np.unique(np.concatenate([w for _, _, w in _scale_seeds_both(t, tau, cfg)]).astype(np.int64))
    assert want.size > 20
    np.testing.assert_array_equal(got, want)
