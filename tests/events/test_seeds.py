"""``stzlab.events._kernels.seeds.scale_seeds`` on records whose runs below the threshold
span many grid blocks (slow slips, steps at coarse scales): the block shortcut
(``_below_block``) and the galloping skip (``_skip``) must give the numpy rates' seeds
(tests/events/events_scan_reference.py), scale by scale."""

import dataclasses

import numpy as np
import pytest

from stzlab.events import scan

from . import events_scan_reference as ref
from .test_kernels import _scale_seeds_both

SHAPES = ("box", "sine", "steepening", "easing", "steps")


def _slow_slip_record(rng, shape):
    """Uniformly sampled (100 Hz to 10 kHz, clock times from 0 to 1.7e9 s, sometimes
    rounding-level jitter) loading at rate L [MPa/s] with slow slips of 1 to 6 s whose
    slip rate [MPa/s] follows ``shape``: constant (box: equal rates, ties), a half sine
    (one minimum inside a run), steepening or easing (the minimum at the run's end or
    start), or steps of a sharp drop (short runs between long quiet stretches)."""
    rate = rng.choice([100.0, 1000.0, 10_000.0])
    n = int(rng.integers(20_000, 60_000))
    off = rng.choice([0.0, 123.456, 3.6e4, 1.7e9])
    dt = 1.0 / rate
    t = off + np.arange(n) * dt
    if rng.random() < 0.3:
        t = t + rng.uniform(-1, 1, n) * 1e-15 * max(1.0, off)
    load = rng.uniform(0.01, 0.2)
    v = np.full(n, load)
    span = n * dt
    for start in np.arange(rng.uniform(0.05, 0.2), 0.9, rng.uniform(0.15, 0.35)) * span:
        dur = min(rng.uniform(1.0, 6.0), 0.1 * span) if shape != "steps" else 2.5 * dt
        a, b = int(start / dt), int((start + dur) / dt)
        x = np.linspace(0.0, 1.0, b - a)
        profile = {"box": np.ones_like(x), "sine": np.sin(np.pi * x), "steepening": 0.2 + x, "easing": 1.2 - x}
        v[a:b] -= rng.uniform(2.0, 20.0) * load * profile.get(shape, np.ones_like(x)) * (1 if shape != "steps" else 50)
    tau = 5.0 + np.concatenate(([0.0], np.cumsum(v[:-1]) * dt))
    noise = rng.choice([0.0, 1e-6, 1e-4, 1e-3])
    tau = tau + rng.normal(0.0, noise, n) if noise else tau
    return t, (np.round(tau, 4) if rng.random() < 0.2 else tau)


@pytest.mark.parametrize("shape", SHAPES)
def test_scale_seeds_match_on_slow_slips(shape):
    rng = np.random.default_rng(SHAPES.index(shape) + 40)
    long_runs = 0
    for _ in range(6):
        t, tau = _slow_slip_record(rng, shape)
        cfg = ref.record_defaults([(t[a:b], tau[a:b]) for a, b in scan.sample_blocks(t.size)])
        for c in (cfg, dataclasses.replace(cfg, loading_rate=0.0)):
            for w, got, want in _scale_seeds_both(t, tau, c):
                assert got == want, f"{shape}: scale {w} s, t0 = {t[0]}"
                long_runs += sum(1 for s in want if w > 100 * (t[1] - t[0]))
    assert long_runs > 0  # coarse scales (windows of >= 100 samples) found runs
