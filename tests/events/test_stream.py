"""Streaming detection gives the in-memory catalogue: every generator shape, every chunk
boundary position around events, file stores (Parquet, spilled CSV and look) and a dask
LocalCluster. The in-memory catalogue (one chunk holding the whole record) is the truth
here; the generator's truth is tested in test_events_synthetic.py."""

import dataclasses
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from stzlab import data, events
from stzlab.data.store import ParquetStore, SpilledStore
from stzlab.events import stream
from stzlab.events.store import DETECTOR_COLUMNS, read_sample
from stzlab.recordmeta import meta_of
from stzlab.testing import synthetic

#: summed across chunks in a different order: equal to rounding
SUMMED = ("loading_slope",)


def assert_same(ref, cat):
    """Same events, bitwise the same values (loading_slope to 1e-12 relative)."""
    assert len(cat) == len(ref), (len(cat), len(ref))
    for col in ref.columns:
        if col == "event_class":
            assert list(cat[col]) == list(ref[col])
            continue
        a, b = ref[col].to_numpy(float), cat[col].to_numpy(float)
        if col in SUMMED:
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-15, err_msg=col)
        else:
            np.testing.assert_array_equal(b, a, err_msg=col)
    for key in ("slip_source", "normal_stress", "record_duration", "warnings"):
        got, want = getattr(meta_of(cat), key), getattr(meta_of(ref), key)
        assert got == want or (got != got and want != want), key
    np.testing.assert_allclose(meta_of(cat).aseismic_fraction, meta_of(ref).aseismic_fraction, rtol=1e-12)


@pytest.fixture(scope="module")
def records():
    return {name: synthetic.generate(name) for name in synthetic.SHAPES}


@pytest.mark.parametrize("name", sorted(synthetic.SHAPES))
def test_every_shape_chunked_equals_one_pass(records, name):
    table = records[name].table
    ref = events.detect(table)
    assert len(ref) > 0
    n = len(table)
    for rows in (n // 7, n // 3 + 1) + ((997,) if n < 50_000 else ()):
        assert_same(ref, events.detect(table, chunk_rows=rows, workers=2))


def _split_at(monkeypatch, boundaries):
    def cores(n_rows, chunk_rows):
        edges = [0, *boundaries, n_rows]
        return list(zip(edges[:-1], edges[1:]))

    monkeypatch.setattr(stream, "cores", cores)


@pytest.mark.parametrize(
    "name, picks",
    [("glass_beads", (0, 15, 30)), ("stepped", (9, 30)), ("fast_100hz", (0, 7, 13)), ("quartz_slow", (22,))],
)
def test_every_boundary_position_around_an_event(records, monkeypatch, name, picks):
    """A core boundary at every row from 3 before an event's onset to 3 after its end:
    the event is found once, with the same onset, end, drop and values."""
    table = records[name].table
    ref = events.detect(table)
    t = table["time"].to_numpy()
    for k in picks:
        on = int(np.searchsorted(t, ref["t_onset"].iloc[k]))
        end = int(np.searchsorted(t, ref["t_end"].iloc[k]))
        for b in range(on - 3, end + 4):
            _split_at(monkeypatch, [b])
            assert_same(ref, events.detect(table, chunk_rows=1, workers=1))


def test_many_small_cores_and_a_stick_spanning_them(records, monkeypatch):
    """Cores far shorter than a stick: loading slopes summed over several chunks."""
    table = records["glass_beads"].table
    ref = events.detect(table)
    assert_same(ref, events.detect(table, chunk_rows=25))


def test_chunk_rows_must_be_a_positive_whole_number(records):
    with pytest.raises(Exception, match="chunk_rows"):
        events.detect(records["fast_10hz"].table, chunk_rows=0)


def test_an_error_in_a_later_chunk_names_its_row(records):
    table = records["glass_beads"].table.copy()
    table.loc[2500, "time"] = table["time"].iloc[2400]
    with pytest.raises(Exception, match=r"row 2500, column 'time'.*does not increase"):
        events.detect(table, chunk_rows=300)


def _file_records(tmp_path, rec):
    """The same record as Parquet (stzlab), a pandas-style CSV and a look binary."""
    pq = tmp_path / "r.parquet"
    data.write(rec.table, pq)
    csv = tmp_path / "r.csv"
    rec.to_csv(csv)
    look = tmp_path / "r.look"
    data.look.write(look, {c: rec.table[c].to_numpy() for c in ("time", "shear_stress")})
    return {"parquet": pq, "csv": csv, "look": look}


@pytest.mark.parametrize("kind", ["parquet", "csv", "look"])
def test_file_stores_give_the_catalogue_of_the_read_table(tmp_path, records, kind):
    rec = records["stepped"]
    path = _file_records(tmp_path, rec)[kind]
    ref = events.detect(data.read(path))
    store_type = ParquetStore if kind == "parquet" else SpilledStore
    store = store_type(path, DETECTOR_COLUMNS) if kind == "parquet" else SpilledStore(path, DETECTOR_COLUMNS, rows=777)
    with store:
        assert store.n_rows == len(rec.table)
        for rows in (None, 1500):
            assert_same(ref, events.detect_store(store, chunk_rows=rows))
        assert_same(ref, events.detect_store(store, chunk_rows=1500, sample=read_sample(store)))
    if kind != "parquet":
        assert not pathlib.Path(store.dir).exists(), "spill directory left behind"


def test_cli_streams_a_file_with_the_same_catalogue(tmp_path):
    """A 10-minute 100 Hz CSV in chunks of 10,000 rows (6 cores, each window ~70 s wider)."""
    rec = synthetic.generate(dataclasses.replace(synthetic.SHAPES["slow"], duration=600.0))
    path = tmp_path / "long.csv"
    rec.to_csv(path)
    ref = events.to_json_dict(events.detect(data.read(path)))
    assert ref["summary"]["n_events"] > 50
    out = subprocess.run(
        [sys.executable, "-m", "stzlab.cli", "events", str(path), "--json", "--chunk-rows", "10000"],
        capture_output=True,
        text=True,
        check=True,
    )
    got = json.loads(out.stdout)
    assert got == ref


def test_dask_local_cluster_gives_the_same_catalogues(tmp_path, records):
    distributed = pytest.importorskip("distributed")
    rec = records["stepped"]
    paths = _file_records(tmp_path, rec)
    ref = events.detect(data.read(paths["parquet"]))
    from stzlab.cli._events_files import catalogue_file

    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        split = catalogue_file(paths["parquet"], {"chunk_rows": 2000}, {}, client=client)
        assert_same(ref, split.to_frame())  # the CLI's catalogue: Columns
        futures = client.map(
            catalogue_file, [paths["parquet"], paths["csv"]], options={"chunk_rows": 3000}, settings={}, pure=False
        )
        for cat in client.gather(futures):
            assert_same(ref, cat.to_frame())


def test_merged_events_and_long_sticks_are_redone_across_chunks(records):
    """min_separation merges events across core boundaries; their values and the sticks
    after them come from the second pass and still equal the one-pass catalogue."""
    table = records["glass_beads"].table
    ref = events.detect(table, min_separation=12.0)
    assert len(ref) < len(events.detect(table))  # some events were merged
    for rows in (200, 450):
        assert_same(ref, events.detect(table, min_separation=12.0, chunk_rows=rows))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["glass_beads", "stepped", "quartz_slow", "fast_100hz", "slow"])
def test_every_boundary_position_around_every_event(records, monkeypatch, name):
    """As above, for every event of the record (slow: run with -m slow)."""
    table = records[name].table
    ref = events.detect(table)
    t = table["time"].to_numpy()
    for k in range(len(ref)):
        on = int(np.searchsorted(t, ref["t_onset"].iloc[k]))
        end = int(np.searchsorted(t, ref["t_end"].iloc[k]))
        for b in range(on - 3, end + 4):
            _split_at(monkeypatch, [b])
            assert_same(ref, events.detect(table, chunk_rows=1, workers=1))


def test_a_logging_pause_is_reported_with_its_rows(records):
    """A 30 s hole in a 10 Hz record: one warning naming the rows either side, from any
    chunking; an intact record has none."""
    table = records["glass_beads"].table
    assert list(meta_of(events.detect(table)).warnings) == []
    holed = table[(table["time"] < 100) | (table["time"] > 130)].reset_index(drop=True)
    row = int(np.searchsorted(holed["time"].to_numpy(), 130.0))
    for rows in (None, 500):
        notes = meta_of(events.detect(holed, chunk_rows=rows)).warnings
        assert len(notes) == 1 and f"from row {row - 1} " in notes[0] and f"to row {row};" in notes[0]
        gap = holed["time"].iloc[row] - holed["time"].iloc[row - 1]
        assert f"jumps by {gap:.6g} s" in notes[0]


def test_a_parquet_file_of_one_huge_row_group_is_spilled_with_the_same_catalogue(tmp_path, records, monkeypatch):
    """A Parquet file whose row group exceeds ROW_GROUP_LIMIT (some writers put the whole
    file in one) is read once into a spilled store instead of decoding that group for
    every window and sampled block; the catalogue is the one of the read table."""
    import pyarrow.parquet as papq

    from stzlab.data import store as data_store

    rec = records["stepped"]
    one_group = tmp_path / "one_group.parquet"
    data.write(rec.table, tmp_path / "r.parquet")
    papq.write_table(papq.read_table(tmp_path / "r.parquet"), one_group, row_group_size=len(rec.table))
    assert papq.ParquetFile(one_group).metadata.num_row_groups == 1
    ref = events.detect(data.read(tmp_path / "r.parquet"))
    monkeypatch.setattr(data_store, "ROW_GROUP_LIMIT", len(rec.table) - 1)
    with data_store.open_store(one_group, DETECTOR_COLUMNS) as store:
        assert isinstance(store, SpilledStore)
        assert_same(ref, events.detect_store(store, chunk_rows=1500))
    monkeypatch.setattr(data_store, "ROW_GROUP_LIMIT", len(rec.table))
    with data_store.open_store(one_group, DETECTOR_COLUMNS) as store:
        assert isinstance(store, ParquetStore)


def _cli_events(*args):
    import contextlib
    import io

    from stzlab.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["events", *map(str, args), "--json"])
    return status, out.getvalue(), err.getvalue()


def test_parquet_with_lab_column_names_reads_through_a_column_map(tmp_path, records):
    """A pandas Parquet file with a lab's names (Time, ShearStress, ...): --columns maps
    them, and the catalogue is that of the same record under stzlab's names; without the
    map the error lists the file's columns; a map naming an absent column is refused."""

    rec = records["stepped"]
    names = {
        "time": "Time",
        "shear_stress": "ShearStress",
        "normal_stress": "NormStress",
        "layer_thickness": "LayerThick",
    }
    table = rec.table[[c for c in names if c in rec.table.columns]]
    table.to_parquet(tmp_path / "canonical.parquet")
    table.rename(columns=names).to_parquet(tmp_path / "lab.parquet")
    status, want, _ = _cli_events(tmp_path / "canonical.parquet")
    assert status == 0 and json.loads(want)["summary"]["n_events"] > 3
    mapping = ",".join(f"{k}={v}" for k, v in names.items() if k in table.columns)
    status, got, _ = _cli_events(tmp_path / "lab.parquet", "--columns", mapping)
    assert status == 0 and json.loads(got) == json.loads(want)
    status, _, err = _cli_events(tmp_path / "lab.parquet")
    assert status == 2 and "ShearStress" in err and len(err.strip().splitlines()) == 1
    status, _, err = _cli_events(tmp_path / "lab.parquet", "--columns", "time=Tim,shear_stress=ShearStress")
    assert status == 2 and "'Tim'" in err


@pytest.mark.parametrize("kind", ["datetime", "text"])
def test_a_parquet_time_column_that_is_not_numbers_is_refused(tmp_path, records, kind):
    """A datetime or text time column must not become numbers silently (0 events, exit 0)."""
    import pandas as pd

    table = records["stepped"].table[["time", "shear_stress"]].copy()
    table["time"] = pd.to_datetime(table["time"], unit="s") if kind == "datetime" else table["time"].map(repr)
    path = tmp_path / "t.parquet"
    table.to_parquet(path)
    status, out, err = _cli_events(path)
    assert status == 2 and out == "" and "'time' has type" in err and "expected numbers" in err


def test_a_bad_cell_error_names_the_file_once(tmp_path, records):
    table = records["stepped"].table[["time", "shear_stress"]].copy()
    path = tmp_path / "nan_cell.csv"
    table.to_csv(path, index=False)
    lines = path.read_text().splitlines()
    lines[101] = lines[101].split(",")[0] + ","
    path.write_text("\n".join(lines) + "\n")
    status, out, err = _cli_events(path)
    assert status == 2 and err.count(str(path)) == 1 and "line 102" in err


@pytest.mark.parametrize("hole, warned", [(3.0, True), (0.3, False)])
def test_a_gap_in_a_fast_record_is_a_time_step_over_a_second(hole, warned):
    """docs/events.md: a time gap is a step over 100 finest intervals and 1 s (GAP_SECONDS).
    At 1 kHz the 100 intervals are 0.1 s, so the second decides: a 3 s hole is a logging pause,
    a 0.3 s one is not. A limit of 10 s or 0.1 s turns one of the two around."""
    table = synthetic.generate("large_noisy").table
    holed = table[(table["time"] < 12.0) | (table["time"] >= 12.0 + hole)].reset_index(drop=True)
    notes = [w for w in meta_of(events.detect(holed)).warnings if "time jumps by" in w]
    assert bool(notes) is warned, notes
    if warned:
        row = int(np.searchsorted(holed["time"].to_numpy(), 12.0 + hole))
        assert f"from row {row - 1} " in notes[0] and "longer than 1 s" in notes[0]


def test_a_gap_in_a_slow_record_is_a_time_step_over_100_intervals():
    """docs/events.md: at 10 Hz the 100 finest intervals (GAP_INTERVALS) are 10 s and decide
    over the 1 s: a 5 s hole (50 intervals) is no gap, so no warning (a limit of 10 intervals
    would make it one); the 30 s hole above is."""
    table = synthetic.generate("glass_beads").table
    holed = table[(table["time"] < 100.0) | (table["time"] >= 105.0)].reset_index(drop=True)
    assert not [w for w in meta_of(events.detect(holed)).warnings if "time jumps by" in w]
