"""The detector's defaults against realistic generated records with known truth
(``stzlab.testing.synthetic``), the two Penn State record shapes through the command line,
and the monotone-threshold property.

Truth is measured by the generator on the noise-free recorded signal (docs/events.md
§Synthetic records); the detector never sees it.
"""

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stzlab import events
from stzlab.cli import main
from stzlab.testing import synthetic

#: shape -> record length used here [s] (short records keep the default run fast)
SUITE = {
    "glass_beads": None,
    "quartz_slow": None,
    "fast": 5.0,
    "fast_1000hz": 8.0,
    "fast_100hz": 8.0,
    "slow": None,
    "large_noisy": None,
    "stepped": None,
}
#: rounded slow peaks: the top is flat within the noise for several samples, so the onset
#: is known only to a tenth of the drop's duration (docs/events.md §Limits)
ROUNDED = {"slow", "quartz_slow"}


def _record(name, seed=None):
    shape = synthetic.SHAPES[name]
    if SUITE.get(name):
        shape = dataclasses.replace(shape, duration=SUITE[name])
    return synthetic.generate(shape, seed=seed)


@pytest.mark.parametrize("name", sorted(SUITE))
def test_defaults_find_every_event(name):
    rec = _record(name)
    cat = events.detect(rec.table)
    got = synthetic.score(cat, rec.truth, rec.shape.rate_hz)
    assert got["precision"] >= 0.98 and got["recall"] >= 0.98, got
    dt = 1.0 / rec.shape.rate_hz
    tol = max(2e-3, dt)
    if name in ROUNDED:
        tol = max(tol, 0.1 * float(rec.truth["duration"].median()))
    if name == "large_noisy":  # noise 1 % of the stress: a half-cosine start is 2 sigma down
        tol = 5e-3  # only ~3 ms after the true peak (docs/events.md §Limits)
    assert got["onset_error_max"] <= tol + 1e-9, got
    assert got["drop_error_max"] <= 0.05 + 0.02 * (name == "stepped"), got  # stepped: see docs
    assert got["recurrence_error"] <= 0.02, got


def test_fast_and_slow_events_are_classed():
    assert set(events.detect(_record("fast_1000hz").table).event_class) == {"fast"}
    slow = events.detect(_record("quartz_slow").table).event_class
    assert (slow == "slow").mean() >= 0.9


@pytest.mark.parametrize("name", ["glass_beads", "quartz_slow"])
def test_penn_state_shapes_through_the_cli(tmp_path, capsys, name):
    """Acceptance: 10 Hz pandas CSV, index column, PSU names, junk NormStress."""
    rec = synthetic.generate(name)
    path = rec.to_csv(tmp_path / f"{name}.csv")
    before = path.read_bytes()
    assert main(["events", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert "mu omitted" in err  # the NormStress column is not a stress: said, not hidden
    got = json.loads(out)
    assert got["summary"]["mu_peak_mean"] is None
    score = synthetic.score(
        {k: [e[k] for e in got["events"]] for k in ("t_onset", "stress_drop")}, rec.truth, rec.shape.rate_hz
    )
    assert score["precision"] >= 0.98 and score["recall"] >= 0.98, score
    assert score["recurrence_error"] <= 0.02 and score["drop_error_max"] <= 0.05, score
    # with the applied normal stress given, friction is back
    assert main(["events", str(path), "--json", "--normal-stress", "8"]) == 0
    got = json.loads(capsys.readouterr()[0])
    mu = got["summary"]["mu_peak_mean"]
    assert mu == pytest.approx(max(e["shear_stress_peak"] for e in got["events"]) / 8, rel=0.2)
    assert path.read_bytes() == before


# --------------------------------------------------------------------------- monotone thresholds

_SMALL = dataclasses.replace(synthetic.SHAPES["stepped"], duration=30.0, normal_step=None, velocity_step=(15.0, 2.0))

#: threshold -> (strategy of values, True when a larger value is stricter)
_THRESHOLDS = {
    "min_drop": (st.floats(1e-3, 0.4), True),
    "min_mu_drop": (st.floats(1e-4, 0.06), True),
    "min_rate": (st.floats(1e-3, 20.0), True),
    "min_duration": (st.floats(0.0, 0.06), True),
    "max_duration": (st.floats(0.01, 10.0), False),
    "min_separation": (st.floats(0.0, 5.0), True),
    "glitch_fraction": (st.floats(0.05, 5.0), False),
}


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 3), name=st.sampled_from(sorted(_THRESHOLDS)), data=st.data())
def test_loosening_a_threshold_never_removes_an_event(seed, name, data):
    strategy, larger_is_stricter = _THRESHOLDS[name]
    a, b = sorted((data.draw(strategy), data.draw(strategy)))
    strict, loose = (b, a) if larger_is_stricter else (a, b)
    table = synthetic.generate(_SMALL, seed=seed).table
    tight = events.detect(table, **{name: strict})
    wide = events.detect(table, **{name: loose})
    for on, end in zip(tight.t_onset, tight.t_end):  # every strict event is covered
        assert np.any((wide.t_onset <= end) & (wide.t_end >= on)), (name, strict, loose, on)
    if name != "min_separation":  # thresholds that only select: the very same events
        assert set(tight.t_onset) <= set(wide.t_onset)
        assert len(wide) >= len(tight)


# --------------------------------------------------------------------------- bad samples, friction


@pytest.mark.parametrize("value", [1e3, 1e12, 1e308, -1e300])
def test_one_absurd_sample_is_refused_with_its_row(value):
    table = _record("quartz_slow").table.copy()
    table.loc[1234, "shear_stress"] = value
    with pytest.raises(Exception, match=r"row 1234, column 'shear_stress'.*absurdly far"):
        events.detect(table)


def test_moderate_spike_is_not_an_event():
    rec = _record("quartz_slow")
    table = rec.table.copy()
    i = int(np.searchsorted(table.time, 100.3))
    table.loc[i, "shear_stress"] += 1.5  # a one-sample glitch ten drops high
    got = synthetic.score(events.detect(table), rec.truth, rec.shape.rate_hz)
    assert got["precision"] >= 0.98 and got["recall"] >= 0.98, got


@pytest.mark.parametrize("normal", [0.0, -3.0])
def test_normal_stress_not_positive_is_an_error(normal, tmp_path, capsys):
    table = _record("glass_beads").table.assign(normal_stress=normal)
    with pytest.raises(Exception, match=r"column 'normal_stress'.*not > 0.*--normal-stress"):
        events.detect(table)
    path = tmp_path / "zero.csv"
    table.to_csv(path, index=False)
    assert main(["events", str(path)]) == 2
    assert "not > 0" in capsys.readouterr().err
    assert main(["events", str(path), "--normal-stress", "8", "--json"]) == 0
    got = json.loads(capsys.readouterr()[0])
    assert 0.3 < got["summary"]["mu_peak_mean"] < 0.6  # 3.4-3.8 MPa on 8 MPa


# --------------------------------------------------------------------------- stepped records


def test_segment_by_normal_stress(tmp_path, capsys):
    """One stepped record (6 -> 9 MPa): two plateaus; the step is not an event; per-plateau
    drops follow the truth events of the same span; friction drop is the same on both."""
    rec = synthetic.generate("stepped")
    path = rec.to_csv(tmp_path / "stepped.csv")
    assert main(["events", str(path), "--segment-by", "normal_stress", "--json"]) == 0
    got = json.loads(capsys.readouterr()[0])
    plats = got["plateaus"]
    assert [round(p["normal_stress"]) for p in plats] == [6, 9]
    (step,) = got["steps"]
    true_step = rec.steps[0]
    assert step["t_start"] <= true_step["time"] + true_step["duration"] and step["t_end"] >= true_step["time"]
    truth = rec.truth
    skipped = {round(e["t_onset"], 6) for e in got["transients"] + got["at_steps"]}
    for p in plats:
        sel = (truth.t_onset >= p["t_start"]) & (truth.t_end <= p["t_end"])
        sel &= ~truth.t_onset.round(6).isin(skipped)
        assert p["n_events"] == int(sel.sum())
        assert p["stress_drop_mean"] == pytest.approx(truth.stress_drop[sel].mean(), rel=0.03)
    ratio = plats[1]["stress_drop_mean"] / plats[0]["stress_drop_mean"]
    assert ratio == pytest.approx(9 / 6, rel=0.15)  # stress drop grows with normal stress
