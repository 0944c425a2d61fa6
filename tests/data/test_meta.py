"""Sampling-rate segments and the time check shared by all readers."""

import numpy as np
import pytest

from stzlab.data import meta
from stzlab.errors import DataError


def test_sampling_segments_with_jitter():
    rng = np.random.default_rng(0)
    steps = np.concatenate([np.full(10, 1.0), np.full(50, 0.1), 1e-3 * (1 + 1e-4 * rng.standard_normal(1000))])
    time = np.cumsum(steps)
    rates, segments = meta.sampling(time)
    assert rates == [1.0, 10.0, 1000.0]
    assert segments == [[0, 9, 1.0], [10, 59, 10.0], [60, 1059, 1000.0]]


def test_sampling_from_exact_periods_equals_from_times():
    ticks = np.repeat([10000.0, 1000.0, 10.0, 1000.0], [5, 20, 300, 7])
    time = np.cumsum(ticks) / 1e4
    assert meta.sampling(time, step=ticks, step_scale=1e-4) == meta.sampling(time)
    assert meta.sampling(time)[1] == [[0, 4, 1.0], [5, 24, 10.0], [25, 324, 1000.0], [325, 331, 10.0]]


def test_irregular_sampling_is_summarised():
    time = np.cumsum(np.random.default_rng(1).uniform(0.5, 1.5, 5000))
    rates, segments = meta.sampling(time)
    assert segments == [] and 0 < len(rates) <= 200


def test_check_time_continues_across_a_boundary():
    meta.check_time([2.0, 3.0], "f", first_row=10, before=1.0)
    with pytest.raises(
        DataError,
        match=r"f: time repeated at data row 10 \(column 'time': 1.0 s "
        r"after 1.0 s\)",
    ):
        meta.check_time([1.0, 3.0], "f", first_row=10, before=1.0)


def _records():
    rng = np.random.default_rng(1)
    ticks = np.repeat([10, 100, 1000, 10, 1], [50, 30, 20, 40, 60]).astype(np.float32)
    yield np.cumsum(ticks.astype(float)) / 1e4, ticks  # exact periods
    yield np.cumsum(ticks.astype(float)) / 1e4, None  # the same from the times
    yield np.cumsum(rng.uniform(0.5, 1.5, 30000)), None  # irregular: summarised
    tk = rng.integers(1, 5, 30000).astype(np.float32)
    yield np.cumsum(tk.astype(float)) / 1e4, tk  # irregular exact periods
    t = np.arange(1, 5000) * 1e-3
    t[2000:] += np.cumsum(np.full(2999, 1e-3))
    yield t, None  # a rate change inside a chunk or at its edge
    yield np.array([1.0, 2.0]), None
    yield np.array([1.0, 2.0, 2.5]), np.array([1.0, 1.0, 0.5])


@pytest.mark.parametrize("rows", [1, 2, 7, 1000, 10**6])
def test_streamed_sampling_equals_the_whole_record(rows):
    for t, step in _records():
        scale = 1e-4 if step is not None else 1.0
        whole = meta.sampling(t, step=step, step_scale=scale)
        acc = meta.Sampling(step_scale=scale)
        for i in range(0, t.size, rows):
            acc.add(t[i : i + rows], None if step is None else step[i : i + rows])
        again = lambda t=t: (t[i : i + rows] for i in range(0, t.size, rows))  # noqa: E731
        assert acc.result(again) == whole
