"""``stzlab info`` on a record with a logger dropout: the sampling rate and jitter of the
samples themselves, the gap reported on its own line (units.GAP_FACTOR, data.meta.time_gaps).

Truth: the records are built here, a regular 100 Hz clock with rows removed."""

import json

import numpy as np
import pytest

from stzlab.cli import main
from stzlab.data import meta


def _clock(dropouts, rate=100.0, span=300.0):
    """Times [s] of a ``rate`` Hz clock over ``span`` s without the (start, length) ``dropouts``
    (the last sample before each at ``start``)."""
    t = np.arange(round(span * rate)) / rate
    keep = np.ones(t.size, bool)
    for start, length in dropouts:
        keep &= ~((t > start + 1e-9) & (t < start + length - 1e-9))
    return t[keep]


def _info(tmp_path, capsys, t):
    path = tmp_path / "gap.csv"
    path.write_text("time,shear_stress\n" + "".join(f"{v:.4f},5\n" for v in t))
    assert main(["info", "--json", str(path)]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_5_s_gap_leaves_the_rate_and_jitter_of_a_100_hz_clock(tmp_path, capsys):
    info = _info(tmp_path, capsys, _clock([(120.0, 5.0)]))
    assert info["sampling_rates_hz"] == [100.0]
    assert len(info["sampling_segments"]) == 1
    assert info["sampling_jitter"] == pytest.approx(0.0, abs=1e-6)
    assert [(g["t_s"], g["length_s"]) for g in info["gaps"]] == [pytest.approx((120.0, 5.0))]


def test_the_gap_line(tmp_path, capsys):
    path = tmp_path / "gap.csv"
    path.write_text("time,shear_stress\n" + "".join(f"{v:.4f},5\n" for v in _clock([(120.0, 5.0)])))
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "gaps      1 gap, 5 s at t = 120 s" in out and "sampling  100 Hz" in out


@pytest.mark.parametrize("length, is_gap", [(0.2, True), (0.04, False)])
def test_the_gap_threshold(length, is_gap):
    # 0.2 s is 20 steps of 10 ms: a gap under GAP_FACTOR = 5 and not under 50; a 40 ms step
    # (4 steps) is sampling under 5 and would be a gap under 0.5
    t = _clock([(100.0, length)])
    gaps = meta.time_gaps(t)
    assert [(g.start, g.length) for g in gaps] == ([pytest.approx((100.0, length))] if is_gap else [])
    if is_gap:  # the clock's own rate, one segment
        assert meta.sampling(t) == ([100.0], [[0, t.size - 1, 100.0]])


def test_a_slower_segment_is_not_a_gap():
    # 100 Hz, then 60 s at 1 Hz, then 100 Hz: three segments, no gap
    slow = 59.99 + np.arange(1, 61)
    t = np.concatenate((np.arange(6000) / 100, slow, slow[-1] + np.arange(1, 6001) / 100))
    assert meta.time_gaps(t) == []
    assert meta.sampling(t)[0] == [100.0, 1.0]
