"""Sampling-rate segments and the time check shared by all readers."""

import numpy as np
import pytest

from stzlab.errors import DataError
from stzlab.data import meta


def test_sampling_segments_with_jitter():
    rng = np.random.default_rng(0)
    steps = np.concatenate([np.full(10, 1.0), np.full(50, 0.1),
                            1e-3 * (1 + 1e-4 * rng.standard_normal(1000))])
    time = np.cumsum(steps)
    rates, segments = meta.sampling(time)
    assert rates == [1.0, 10.0, 1000.0]
    assert segments == [[0, 9, 1.0], [10, 59, 10.0], [60, 1059, 1000.0]]


def test_sampling_from_exact_periods_equals_from_times():
    ticks = np.repeat([10000.0, 1000.0, 10.0, 1000.0], [5, 20, 300, 7])
    time = np.cumsum(ticks) / 1e4
    assert meta.sampling(time, step=ticks, step_scale=1e-4) == meta.sampling(time)
    assert meta.sampling(time)[1] == [[0, 4, 1.0], [5, 24, 10.0], [25, 324, 1000.0],
                                      [325, 331, 10.0]]


def test_irregular_sampling_is_summarised():
    time = np.cumsum(np.random.default_rng(1).uniform(0.5, 1.5, 5000))
    rates, segments = meta.sampling(time)
    assert segments == [] and 0 < len(rates) <= 200


def test_check_time_continues_across_a_boundary():
    meta.check_time([2.0, 3.0], "f", first_row=10, before=1.0)
    with pytest.raises(DataError, match=r"f: time repeated at data row 10 \(column 'time': 1.0 s "
                                        r"after 1.0 s\)"):
        meta.check_time([1.0, 3.0], "f", first_row=10, before=1.0)
