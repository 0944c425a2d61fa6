"""Streamed look binary -> Parquet (``stzlab.data.convert``, ``stzlab read X.look --out
x.parquet``): the output reads back as ``data.read(look)`` (values and attrs), for every
variant and chunk size; failures leave outputs as they were; the whole-table path agrees."""

import dataclasses
import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.data import convert, writers
from stzlab.data.formats import look
from stzlab.errors import DataError
from stzlab.recordmeta import RecordMeta, meta_of, with_record_meta

P655 = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655", "p655intact100l")
PROVENANCE = ("source", "sha256", "format", "variant")


def assert_same(parquet, whole):
    """``parquet`` (read back) holds ``whole`` (a read of the look file): values, dtypes,
    attrs; the look file's provenance under ``origin``."""
    assert list(parquet.columns) == list(whole.columns)
    for c in whole.columns:
        assert parquet[c].dtype == whole[c].dtype, c
        assert parquet[c].to_numpy().tobytes() == whole[c].to_numpy().tobytes(), c
    back, read = meta_of(parquet), meta_of(whole)
    assert back.origin == {k: getattr(read, k) for k in PROVENANCE}
    for key, value in read.to_dict().items():
        if key not in PROVENANCE:
            assert back.to_dict()[key] == value, key


def _record(n, seed=0):
    rng = np.random.default_rng(seed)
    return {
        "Time": np.repeat([10.0, 100.0, 1.0], [n // 3, n // 3, n - 2 * (n // 3)]),
        "LP_disp": np.cumsum(rng.uniform(0, 1, n)),
        "Shr_stress": rng.normal(38, 1, n),
        "Vert_Load": np.round(rng.normal(-2e4, 3, n)),
        "Layer_thick": rng.normal(4, 0.1, n),
    }


UNITS = {"LP_disp": "micron", "Shr_stress": "MPa", "Vert_Load": "bits", "Layer_thick": "mm"}


@pytest.mark.parametrize("rows", [1, 7, 1000])
@pytest.mark.parametrize("variant", ["look16-f32-be", "look32-f32-be", "look32-f64-le"])
def test_streamed_output_reads_back_as_the_look_file(tmp_path, variant, rows):
    path = look.write(tmp_path / "r.look", _record(61), variant=variant, units=UNITS)
    n, ncols = convert.look_to_parquet(path, tmp_path / "r.parquet", rows=rows)
    whole = data.read(path)
    assert (n, ncols) == whole.shape
    assert_same(data.read(tmp_path / "r.parquet"), whole)


def test_time_column_and_irregular_sampling(tmp_path):
    rng = np.random.default_rng(4)
    rec = _record(5000)
    rec["Time"] = np.cumsum(rng.uniform(0.5, 1.5, 5000)) * 1e-3  # > 2000 runs: summarised
    path = look.write(tmp_path / "t.look", rec, variant="look32-f64-le", units=dict(UNITS, Time="s"))
    whole = data.read(path)
    assert list(meta_of(whole).sampling_segments) == [] and len(meta_of(whole).sampling_rates_hz) > 10
    for rows in (333, 10_000):
        convert.look_to_parquet(path, tmp_path / "t.parquet", rows=rows)
        assert_same(data.read(tmp_path / "t.parquet"), whole)


def test_real_record_through_the_cli_equals_the_whole_table_path(tmp_path, capsys):
    assert main(["read", P655, "--out", str(tmp_path / "s.parquet")]) == 0
    streamed = data.read(tmp_path / "s.parquet")
    assert_same(streamed, data.read(P655))
    # the whole-table path (read, plausibility, data.write) writes the same attrs
    from stzlab.data import plausible

    table = data.read(P655)
    table = with_record_meta(table, plausibility=tuple(plausible.check(table)))
    data.write(table, tmp_path / "w.parquet")
    whole = data.read(tmp_path / "w.parquet")
    s = meta_of(streamed)
    assert s == dataclasses.replace(meta_of(whole), sha256=s.sha256, source=s.source)
    for c in whole.columns:
        assert whole[c].to_numpy().tobytes() == streamed[c].to_numpy().tobytes()


def test_plausibility_warnings_as_on_the_whole_path(tmp_path, capsys):
    rec = _record(300)
    rec["Norm_stress"] = np.full(300, 0.001)  # shear / normal ~ 38000: not a stress in MPa
    path = look.write(tmp_path / "p.look", rec, units=dict(UNITS, Norm_stress="MPa"))
    assert main(["read", str(path), "--out", str(tmp_path / "s.parquet")]) == 0
    err = capsys.readouterr().err
    assert main(["read", str(path), "--out", str(tmp_path / "s.csv")]) == 0
    assert capsys.readouterr().err == err and "friction shear_stress/normal_stress" in err
    got = meta_of(data.read(tmp_path / "s.parquet")).plausibility
    from stzlab.data import plausible

    assert list(got) == plausible.check(data.read(path)) and len(got) >= 1


def _listing(directory):
    return sorted(os.listdir(directory))


def test_a_bad_record_mid_stream_leaves_the_old_output(tmp_path):
    rec = _record(200)
    rec["Time"][150] = 0.0  # a zero sample period, found in a late chunk
    path = look.write(tmp_path / "bad.look", rec)
    out = tmp_path / "out.parquet"
    out.write_bytes(b"old contents")
    before = _listing(tmp_path)
    with pytest.raises(DataError, match="sample period .* is 0.0 at row 150"):
        convert.look_to_parquet(path, out, rows=16)
    assert out.read_bytes() == b"old contents" and _listing(tmp_path) == before
    assert main(["read", str(path), "--out", str(out)]) == 2
    assert out.read_bytes() == b"old contents" and _listing(tmp_path) == before


def test_empty_record_is_refused_and_nothing_written(tmp_path):
    path = look.write(tmp_path / "e.look", {"Time": np.zeros(0), "LP_disp": np.zeros(0)})
    with pytest.raises(DataError, match="no data rows"):
        data.read(path)
    with pytest.raises(DataError, match="no data rows"):
        convert.look_to_parquet(path, tmp_path / "e.parquet")
    assert not (tmp_path / "e.parquet").exists()


def test_chunked_writer_refuses_csv_and_an_empty_stream(tmp_path):
    with pytest.raises(DataError, match="Parquet files"):
        writers.write_parquet_chunks([], tmp_path / "x.csv", dict)
    with pytest.raises(DataError, match="no table to write"):
        writers.write_parquet_chunks([], tmp_path / "x.parquet", dict)
    assert _listing(tmp_path) == []


def test_producer_error_reaches_the_writer_and_stops_it(tmp_path):
    made = []

    def chunks():
        for i in range(100):
            made.append(i)
            if i == 3:
                raise DataError("chunk 3 is bad")
            yield pd.DataFrame({"time": np.arange(i * 10, i * 10 + 10, dtype=float) + 1})

    with pytest.raises(DataError, match="chunk 3 is bad"):
        writers.write_parquet_chunks(chunks(), tmp_path / "x.parquet", dict)
    assert made == [0, 1, 2, 3] and _listing(tmp_path) == []


def test_whole_table_writer_keeps_mixed_columns(tmp_path):
    table = pd.DataFrame(
        {
            "time": [1.0, 2.0, 3.0],
            "n": np.array([1, 2, 3], dtype=np.int32),
            "flag": [True, False, True],
            "label": ["a", "b", "c"],
        }
    )
    table = with_record_meta(table, RecordMeta(units={"time": "s"}))
    data.write(table, tmp_path / "m.parquet")
    import pyarrow.parquet as pq

    back = pq.read_table(tmp_path / "m.parquet").to_pandas()
    pd.testing.assert_frame_equal(back, table, check_dtype=False)
    assert list(back.dtypes[:3]) == [np.float64, np.int32, bool]
    numeric = table[["time", "n", "flag"]]
    schema = writers.arrow_table(numeric).schema  # numpy columns: non-nullable, same memory
    assert all(not f.nullable for f in schema)


def test_read_ahead_stops_its_producer_when_the_consumer_stops():
    made = []

    def numbers():
        for i in range(1000):
            made.append(i)
            yield i

    ahead = writers._ahead(numbers(), depth=2)
    assert next(ahead) == 0
    ahead.close()  # e.g. the Parquet writer failed: the producer must not run on
    assert len(made) <= 5
