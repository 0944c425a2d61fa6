"""Reduced CSV/TSV and generic column-map readers: aliases, separators, header styles,
stzlab's own outputs, and every documented bad input."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stzlab import data
from stzlab import data as io
from stzlab.data.formats import generic
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of
from tests.helpers import lab_record as _record

#: canonical name -> spellings labs use (the issue's list), with the unit written for it
SPELLINGS = {
    "time": (["Time", "time_s", "time"], "sec"),
    "lp_disp": (["LP_Disp", "LP_disp", "LPDisp"], "micron"),
    "shear_stress": (["Shr_stress", "Shear_stress", "ShearStress"], "MPa"),
    "normal_stress": (["Nor_stress", "NormStress"], "MPa"),
    "nor_disp": (["nor_disp"], "µm"),
    "layer_thickness": (["layer_thick", "layer_thick.", "LayerThick"], "micron"),
    "mu": (["mu"], "."),
    "ec_disp": (["ec_disp"], "um"),
    "rec": (["Rec"], "."),
}
UNIT = {
    "time": "s",
    "lp_disp": "µm",
    "shear_stress": "MPa",
    "normal_stress": "MPa",
    "nor_disp": "µm",
    "layer_thickness": "µm",
    "mu": "",
    "ec_disp": "µm",
    "rec": "",
}
SEPARATORS = [",", ", ", "\t", " ", "   "]


def write_text(path, names, rows, sep=",", units=None):
    lines = [sep.join(names)]
    if units is not None:
        lines.append(sep.join(units))
    lines += [sep.join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@st.composite
def tables(draw):
    """A random reduced table: columns (always time), their spellings and order, values."""
    others = draw(
        st.lists(st.sampled_from([c for c in SPELLINGS if c != "time"]), unique=True, max_size=len(SPELLINGS) - 1)
    )
    canon = draw(st.permutations(["time"] + others))
    spelled = [draw(st.sampled_from(SPELLINGS[c][0])) for c in canon]
    n = draw(st.integers(min_value=1, max_value=8))
    steps = draw(st.lists(st.floats(min_value=1e-3, max_value=10.0), min_size=n, max_size=n))
    data = {"time": np.cumsum(steps)}
    for c in others:
        col = draw(st.lists(finite, min_size=n, max_size=n))
        col[-1] = col[-1] or 1.0  # last row not all-zero (that would be trimmed)
        data[c] = np.array(col)
    return canon, spelled, data


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tables(), st.sampled_from(SEPARATORS), st.booleans())
def test_any_order_separator_alias_and_header_style_parse_the_same(tmp_path, table, sep, units):
    canon, spelled, data = table
    rows = np.column_stack([data[c] for c in canon])
    unit_row = [SPELLINGS[c][1] for c in canon] if units else None
    path = write_text(tmp_path / "t.csv", spelled, rows, sep=sep, units=unit_row)
    got = io.read(path)
    assert meta_of(got).format == "text"
    assert sorted(got.columns) == sorted(canon)
    for c in canon:
        assert got[c].to_numpy().tobytes() == np.asarray(data[c], dtype=float).tobytes()
        assert meta_of(got).units[c] == UNIT[c]
    assert meta_of(got).variant.endswith(f"{2 if units else 1} header line{'s' if units else ''}")


def test_simulate_output_reads_as_a_reduced_table(tmp_path):
    names = ["time", "mu", "chi", "gdot_pl", "shear_stress", "normal_stress", "lp_disp", "layer_thickness", "slip"]
    rng = np.random.default_rng(3)
    frame = pd.DataFrame(rng.random((20, len(names))), columns=names)
    frame["time"] = np.arange(1, 21) * 0.01
    frame.to_csv(tmp_path / "sim.csv", index=False, float_format="%.17g")
    got = io.read(tmp_path / "sim.csv")
    assert list(got.columns) == names
    np.testing.assert_array_equal(got.to_numpy(), frame.to_numpy())
    assert meta_of(got).units["gdot_pl"] == "1/s" and meta_of(got).units["slip"] == "µm"
    assert list(meta_of(got).sampling_rates_hz) == [100.0]


def test_units_row_converts_known_units(tmp_path):
    path = write_text(
        tmp_path / "mm.csv",
        ["Time", "LP_disp", "Shr_stress"],
        [[1.0, 1.5, 2000.0], [2.0, 2.5, 3000.0]],
        units=["ms", "mm", "kPa"],
    )
    got = io.read(path)
    np.testing.assert_allclose(got["time"], [1e-3, 2e-3])
    np.testing.assert_allclose(got["lp_disp"], [1500.0, 2500.0])
    np.testing.assert_allclose(got["shear_stress"], [2.0, 3.0])
    assert any("converted from 'mm'" in w for w in meta_of(got).warnings)


def test_trailing_zero_rows_dropped_with_warning(tmp_path):
    rows = [[1.0, 5.0], [2.0, 6.0], [0.0, 0.0], [0.0, 0.0]]
    got = io.read(write_text(tmp_path / "z.csv", ["Time", "mu"], rows))
    assert len(got) == 2 and meta_of(got).rows_dropped == 2
    assert any("dropped 2 trailing all-zero row(s)" in w for w in meta_of(got).warnings)


def test_crlf_line_ends_and_byte_order_mark(tmp_path):
    (tmp_path / "w.csv").write_bytes("\ufeffTime,Shr_stress\r\nsec,MPa\r\n1,2\r\n2,3\r\n".encode())
    got = io.read(tmp_path / "w.csv")
    assert list(got.columns) == ["time", "shear_stress"] and meta_of(got).units["time"] == "s"
    np.testing.assert_array_equal(got["shear_stress"], [2.0, 3.0])


def test_leading_comment_lines(tmp_path):
    (tmp_path / "c.csv").write_text("# stzlab simulate\n# preset: fig2\n\ntime,mu\n1,0.5\n2,x\n")
    with pytest.raises(DataError, match=r"non-numeric cell 'x' at line 6 \(data row 1\)"):
        io.read(tmp_path / "c.csv")
    (tmp_path / "c.csv").write_text("# stzlab simulate\n# preset: fig2\ntime,mu\n1,0.5\n2,0.6\n")
    got = io.read(tmp_path / "c.csv")
    assert list(meta_of(got).comments) == ["stzlab simulate", "preset: fig2"]
    np.testing.assert_array_equal(got["mu"], [0.5, 0.6])


def test_quoted_header_names(tmp_path):
    (tmp_path / "q.csv").write_text('"Time","LP_disp"\n"s","micron"\n1,2\n')
    got = io.read(tmp_path / "q.csv")
    assert list(got.columns) == ["time", "lp_disp"] and meta_of(got).units["lp_disp"] == "µm"


def test_non_canonical_columns_keep_sanitised_names(tmp_path):
    # a unit in the name is read as its unit; an unknown bracket keeps the whole name
    got = io.read(write_text(tmp_path / "s.csv", ["Time", "Vert Load (bits)", "Shear (corrected)"], [[1.0, 2.0, 3.0]]))
    assert list(got.columns) == ["time", "vert_load", "shear_corrected"]
    assert meta_of(got).units["vert_load"] == "bits"


# ----------------------------------------------------------------------------- generic
def test_generic_column_map(tmp_path):
    path = write_text(tmp_path / "g.csv", ["t_s", "tau_MPa", "other"], [[0.5, 1.0, 7.0], [1.0, 2.0, 8.0]])
    got = io.read(path, columns="time=t_s,shear_stress=tau_MPa")
    assert meta_of(got).format == "generic"
    assert list(got.columns) == ["time", "shear_stress", "other"]
    np.testing.assert_array_equal(got["shear_stress"], [1.0, 2.0])
    assert meta_of(got).units["shear_stress"] == "MPa"
    # unmapped columns keep their aliases ("tau" with a unit suffix is the shear stress) ...
    assert io.read(path, columns={"time": "t_s"}).columns[1] == "shear_stress"
    # ... unless the map gives that role to another column
    got = io.read(path, columns={"time": "t_s", "shear_stress": "other"})
    assert list(got.columns) == ["time", "tau", "shear_stress"] and meta_of(got).units["tau"] == "MPa"


def test_generic_map_naming_a_missing_column(tmp_path):
    path = write_text(tmp_path / "g.csv", ["t_s", "tau"], [[0.5, 1.0]])
    with pytest.raises(
        DataError,
        match=r"column map names 'sigma' for 'normal_stress', but the "
        r"file has no such column; its columns are \['t_s', 'tau'\]",
    ):
        io.read(path, columns="time=t_s,normal_stress=sigma")


@pytest.mark.parametrize(
    "spec, message",
    [
        ("time", r"column map entry 'time' is not NAME=COLUMN"),
        ("time=a,time=b", r"column map gives 'time' twice"),
        (" , ", r"column map ' , ' is empty"),
    ],
)
def test_generic_map_syntax_errors(spec, message):
    with pytest.raises(DataError, match=message):
        generic.parse_map(spec)


# -------------------------------------------------------------------------- bad input
def test_empty_file(tmp_path):
    (tmp_path / "e.csv").write_text("\n")
    with pytest.raises(DataError, match="empty file; expected a header row"):
        io.read(tmp_path / "e.csv")


def test_header_only_or_all_zero_file_has_no_data_rows(tmp_path):
    (tmp_path / "h.csv").write_text("Time,mu\ns,.\n")
    with pytest.raises(DataError, match=r"h.csv: no data rows; expected at least one record"):
        io.read(tmp_path / "h.csv")
    (tmp_path / "z.csv").write_text("Time,mu\n0,0\n0,0\n")
    with pytest.raises(DataError, match=r"no data rows \(2 all-zero row\(s\) dropped\)"):
        io.read(tmp_path / "z.csv")


def test_missing_required_column(tmp_path):
    path = write_text(tmp_path / "m.csv", ["LP_disp", "mu"], [[1.0, 2.0]])
    with pytest.raises(
        DataError,
        match=r"missing required column\(s\) \['time'\]; the file has "
        r"\['LP_disp', 'mu'\]",
    ):
        io.read(path)


def test_duplicate_columns(tmp_path):
    path = write_text(tmp_path / "d.csv", ["Time", "Shr_stress", "ShearStress"], [[1.0, 2.0, 3.0]])
    with pytest.raises(
        DataError,
        match=r"duplicate column 'shear_stress': header columns 2 "
        r"\('Shr_stress'\) and 3 \('ShearStress'\)",
    ):
        io.read(path)


def test_non_numeric_cell(tmp_path):
    (tmp_path / "n.csv").write_text("Time,mu\ns,.\n1,0.5\n2,abc\n3,0.6\n")
    with pytest.raises(
        DataError,
        match=r"n.csv: non-numeric cell 'abc' at line 4 \(data row 1\), "
        r"column 2 \('mu'\); expected a number",
    ):
        io.read(tmp_path / "n.csv")


@pytest.mark.parametrize("body", ["1,0.5\n2,\n3,0.6\n", "1,0.5\n2,NaN\n3,0.6\n", "1,0.5\n2\n3,0.6\n"])
def test_nan_or_empty_cell(tmp_path, body):
    (tmp_path / "nan.csv").write_text("Time,mu\n" + body)
    with pytest.raises(
        DataError,
        match=r"empty or NaN cell at line 3 \(data row 1\), column 2 "
        r"\('mu'\)",
    ):
        io.read(tmp_path / "nan.csv")


def test_too_many_fields(tmp_path):
    (tmp_path / "f.csv").write_text("Time,mu\n1,0.5\n2,0.5,9\n")
    with pytest.raises(
        DataError,
        match=r"f.csv, line 3: 3 fields where the header has 2 "
        r"\(\['time', 'mu'\]\)",
    ):
        io.read(tmp_path / "f.csv")


@pytest.mark.parametrize("times, kind, row", [([1, 2, 2, 3], "repeated", 2), ([1, 3, 2, 4], "decreases", 2)])
def test_non_monotonic_or_repeated_time(tmp_path, times, kind, row):
    path = write_text(tmp_path / "t.csv", ["Time", "mu"], [[t, 0.5] for t in times])
    with pytest.raises(DataError, match=rf"time {kind} at data row {row} \(column 'time'"):
        io.read(path)


def test_empty_column_name(tmp_path):
    (tmp_path / "h.csv").write_text("Time,,mu\n1,2,3\n")
    with pytest.raises(DataError, match="empty column name at position 2"):
        io.read(tmp_path / "h.csv")


def test_unknown_format_and_misplaced_column_map(tmp_path):
    path = write_text(tmp_path / "x.csv", ["Time"], [[1.0]])
    with pytest.raises(DataError, match=r"unknown format 'hdf5'"):
        io.read(path, format="hdf5")
    with pytest.raises(
        DataError, match=r"a column map works with a look binary file, an xlook ASCII export, a CSV/TSV table"
    ):
        io.read(path, format="nosuch", columns="time=Time")
    assert meta_of(io.read(path, format="text", columns="time=Time")).format == "generic"
    with pytest.raises(DataError, match=r"no such file"):
        io.read(tmp_path / "missing.csv")


def test_a_mistyped_cell_in_the_first_data_row_is_an_error_not_a_units_row(tmp_path):
    """Found trying the product as a new user: a mistyped cell in the first data row is an error not a units row."""
    assert len(data.read(_record(tmp_path))) == 300  # every data row is data
    with pytest.raises(DataError, match=r"non-numeric cell '4\.3x' at line 2 \(data row 0\)"):
        data.read(_record(tmp_path, "4.3x"))


# -- decimal commas (a European locale's export: ';' between fields, 0,123) -----------------


def _european(path, table, sep=";"):
    """``table`` written as a European spreadsheet writes it: ``sep`` and decimal commas."""
    table.to_csv(path, sep=sep, decimal=",", index=False, float_format="%.6f")
    return path


@pytest.mark.parametrize("sep", [";", "\t"])
def test_decimal_commas_are_read_as_the_same_numbers(tmp_path, sep):
    """Guards the finding that such a file was refused with no hint: pandas writes it with
    decimal=',', and the numbers read back equal the table written (to the 6 decimals)."""
    t = np.arange(50) * 0.1
    table = pd.DataFrame({"time": t, "shear_stress": 5 + 0.25 * np.sin(t), "lp_disp": 10.0 * t})
    got = io.read(_european(tmp_path / "eu.csv", table, sep))
    np.testing.assert_allclose(got[table.columns].to_numpy(), table.to_numpy(), atol=5e-7)
    assert "decimal comma" in meta_of(got).variant
    assert any("decimal comma" in w for w in meta_of(got).warnings)


def test_decimal_commas_under_a_units_row_are_read(tmp_path):
    path = tmp_path / "eu_units.csv"
    path.write_text("time;shear_stress\ns;kPa\n0,0;5000,5\n0,1;5001,5\n0,2;5002,5\n")
    got = io.read(path)
    assert got["shear_stress"].tolist() == pytest.approx([5.0005, 5.0015, 5.0025], rel=1e-12)


def test_decimal_commas_with_thousands_separators_are_refused(tmp_path):
    path = tmp_path / "thousands.csv"
    path.write_text("time;shear_stress\n0,0;1.234,5\n0,1;1.235,5\n0,2;1.236,5\n")
    with pytest.raises(DataError, match="decimal commas and with '.'.*export with one decimal mark"):
        io.read(path)


def test_a_decimal_comma_after_the_first_rows_is_refused_naming_the_fix(tmp_path):
    path = tmp_path / "late.csv"
    path.write_text("time;shear_stress\n" + "".join(f"{i};{i}\n" for i in range(8)) + "8,5;1,7\n")
    with pytest.raises(DataError, match=r"non-numeric cell '8,5'.*a decimal comma\?.*export with '\.'"):
        io.read(path)


def test_a_comma_separated_file_keeps_commas_as_separators(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("time,shear_stress\n0,5\n1,6\n2,7\n")
    got = io.read(path)
    assert got["shear_stress"].tolist() == [5.0, 6.0, 7.0] and "decimal" not in meta_of(got).variant


@pytest.mark.parametrize("cells", [("1,000", "12,345", "2,500"), ("-1,234,567", "3,000", "4,125")])
def test_comma_numbers_that_read_as_thousands_are_refused(tmp_path, cells):
    """Integers with comma grouping (raw counts) in a ';' file: 1,000 is a thousand or one; the
    reader refuses to guess (a decimal-comma reading would be 1000 times too small)."""
    path = tmp_path / "counts.csv"
    rows = "\n".join(f"{i};{c};8;{i * 10}" for i, c in enumerate(cells))
    path.write_text("time;shear_stress;normal_stress;lp_disp\n" + rows + "\n")
    with pytest.raises(DataError, match=r"three digits after it.*cannot be told apart"):
        io.read(str(path))


def test_one_decimal_comma_number_without_three_digits_is_read_as_decimal(tmp_path):
    """One field such as 2,5 settles the mark: the file is read with decimal commas."""
    path = tmp_path / "dec.csv"
    path.write_text("time;shear_stress;normal_stress;lp_disp\n0;1,000;8;0\n1;2,5;8;10\n")
    got = io.read(str(path))
    assert got["shear_stress"].tolist() == [1.0, 2.5]
