"""xlook ASCII exports: round trip through an independent writer, header checks, bad input."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stzlab import data as io
from stzlab.data.formats import xlook_ascii
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of


def ascii_export(path, names, units, rows, records=None, counts=None):
    """Independent writer of the xlook ASCII layout (5 header lines, 12-character fields)."""
    n = len(names)
    records = len(rows) if records is None else records
    counts = [records] * n if counts is None else counts
    lines = [
        f"number of records = {records}",
        "     " + "".join(f"{'col ' + str(i + 1):>12}" for i in range(n)),
        "     " + "".join(f"{x:<12}" for x in names),
        "     " + "".join(f"{x:<12}" for x in units),
        "     " + "".join(f"{str(c) + ' recs':>12}" for c in counts),
    ]
    lines += [f"{i:8d}" + "".join(f" {v:>11}" for v in row) for i, row in enumerate(rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


# values whose repr is short and exact, so the file holds them without rounding
short = st.integers(min_value=-999999, max_value=999999).map(lambda k: k / 64.0)
SPELLINGS = {
    "lp_disp": ["LP_disp", "LPDisp"],
    "shear_stress": ["Shr_stress", "ShearStress"],
    "nor_disp": ["nor_disp"],
    "layer_thickness": ["layer_thick.", "LayerThick"],
    "mu": ["mu"],
}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data(), st.integers(min_value=1, max_value=12))
def test_round_trip_bit_exact_any_order_and_alias(tmp_path, data, n):
    others = data.draw(st.lists(st.sampled_from(sorted(SPELLINGS)), unique=True, min_size=1))
    order = data.draw(st.permutations(["time"] + others))
    spelled = [("Time" if c == "time" else data.draw(st.sampled_from(SPELLINGS[c]))) for c in order]
    values = {
        c: [float(i + 1) for i in range(n)] if c == "time" else data.draw(st.lists(short, min_size=n, max_size=n))
        for c in order
    }
    values[others[0]][-1] = values[others[0]][-1] or 1.0  # last row not all-zero
    text = [[repr(values[c][i]) for c in order] for i in range(n)]
    units = ["sec" if c == "time" else "." if c == "mu" else "MPa" if "stress" in c else "micron" for c in order]
    path = ascii_export(tmp_path / "x.txt", spelled, units, text)
    got = io.read(path)
    assert meta_of(got).format == "xlook_ascii"
    assert list(got.columns) == ["rec"] + order
    for c in order:
        assert got[c].to_numpy().tobytes() == np.array(values[c], dtype=float).tobytes()
    np.testing.assert_array_equal(got["rec"], np.arange(n))
    assert meta_of(got).units["time"] == "s"


def test_library_writer_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    data = {"Time": np.arange(1, 101) / 1e3, "Vert_Load": rng.integers(-32768, 32767, 100)}
    xlook_ascii.write(tmp_path / "w.txt", data, units={"Time": "sec", "Vert_Load": "bits"})
    got = io.read(tmp_path / "w.txt")
    np.testing.assert_array_equal(got["vert_load"], data["Vert_Load"])
    np.testing.assert_array_equal(got["time"], [float(f"{t:.7g}") for t in data["Time"]])
    assert meta_of(got).units == {"rec": "", "time": "s", "vert_load": "bits"}


def test_seven_digits_cannot_resolve_10_khz_after_1000_s(tmp_path):
    data = {"Time": 1000.0 + np.arange(1, 6) * 1e-4, "mu": np.full(5, 0.5)}
    xlook_ascii.write(tmp_path / "a.txt", data)
    with pytest.raises(DataError, match="time repeated at data row"):
        io.read(tmp_path / "a.txt")
    xlook_ascii.write(tmp_path / "b.txt", data, fmt={"Time": "%12.9g"})
    np.testing.assert_allclose(io.read(tmp_path / "b.txt")["time"], data["Time"], rtol=1e-12)


def test_blank_units_use_fixed_width_fields(tmp_path):
    path = ascii_export(tmp_path / "b.txt", ["Time", "mu"], ["sec", ""], [["1", "0.5"], ["2", "0.6"]])
    got = io.read(path)
    assert meta_of(got).units["mu"] == ""
    np.testing.assert_array_equal(got["mu"], [0.5, 0.6])


def test_trailing_zero_rows_dropped(tmp_path):
    path = ascii_export(tmp_path / "z.txt", ["Time", "mu"], ["sec", "."], [["1", "0.5"], ["2", "0.6"], ["0", "0"]])
    text = path.read_text().splitlines()
    text[-1] = "       2           0           0"  # a zero-padded record
    path.write_text("\n".join(text) + "\n")
    got = io.read(path)
    assert len(got) == 2
    assert any("dropped 1 trailing all-zero row(s)" in w for w in meta_of(got).warnings)


def test_truncated_export(tmp_path):
    path = ascii_export(tmp_path / "t.txt", ["Time", "mu"], ["sec", "."], [["1", "0.5"]], records=5)
    with pytest.raises(
        DataError,
        match=r"truncated xlook ASCII file: 1 data rows, the header "
        r"says 5 records",
    ):
        io.read(path)


def test_header_counts_disagree(tmp_path):
    path = ascii_export(tmp_path / "c.txt", ["Time", "mu"], ["sec", "."], [["1", "0.5"]], counts=[1, 2])
    with pytest.raises(DataError, match=r"column record counts \[1, 2\] differ from the header's 1"):
        io.read(path)


def test_truncated_header(tmp_path):
    (tmp_path / "h.txt").write_text("number of records = 3\n      col 1\n")
    with pytest.raises(DataError, match="truncated xlook ASCII header: 2 of 5 header lines"):
        io.read(tmp_path / "h.txt")


def test_non_numeric_cell(tmp_path):
    path = ascii_export(tmp_path / "n.txt", ["Time", "mu"], ["sec", "."], [["1", "0.5"], ["2", "x"]])
    with pytest.raises(
        DataError,
        match=r"non-numeric cell 'x' at line 7 \(data row 1\), column 3 "
        r"\('mu'\)",
    ):
        io.read(path)


def test_reader_called_on_other_text(tmp_path):
    (tmp_path / "o.txt").write_text("Time,mu\n1,2\n")
    with pytest.raises(DataError, match="an xlook ASCII file starts with 'number of records = N'"):
        xlook_ascii.read(tmp_path / "o.txt")
