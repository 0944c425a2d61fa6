"""xlook r-file interpreter: every supported command against hand-computed values, xlook's
row/column conventions, the error paths (warning with line number; --strict error), the
bundled p655_r against the independently written TOML recipe, and recipe replay."""

import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data as io
from stzlab.data import reduce, xlook
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655")
P655 = os.path.join(DATA, "p655intact100l")
RFILE = os.path.join(DATA, "p655_r")
RECIPE = os.path.join(DATA, "p655_recipe.toml")


def table(n=12):
    x = np.arange(n, dtype=float)
    t = pd.DataFrame(
        {
            "disp": 2.0 * x + 1.0,
            "load": x**2,
            "zeros": np.zeros(n),
            "wiggle": np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0, 5.0, 3.0, 5.0, 8.0])[:n],
        }
    )
    t.attrs = {"units": {"disp": "bits", "load": "bits", "zeros": "", "wiggle": ""}}
    return t


def run(tmp_path, body, data=None, **kw):
    path = tmp_path / "test_r"
    path.write_text("begin\n" + body + "\nend\n")
    return xlook.run(table() if data is None else data, path, **kw)


def col(result, name):
    return result.table[name].to_numpy(dtype=float)


def test_math_forms_rows_names_and_units(tmp_path):
    r = run(
        tmp_path,
        "math 1 * 0.5 = 5 half micron\n"
        "math 1 + 2 : 6 sum bits\n"
        "math_int 1 - 100 = 1 2 4 disp2 mic\n"
        "mathint 2 / 2 : 7 0 -1 one .",
    )
    x = np.arange(12.0)
    np.testing.assert_allclose(col(r, "half"), (2 * x + 1) * 0.5)
    np.testing.assert_allclose(col(r, "sum"), 2 * x + 1 + x**2)
    expect = 2 * x + 1
    expect[2:5] -= 100  # rows 2..4 inclusive
    np.testing.assert_allclose(col(r, "disp2"), expect)
    one = col(r, "one")
    assert np.isnan(one[0]) and np.allclose(one[1:], 1.0)  # 0/0 at row 0, as IEEE (xlook)
    assert meta_of(r.table).units["half"] == "micron" and meta_of(r.table).units["one"] == "."
    assert any("line 5" in w and "division by zero in 1 row" in w for w in r.warnings)


def test_summation_zero_offset_int_r_col_and_r_row(tmp_path):
    r = run(
        tmp_path, "summation 1 5 total bits\nzero 2,3\noffset_int 4 2 6 y\nr_col 3\nr_row 0 1\nrr 8 100"
    )  # clamped to the last row
    x = np.arange(12.0)
    assert "zeros" not in r.table.columns and len(r.table) == 8  # rows 2..9 are left
    np.testing.assert_allclose(col(r, "total"), (np.cumsum(2 * x + 1) - 1)[2:10])  # row 0: 0
    np.testing.assert_allclose(col(r, "load"), (x**2 - 9.0)[2:10])
    w = table()["wiggle"].to_numpy()
    held = w.copy()
    held[2:6] = w[2]
    held[6:] -= w[6] - w[2]
    np.testing.assert_allclose(col(r, "wiggle"), held[2:10])
    assert any("line 7" in s and "clamps" in s for s in r.warnings)


def test_ec_strain_order_slope_smooth(tmp_path):
    r = run(
        tmp_path,
        "ec 1 2 5 3 -1 0.5 dcor mic\n"
        "math 3 + 4 = 6 h mic\n"
        "strain 1 6 7 0 -1 gamma .\n"
        "ras 1 2 8 0 -1 3 slope .\n"
        "smooth 1 9 0 -1 3 sm .",
    )
    x = np.arange(12.0)
    d, tau = 2 * x + 1, x**2
    dcor = col(r, "dcor")
    assert np.all(dcor[:3] == 0)  # a new column outside the range: 0, as xlook's zeroed memory
    np.testing.assert_allclose(dcor[3:], d[3:] - (tau[3:] - tau[3]) / 0.5)
    np.testing.assert_allclose(col(r, "gamma"), d / 4.0)  # constant thickness: strain = d / h
    slope = col(r, "slope")  # d(x^2)/d(2x+1) = x exactly for a centred 3-point window
    np.testing.assert_allclose(slope[1:11], x[1:11])
    assert slope[0] == slope[1] and slope[11] == slope[9]  # xlook's end padding
    sm = col(r, "sm")  # linear data: the running mean is the data, except xlook's ends
    np.testing.assert_allclose(sm[1:11], d[1:11])
    assert sm[0] == pytest.approx((d[0] + d[0] + d[1]) / 3)
    assert sm[11] == pytest.approx((d[10] + d[11] + d[11]) / 3)


def test_smooth_reproduces_xlooks_end_arithmetic(tmp_path):
    sm = col(run(tmp_path, "smooth 1 5 0 -1 5 sm ."), "sm")
    d = 2 * np.arange(12.0) + 1  # 1, 3, ..., 23
    np.testing.assert_allclose(sm[2:10], d[2:10])  # centred means of a line
    assert sm[0] == pytest.approx((3 * d[0] + d[1] + d[2]) / 5)  # padded with the first value
    assert sm[10] == pytest.approx((d[8] + d[9] + d[10] + 2 * d[11]) / 5)
    # xlook's running sum then drops d[11 - 5] instead of d[8]: (80 + 2*23 - 13) / 5
    assert sm[11] == pytest.approx(22.6)


def test_order_keeps_rows_above_every_earlier_value(tmp_path):
    w = table()["wiggle"].to_numpy()
    r = run(tmp_path, "order 4 0 -1")
    np.testing.assert_array_equal(col(r, "wiggle"), [3, 4, 5, 9])
    np.testing.assert_array_equal(col(r, "disp"), 2 * np.array([0, 2, 4, 5]) + 1.0)
    r = run(tmp_path, "sort -4 0 -1")  # negative column: descending
    np.testing.assert_array_equal(col(r, "wiggle"), [3, 1])
    r = run(tmp_path, "order 4 0 6")  # stop before the end: row 6 kept, the last row dropped
    np.testing.assert_array_equal(col(r, "wiggle"), np.concatenate([[3, 4, 5, 9], w[6:11]]))


def brute_order(x, first, last):
    """xlook's sort loop written out: step from a kept row to the next strictly larger one."""
    good, i = [first], first
    while i < last:
        k = 1
        while i + k <= last and x[i + k] <= x[i]:
            k += 1
        i += k
        if i <= last:
            good.append(i)
    removed = last - first - len(good) + 1
    rows = list(range(first)) + good + list(range(last, len(x)))
    return rows[: len(x) - removed]


@pytest.mark.parametrize("seed", range(5))
def test_order_matches_xlooks_loop(seed):
    rng = np.random.default_rng(seed)
    x = np.round(np.cumsum(rng.normal(0.3, 1.0, 200)))  # repeats and steps back, like counts
    t = pd.DataFrame({"x": x, "i": np.arange(200.0)})
    t.attrs = {"units": {}}
    for first, last in ((0, 199), (10, 150)):
        got = reduce.STEPS["order"](t, "x", start=first, stop=last)["i"].to_numpy()
        np.testing.assert_array_equal(got, brute_order(x, first, last))


def test_structure_comments_end_display_read_and_name(tmp_path):
    r = run(
        tmp_path,
        "com_file\nread somefile\n# a comment\n\nplotall 1 2\n"
        "name 1 LP_disp micron\ntypeall S\nend\nmath 1 * 0 = 1 gone .",
    )
    assert [s[0] for s in r.skipped] == [3, 6, 8]
    assert "LP_disp" in r.table.columns and "lp_disp" in r.table.columns  # canonical copy
    np.testing.assert_allclose(col(r, "lp_disp"), 2 * np.arange(12.0) + 1)  # after end: not run
    assert r.warnings == ["line 2: `com_file`: unknown command (xlook ignores it silently)"]
    path = tmp_path / "out.csv"  # xlook's and the canonical name side by side read back
    io.write(r.table, path, units_row=True)
    back = io.read(path, require=("lp_disp",))
    assert {"LP_disp", "lp_disp"} <= set(back.columns) and meta_of(back).units["LP_disp"] == "µm"
    np.testing.assert_allclose(back["LP_disp"], back["lp_disp"])


@pytest.mark.parametrize(
    "line, message",
    [
        ("frobnicate 1 2", "unknown command"),
        ("math 1 * 2 = 5 x", "takes 7 arguments"),
        ("math_int 1 * 2 = 5 3 40 x .", "row out of range"),
        ("math_int 1 * 2 = 5 -3 4 x .", "row out of range"),
        ("math 9 * 2 = 5 x .", "column 9 is empty"),
        ("zero 1 12", "outside the table"),
        ("math 1 ^ 2 = 5 x .", "illegal operation"),
        ("smooth 1 5 0 4 9 s .", "window 9 is longer"),
        ("qi.p 1 2 3 0 4 8 4 0 1e-3 0.1 0 1e-3 1 10 0.6 0.01 0.01 10 1 -1", "not supported"),
        ("interpolate 1 2 3 4 0 5 d a b c d", "does not run"),
    ],
)
def test_errors_warn_with_line_and_strict_raises(tmp_path, line, message):
    r = run(tmp_path, "math 1 * 1 = 1 d .\n" + line)
    assert len(r.warnings) == 1 and r.warnings[0].startswith(f"line 3: `{line}`")
    assert message in r.warnings[0]
    assert "d" in r.table.columns  # the run went on
    with pytest.raises(DataError, match=f"line 3.*{message}"):
        run(tmp_path, "math 1 * 1 = 1 d .\n" + line, strict=True)


def test_file_must_begin_with_begin(tmp_path):
    path = tmp_path / "bad_r"
    path.write_text("math 1 * 1 = 1 d .\nend\n")
    with pytest.raises(DataError, match="must begin with 'begin'"):
        xlook.run(table(), path)


@pytest.fixture(scope="module")
def p655():
    raw = io.read(P655)
    return xlook.run(raw, RFILE), reduce.apply(raw, reduce.load_recipe(RECIPE))


def test_p655_rfile_runs_to_the_end(p655):
    r, _ = p655
    ran = {name for _, name in r.ran}
    assert {"math", "math_int", "summation", "r_col", "offset_int", "ec", "zero", "strain", "r_row"} <= ran
    assert [s[0] for s in r.skipped] == [4]  # read: the given FILE is used
    t = r.table
    assert len(t) == 86814 - 1
    for name, unit in (
        ("LP_disp", "micron"),
        ("Shear_stress", "MPa"),
        ("Nor_stress", "MPa"),
        ("layer_thick.", "micron"),
        ("Time", "sec"),
        ("ec_disp", "mic"),
        ("shear_str", "."),
        ("mu", "."),
        ("lp_disp", "µm"),
        ("time", "s"),
        ("normal_stress", "MPa"),
        ("layer_thickness", "µm"),
    ):
        assert meta_of(t).units[name] == unit, name


def test_p655_rfile_against_the_hand_written_recipe(p655):
    r, rec = p655
    x = r.table
    for c in ("time", "lp_disp", "normal_stress", "layer_thickness"):
        np.testing.assert_allclose(x[c], rec[c], rtol=1e-9, atol=1e-9, err_msg=c)
    # the r-file's offset_int 2 4075 4089 y shifts all later shear stress; the recipe does not
    shift = (rec["shear_stress"] - x["shear_stress"]).to_numpy()[4089:]
    assert np.ptp(shift) < 1e-9 and shift[0] == pytest.approx(0.0559, abs=1e-3)
    assert np.isnan(x["mu"][64]) and rec["mu"][64] == 0.0  # the zero at row 64 undoes '+ 1e-7'


def test_recipe_written_from_the_rfile_replays_to_the_same_table(p655, tmp_path):
    r, _ = p655
    path = tmp_path / "p655x.toml"
    path.write_text(reduce.dump_recipe(r.steps, comments=["from p655_r"], name="p655x"))
    again = reduce.apply(io.read(P655), reduce.load_recipe(path))
    assert list(again.columns) == list(r.table.columns)
    for c in again.columns:
        np.testing.assert_array_equal(again[c].to_numpy(), r.table[c].to_numpy(), err_msg=c)
    assert meta_of(again).units == meta_of(r.table).units


# ----------------------------------------------------------------------------- recipes
def counts_table(n=10):
    t = pd.DataFrame(
        {"time": np.arange(1.0, n + 1), "counts": np.arange(n) * 2.0 + 100.0, "load": np.linspace(0.0, 9.0, n)}
    )
    t.attrs = {"units": {"time": "s", "counts": "bits", "load": "MPa"}}
    return t


def test_rfile_division_by_constant_zero_is_refused_like_the_recipe(tmp_path):
    """The r-file route refuses the same constant division (a warning naming the line, the
    command not run), so replaying its recipe cannot differ."""
    from stzlab.data import xlook

    csv = tmp_path / "d.csv"
    counts_table().to_csv(csv, index=False)
    rfile = tmp_path / "r"
    rfile.write_text("begin\nmath 1 / 0 = 4 bad .\nend\n")
    from stzlab import data

    r = xlook.run(data.read(csv), rfile)
    assert any("line 2" in w and "gives inf" in w for w in r.warnings), r.warnings
    assert not any(np.isinf(r.table[c]).any() for c in r.table.columns)
