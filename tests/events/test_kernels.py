"""The compiled scanning passes (stzlab/events/_kernels.py) against the numpy passes they
replaced (tests/events/events_scan_reference.py, the code as it was): same record defaults, same
seeds, candidates and event indices, levels within 1e-9 MPa, on every synthetic shape at
10 Hz, 1 kHz and 10 kHz, on strongly non-uniform sampling and on noise-free records."""

import dataclasses
import pathlib

import numpy as np
import pytest

from stzlab.errors import DataError  # noqa: E402
from stzlab.events import (
    scan,  # noqa: E402
    signal,  # noqa: E402
    store,  # noqa: E402
)
from stzlab.events.signal import Integral  # noqa: E402
from stzlab.testing import synthetic  # noqa: E402

from . import events_rows_reference as rows_ref  # noqa: E402
from . import events_scan_reference as ref  # noqa: E402

RATES = (10.0, 1000.0, 10_000.0)
DURATION = {10.0: 300.0, 1000.0: 40.0, 10_000.0: 8.0}  # s; longest record per rate (test time)


def _shape_at(name, rate, **changes):
    """SHAPES[name] recorded at ``rate`` Hz (decimated from its source when that is an
    integer multiple of the rate, else generated at the rate), at most DURATION[rate] s."""
    shape = synthetic.SHAPES[name]
    source = shape.source_hz or shape.rate_hz
    source = source if source > rate and (source / rate) % 1 == 0 else None
    return dataclasses.replace(
        shape, rate_hz=rate, source_hz=source, duration=min(shape.duration, DURATION[rate]), **changes
    )


def _record(shape):
    table = synthetic.generate(shape).table
    return table["time"].to_numpy(float), table["shear_stress"].to_numpy(float)


def _nonuniform(t, tau, seed=1):
    """Every third sample dropped at random and the rest jittered by up to 40 % of an
    interval: intervals vary by a factor of ~5 (strictly increasing)."""
    rng = np.random.default_rng(seed)
    keep = np.sort(
        np.concatenate(([0, t.size - 1], rng.choice(np.arange(1, t.size - 1), size=(2 * t.size) // 3, replace=False)))
    )
    dt = np.median(np.diff(t))
    tj = t + rng.uniform(-0.2, 0.2, t.size) * dt
    return tj[keep], tau[keep]


def _fast_rise(cfg):
    def fast_rise(drop, duration):
        return max(
            scan.GLITCH_RATE_FRACTION * drop / max(duration, cfg.fine_interval), scan.GLITCH_LOADING * cfg.loading_rate
        )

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
        a, b = np.searchsorted(t, lo, side="left"), np.searchsorted(t, hi, side="right")
        if b - a == 3:  # the reference's np.convolve 'same' gives 3 rates for 2 differences (and
            # may index past the end): the window's one smoothed rate (tau2 - tau0) / (t2 - t0)
            # is the rise, its gain tau2 - tau0 when faster than fast
            gain, rate = tau[a + 2] - tau[a], (tau[a + 2] - tau[a]) / (t[a + 2] - t[a])
            assert scan.glitch_rise(t, tau, lo, hi, fast) == pytest.approx(gain if rate > fast else 0.0, abs=1e-12)
            continue
        want = ref.glitch_rise(t, tau, lo, hi, fast)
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
    x = {
        "normal": rng.normal(size=n),
        "cauchy": rng.standard_cauchy(n),
        "sorted": np.sort(rng.normal(size=n)),
        "periodic": np.tile(np.arange(997.0), n // 997),
        "few_values": rng.integers(0, 4, n) * 0.5,
    }[kind]
    for q in ((0.1, 99.9), (0.5, 99.5), (5.0, 95.0)):
        assert signal.percentile_pair(x, *q) == tuple(float(v) for v in np.percentile(x, q))


def _scale_seeds_both(t, tau, cfg):
    """Per scale: (compiled seeds, numpy seeds) of scan.seeds' rule at that scale."""
    t = np.asarray(t, dtype=float)
    ig, want_ig = Integral(t, tau), ref.Integral(t, tau)
    cum = scan._kernels.running_integral(t, tau, ig.ref)
    np.testing.assert_array_equal(cum, want_ig.cum)
    inputs = scan._kernels.seed_inputs(t, tau, ig.ref, cum)
    assert inputs[:2] == (float(np.max(np.abs(ig.y))), float(np.max(np.abs(ig.cum))))
    assert inputs[2:4] == (float(np.min(np.diff(t))), float(np.max(np.diff(t))))
    out = []
    for w in cfg.scales:
        if w > 0.5 * (t[-1] - t[0]):
            break
        got = scan._kernels.scale_seeds(
            t, tau, ig.ref, cum, float(w), scan.RATE_SIGMAS * cfg.noise, scan.LOAD_FRACTION * cfg.loading_rate, *inputs
        )
        rate, noise = ref.scale_rate(t, want_ig, w)
        thr = np.maximum(scan.RATE_SIGMAS * cfg.noise * noise, scan.LOAD_FRACTION * cfg.loading_rate)
        starts, ends = ref.runs(rate < -thr)
        want = [a + int(np.argmin(rate[a : b + 1])) for a, b in zip(starts, ends)]
        out.append((w, got.tolist(), want))
    return out


@pytest.mark.parametrize("offset", [0.0, 3.6e3, 3.6e4])  # s: the record's start time
@pytest.mark.parametrize("timing", ["exact", "rounding", "jitter", "gap"])
def test_scale_seeds_on_grids_match_every_scale(offset, timing):
    """The grid pass (uniform sampling: window ends on samples) against the numpy rates,
    scale by scale: clock times far from zero, time jitter at the rounding level (some
    window ends within the grid tolerance, some not), jitter beyond it (the search path
    only), and a logging gap with one near-duplicate time (grid bounds over blocks of
    very different spacing)."""
    t, tau = _record(_shape_at("fast", 10_000.0))
    rng = np.random.default_rng(9)
    t = t + offset
    if timing == "rounding":
        t = t + rng.uniform(-1, 1, t.size) * 4e-16 * max(offset, 1.0) * rng.integers(0, 2, t.size)
    elif timing == "jitter":
        t = t + rng.uniform(-1e-7, 1e-7, t.size)
    elif timing == "gap":
        keep = np.ones(t.size, bool)
        keep[20_000:23_000] = False
        t, tau = t[keep], tau[keep]
        t[30_000] = t[29_999] + 1e-9
    assert np.all(np.diff(t) > 0)
    blocks = [(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)]
    cfg = ref.record_defaults(blocks)
    runs = 0
    for c in (cfg, dataclasses.replace(cfg, loading_rate=0.0)):
        for w, got, want in _scale_seeds_both(t, tau, c):
            assert got == want, f"scale {w} s"
            runs += len(want)
    assert runs > 20


def test_find_matches_on_the_real_p655_record():
    """The bundled p655 biax record (data/p655; its sample period steps between 1 s and
    1 ms, so grid blocks, mixed blocks and non-uniform stretches all occur, with real
    noise): the compiled passes give the numpy passes' seeds, candidates and events."""
    from stzlab import data as stz_data
    from stzlab.data import reduce

    root = pathlib.Path(__file__).resolve().parents[2] / "data" / "p655"
    table = reduce.apply(stz_data.read(root / "p655intact100l"), reduce.load_recipe(root / "p655_recipe.toml"))
    t, tau = table["time"].to_numpy(float), table["shear_stress"].to_numpy(float)
    ok = np.isfinite(t) & np.isfinite(tau)
    t, tau = t[ok], tau[ok]
    keep = np.concatenate(([True], np.diff(t) > 0))
    assert _compare(t[keep], tau[keep]) > 0


def test_kernel_cache_stamp_covers_every_compiled_function():
    """Every cached dispatcher of the detector's kernels lives in a file that the freshness
    hash (stzlab.jitcache) covers: an edit of a helper another file calls reaches the
    cached code."""
    from stzlab import jitcache
    from stzlab.events import _kernels

    sources = {f.resolve() for f in _kernels.source_files()}
    modules = (_kernels.common, _kernels.grid, _kernels.integral, _kernels.rows, _kernels.seeds, _kernels.walks)
    dispatchers = jitcache.cached_dispatchers(*modules)
    assert {"scale_seeds", "_grid_block", "seed_inputs", "running_integral", "extend_all"} <= {
        d.py_func.__name__ for d in dispatchers
    }
    for d in dispatchers:
        assert pathlib.Path(d.py_func.__code__.co_filename).resolve() in sources
    assert {pathlib.Path(m.__file__).resolve() for m in modules} | {
        pathlib.Path(_kernels.__file__).resolve()
    } == sources


def test_savitzky_golay_coefficients_are_scipys():
    """The level smoothing's coefficients (numpy's least squares) are bitwise those of
    scipy.signal.savgol_coeffs, for every length the detector uses and more."""
    from scipy.signal import savgol_coeffs

    for k in sorted(set(scan.FIT_LENGTHS) | set(range(1, 40)) | {100, 144}):
        np.testing.assert_array_equal(scan._sg_coeffs(k), savgol_coeffs(2 * k + 1, min(scan.SG_ORDER, 2 * k)))


def _chunk_rows(t, tau, c0, c1, w0, absurd, limit, sn):
    """store.check_rows as scan_chunk uses it, in the form of rows_ref.chunk_rows."""
    try:
        rows = store.check_rows(None, t, tau, c0, core=(c0 - w0, c1 - w0), absurd=absurd, gap=limit, sn=sn)
    except DataError as exc:
        return str(exc)
    gaps = (
        (0, -1, np.nan, np.nan)
        if rows.gap_count == 0
        else (
            rows.gap_count,
            w0 + rows.gap_first + 1,
            float(t[rows.gap_first]),
            float(t[rows.gap_first + 1] - t[rows.gap_first]),
        )
    )
    bad_sn = None if sn is None else (rows.sn_count, w0 + rows.sn_first if rows.sn_count else -1)
    return (rows.lo, rows.hi), gaps, bad_sn


def test_row_checks_match_the_numpy_checks():
    """One compiled pass (store.check_rows) against the numpy checks it replaced, on windows
    with bad rows (NaN, inf, absurd, repeated or falling times, gaps, normal stress <= 0)
    in the core, at its edges and in the overlaps."""
    rng = np.random.default_rng(11)
    for trial in range(600):
        n = int(rng.choice([rng.integers(5, 300), rng.integers(20_000, 60_000)]))
        t = np.cumsum(rng.uniform(0.5, 1.5, n))
        tau = rng.normal(4.0, 0.1, n)
        sn = rng.normal(8.0, 0.1, n)
        a = int(rng.integers(0, n - 1))
        b = int(rng.integers(a + 1, n + 1))
        for _ in range(int(rng.integers(0, 4))):
            j = int(rng.choice([rng.integers(0, n), a - 1, a, b - 1, b, 0, n - 1])) % n
            kind = rng.integers(0, 7)
            if kind == 0:
                t[j] = rng.choice([np.nan, np.inf, -np.inf])
            elif kind == 1:
                tau[j] = rng.choice([np.nan, np.inf])
            elif kind == 2:
                tau[j] = rng.choice([1e3, -1e3])
            elif kind == 3 and j > 0:
                t[j] = t[j - 1] - rng.choice([0.0, 0.5])
            elif kind == 4:
                t[j:] += rng.uniform(5, 50)
            elif kind == 5:
                sn[j] = rng.choice([0.0, -1.0, np.nan])
        absurd = (3.5, 4.5, 10.0) if trial % 3 else None
        for s in (sn, None):
            want = rows_ref.chunk_rows(None, t, tau, 1000 + a, 1000 + b, 1000, absurd, 3.0, s)
            got = _chunk_rows(t, tau, 1000 + a, 1000 + b, 1000, absurd, 3.0, s)
            if isinstance(want, str) or isinstance(got, str):
                assert got == want
            else:
                assert got[0] == want[0] and got[2] == want[2]
                np.testing.assert_equal(got[1], want[1])


def _random_record(rng):
    """A random stick-slip record as labs clock them: 10 Hz to 10 kHz, clock times from 0
    to Unix epoch seconds, t = i/rate, a running sum, rounding-level jitter, a logging
    pause or 6-decimal times; noise-free or noisy, sometimes a quantised load cell."""
    rate = rng.choice([10.0, 100.0, 1000.0, 10_000.0])
    n = int(rng.integers(5_000, 40_000))
    off = rng.choice([0.0, 1.0, 123.456, 3.6e3, 3.6e4, 1.7e9])
    t = off + np.arange(n) / rate
    kind = rng.integers(0, 5)
    if kind == 1:
        t = off + np.cumsum(np.full(n, 1.0 / rate))
    elif kind == 2:
        t = t + rng.uniform(-1, 1, n) * rng.choice([1e-15, 1e-13, 1e-11]) * max(1.0, abs(off))
    elif kind == 3:
        t[n // 3 :] += rng.uniform(1, 50) / rate
    elif kind == 4:
        t = np.round(t, 6)
    t = np.maximum.accumulate(t)
    t = t[np.concatenate(([True], np.diff(t) > 0))]
    period = rng.uniform(0.05, 0.5) * (t[-1] - t[0])
    phase = ((t - t[0]) % period) / period
    tau = 5 + rng.uniform(0.001, 0.2) * period * phase - rng.uniform(0.05, 0.5) * (phase > rng.uniform(0.5, 0.99))
    noise = rng.choice([0.0, 1e-5, 1e-3, 1e-2])
    tau = tau + rng.normal(0, noise, t.size) if noise else tau
    return t, (np.round(tau, 3) if rng.random() < 0.2 else tau)


def test_scale_seeds_match_on_random_records():
    """25 random records (a differential test: 3,600 such records ran clean while the grid
    pass was written): every scale's seeds equal the numpy rates' on each."""
    rng = np.random.default_rng(10)
    for _ in range(25):
        t, tau = _random_record(rng)
        cfg = ref.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
        for c in (cfg, dataclasses.replace(cfg, loading_rate=0.0)):
            for w, got, want in _scale_seeds_both(t, tau, c):
                assert got == want, f"scale {w} s, t0 = {t[0]}"
