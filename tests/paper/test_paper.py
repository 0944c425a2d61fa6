"""stzlab.paper: settings, catalogues, stick
phases, claims against independently known behaviour (docs/model.md §9, reports/table1_regimes.md)."""

import numpy as np
import pandas as pd
import pytest

from stzlab import paper as scenes
from stzlab.errors import ParameterError
from stzlab.paper import protocols


def test_settings_fill_defaults_and_reject_unknown_scenes():
    cfg = scenes.settings("stick_slip", quick=True, duration=42.0, pressures=None)
    assert cfg["duration"] == 42.0 and cfg["pressures"] == scenes.SETTINGS["stick_slip"][True]["pressures"]
    assert cfg["quick"] is True
    with pytest.raises(ParameterError, match="unknown scene 'fig9'; use one of stick_slip"):
        scenes.settings("fig9")


def test_default_preset_is_calibrated_when_present(monkeypatch):
    monkeypatch.setattr(protocols, "presets", lambda: ["table1", "table1-r0x10"])
    assert scenes.default_preset() == "table1-r0x10"
    monkeypatch.setattr(protocols, "presets", lambda: ["table1", "paper-calibrated"])
    assert scenes.default_preset() == "paper-calibrated" == scenes.resolve_preset(None)
    assert scenes.resolve_preset("table1") == "table1"


@pytest.fixture(scope="module")
def r0x10_8mpa():
    return scenes.stick_slip("table1-r0x10", [8.0], 100.0, dt=0.01)[8.0]


def test_recurrence_matches_the_scipy_regimes_report(r0x10_8mpa):
    # reports/table1_regimes.md (scipy Radau, rtol 1e-8, 300 s): 22.91 s, 1.005 MPa, 30.68 µm at 8 MPa
    st = scenes.late_stats(r0x10_8mpa)
    assert st["recurrence"] == pytest.approx(22.91, rel=5e-3)
    assert st["stress_drop"] == pytest.approx(1.005, rel=0.03)
    assert st["thickness_drop"] == pytest.approx(30.68, rel=0.03)


def test_stick_mask_selects_between_end_and_next_onset():
    table = pd.DataFrame({"time": np.arange(0.0, 10.0, 1.0)})
    cat = pd.DataFrame({"t_onset": [1.5, 5.5], "t_end": [2.5, 6.5]})
    assert np.flatnonzero(scenes.stick_mask(table.time, cat)).tolist() == [3, 4, 5]


def test_table1_as_printed_slides_stably_and_fails_the_stick_slip_claims():
    runs = scenes.stick_slip("table1", [2.0, 8.0], 60.0, dt=0.05)
    claims = {c.claim: c for c in scenes.stick_slip_claims("4", runs)}
    assert claims["stick-slip at p = 4-8 MPa"].verdict == scenes.FAIL
    assert claims["p = 2 MPa and below: steady sliding"].verdict == scenes.PASS
    (c7,) = scenes.plastic_rate_claims("7", runs[8.0])
    assert c7.verdict == scenes.FAIL and "no stick phase" in c7.measured


def test_fig7_stick_rate_is_below_the_imposed_rate(r0x10_8mpa):
    s = scenes.plastic_rate_stats(r0x10_8mpa)
    assert s["peak_ratio"] > 10 and 0 < s["min_ratio"] < 1 and s["median_decades"] < 0


def test_experiment_recurrence_needs_normal_stress():
    with pytest.raises(ParameterError, match="no normal_stress column"):
        scenes.experiment_recurrence(
            pd.DataFrame({"time": [0.0, 1.0]}), pd.DataFrame({"t_onset": [], "recurrence": []})
        )


def test_as_paths_accepts_none_one_or_many(tmp_path):
    assert scenes.as_paths(None) == []
    assert scenes.as_paths("a.txt") == ["a.txt"]
    assert scenes.as_paths(tmp_path) == [tmp_path]
    assert scenes.as_paths(["a", "b"]) == ["a", "b"]


def test_fig8_points_of_one_stepped_record_come_per_plateau():
    """A single record with a normal-stress step (6 -> 9 MPa at 80.7 s, known truth): Fig 8's
    experiment points are per plateau, no interval spans the step, the transient after it is
    left out, and the intervals are those of the true onsets within each plateau."""
    from stzlab import events
    from stzlab.testing import synthetic

    rec = synthetic.generate("stepped")
    out = scenes.experiment_recurrence(rec.table, events.detect(rec.table))
    assert set(out.normal_stress) == {6.0, 9.0}
    t_step = rec.steps[0]["time"]
    onsets = rec.truth.t_onset.to_numpy()
    before = np.diff(onsets[onsets < t_step])
    after = np.diff(onsets[onsets > t_step + rec.steps[0]["duration"]])
    got6, got9 = out[out.normal_stress == 6.0].recurrence, out[out.normal_stress == 9.0].recurrence
    assert len(got6) == len(before) and got6.sum() == pytest.approx(before.sum(), abs=0.05)
    assert 0 < len(after) - len(got9) <= 2  # the transient after the step is not counted
    assert got9.max() <= after.max() + 0.05
