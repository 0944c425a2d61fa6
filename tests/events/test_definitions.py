"""One definition per event value: the lab detector on a simulated table and the model's
native catalogue measure the same events with the same functions (stzlab.events.definitions).

Where they differ, the difference is a sampling effect of the lab side, tested as such:
- onsets and ends lie on the table's sample grid: within one output interval dt;
- values the detector takes as one-sided means over its window ``smooth`` (layer thickness
  and slip before the onset and after the end) carry a bias proportional to that window (the
  signals keep changing there: compaction, creep at the load rate), so the difference
  doubles when the window doubles and extrapolates to zero; friction is taken at the peak
  and trough levels (definitions.friction_at), so it carries no window bias
  (tests/test_events_values.py);
- the detector's peak slip rate is a derivative smoothed over ``smooth``: below the exact
  peak rate, and closer to it the shorter the window.
"""

import numpy as np
import pytest

from stzlab import events
from stzlab.events import definitions
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.recordmeta import meta_of

DT, V_UM = 2e-3, 5.0


@pytest.fixture(scope="module")
def run():
    sim = simulate(load_params("table1-r0x10"), constant_rate(velocity=V_UM, normal_stress=8.0, duration=80.0), dt=DT)
    assert sim.ok
    native, table = events.native_catalogue(sim), sim.table()
    assert len(native) == 3
    return sim, native, table


def _rel(detected, native, column):
    a, b = native[column].to_numpy(float), detected[column].to_numpy(float)
    ok = np.isfinite(a)
    return (b[ok] - a[ok]) / np.abs(a[ok])


def test_lab_and_model_catalogues_agree_value_by_value(run):
    sim, native, table = run
    detected = events.detect(table)
    assert len(detected) == len(native)
    for column in ("t_onset", "t_end"):
        np.testing.assert_allclose(detected[column], native[column], rtol=0, atol=DT)
    np.testing.assert_allclose(detected.duration, native.duration, rtol=0, atol=2 * DT)
    for column in (
        "recurrence",
        "shear_stress_peak",
        "shear_stress_trough",
        "stress_drop",
        "mu_peak",
        "mu_drop",
        "thickness_drop",
        "dilation_before",
    ):
        assert np.all(np.abs(_rel(detected, native, column)) < 1e-3), column
    # slip: both window means straddle a rate crossing, where the slip rate is the load rate
    smooth = meta_of(detected).settings["smooth"]
    np.testing.assert_allclose(detected.slip - V_UM * smooth, native.slip, rtol=1e-3)


@pytest.mark.parametrize("column", ["thickness_drop", "slip"])
def test_window_mean_differences_are_proportional_to_the_window(run, column):
    sim, native, table = run
    w = 0.02
    d1, d2 = (np.mean(_rel(events.detect(table, smooth=s), native, column)) for s in (w, 2 * w))
    assert d2 / d1 == pytest.approx(2.0, rel=0.1)
    assert abs(2 * d1 - d2) < 1e-3  # extrapolated to a zero window they agree within 0.1 %


def test_the_smoothed_peak_slip_rate_approaches_the_exact_one(run):
    sim, native, table = run
    exact = native.peak_slip_rate.to_numpy()
    previous = np.zeros_like(exact)
    for smooth in (0.08, 0.02, 0.005):
        rate = events.detect(table, smooth=smooth).peak_slip_rate.to_numpy()
        assert np.all(rate < exact) and np.all(rate > previous), smooth
        previous = rate


def test_one_definition_serves_both_catalogues(run, monkeypatch):
    """Changing the thickness-drop definition is one function: both catalogues follow."""
    sim, native, table = run
    monkeypatch.setattr(definitions, "thickness_drop", lambda h_before, h_after: 2.0 * (h_before - h_after))
    np.testing.assert_allclose(events.native_catalogue(sim).thickness_drop, 2 * native.thickness_drop, rtol=1e-12)
    again = events.detect(table)
    monkeypatch.undo()
    np.testing.assert_allclose(again.thickness_drop, 2 * events.detect(table).thickness_drop, rtol=1e-12)


def test_native_values_are_the_table_columns_at_the_crossings(run):
    """The model catalogue takes the model's own table columns at the rate crossings: the
    layer thickness there is eq (18) of the crossing's chi, exactly."""
    sim, native, _ = run
    ev, p = sim.events, sim.params
    np.testing.assert_allclose(ev.layer_thickness_onset, 1e6 * (p.h0 + p.h1 * ev.chi_onset), rtol=1e-12)
    np.testing.assert_allclose(native.thickness_drop, 1e6 * p.h1 * (ev.chi_onset - ev.chi_end), rtol=1e-9)
    np.testing.assert_allclose(native.shear_stress_peak, 8.0 * ev.mu_onset, rtol=1e-12)
    np.testing.assert_allclose(definitions.chi_drop(native.thickness_drop, p.h1), ev.chi_onset - ev.chi_end, rtol=1e-9)
