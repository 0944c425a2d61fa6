"""stzlab.data.plausible: time gets a plausibility check like stress.

A record whose time column is in ms with no unit said (a synthetic record's time x 1000)
reads as sampled at 1 s or 10 s steps, with stick-slip every 5e3 s or no event at all:
each raises one line of doubt (limits units.LAB_LIMITS: time_step, recurrence,
event_free_span); the record in seconds raises none.
"""

import dataclasses

import pytest

from stzlab import events, units
from stzlab.cli import main
from stzlab.data import plausible
from stzlab.events import doubts
from stzlab.recordmeta import meta_of
from stzlab.testing import synthetic

SHAPE = synthetic.Shape(duration=60.0, rate_hz=200.0)


def _table(shape, scale=1.0):
    table = synthetic.generate(shape).table.copy()
    table["time"] = table["time"] * scale
    return table


def test_the_record_in_seconds_raises_no_doubt():
    table = _table(SHAPE)
    assert plausible.check(table) == []
    cat = events.detect(table)
    assert len(cat) >= 8 and doubts.event_doubts(cat, 60.0) == []


@pytest.mark.parametrize("rate_hz, step", [(200.0, 5.0), (100.0, 10.0)])
def test_time_in_ms_gives_a_doubt_about_the_time_step(rate_hz, step):
    doubts = plausible.check(_table(dataclasses.replace(SHAPE, rate_hz=rate_hz), 1000.0))
    assert len(doubts) == 1 and "is time in ms?" in doubts[0]
    assert f"median step of {step:g} s ({1 / step:.3g} Hz)" in doubts[0]


def test_a_tenfold_limit_silences_the_step_doubt(monkeypatch):
    table = _table(SHAPE, 1000.0)  # 5 s steps
    monkeypatch.setitem(units.LAB_LIMITS, "time_step", (1e-9, 10.0, "s"))
    assert plausible.time_doubts(table) == []


def test_stick_slip_every_5e3_s_gives_a_doubt_about_the_recurrence():
    cat = events.detect(_table(SHAPE, 1000.0))
    assert len(cat) >= 5
    (doubt,) = doubts.event_doubts(cat, 6e4)
    assert "events recur every" in doubt and "is time in ms?" in doubt
    assert any("events recur every" in w for w in meta_of(cat).warnings)


def test_no_event_in_a_long_record_gives_a_doubt():
    empty = events.detect(_table(SHAPE)).iloc[:0]
    high = units.LAB_LIMITS["event_free_span"][1]
    assert doubts.event_doubts(empty, 2 * high) and not doubts.event_doubts(empty, high / 2)
    (doubt,) = doubts.event_doubts(empty, 1e5)
    assert doubt.startswith("no event in 1e+05 s of record")


def test_the_events_command_warns_in_one_line_each(tmp_path, capsys):
    path = tmp_path / "ms record.csv"
    _table(dataclasses.replace(SHAPE, rate_hz=100.0), 1000.0).to_csv(path, index=False)
    assert main(["events", str(path)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert any("median step of 10 s" in line for line in err)
    assert all(line.startswith(f"stzlab events: warning: {path}: ") for line in err)
