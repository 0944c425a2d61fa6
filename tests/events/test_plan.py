"""stzlab.events.plan: the record defaults behind the automatic thresholds are those of each
loading, so a step of the load-point velocity does not raise the default min_rate.

Truth: sawtooth records with known onsets (tests/events/sawtooth_records.py): slow slip
(0.5 MPa falls over 3 s or 2 s: 0.17 or 0.25 MPa/s) loaded at 0.05 MPa/s and, after a
velocity step at 100 s, at 0.10 or 0.15 MPa/s. Every complete drop is an event (the spread of
both loading rates together, 3 x 0.065 MPa/s, is faster than a 3 s drop: none was found);
a tenfold RATE_SPREADS loses them.
"""

import dataclasses
import warnings

import pytest

from stzlab import events
from stzlab.events import plan, scan, settings
from stzlab.events.catalogue import catalogue_meta
from tests.events.sawtooth_records import matched, sawtooth


@pytest.mark.parametrize("drop_s, v2", [(3.0, 10.0), (2.0, 15.0)])
def test_every_slow_slip_drop_is_found_across_a_velocity_step(drop_s, v2):
    rec = sawtooth(drop_s=drop_s, v2=v2)
    cat = events.detect(rec.table)
    assert len(cat) == len(rec.onsets) == matched(cat["t_onset"], rec.onsets)
    assert catalogue_meta(cat).settings["min_rate"] < 0.5 / drop_s  # below the drops' fall rate


def test_a_tenfold_rate_spreads_loses_the_slow_slip(monkeypatch):
    monkeypatch.setattr(settings, "RATE_SPREADS", settings.RATE_SPREADS * 10)
    rec = sawtooth(drop_s=3.0, v2=10.0)
    assert len(events.detect(rec.table)) < len(rec.onsets) // 2


def test_the_sample_is_cut_at_the_velocity_step():
    rec = sawtooth(drop_s=3.0, v2=10.0)
    block = {k: rec.table[k].to_numpy() for k in ("time", "shear_stress", "lp_disp")}
    pieces = plan.loading_pieces([block])
    assert [p[2] for p in pieces] == [0, 1] and pieces[1][0][0] == pytest.approx(100.0, abs=0.05)
    # one loading each: the spread about each piece's median is the noise's, not the rate step's
    whole = scan.record_defaults([(block["time"], block["shear_stress"])])
    cut = scan.record_defaults([(block["time"], block["shear_stress"])], pieces)
    assert cut.loading_rate == pytest.approx(whole.loading_rate, rel=0.01)
    assert cut.rate_spread < 0.5 * whole.rate_spread


def test_an_automatic_min_rate_above_the_loading_rate_is_warned_of():
    rec = sawtooth(drop_s=3.0, v2=10.0)
    t, tau = rec.table["time"].to_numpy(), rec.table["shear_stress"].to_numpy()
    cfg = settings.DetectorSettings().resolve(scan.record_defaults([(t, tau)]))
    high = dataclasses.replace(cfg, min_rate=4 * cfg.loading_rate)
    (note,) = settings.DetectorSettings().threshold_notes(high)
    assert "exceeds the stick loading rate" in note and "--min-rate" in note
    assert settings.DetectorSettings(min_rate=0.2).threshold_notes(high) == []  # the user's own
    low = dataclasses.replace(cfg, min_rate=cfg.loading_rate)
    assert settings.DetectorSettings().threshold_notes(low) == []


def test_a_record_of_one_velocity_is_one_loading():
    rec = sawtooth(drop_s=3.0, v2=5.0)
    block = {k: rec.table[k].to_numpy() for k in ("time", "shear_stress", "lp_disp")}
    assert plan.loading_pieces([block, block]) is None
    cat = events.detect(rec.table)
    assert len(cat) == len(rec.onsets) == matched(cat["t_onset"], rec.onsets)
    assert not [w for w in catalogue_meta(cat).warnings if "min_rate" in w]


@pytest.mark.parametrize("friction, omitted", [(20.0, False), (250.0, True)])
def test_a_normal_stress_column_giving_friction_above_50_is_not_a_stress(friction, omitted):
    """docs/events.md: a normal-stress column whose shear/normal median is outside 0-50
    (MU_IMPLAUSIBLE) is not the applied stress in MPa (e.g. a NormStress column in kN): mu is
    omitted, with one warning. A median friction of 250 is omitted, one of 20 (absurd for rock,
    but a stress column) kept; a bound of 500 or 5 turns one around."""
    rec = sawtooth()
    table = rec.table.assign(normal_stress=float(rec.table["shear_stress"].median()) / friction)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "column 'normal_stress': median")  # the readers' unit doubt, said apart
        cat = events.detect(table)
    notes = [w for w in catalogue_meta(cat).warnings if "is not the applied stress" in w]
    assert bool(notes) is omitted, notes
    assert bool(cat["mu_drop"].isna().all()) is omitted
    assert len(cat) == len(rec.onsets)  # the events are those of the shear stress either way
