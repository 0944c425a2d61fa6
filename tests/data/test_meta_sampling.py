"""stzlab.data.meta.sampling: timestamp jitter is not a sampling segment, a rate change is.

A clock whose odd sample is late (or early) gives steps that change by more than the 0.1 %
tolerance for a row or two; those runs join their neighbour (meta.MIN_SEGMENT_ROWS) and
neighbours within meta.RATE_TOLERANCE merge, so ``stzlab info`` shows one segment and a
jitter figure (meta.step_jitter, checked against the jitter put in) instead of ~60 one-row
segments; a genuine change of rate stays a segment of its own.
"""

import numpy as np
import pytest

from stzlab.cli import main
from stzlab.data import meta


def _jittered(n=3000, dt=1e-3, late=60, by=2e-5, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    t[rng.choice(np.arange(1, n - 1), late, replace=False)] += by
    return t


def test_late_samples_make_one_segment_and_a_jitter_figure():
    t = _jittered()
    rates, segments = meta.sampling(t)
    assert rates == [1000.0] and segments == [[0, 2999, 1000.0]]
    # truth: each late sample makes two steps off by +-by; rms over n-1 steps, over dt
    expected = np.sqrt(2 * 60 * 2e-5**2 / 2999) / 1e-3
    assert meta.step_jitter(t, segments) == pytest.approx(expected, rel=0.05)
    assert meta.step_jitter(np.arange(100) * 0.01, [[0, 99, 100.0]]) == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize("factor", [10.0, 0.5, 1.05])
def test_a_genuine_rate_change_is_still_a_segment(factor):
    first = np.arange(2000) * 1e-3
    second = first[-1] + np.arange(1, 2001) * 1e-3 / factor
    t = np.concatenate((first, second))
    late = np.random.default_rng(2).choice(np.arange(1, t.size - 1), 80, replace=False)
    t[late] += 0.2 * np.diff(t)[late]  # 2 % of the samples late by a fifth of their step
    rates, segments = meta.sampling(t)
    assert [s[:2] for s in segments] == [[0, 1999], [2000, 3999]]
    assert rates == pytest.approx([1000.0, 1000.0 * factor], rel=0.01)


def test_a_run_of_min_segment_rows_is_kept():
    # exact periods: 5 rows at 1 Hz are a segment (look files log them), 2 rows are not
    for rows, kept in ((meta.MIN_SEGMENT_ROWS, True), (meta.MIN_SEGMENT_ROWS - 1, False)):
        t = np.concatenate((np.arange(50) * 0.1, 4.9 + np.arange(1, rows + 1) * 1.0))
        t = np.concatenate((t, t[-1] + np.arange(1, 51) * 0.1))
        _, segments = meta.sampling(t)
        assert (len(segments) == 3) is kept, (rows, segments)


def test_info_lists_one_segment_and_the_jitter(tmp_path, capsys):
    t = _jittered()
    path = tmp_path / "jitter.csv"
    path.write_text("time,shear_stress\n" + "".join(f"{v:.6f},5\n" for v in t))
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.count(" Hz\n") == 2  # the rates line and one segment
    assert "rows 0-2999: 1000 Hz" in out and "jitter    0.39 % of the time step" in out
