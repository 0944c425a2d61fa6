"""stzlab.events.values: the catalogue's friction follows the stress levels of the same row.

mu_peak and mu_drop are friction at the peak and trough levels (definitions.friction_at),
so on a constant normal stress sigma, mu_peak = shear_stress_peak / sigma and mu_drop =
stress_drop / sigma exactly, in the lab catalogue (a synthetic record, a simulated one read
as a lab record) and the model's native catalogue alike. One-sided means over the window put
mu_drop below stress_drop / sigma (1.3 % here at smooth = 1 s, 21 % on the record of issue
27): the stick reloads and the slip decays inside the window.
"""

import numpy as np
import pytest

from stzlab import events
from stzlab.events import definitions
from stzlab.events.catalogue import catalogue_meta
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.testing import synthetic

SIGMA = 8.0


def _check_levels(cat, sigma=SIGMA, rtol=1e-9):
    assert len(cat) >= 3
    np.testing.assert_allclose(cat["mu_peak"], cat["shear_stress_peak"] / sigma, rtol=rtol)
    np.testing.assert_allclose(cat["mu_drop"], cat["stress_drop"] / sigma, rtol=rtol)
    trough = definitions.mu_trough(cat["mu_peak"], cat["mu_drop"])
    np.testing.assert_allclose(trough, cat["shear_stress_trough"] / sigma, rtol=rtol)


@pytest.mark.parametrize("smooth", [None, 1.0, 0.05])
def test_a_synthetic_record_on_a_constant_normal_stress(smooth):
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=SIGMA)).table
    table = table.assign(normal_stress=SIGMA)  # the applied stress, constant
    cat = events.detect(table) if smooth is None else events.detect(table, smooth=smooth)
    _check_levels(cat)


def test_a_record_with_a_friction_column_and_no_normal_stress():
    # another shape: friction and shear stress logged, the normal stress not (sigma = 5 MPa)
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=5.0)).table
    table = table.assign(mu=table["shear_stress"] / 5.0).drop(columns=["normal_stress"])
    _check_levels(events.detect(table), sigma=5.0)


@pytest.fixture(scope="module")
def simulated():
    sim = simulate(
        load_params("table1-r0x10"), constant_rate(velocity=5.0, normal_stress=SIGMA, duration=80.0), dt=2e-3
    )
    assert sim.ok
    return sim


def test_a_simulated_record_lab_and_model_catalogues(simulated):
    _check_levels(events.native_catalogue(simulated), rtol=1e-6)
    lab = events.detect(simulated.table())
    _check_levels(lab, rtol=1e-6)
    native = events.native_catalogue(simulated)
    np.testing.assert_allclose(lab["mu_drop"], native["mu_drop"], rtol=2e-3)


def test_min_mu_drop_selects_by_the_catalogue_s_mu_drop():
    # the rule and the column are one value: a threshold just above the smallest mu_drop
    # removes exactly that event, one just below keeps every event
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=SIGMA, cv=0.3)).table.assign(
        normal_stress=SIGMA
    )
    cat = events.detect(table)
    smallest = float(cat["mu_drop"].min())
    assert len(events.detect(table, min_mu_drop=smallest * (1 - 1e-6))) == len(cat)
    kept = events.detect(table, min_mu_drop=smallest * (1 + 1e-6))
    assert len(kept) == len(cat) - 1 and float(kept["mu_drop"].min()) > smallest


# --- an event's drop across a gap in the time column (definitions.gap_in_drop) -----------


def _with_dropout(rec, k, keep):
    """``rec``'s table without the rows inside truth event ``k``'s drop, but for ``keep`` s
    after its onset and before its end: a logger dropout across the drop."""
    a, b = rec.truth.t_onset[k], rec.truth.t_end[k]
    t = rec.table["time"].to_numpy()
    return rec.table[~((t > a + keep) & (t < b - keep))].reset_index(drop=True)


@pytest.mark.parametrize("gap_samples", [140, 12])
def test_an_event_across_a_gap_has_no_duration_and_a_flag(gap_samples):
    # truth: the slow shape at 100 Hz; event 3 drops over 1.52 s, rows removed inside it leave a
    # gap of ~gap_samples intervals (12: flagged under GAP_FACTOR = 5, not under 50)
    rec = synthetic.generate(synthetic.SHAPES["slow"])
    k, dt = 3, 0.01
    keep = (rec.truth.duration[k] - gap_samples * dt) / 2
    cat = events.detect(_with_dropout(rec, k, keep))
    truth_on = rec.truth.t_onset[k]
    hit = np.flatnonzero(np.abs(cat["t_onset"].to_numpy() - truth_on) < rec.truth.duration[k])
    assert hit.size == 1
    row = cat.iloc[hit[0]]
    assert row["gap_in_drop"] == pytest.approx(gap_samples * dt, abs=2.5 * dt)
    assert np.isnan(row["duration"]) and np.isnan(row["fall_rate"]) and row["event_class"] == "unknown"
    others = cat.drop(index=cat.index[hit[0]])
    assert (others["gap_in_drop"] == 0).all() and np.isfinite(others["duration"]).all()
    notes = [w for w in catalogue_meta(cat).warnings if "gap in the time column" in w]
    assert len(notes) == 1 and f"t = {row['t_onset']:.6g} s" in notes[0]


def test_late_samples_are_not_gaps():
    # a clock whose samples come 0.8 intervals late (a step of 1.8 intervals: jitter, not a dropout): no event
    # flagged, and the catalogue is the one of the regular record (0.5 x GAP_FACTOR flags all)
    rec = synthetic.generate(synthetic.SHAPES["slow"])
    table = rec.table.copy()
    late = np.arange(50, len(table) - 50, 97)
    t = table["time"].to_numpy().copy()
    t[late] += 0.008
    table["time"] = t
    cat = events.detect(table)
    assert len(cat) >= 5 and (cat["gap_in_drop"] == 0).all() and np.isfinite(cat["duration"]).all()


@pytest.mark.parametrize("drop_s, event_class", [(1.0, "fast"), (3.0, "slow")])
def test_an_event_falling_less_than_five_times_faster_than_the_stick_loads_is_slow(drop_s, event_class):
    """docs/events.md: event_class is fast when the mean fall rate is at least 5 × the stick
    loading rate (SLOW_RATIO), else slow. Sawtooth records (tests/events/sawtooth_records.py)
    loaded at 0.05 MPa/s with 0.5 MPa drops over 1 s (10 ×: fast) or 3 s (3.3 ×: slow slip).
    A ratio of 50 or 0.5 turns one around."""
    from tests.events.sawtooth_records import sawtooth

    rec = sawtooth(drop_s=drop_s, v2=5.0)
    cat = events.detect(rec.table)
    assert len(cat) == len(rec.onsets) and set(cat["event_class"]) == {event_class}
