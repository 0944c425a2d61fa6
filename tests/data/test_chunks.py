"""Chunked reading: concatenated chunks equal a whole read, and errors keep file positions."""

import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data as io
from stzlab.data.formats import xlook_ascii
from stzlab.errors import DataError
from stzlab.recordmeta import Chunk, meta_of

P655 = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655", "p655intact100l")


def same(chunks, whole):
    joined = pd.concat(chunks, ignore_index=True)
    assert list(joined.columns) == list(whole.columns)
    for c in whole.columns:
        assert joined[c].to_numpy().tobytes() == whole[c].to_numpy().tobytes(), c
    for chunk in chunks:
        assert meta_of(chunk).units == meta_of(whole).units
        assert meta_of(chunk).sha256 == meta_of(whole).sha256


def test_look_chunks_equal_whole_read():
    chunks = list(io.iter_chunks(P655, rows=10_000))
    assert len(chunks) == 9 and [meta_of(c).chunk.first_row for c in chunks][:3] == [0, 10_000, 20_000]
    same(chunks, io.read(P655))


def test_text_chunks_with_trailing_zeros_and_units_row(tmp_path):
    n = 1000
    t = pd.DataFrame({"Time": np.arange(1, n + 1) * 0.001, "Shr_stress": np.sin(np.arange(n))})
    lines = ["Time,Shr_stress", "s,MPa"] + [f"{float(a)!r},{float(b)!r}" for a, b in t.to_numpy()] + ["0,0"] * 250
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    whole = io.read(tmp_path / "t.csv")
    chunks = list(io.iter_chunks(tmp_path / "t.csv", rows=100))
    assert sum(len(c) for c in chunks) == n == len(whole)
    assert meta_of(chunks[-1]).rows_dropped == 250
    same(chunks, whole)


def test_xlook_and_generic_chunks(tmp_path):
    data = {"Time": np.arange(1, 501) / 100.0, "mu": np.linspace(0.1, 0.6, 500)}
    xlook_ascii.write(tmp_path / "x.txt", data, units={"Time": "sec", "mu": "."})
    same(list(io.iter_chunks(tmp_path / "x.txt", rows=64)), io.read(tmp_path / "x.txt"))
    (tmp_path / "g.csv").write_text("t\tf\n" + "\n".join(f"{i}\t{i * 2}" for i in range(1, 300)))
    same(
        list(io.iter_chunks(tmp_path / "g.csv", rows=50, columns="time=t,mu=f")),
        io.read(tmp_path / "g.csv", columns="time=t,mu=f"),
    )


def test_errors_point_at_the_file_row_across_chunks(tmp_path):
    rows = [f"{i},{0.5}" for i in range(1, 301)]
    rows[250] = "250,0.5"  # time repeats at data row 250, in the third chunk of 100
    (tmp_path / "r.csv").write_text("Time,mu\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataError, match=r"time repeated at data row 250 "):
        list(io.iter_chunks(tmp_path / "r.csv", rows=100))
    rows[250] = "251,"
    (tmp_path / "n.csv").write_text("Time,mu\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataError, match=r"empty or NaN cell at line 252 \(data row 250\), column 2"):
        list(io.iter_chunks(tmp_path / "n.csv", rows=100))
    # and the time check also crosses a chunk boundary exactly
    rows[250] = "251,0.5"
    rows[200] = "200,0.5"
    (tmp_path / "b.csv").write_text("Time,mu\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataError, match=r"time repeated at data row 200 "):
        list(io.iter_chunks(tmp_path / "b.csv", rows=100))


def test_truncated_xlook_export_in_chunks(tmp_path):
    xlook_ascii.write(tmp_path / "x.txt", {"Time": np.arange(1.0, 11.0)})
    lines = (tmp_path / "x.txt").read_text().splitlines()
    (tmp_path / "x.txt").write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(DataError, match="truncated xlook ASCII file: 7 data rows, the header says 10"):
        list(io.iter_chunks(tmp_path / "x.txt", rows=4))


def test_bad_chunk_size():
    with pytest.raises(DataError, match="chunk size must be >= 1 row, got 0"):
        io.iter_chunks(P655, rows=0)


# --- column subsets: iter_chunks(names=...) ------------------------------------------------

WANTED = (
    "time",
    "shear_stress",
    "mu",
    "normal_stress",
    "layer_thickness",
    "slip",
    "ec_disp",
    "lp_disp",
)  # the streaming event detector's request; the files lack some of them


def _record(n=53, seed=3):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.choice([1.0, 10.0], n)) / 1e4
    return {
        "Time": t,
        "Shr_stress": rng.normal(38, 1, n),
        "Norm_stress": rng.normal(75, 1, n),
        "LP_disp": np.cumsum(rng.uniform(0, 1, n)),
        "Vert_Load": rng.normal(-2e4, 3, n),
        "Layer_thick": rng.normal(4000, 1, n),
    }


def _files(tmp_path):
    """One small file per format (and look variant), all holding the same record."""
    from stzlab.data.formats import look

    rec = _record()
    units = {
        "Time": "sec",
        "Shr_stress": "MPa",
        "Norm_stress": "MPa",
        "LP_disp": "micron",
        "Vert_Load": "bits",
        "Layer_thick": "mm",
    }
    ticks = dict(rec, Time=np.repeat([10.0, 100.0], [30, len(rec["Time"]) - 30]))
    files = {}
    for variant in ("look16-f32-be", "look32-f32-be", "look32-f64-le"):
        files[variant] = look.write(tmp_path / variant, ticks, variant=variant, units=units)
    files["look-time-column"] = look.write(
        tmp_path / "tc.look", rec, variant="look32-f64-le", units=dict(units, Time="s")
    )
    xlook_ascii.write(tmp_path / "x.txt", rec, units=units, fmt={"Time": "%12.9g"})
    files["xlook_ascii"] = tmp_path / "x.txt"
    frame = pd.DataFrame(rec)
    for name, sep in (("csv", ","), ("tsv", "\t")):
        frame.to_csv(tmp_path / f"r.{name}", sep=sep, index=False)
        files[name] = tmp_path / f"r.{name}"
    frame.rename(columns={"Time": "t_s", "Shr_stress": "tau"}).to_csv(tmp_path / "g.csv", index=False)
    files["generic"] = (tmp_path / "g.csv", "time=t_s,shear_stress=tau")
    io.write(io.read(tmp_path / "r.csv"), tmp_path / "r.parquet")
    files["parquet"] = tmp_path / "r.parquet"
    return files


def _whole_and_chunks(spec, rows, names, require=("time",)):
    path, columns = spec if isinstance(spec, tuple) else (spec, None)
    whole = io.read(path, columns=columns)
    chunks = list(io.iter_chunks(path, rows=rows, columns=columns, names=names, require=require))
    return whole, chunks


@pytest.mark.parametrize("rows", [1, 7, 10_000])
def test_chunks_with_names_equal_the_whole_read_restricted(tmp_path, rows):
    for label, spec in _files(tmp_path).items():
        for names in (WANTED, ("time", "shear_stress"), ["lp_disp", "time", "absent"]):
            whole, chunks = _whole_and_chunks(spec, rows, names)
            present = [c for c in whole.columns if c in names]
            assert "time" in present and len(present) >= 2, (label, list(whole.columns))
            assert all(list(c.columns) == present for c in chunks), (label, names)
            assert len(chunks) == -(-len(whole) // rows)
            joined = pd.concat(chunks, ignore_index=True)
            for c in present:
                assert joined[c].to_numpy().tobytes() == whole[c].to_numpy().tobytes(), (label, c)
            first = 0
            for chunk in chunks:
                assert meta_of(chunk).chunk == Chunk(first, len(chunk))
                first += len(chunk)
                assert meta_of(chunk).units == {c: meta_of(whole).units[c] for c in present}
                # the same metadata as read; warnings about columns not returned may go
                assert set(meta_of(chunk).warnings) <= set(meta_of(whole).warnings), label
                skip = ("units", "warnings", "sampling_rates_hz", "sampling_segments")
                same = {k: v for k, v in meta_of(whole).to_dict().items() if k not in skip}
                assert {k: meta_of(chunk).to_dict().get(k) for k in same} == same, label


def test_names_without_time_still_require_it(tmp_path):
    files = _files(tmp_path)
    for spec in files.values():
        with pytest.raises(DataError, match=r"missing required column\(s\) \['time'\]"):
            _whole_and_chunks(spec, 7, ("shear_stress",))
        whole, chunks = _whole_and_chunks(spec, 7, ("shear_stress",), require=())
        assert all(list(c.columns) == ["shear_stress"] for c in chunks)
        joined = pd.concat(chunks, ignore_index=True)
        assert joined["shear_stress"].to_numpy().tobytes() == whole["shear_stress"].to_numpy().tobytes()


def test_look_names_read_only_the_channels_asked_for(tmp_path, monkeypatch):
    from stzlab.data.formats import look

    path = _files(tmp_path)["look32-f32-be"]
    plan = look._plan(path)
    read = []
    real = look._column
    monkeypatch.setattr(look, "_column", lambda p, pl, c, a, b: read.append(c) or real(p, pl, c, a, b))
    list(io.iter_chunks(path, rows=20, names=("time", "lp_disp")))
    assert set(read) == {0, plan["names"].index("lp_disp")}  # time derives from the periods
    read.clear()
    list(io.iter_chunks(path, rows=20, names=("lp_disp",), require=()))
    assert set(read) <= {0, plan["names"].index("lp_disp")} and 0 not in read[-3:]


def test_checks_stay_on_the_columns_returned(tmp_path):
    from stzlab.data.formats import look

    rec = _record()
    rec["Time"] = np.repeat([10.0, 100.0], [30, len(rec["Time"]) - 30])
    rec["Time"][40] = 0.0  # a zero sample period in the fifth chunk of 10
    look.write(tmp_path / "bad.look", rec)
    with pytest.raises(DataError, match="sample period .* is 0.0 at row 40"):
        list(io.iter_chunks(tmp_path / "bad.look", rows=10, names=("time", "lp_disp")))
    rows = [f"{i},{0.5}" for i in range(1, 301)]
    rows[200] = "200,0.5"  # time repeats across a chunk boundary
    (tmp_path / "b.csv").write_text("Time,mu\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataError, match=r"time repeated at data row 200 "):
        list(io.iter_chunks(tmp_path / "b.csv", rows=100, names=("time",)))


def test_names_must_be_strings():
    with pytest.raises(DataError, match="names must be column names"):
        io.iter_chunks(P655, rows=10, names=("time", 3))
