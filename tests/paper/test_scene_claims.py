"""Fig 4's shape predictions (scene_claims.stick_shape_claims) on synthetic runs of known shape:
a hand-made s(t) of stick-slip cycles whose stick is straight or concave (an exponential
approach, the layer softening before it fails), with known trough and drop s/p per pressure.
Each tolerance is bracketed: one synthetic passes and one fails, so a tolerance changed
tenfold either way turns a test red."""

import math

import numpy as np
import pandas as pd
import pytest

from stzlab.paper import base_rates as BR
from stzlab.paper import scene_claims as SC
from stzlab.paper.measures import stick_curvature
from stzlab.paper.protocols import Run

T, SLIP, FIRST, DURATION, DT = 12.0, 0.5, 5.0, 200.0, 0.01


def _shape(x, k):
    """Stick shape on x in [0, 1]: a straight ramp (k = 0) or a concave exponential approach."""
    return x if k == 0 else (1 - np.exp(-k * x)) / (1 - math.exp(-k))


def _run(p, trough, drop, k=0.0):
    """A synthetic Run at p [MPa]: events every T s from FIRST s, each a linear drop of ``drop``
    (s/p) to ``trough`` over SLIP s, then a stick of shape k back to the peak."""
    t = np.arange(0.0, DURATION, DT)
    onsets = np.arange(FIRST, DURATION - T, T)
    peak = trough + drop
    mu = peak * t / FIRST
    for on in onsets:
        slip = (t >= on) & (t < on + SLIP)
        mu[slip] = peak - drop * (t[slip] - on) / SLIP
        stick = (t >= on + SLIP) & (t < on + T)
        mu[stick] = trough + drop * _shape((t[stick] - on - SLIP) / (T - SLIP), k)
    mu[t >= onsets[-1] + T] = peak
    n = len(onsets)
    cat = pd.DataFrame(
        {
            "t_onset": onsets,
            "t_end": onsets + SLIP,
            "recurrence": np.r_[np.nan, np.diff(onsets)],
            "mu_peak": np.full(n, peak),
            "mu_drop": np.full(n, drop),
            "stress_drop": np.full(n, drop * p),
            "thickness_drop": np.full(n, 12.0),
            "dilation_before": np.full(n, 1.0),
        }
    )
    table = pd.DataFrame({"time": t, "mu": mu, "shear_stress": mu * p})
    return Run("table1", float(p), None, table, cat, {})


def _claims(runs):
    return {c.claim.split(":")[0].split(" (")[0]: c for c in SC.stick_shape_claims("4", "table1", runs)}


SOFT, TROUGH, DROP = "pre-failure softening", "dynamic friction", "s/p drop per slip the same at 4-8 MPa"


def _runs(troughs=(0.35, 0.35, 0.35), drops=(0.08, 0.08, 0.08), k=0.0):
    return {p: _run(p, a, b, k) for p, a, b in zip((4.0, 6.0, 8.0), troughs, drops)}


def test_the_stick_curvature_of_an_exponential_stick_is_its_rate_ratio():
    """Independent truth: the rate of an exponential stick falls by exp(k dx) between the
    centres of the early (15-35 %) and late (55-80 %) windows of a recurrence after the onset."""
    k = 1.0
    dx = (0.675 - 0.25) * T / (T - SLIP)
    assert stick_curvature(_run(8.0, 0.35, 0.08, k)) == pytest.approx(math.exp(k * dx), rel=0.03)
    assert stick_curvature(_run(8.0, 0.35, 0.08, 0.0)) == pytest.approx(1.0, abs=1e-6)


def test_softening_passes_a_curved_stick_and_fails_a_straight_one():
    """Curvature 1.5 (k = 1) passes; a straight ramp (1.0) fails. With SOFTENING_MIN ×10 (12)
    the curved stick would fail, ÷10 (0.12) the straight one would pass."""
    assert _claims(_runs(k=1.0))[SOFT].verdict == "pass"
    assert _claims(_runs(k=0.0))[SOFT].verdict == "fail"


def test_softening_fails_when_one_pressure_is_straight():
    runs = _runs(k=1.0)
    runs[6.0] = _run(6.0, 0.35, 0.08, 0.0)
    assert _claims(runs)[SOFT].verdict == "fail"


@pytest.mark.parametrize(
    "troughs, expected",
    [((0.340, 0.350, 0.360), "pass"), ((0.330, 0.355, 0.380), "fail")],
)
def test_dynamic_friction_the_same_within_its_tolerance(troughs, expected):
    """Trough s/p spread 0.02 passes, 0.05 fails (tolerance 0.03: ×10 passes both, ÷10 fails both)."""
    assert _claims(_runs(troughs=troughs))[TROUGH].verdict == expected


@pytest.mark.parametrize(
    "drops, expected",
    [((0.080, 0.085, 0.090), "pass"), ((0.060, 0.080, 0.100), "fail")],
)
def test_the_drop_the_same_within_its_tolerance(drops, expected):
    """s/p drop spread (max - min)/mean 0.12 passes, 0.5 fails (tolerance 0.2: ×10 passes
    both, ÷10 fails both)."""
    assert _claims(_runs(drops=drops))[DROP].verdict == expected


def test_a_pressure_without_late_events_fails_every_shape_prediction():
    runs = _runs(k=1.0)
    r = runs[4.0]
    runs[4.0] = Run(r.preset, r.normal_stress, None, r.table, r.catalogue.iloc[:1], {})
    assert {c.verdict for c in _claims(runs).values()} == {"fail"}


@pytest.mark.parametrize("rate, counted", [(0.0, True), (0.5, True), (0.95, False)])
def test_the_shape_rows_carry_their_base_rates_and_count_below_implied(monkeypatch, rate, counted):
    """Each shape row of a calibrated preset reads its base rate by its base_rates.EXTRA name
    and counts only below base_rates.IMPLIED (0.9)."""
    names = ("pre-failure softening at 4-8 MPa", "trough s/p the same at 4-8 MPa", "s/p drop the same at 4-8 MPa")
    monkeypatch.setattr(BR, "base_rates", lambda preset: ({n: rate for n in names}, 33))
    runs = _runs(k=1.0)
    rows = SC.stick_shape_claims("4", "paper-calibrated", runs)
    assert [r.base_rate for r in rows] == [rate] * 3 and {r.base_pool for r in rows} == {33}
    assert all(r.role == "prediction" and r.counts is counted for r in rows)


def test_one_pressure_gives_no_spread_rows():
    rows = SC.stick_shape_claims("4", "table1", {8.0: _run(8.0, 0.35, 0.08, 1.0)})
    assert [r.claim.split(":")[0] for r in rows] == [SOFT]
