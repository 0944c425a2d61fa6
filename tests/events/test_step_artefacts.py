"""stzlab.events.step_artefacts: a drop at a loading step (load-point velocity or normal
stress) is left out of the catalogue only when it is not like the record's slip events.

Truth: sawtooth records with known onsets (tests/events/sawtooth_records.py). A real slip
drop (0.5 MPa, friction drop 0.0625) 1.35 s after a 5 -> 10 µm/s step, inside the step's
50 µm window, is an event: its friction drop is the record's median and above
RSF_BOUND ln 2 = 0.021. A normal-stress step 8 -> 6 MPa whose friction dips by 0.02
(0.32 x the events' median) is a drop of the step, not an event: it is left out with one
warning naming the normal stress, while the real drop 5 s after the step stays. Moving
RSF_BOUND or EVENT_FRACTION tenfold turns a test red.
"""

import numpy as np
import pytest

from stzlab import events
from stzlab.events import step_artefacts
from stzlab.events.catalogue import catalogue_meta
from tests.events.sawtooth_records import matched, sawtooth


@pytest.fixture(scope="module")
def velocity_step():
    return sawtooth(drop_s=0.3, v2=10.0)


@pytest.fixture(scope="module")
def normal_step():
    return sawtooth(drop_s=0.3, v2=5.0, sn2=6.0, t_sn=46.0, dip=0.02)


def _step_notes(cat):
    return [w for w in catalogue_meta(cat).warnings if "steps (t =" in w]


def test_a_real_drop_just_after_a_velocity_step_is_an_event(velocity_step):
    cat = events.detect(velocity_step.table)
    assert len(cat) == len(velocity_step.onsets) == matched(cat["t_onset"], velocity_step.onsets)
    assert np.min(np.abs(cat["t_onset"] - 101.35)) < 0.1  # 1.35 s (13.5 µm) after the step
    assert _step_notes(cat) == []


@pytest.mark.parametrize("name, factor", [("RSF_BOUND", 10.0), ("EVENT_FRACTION", 10.0)])
def test_a_tenfold_bound_leaves_the_real_drop_out(velocity_step, monkeypatch, name, factor):
    monkeypatch.setattr(step_artefacts, name, getattr(step_artefacts, name) * factor)
    cat = events.detect(velocity_step.table)
    assert len(cat) == len(velocity_step.onsets) - 1
    assert np.min(np.abs(cat["t_onset"] - 101.35)) > 1.0


def test_a_normal_stress_step_is_no_slip_event(normal_step):
    cat = events.detect(normal_step.table)
    assert len(cat) == len(normal_step.onsets) == matched(cat["t_onset"], normal_step.onsets)
    assert np.min(np.abs(cat["t_onset"] - 46.0)) > 1.0
    assert np.min(np.abs(cat["t_onset"] - 51.2)) < 0.1  # a real drop within the step's window
    notes = _step_notes(cat)
    assert len(notes) == 1 and notes[0].startswith("1 drop(s) at normal-stress steps (t = 46.0 s)")
    # the recurrences are those of the real events: none is cut short by the step
    assert cat["recurrence"].dropna().min() == pytest.approx(10.3, abs=0.05)


def test_a_tenfold_smaller_event_fraction_keeps_the_normal_stress_step(normal_step, monkeypatch):
    monkeypatch.setattr(step_artefacts, "EVENT_FRACTION", step_artefacts.EVENT_FRACTION / 10)
    cat = events.detect(normal_step.table)
    assert len(cat) == len(normal_step.onsets) + 1
    assert np.min(np.abs(cat["t_onset"] - 46.0)) < 0.1


def test_the_warning_names_each_control_that_stepped():
    (line,) = step_artefacts.warning([100.0, 120.04, 300.0], ["normal stress", "load-point velocity", "normal stress"])
    assert line.startswith(
        "3 drop(s) at load-point velocity steps (t = 120.0 s) and normal-stress steps (t = 100.0, 300.0 s)"
    )
    assert step_artefacts.warning([], []) == []


@pytest.mark.slow
def test_a_model_run_with_a_normal_stress_step_has_the_models_events(tmp_path):
    # truth: the model's own slip events (8; the solver's list), none at the 8 -> 6 MPa step
    import os
    import subprocess
    import sys

    from stzlab import data

    (tmp_path / "load.csv").write_text("duration,velocity,normal_stress\n100,5,8\n100,5,6\n")
    run = subprocess.run(
        [sys.executable, "-m", "stzlab", "simulate", "--params", "table1-r0x10", "--loading", "load.csv"]
        + ["--out", "sim.csv"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert run.returncode == 0, run.stderr
    n_model = int((run.stdout + run.stderr).split("rows, ")[1].split(" slip event")[0])
    cat = events.detect(data.read(tmp_path / "sim.csv"))
    assert len(cat) == n_model == 8
    assert np.min(np.abs(cat["t_onset"] - 100.0)) > 1.0
    assert _step_notes(cat)[0].startswith("1 drop(s) at normal-stress steps (t = 100.0 s)")


def _parquet(table, path, group_rows=2000):
    table.to_parquet(path, index=False, row_group_size=group_rows)
    from stzlab.data.store import open_store

    return open_store(path, tuple(table.columns))


@pytest.mark.parametrize("kind", ["normal", "velocity"])
def test_a_parquet_records_steps_are_found_from_its_statistics_gate(kind, normal_step, velocity_step, tmp_path):
    """A Parquet record is searched for steps only where its row-group statistics leave one
    possible: a stepped record's step is still found (the same as from the table), and the
    same record without the step is ruled out without reading the column."""
    rec = normal_step if kind == "normal" else velocity_step
    stepped = _parquet(rec.table, tmp_path / "stepped.parquet")
    found = step_artefacts.loading_steps(stepped, 0.05)
    control = "normal stress" if kind == "normal" else "load-point velocity"
    assert [s.control for s in found] == [control], found
    flat = rec.table.copy()
    if kind == "normal":
        flat["normal_stress"] = 8.0
        assert step_artefacts._one_level(_parquet(flat, tmp_path / "flat.parquet"), "normal_stress")
        assert not step_artefacts._one_level(stepped, "normal_stress")
    else:
        flat["lp_disp"] = 5.0 * flat["time"]
        assert step_artefacts._one_velocity(_parquet(flat, tmp_path / "flat.parquet"))
        assert not step_artefacts._one_velocity(stepped)


def test_one_velocity_ratio_separates_a_step_of_one_and_a_half():
    """velocity_changes finds changes of 1.5x: the statistics gate must not rule one out, and
    must rule out a constant velocity with 5 % wander (ONE_VELOCITY_RATIO 1.2)."""

    class Groups:
        def __init__(self, v):
            t0 = np.arange(len(v)) * 10.0
            self.t = np.column_stack([t0, t0 + 10.0])
            lp0 = np.concatenate([[0.0], np.cumsum(np.asarray(v) * 10.0)])[:-1]
            self.lp = np.column_stack([lp0, lp0 + np.asarray(v) * 10.0])

        def group_ranges(self, name):
            return self.t if name == "time" else self.lp

    assert step_artefacts._one_velocity(Groups([5.0, 5.2, 4.95, 5.1]))
    assert not step_artefacts._one_velocity(Groups([5.0, 5.0, 7.5, 7.5]))
