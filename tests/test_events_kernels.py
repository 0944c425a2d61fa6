"""The compiled scanning passes (stzlab/events/_kernels.py) against the numpy passes they
replaced (tests/events_scan_reference.py, the code as it was): same record defaults, same
seeds, candidates and event indices, levels within 1e-9 MPa, on every synthetic shape at
10 Hz, 1 kHz and 10 kHz, on strongly non-uniform sampling and on noise-free records."""

import dataclasses
import sys
import pathlib

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import events_scan_reference as ref  # noqa: E402
from stzlab.data import synthetic  # noqa: E402
from stzlab.events import scan  # noqa: E402
from stzlab.events import signal  # noqa: E402
from stzlab.events.signal import Integral  # noqa: E402

RATES = (10.0, 1000.0, 10_000.0)
DURATION = {10.0: 300.0, 1000.0: 40.0, 10_000.0: 8.0}  # s; longest record per rate (test time)


def _shape_at(name, rate, **changes):
    """SHAPES[name] recorded at ``rate`` Hz (decimated from its source when that is an
    integer multiple of the rate, else generated at the rate), at most DURATION[rate] s."""
    shape = synthetic.SHAPES[name]
    source = shape.source_hz or shape.rate_hz
    source = source if source > rate and (source / rate) % 1 == 0 else None
    return dataclasses.replace(shape, rate_hz=rate, source_hz=source,
                               duration=min(shape.duration, DURATION[rate]), **changes)


def _record(shape):
    table = synthetic.generate(shape).table
    return table["time"].to_numpy(float), table["shear_stress"].to_numpy(float)


def _nonuniform(t, tau, seed=1):
    """Every third sample dropped at random and the rest jittered by up to 40 % of an
    interval: intervals vary by a factor of ~5 (strictly increasing)."""
    rng = np.random.default_rng(seed)
    keep = np.sort(np.concatenate(([0, t.size - 1], rng.choice(np.arange(1, t.size - 1),
                                                                 size=(2 * t.size) // 3, replace=False))))
    dt = np.median(np.diff(t))
    tj = t + rng.uniform(-0.2, 0.2, t.size) * dt
    return tj[keep], tau[keep]


def _fast_rise(cfg):
    def fast_rise(drop, duration):
        return max(scan.GLITCH_RATE_FRACTION * drop / max(duration, cfg.fine_interval),
                   scan.GLITCH_LOADING * cfg.loading_rate)
    return fast_rise


def _compare(t, tau):
    blocks = [(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)]
    cfg = ref.record_defaults(blocks)
    assert scan.record_defaults(blocks) == cfg
    for c in (cfg, dataclasses.replace(cfg, loading_rate=0.0)):  # also the noise-only threshold
        np.testing.assert_array_equal(scan.seeds(t, tau, c), ref.seeds(t, tau, c))
    assert scan.candidates(t, tau, cfg) == ref.candidates(t, tau, cfg)
    got = scan.find(t, tau, cfg, _fast_rise(cfg))
    want = ref.find(t, tau, cfg, _fast_rise(cfg))
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    np.testing.assert_allclose(got[2], want[2], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got[3], want[3], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(got[4], want[4])
    return len(want[0])


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("name", sorted(synthetic.SHAPES))
def test_find_matches_numpy_passes(name, rate):
    t, tau = _record(_shape_at(name, rate))
    _compare(t, tau)


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("name", ["fast", "glass_beads", "stepped"])
def test_find_matches_on_nonuniform_sampling(name, rate):
    t, tau = _nonuniform(*_record(_shape_at(name, rate)))
    _compare(t, tau)


@pytest.mark.parametrize("rate", RATES)
def test_find_matches_on_noise_free_records(rate):
    """Exactly smooth records: ties and thresholds met with no noise to hide a rounding
    difference."""
    n = _compare(*_record(_shape_at("fast", rate, noise=0.0)))
    assert n > 0


def test_a_long_10khz_record_matches():
    """36 s at 10 kHz (360 k rows): the coarse scales' skipping over quiet sticks."""
    shape = dataclasses.replace(synthetic.SHAPES["fast"], duration=36.0)
    assert _compare(*_record(shape)) > 10


def test_integral_arrays_are_bitwise_the_numpy_ones():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.1, 2.0, 20_000))
    y = rng.normal(3.0, 1.0, t.size)
    got, want = Integral(t, y), ref.Integral(t, y)
    x = rng.uniform(t[0] - 1, t[-1] + 1, 300)
    lazy = Integral(t, y)  # before its arrays exist: one pass at the needed intervals
    np.testing.assert_array_equal(lazy.mean(x, x + 3.0), want.mean(x, x + 3.0))
    np.testing.assert_array_equal(lazy.mean(x[:1], x[:1]), want.mean(x[:1], x[:1]))
    assert lazy.at(float(x[7] % t[-1]))[0] == want.at(float(x[7] % t[-1]))[0]
    assert got.ref == want.ref
    for name in ("y", "slope", "cum"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
    for a, b in zip(got.at(np.clip(x, t[0], t[-1])), want.at(np.clip(x, t[0], t[-1]))):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(got.mean(x, x + 3.0), want.mean(x, x + 3.0))


def test_extend_and_glitch_rise_match_on_random_seeds_and_windows():
    t, tau = _nonuniform(*_record(_shape_at("large_noisy", 1000.0)))
    rng = np.random.default_rng(4)
    for c in rng.integers(0, t.size, 200):
        h = rng.uniform(0.0, 0.1)
        assert scan.extend(t, tau, int(c), h, 2.0) == ref.extend(t, tau, int(c), h, 2.0)
    for _ in range(300):
        lo = rng.uniform(t[0] - 0.1, t[-1])
        hi = lo + rng.choice([0.0, 0.0015, 0.0025, 0.003, 0.01, 0.5, 3.0])  # 0 to ~3000 samples
        fast = rng.uniform(-1.0, 20.0)
        try:
            want = ref.glitch_rise(t, tau, lo, hi, fast)
        except IndexError:  # the numpy pass on a 3-sample window ending in a fast rise
            with pytest.raises(IndexError):
                scan.glitch_rise(t, tau, lo, hi, fast)
            continue
        assert scan.glitch_rise(t, tau, lo, hi, fast) == want


def test_quiet_line_agrees_with_polyfit():
    t, tau = _record(_shape_at("fast", 10_000.0))
    rng = np.random.default_rng(5)
    sigma = 1e-3 * float(np.mean(tau))
    for i in rng.integers(200, t.size - 200, 300):
        for side in (-1, 1):
            got = scan._quiet_line(tau, int(i), side, sigma, 0, t.size - 1)
            want = ref._quiet_line(tau, int(i), side, sigma, 0, t.size - 1)
            assert (got is None) == (want is None)
            if got is not None:
                assert abs(got - want) <= 1e-12


def _absurd(tau):
    """scan.absurd_limits + scan.absurd_rows in the reference's form."""
    limits = scan.absurd_limits(tau)
    first, count = scan.absurd_rows(tau, limits)
    return (first, float(tau[first]), count, limits[0], limits[1]) if count else None


def test_check_absurd_matches():
    rng = np.random.default_rng(6)
    t = np.arange(100_001) * 1e-3
    for tau in (rng.normal(4.0, 0.1, t.size), np.full(t.size, 2.5), rng.integers(0, 5, t.size) * 1.0):
        assert _absurd(tau) == ref.check_absurd(t, tau)
        bad = tau.copy()
        bad[[17, 5000, 99_999]] = [1e3, -1e3, 1e4]
        assert _absurd(bad) == ref.check_absurd(t, bad)


def test_trapezoid_weights_match():
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.1, 2.0, 1000))
    d = np.diff(t)
    want = np.concatenate(([d[0] / 2], (d[1:] + d[:-1]) / 2, [d[-1] / 2]))
    np.testing.assert_array_equal(signal.trapezoid_weights(t), want)


@pytest.mark.parametrize("kind", ["normal", "cauchy", "sorted", "periodic", "few_values"])
def test_percentile_pair_is_numpy_percentile(kind):
    rng = np.random.default_rng(8)
    n = 400_003
    x = {"normal": rng.normal(size=n), "cauchy": rng.standard_cauchy(n),
         "sorted": np.sort(rng.normal(size=n)), "periodic": np.tile(np.arange(997.0), n // 997),
         "few_values": rng.integers(0, 4, n) * 0.5}[kind]
    for q in ((0.1, 99.9), (0.5, 99.5), (5.0, 95.0)):
        assert signal.percentile_pair(x, *q) == tuple(float(v) for v in np.percentile(x, q))
