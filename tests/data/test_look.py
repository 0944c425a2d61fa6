"""Penn State look binary reader: the real p655 file, round trips in every variant, bad input."""

import hashlib
import os
import struct

import numpy as np
import pytest

from stzlab import data as io
from stzlab.data.formats import look
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of

P655 = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655", "p655intact100l")


def struct_look(
    path, columns, slots=32, fmt=">f", title=b"synthetic", units=None, trailer=b"", records=None, ncols=None, nelem=None
):
    """Independent look writer (struct, value by value) used to check the reader."""
    names = list(columns)
    n = len(columns[names[0]])
    out = title.ljust(20, b"\0")[:20]
    out += struct.pack(">4i", n if records is None else records, len(names) if ncols is None else ncols, 0, 0)
    for slot in range(slots):
        if slot < len(names):
            name, unit = names[slot].encode(), (units or {}).get(names[slot], "bits").encode()
            count, gain, comment = (n if nelem is None else nelem), 1.0, b""
        else:  # unused slots as in p655: no_val, gain 0, comment "none"
            name, unit, count, gain, comment = b"no_val", b"no_val", 0, 0.0, b"none"
        out += name.ljust(13, b"\0") + unit.ljust(13, b"\0") + struct.pack(">f", gain)
        out += comment.ljust(50, b"\0") + struct.pack(">i", count)
    for name in names:
        for v in columns[name]:
            out += struct.pack(fmt, v)
    with open(path, "wb") as handle:
        handle.write(out + trailer)
    return path


def synthetic(n=500, seed=1):
    rng = np.random.default_rng(seed)
    ticks = np.repeat(rng.choice([10.0, 100.0, 1000.0], size=n // 50 + 1), 50)[:n]  # runs
    return {
        "Time": ticks,
        "Vert_Disp": rng.integers(-32768, 32767, n).astype(float),
        "Vert_Load": rng.standard_normal(n).astype(np.float32).astype(float) * 1e3,
        "Hor_Disp": rng.integers(-32768, 32767, n).astype(float),
        "Hor_Load.": rng.standard_normal(n).astype(np.float32).astype(float),
    }


# ------------------------------------------------------------------------------- p655
@pytest.fixture(scope="module")
def p655():
    return io.read(P655)


def test_p655_variant_records_columns(p655):
    a = meta_of(p655)
    assert a.format == "look" and a.variant == "look32-f32-be"
    assert len(p655) == 86814
    assert [c["name"] for c in a.header["columns"]] == ["Time", "Vert_Disp", "Vert_Load", "Hor_Disp", "Hor_Load."]
    assert list(p655.columns) == ["time", "sample_period", "vert_disp", "vert_load", "hor_disp", "hor_load"]
    assert a.units["time"] == "s" and a.units["vert_load"] == "bits"
    with open(P655, "rb") as handle:
        assert a.sha256 == hashlib.sha256(handle.read()).hexdigest()
    assert a.sha256 == "7268e3a01d57cce828bcb7e0ff82f9048ab3a70520c58516a1145b51f7032a1d"


def test_p655_time_is_cumulative_sample_period(p655):
    # docs/io.md: Time holds the sample period in 1e-4 s ticks; time = cumsum / 1e4
    ticks = np.frombuffer(open(P655, "rb").read()[2724 : 2724 + 4 * 86814], dtype=">f4")
    assert set(np.unique(ticks)) == {10.0, 100.0, 1000.0, 10000.0}
    np.testing.assert_array_equal(p655["sample_period"].to_numpy(), ticks)
    np.testing.assert_allclose(p655["time"].to_numpy(), np.cumsum(ticks.astype(float)) / 1e4)
    assert p655["time"].iloc[-1] == pytest.approx(4500.0, abs=1.0)  # the run lasts ≈ 4500 s


def test_p655_sampling_segments_match_readme(p655):
    # PROVENANCE.md, "Sampling-rate quirks (measured)"
    readme = [
        (0, 863, 1),
        (864, 22193, 10),
        (22194, 30393, 100),
        (30394, 64393, 1000),
        (64394, 65793, 100),
        (65794, 71873, 10),
        (71874, 72173, 100),
        (72174, 73303, 10),
        (73304, 75603, 100),
        (75604, 80603, 1000),
        (80604, 86813, 10),
    ]
    assert [tuple(s) for s in meta_of(p655).sampling_segments] == readme
    assert list(meta_of(p655).sampling_rates_hz) == [1.0, 10.0, 100.0, 1000.0]


def test_reader_leaves_the_file_untouched(tmp_path):
    path = struct_look(tmp_path / "x", synthetic(50))
    before = (os.stat(path).st_mtime_ns, open(path, "rb").read())
    io.read(path)
    assert (os.stat(path).st_mtime_ns, open(path, "rb").read()) == before


# ------------------------------------------------------------------------ round trips
@pytest.mark.parametrize(
    "slots, fmt, variant",
    [
        (16, ">f", "look16-f32-be"),
        (32, ">f", "look32-f32-be"),
        (32, "<d", "look32-f64-le"),
        (32, ">d", "look32-f64-be"),
    ],
)
def test_round_trip_every_variant_bit_exact(tmp_path, slots, fmt, variant):
    data = synthetic()
    path = struct_look(tmp_path / variant, data, slots=slots, fmt=fmt)
    table = io.read(path)
    assert meta_of(table).variant == variant
    dtype = np.float32 if fmt[-1] == "f" else np.float64
    for raw, name in zip(data, ["sample_period", "vert_disp", "vert_load", "hor_disp", "hor_load"]):
        expected = np.asarray(data[raw], dtype=dtype)
        got = table[name].to_numpy()
        assert got.dtype == dtype
        assert got.tobytes() == expected.tobytes()  # bit-exact
    np.testing.assert_array_equal(table["time"], np.cumsum(data["Time"]) / 1e4)


@pytest.mark.parametrize(
    "variant, slots, fmt", [("look16-f32-be", 16, ">f"), ("look32-f32-be", 32, ">f"), ("look32-f64-le", 32, "<d")]
)
def test_library_writer_matches_independent_writer(tmp_path, variant, slots, fmt):
    data = synthetic(80)
    a = struct_look(tmp_path / "a", data, slots=slots, fmt=fmt, title=b"t")
    b = look.write(tmp_path / "b", data, units={k: "bits" for k in data}, variant=variant, title="t")
    assert open(a, "rb").read() == open(b, "rb").read()


def test_strictly_increasing_time_column_is_time_not_period(tmp_path):
    data = {"Time": np.arange(1.0, 11.0) * 0.5, "LP_disp": np.arange(10.0)}
    table = io.read(struct_look(tmp_path / "t", data, units={"Time": "sec", "LP_disp": "micron"}))
    assert "sample_period" not in table
    np.testing.assert_array_equal(table["time"], data["Time"])
    assert meta_of(table).units == {"time": "s", "lp_disp": "µm"}


# -------------------------------------------------------------------------- bad input
def test_empty_file(tmp_path):
    (tmp_path / "e").write_bytes(b"")
    with pytest.raises(DataError, match=r"empty file \(0 bytes\)"):
        io.read(tmp_path / "e")
    with pytest.raises(DataError, match="empty file"):
        look.read(tmp_path / "e")


def test_no_records(tmp_path):
    path = look.write(tmp_path / "0", {"Time": np.array([]), "A": np.array([])})
    with pytest.raises(DataError, match=r"no data rows; expected at least one record"):
        io.read(path)


def test_truncated_header(tmp_path):
    (tmp_path / "h").write_bytes(b"abc\0" * 5)
    with pytest.raises(DataError, match="truncated look file: 20 bytes, the fixed header"):
        io.read(tmp_path / "h")


def test_truncated_data(tmp_path):
    path = struct_look(tmp_path / "t", synthetic(100))
    data = open(path, "rb").read()
    (tmp_path / "cut").write_bytes(data[:-7])
    with pytest.raises(
        DataError,
        match=r"cut: truncated look file: \d+ bytes, but the header "
        r"\(100 records x 5 columns",
    ):
        io.read(tmp_path / "cut")


def test_header_size_mismatch(tmp_path):
    path = struct_look(tmp_path / "m", synthetic(100), trailer=b"\0" * 1000)
    with pytest.raises(DataError, match=r"header/size mismatch: \d+ bytes, but 100 records x 5"):
        io.read(path)


def test_column_count_disagrees_with_descriptors(tmp_path):
    path = struct_look(tmp_path / "c", {"Time": [1.0] * 8, "A": [2.0] * 8}, ncols=4, records=4)
    with pytest.raises(DataError, match=r"header says 4 columns but 2 descriptors are in use"):
        io.read(path)


def test_element_count_disagrees_with_records(tmp_path):
    path = struct_look(tmp_path / "n", synthetic(10), nelem=9)
    with pytest.raises(
        DataError,
        match=r"column 1 \('Time'\) has 9 elements but the header "
        r"says 10 records",
    ):
        io.read(path)


def test_unknown_variant_16_columns_with_doubles(tmp_path):
    path = struct_look(tmp_path / "u", synthetic(10), slots=16, fmt=">d")
    with pytest.raises(DataError, match="unknown look variant: 16-column header with 8-byte"):
        io.read(path)


def test_unknown_variant_two_byte_values(tmp_path):
    path = struct_look(tmp_path / "s", {"Time": [1] * 10, "A": [2] * 10}, fmt=">h")
    with pytest.raises(DataError, match="unknown look variant: 2-byte values"):
        io.read(path)


def test_unknown_variant_bad_column_count(tmp_path):
    (tmp_path / "b").write_bytes(b"x" * 20 + struct.pack(">4i", 10, 99, 0, 0) + b"\0" * 3000)
    with pytest.raises(
        DataError,
        match=r"unknown look variant: header says 10 records and 99 "
        r"columns \(expected >= 0 records and 1-32 columns\)",
    ):
        io.read(tmp_path / "b")


def test_non_positive_sample_period(tmp_path):
    data = synthetic(20)
    data["Time"][5] = 0.0
    with pytest.raises(
        DataError,
        match=r"sample period \(column 1 'Time', ticks of 1e-4 s\) "
        r"is 0.0 at row 5",
    ):
        io.read(struct_look(tmp_path / "z", data))


def test_time_column_with_a_glitch_is_time_not_periods(tmp_path):
    path = struct_look(tmp_path / "d", {"Time": [1.0, 2.0, 3.0, 2.5, 4.0], "A": [0.0] * 5}, units={"Time": "sec"})
    with pytest.raises(
        DataError,
        match=r"time decreases at data row 3 \(column 'time': 2.5 s "
        r"after 3.0 s\)",
    ):
        io.read(path)
    times = np.arange(1.0, 201.0)
    times[150] = times[149]
    path = struct_look(tmp_path / "r", {"Time": times, "A": np.zeros(200)})
    with pytest.raises(DataError, match=r"time repeated at data row 150"):
        io.read(path)
    path = struct_look(tmp_path / "d2", {"A": [0.0] * 5, "Time": [1.0, 2.0, 2.0, 3.0, 4.0]})
    with pytest.raises(DataError, match=r"time repeated at data row 2"):
        io.read(path)


def test_duplicate_raw_columns(tmp_path):
    path = struct_look(tmp_path / "dup", {"Time": [1.0] * 3, "LP_disp": [0.0] * 3, "LPDisp": [0.0] * 3})
    with pytest.raises(
        DataError,
        match=r"duplicate column 'lp_disp': header columns 2 "
        r"\('LP_disp'\) and 3 \('LPDisp'\)",
    ):
        io.read(path)


def test_missing_time_column(tmp_path):
    path = struct_look(tmp_path / "nt", {"A": [0.0] * 3, "B": [1.0] * 3})
    with pytest.raises(DataError, match=r"missing required column\(s\) \['time'\]"):
        io.read(path)
    assert list(io.read(path, require=())) == ["a", "b"]


def test_writer_rejects_unknown_variant(tmp_path):
    with pytest.raises(DataError, match="unknown look variant 'look8-f16-be'"):
        look.write(tmp_path / "w", {"Time": [1.0]}, variant="look8-f16-be")


@pytest.mark.parametrize(
    "ticks",
    [
        np.full(3000, 10.0),
        np.full(3000, 0.5),
        np.repeat([10.0, 100.0, 1.0, 2.5], 750),
        np.random.default_rng(3).uniform(1, 2, 3000),
    ],
    ids=["whole", "fraction", "runs", "random"],
)
@pytest.mark.parametrize("rows", [1, 7, 750, 5000])
def test_time_of_sample_periods_is_the_running_sum_in_any_chunking(ticks, rows):
    # truth: the running sum in file order, one addition at a time (math.fsum would round
    # once; the reader must give what the file-order float64 additions give, bit for bit)
    ticks = ticks.astype(np.float32)
    expect = np.cumsum(ticks.astype(np.float64)) / look.TICKS_PER_S
    got, carry = [], 0.0
    for start in range(0, ticks.size, rows):
        part, carry = look._time_of_ticks(ticks[start : start + rows], carry)
        got.append(part)
    assert np.concatenate(got).tobytes() == expect.tobytes()


def test_time_of_sample_periods_near_the_exact_integer_limit():
    # a carry where float64 sums of whole numbers stop being exact: still the running sum
    carry = 2.0**53 - 4
    ticks = np.full(8, 3.0, dtype=np.float32)
    expect = np.cumsum(np.concatenate(([carry], ticks.astype(np.float64))))[1:]
    got, end = look._time_of_ticks(ticks, carry)
    assert got.tobytes() == (expect / look.TICKS_PER_S).tobytes() and end == expect[-1]
