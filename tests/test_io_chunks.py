"""Chunked reading: concatenated chunks equal a whole read, and errors keep file positions."""

import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data as io
from stzlab.errors import DataError
from stzlab.data import xlook_ascii

P655 = os.path.join(os.path.dirname(__file__), "..", "data", "p655", "p655intact100l")


def same(chunks, whole):
    joined = pd.concat(chunks, ignore_index=True)
    assert list(joined.columns) == list(whole.columns)
    for c in whole.columns:
        assert joined[c].to_numpy().tobytes() == whole[c].to_numpy().tobytes(), c
    for chunk in chunks:
        assert chunk.attrs["units"] == whole.attrs["units"]
        assert chunk.attrs["sha256"] == whole.attrs["sha256"]


def test_look_chunks_equal_whole_read():
    chunks = list(io.iter_chunks(P655, rows=10_000))
    assert len(chunks) == 9 and [c.attrs["chunk"]["first_row"] for c in chunks][:3] == [0, 10_000, 20_000]
    same(chunks, io.read(P655))


def test_text_chunks_with_trailing_zeros_and_units_row(tmp_path):
    n = 1000
    t = pd.DataFrame({"Time": np.arange(1, n + 1) * 0.001, "Shr_stress": np.sin(np.arange(n))})
    lines = ["Time,Shr_stress", "s,MPa"] + [f"{float(a)!r},{float(b)!r}" for a, b in t.to_numpy()] + ["0,0"] * 250
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    whole = io.read(tmp_path / "t.csv")
    chunks = list(io.iter_chunks(tmp_path / "t.csv", rows=100))
    assert sum(len(c) for c in chunks) == n == len(whole)
    assert chunks[-1].attrs["rows_dropped"] == 250
    same(chunks, whole)


def test_xlook_and_generic_chunks(tmp_path):
    data = {"Time": np.arange(1, 501) / 100.0, "mu": np.linspace(0.1, 0.6, 500)}
    xlook_ascii.write(tmp_path / "x.txt", data, units={"Time": "sec", "mu": "."})
    same(list(io.iter_chunks(tmp_path / "x.txt", rows=64)), io.read(tmp_path / "x.txt"))
    (tmp_path / "g.csv").write_text("t\tf\n" + "\n".join(f"{i}\t{i * 2}" for i in range(1, 300)))
    same(list(io.iter_chunks(tmp_path / "g.csv", rows=50, columns="time=t,mu=f")),
         io.read(tmp_path / "g.csv", columns="time=t,mu=f"))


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
