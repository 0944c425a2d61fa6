"""Writers: CSV (optional units row) and Parquet with metadata, atomic replacement."""

import os

import pandas as pd
import pytest

from stzlab import data
from stzlab.data import writers
from stzlab.errors import DataError
from stzlab.recordmeta import RecordMeta, meta_of, with_record_meta


def table():
    t = pd.DataFrame({"time": [0.5, 1.0, 1.5], "shear_stress": [1.25, 2.5, 3.75], "mu": [0.1, 0.2, 0.3]})
    units = {"time": "s", "shear_stress": "MPa", "mu": ""}
    return with_record_meta(
        t, RecordMeta(units=units, source="x", reduction=({"step": "zero", "column": "mu", "row": 0},))
    )


@pytest.mark.parametrize("units_row", [False, True])
def test_csv_round_trip(tmp_path, units_row):
    data.write(table(), tmp_path / "t.csv", units_row=units_row)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == "time,shear_stress,mu"
    assert (lines[1] == "s,MPa,-") is units_row
    got = data.read(tmp_path / "t.csv")
    pd.testing.assert_frame_equal(got, table(), check_like=False)
    assert meta_of(got).units == meta_of(table()).units


def test_parquet_keeps_units_and_reduction(tmp_path):
    import json

    import pyarrow.parquet as pq

    data.write(table(), tmp_path / "t.parquet")
    stored = pq.read_table(tmp_path / "t.parquet")
    attrs = json.loads(stored.schema.metadata[b"stzlab"])
    assert attrs["units"] == meta_of(table()).units
    assert attrs["reduction"] == list(meta_of(table()).reduction)
    pd.testing.assert_frame_equal(stored.to_pandas(), table())


def test_failed_write_leaves_no_file_and_keeps_old(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    with pytest.raises(RuntimeError):
        with writers.atomic_output(out) as tmp:
            open(tmp, "w").write("partial")
            raise RuntimeError("boom")
    assert out.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["t.csv"]


def test_bad_outputs(tmp_path):
    with pytest.raises(DataError, match=r"cannot write a file with '.xlsx'; use .csv or .parquet or .pq"):
        data.write(table(), tmp_path / "t.xlsx")
    with pytest.raises(DataError, match=r"output directory .* does not exist"):
        data.write(table(), tmp_path / "no" / "t.csv")


def test_parquet_reads_back_through_io_read(tmp_path):
    data.write(table(), tmp_path / "t.parquet")
    got = data.read(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(got, table())
    assert meta_of(got).format == "parquet" and meta_of(got).units == meta_of(table()).units
    assert meta_of(got).reduction == meta_of(table()).reduction
    assert meta_of(got).origin["source"] == "x"
    chunks = list(data.iter_chunks(tmp_path / "t.parquet", rows=2))
    assert [len(c) for c in chunks] == [2, 1]
    pd.testing.assert_frame_equal(pd.concat(chunks, ignore_index=True), table())


def test_parquet_bad_content(tmp_path):
    bad = table()
    bad["time"] = [0.5, 0.5, 1.0]
    data.write(bad, tmp_path / "b.parquet")
    with pytest.raises(DataError, match=r"time repeated at data row 1"):
        data.read(tmp_path / "b.parquet")
    (tmp_path / "c.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(DataError, match=r"c.parquet: cannot read Parquet file"):
        data.read(tmp_path / "c.parquet")
    text = table()
    text["label"] = ["a", "b", "c"]
    data.write(text, tmp_path / "s.parquet")
    with pytest.raises(DataError, match=r"column 'label' has type .*; expected numbers"):
        data.read(tmp_path / "s.parquet")
