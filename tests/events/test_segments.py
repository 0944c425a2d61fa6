"""stzlab.events.segments: the plateaus of a stepped normal stress (docs/events.md, "--segment-by").
Truth: a synthetic normal-stress column with steps of known size and timing, sampled at 100 Hz
with 1e-4 MPa of noise. A step is a change of the 1 s median larger than max(2 % of the level,
10 noise sigmas) (STEP_FRACTION); a stretch of at least 5 s between steps is a plateau
(MIN_PLATEAU). Each case sits within a factor 2-5 of one rule, so the rule moved tenfold
either way turns one case around."""

import numpy as np
import pytest

from stzlab.events import segments

RATE, NOISE = 100.0, 1e-4


def _stepped(levels, times, span, seed=0):
    """(time [s], normal stress [MPa]): ``levels[0]`` until ``times[0]``, ``levels[k]`` from
    ``times[k - 1]``, over ``span`` s, plus noise."""
    t = np.arange(round(span * RATE)) / RATE
    y = np.full(t.size, float(levels[0]))
    for level, at in zip(levels[1:], times):
        y[t >= at] = level
    return t, y + np.random.default_rng(seed).normal(0.0, NOISE, t.size)


@pytest.mark.parametrize("after, stepped", [(5.3, True), (5.05, False)])
def test_a_step_is_a_change_beyond_two_percent_of_the_level(after, stepped):
    """5 → 5.3 MPa (6 %, 3000 noise sigmas) is a step between two plateaus; 5 → 5.05 MPa (1 %,
    still 500 sigmas) is one plateau: a load cell's drift, not a step. A rule of 20 % would
    miss the first, one of 0.2 % split the second."""
    t, y = _stepped((5.0, after), (30.0,), 60.0)
    plats, steps = segments.plateaus(t, y)
    if stepped:
        assert len(steps) == 1 and steps[0][0] <= 30.0 <= steps[0][1] + 0.1
        assert [p[2] for p in plats] == pytest.approx([5.0, 5.3], abs=1e-3)
    else:
        assert steps == [] and len(plats) == 1 and plats[0][:2] == (0.0, t[-1])


@pytest.mark.parametrize("between, plateaus", [(10.0, 3), (4.5, 2)])
def test_a_plateau_lasts_at_least_five_seconds_between_steps(between, plateaus):
    """Steps 5 → 6 → 7 MPa ``between`` s apart: each step's 1 s medians move for about 2 s, so
    10 s apart leave an 8 s plateau at 6 MPa (a rule of 50 s would drop it), 4.5 s apart a
    2.5 s stretch that is no plateau (a rule of 0.5 s would keep it)."""
    t, y = _stepped((5.0, 6.0, 7.0), (30.0, 30.0 + between), 60.0 + between)
    plats, steps = segments.plateaus(t, y)
    assert len(steps) == 2
    assert len(plats) == plateaus
    assert [p[2] for p in plats] == pytest.approx([5.0, 6.0, 7.0] if plateaus == 3 else [5.0, 7.0], abs=1e-3)


@pytest.mark.parametrize("after, stepped", [(6.5, True), (5.3, False)])
def test_on_a_noisy_column_a_step_is_beyond_ten_noise_sigmas(after, stepped):
    """STEP_SIGMAS (10): with 0.05 MPa of noise on 5 MPa, 10 σ (0.5 MPa) exceeds 2 % of the
    level and decides. 5 → 6.5 MPa (30 σ) is a step; 5 → 5.3 MPa (6 σ, though 6 % of the
    level) is not. A rule of 100 σ would miss the first, one of 1 σ split the second."""
    t = np.arange(6000) / RATE
    y = np.where(t < 30.0, 5.0, after) + np.random.default_rng(1).normal(0.0, 0.05, t.size)
    plats, steps = segments.plateaus(t, y)
    assert (len(steps) == 1 and len(plats) == 2) if stepped else (steps == [] and len(plats) == 1)
