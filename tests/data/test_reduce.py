"""Reduction steps against hand-computed values, recipes (loading, errors, replay) and the
shipped p655 recipe against the numbers documented for that run."""

import json
import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.data import reduce
from stzlab.errors import DataError, ParameterError, StzlabError
from stzlab.recordmeta import meta_of

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655")
P655 = os.path.join(DATA, "p655intact100l")
RECIPE = os.path.join(DATA, "p655_recipe.toml")


def raw(n=10):
    t = pd.DataFrame(
        {"time": np.arange(1.0, n + 1), "counts": np.arange(n) * 2.0 + 100.0, "load": np.linspace(0.0, 9.0, n)}
    )
    t.attrs = {"units": {"time": "s", "counts": "bits", "load": "MPa"}, "source": "mem"}
    return t


def test_gain_renames_in_place_and_sets_unit():
    out = reduce.gain(raw(), "counts", gain=0.5, to="lp_disp")
    assert list(out.columns) == ["time", "lp_disp", "load"]
    np.testing.assert_allclose(out["lp_disp"], (np.arange(10) * 2.0 + 100.0) * 0.5)
    assert meta_of(out).units["lp_disp"] == "µm"
    assert "counts" in raw().columns  # input untouched


def test_zero_at_row_time_window_and_before():
    x = np.arange(10) * 2.0 + 100.0
    np.testing.assert_allclose(reduce.zero(raw(), "counts", row=3)["counts"], x - x[3])
    np.testing.assert_allclose(reduce.zero(raw(), "counts", time=4.2)["counts"], x - x[3])
    np.testing.assert_allclose(reduce.zero(raw(), "counts", row=3, window=1)["counts"], x - x[2:5].mean())
    got = reduce.zero(raw(), "counts", row=3, before="zero")["counts"].to_numpy()
    np.testing.assert_allclose(got, np.where(np.arange(10) < 3, 0.0, x - x[3]))


def test_set_rows_inclusive_and_negative_stop():
    got = reduce.set_rows(raw(), "counts", 7, -1, value=-1.0)["counts"].to_numpy()
    assert list(got[7:]) == [-1.0] * 3 and got[6] == 112.0


def test_remove_offset_makes_record_continuous():
    x = np.array([0.0, 1, 2, 3, 50, 40, 30, 31, 32, 33])  # reset between rows 3 and 6
    t = pd.DataFrame({"x": x})
    got = reduce.remove_offset(t, "x", 3, 6)["x"].to_numpy()
    np.testing.assert_allclose(got, [0, 1, 2, 3, 3, 3, 3, 4, 5, 6])
    got = reduce.remove_offset(t, "x", 3, 6, hold=False)["x"].to_numpy()
    np.testing.assert_allclose(got[6:], x[6:] - 27.0)
    np.testing.assert_allclose(got[:6], x[:6])


def test_remove_spike_interpolates_in_time():
    t = pd.DataFrame({"time": [0.0, 1, 2, 4, 5], "x": [0.0, 10, 99, 99, 50]})
    got = reduce.remove_spike(t, "x", 1, 4)["x"].to_numpy()
    np.testing.assert_allclose(got, [0, 10, 10 + 40 * 1 / 4, 10 + 40 * 3 / 4, 50])


def test_elastic_correction_and_layer_thickness():
    t = pd.DataFrame({"nor_disp": [0.0, 10.0, 30.0], "normal_stress": [0.0, 1.48, 2.96]})
    ec = reduce.elastic_correction(t, "nor_disp", "normal_stress", stiffness=0.148)
    np.testing.assert_allclose(ec["nor_disp"], [0.0, 0.0, 10.0])
    th = reduce.layer_thickness(ec, initial=4000.0, row=0)
    # two layers share the horizontal displacement; compaction (positive) thins each
    np.testing.assert_allclose(th["layer_thickness"], [4000.0, 4000.0, 3995.0])
    with pytest.raises(ParameterError, match="stiffness must be finite and non-zero"):
        reduce.elastic_correction(t, "nor_disp", "normal_stress", stiffness=0)


def test_friction_guards_unloaded_rows():
    t = pd.DataFrame({"shear_stress": [1.0, 30.0, 40.0], "normal_stress": [0.0, 60.0, 80.0]})
    np.testing.assert_allclose(reduce.friction(t)["mu"], [0.0, 0.5, 0.5])
    assert np.isnan(reduce.friction(t, fill=np.nan)["mu"].iloc[0])


def test_detrend_removes_a_line_exactly():
    time = np.linspace(0, 10, 50)
    wave = np.sin(time * 2 * np.pi / 10)
    t = pd.DataFrame({"time": time, "h": 3.0 + 0.7 * time + wave})
    got = reduce.detrend(t, "h")["h"].to_numpy()
    slope, icpt = np.polyfit(time, wave, 1)
    np.testing.assert_allclose(got, wave - (slope * time + icpt), atol=1e-12)


def test_delete_rows_and_rename():
    out = reduce.delete_rows(raw(), 2, 4)
    assert list(out["time"]) == [1.0, 2.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    out = reduce.rename(raw(), {"counts": "c"})
    assert list(out.columns) == ["time", "c", "load"] and meta_of(out).units["c"] == "bits"


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: reduce.zero(raw(), "nope", row=0), r"zero: no column 'nope'; the table has"),
        (lambda: reduce.zero(raw(), "counts", row=10), r"zero: row 10 is outside the table's rows 0..9"),
        (lambda: reduce.zero(raw(), "counts"), r"zero: give exactly one of row= or time="),
        (lambda: reduce.zero(raw(), "counts", row=1, before="x"), r"zero: before='x'; use 'zero'"),
        (lambda: reduce.set_rows(raw(), "counts", 5, 2), r"set_rows: stop row 2 comes before start row 5"),
        (lambda: reduce.set_rows(raw(), "counts", 1.5, 2), r"set_rows: start must be an integer row"),
        (lambda: reduce.detrend(raw(), "counts", 3, 3), r"detrend: the fit range needs at least two rows"),
    ],
)
def test_step_errors(call, message):
    with pytest.raises((DataError, ParameterError), match=message):
        call()


# ----------------------------------------------------------------------------- recipes
def test_recipe_records_steps_and_replays(tmp_path):
    steps = [
        {"step": "gain", "column": "counts", "gain": 0.25, "to": "shear_stress"},
        {"step": "zero", "column": "shear_stress", "row": 0},
    ]
    path = tmp_path / "r.json"
    path.write_text(json.dumps({"steps": steps}))
    source = raw()
    out = reduce.apply(
        source,
        reduce.load_recipe(path)
        + [
            {"step": "remove_offset", "column": "load", "start": 2, "stop": 5},
            {"step": "set_rows", "column": "time", "start": 0, "stop": 0, "value": 0.5},
        ],
    )
    pd.testing.assert_frame_equal(source, raw())  # the input table is never changed
    assert source.attrs == raw().attrs
    out = reduce.apply(raw(), reduce.load_recipe(path))
    assert list(meta_of(out).reduction) == steps
    assert meta_of(out).source == "mem"
    again = reduce.apply(raw(), meta_of(out).reduction)
    pd.testing.assert_frame_equal(out, again)
    # a second reduction appends to the record
    more = reduce.apply(out, [{"step": "rename", "columns": {"load": "normal_stress"}}])
    assert [s["step"] for s in meta_of(more).reduction] == ["gain", "zero", "rename"]


@pytest.mark.parametrize(
    "content, suffix, message",
    [
        ('[[steps]]\nstep = "blur"\n', ".toml", r"step 1: unknown step 'blur'; known steps"),
        (
            '[[steps]]\nstep = "zero"\ncolumn = "x"\nrow = 1\nwidth = 2\n',
            ".toml",
            r"step 1: step 'zero' has unknown parameter\(s\) \['width'\]; accepted",
        ),
        (
            '[[steps]]\nstep = "gain"\ncolumn = "x"\n',
            ".toml",
            r"step 1: step 'gain' is missing parameter\(s\) \['gain'\]",
        ),
        ('[[steps]]\ncolumn = "x"\n', ".toml", r"step 1: each step needs a 'step' key"),
        ('name = "x"\n', ".toml", r"recipe has no steps"),
        ("[[steps]\n", ".toml", r"cannot parse recipe"),
        ('{"steps": [', ".json", r"cannot parse recipe"),
        ("steps: []", ".txt", r"recipe must be .toml, .json or .yaml, not '.txt'"),
        ("steps: [", ".yaml", r"cannot parse recipe"),
        ("steps: []", ".yml", r"recipe has no steps"),
    ],
)
def test_recipe_errors(tmp_path, content, suffix, message):
    path = tmp_path / f"r{suffix}"
    path.write_text(content)
    with pytest.raises(ParameterError, match=message):
        reduce.load_recipe(path)


def test_yaml_recipe_equals_toml_recipe(tmp_path):
    pytest.importorskip("yaml")
    (tmp_path / "r.yaml").write_text(
        "steps:\n  - step: gain\n    column: counts\n    gain: 0.25\n  - {step: zero, column: counts, row: 0}\n"
    )
    (tmp_path / "r.toml").write_text(
        '[[steps]]\nstep = "gain"\ncolumn = "counts"\n'
        'gain = 0.25\n[[steps]]\nstep = "zero"\ncolumn = "counts"\n'
        "row = 0\n"
    )
    assert reduce.load_recipe(tmp_path / "r.yaml") == reduce.load_recipe(tmp_path / "r.toml")


def test_apply_names_the_failing_step():
    with pytest.raises(DataError, match=r"recipe: step 2: zero: no column 'mu'"):
        reduce.apply(
            raw(), [{"step": "gain", "column": "counts", "gain": 1.0}, {"step": "zero", "column": "mu", "row": 0}]
        )


# ----------------------------------------------------------------------- p655 recipe
@pytest.fixture(scope="module")
def p655():
    return reduce.apply(data.read(P655), reduce.load_recipe(RECIPE))


def _between(table, t0, t1):
    t = table["time"].to_numpy()
    return table[(t > t0) & (t < t1)]


def test_p655_normal_stress_75_then_100(p655):
    assert np.median(_between(p655, 1000, 3100)["normal_stress"]) == pytest.approx(75, abs=1.5)
    assert np.median(_between(p655, 3740, 3875)["normal_stress"]) == pytest.approx(100, abs=1.5)
    assert meta_of(p655).units["normal_stress"] == "MPa"


def test_p655_shear_stress_and_friction_while_sliding(p655):
    low, high = _between(p655, 1500, 3100), _between(p655, 3740, 3875)
    # PROVENANCE.md: ≈ 29–38 MPa at 75 MPa, ≈ 49 MPa at 100 MPa, mu ≈ 0.4–0.5
    assert 29 <= np.median(low["shear_stress"]) <= 40
    assert np.median(high["shear_stress"]) == pytest.approx(49, abs=2)
    for part in (low, high):
        mu = part["mu"].to_numpy()
        np.testing.assert_allclose(mu, part["shear_stress"] / part["normal_stress"])
        assert 0.35 <= np.median(mu) <= 0.55


def test_p655_layer_thickness_near_4_mm_and_thins_with_slip(p655):
    sliding = _between(p655, 930, 3880)["layer_thickness"].to_numpy()
    assert sliding.min() > 3000 and sliding.max() < 4500  # µm, near the 4 mm initial layer
    assert p655["layer_thickness"].iloc[42] == 4000.0
    assert sliding[-1] < sliding[0]  # compaction and wear thin the layer as slip accumulates


def test_p655_recipe_steps_are_recorded_and_row_deleted(p655):
    steps = reduce.load_recipe(RECIPE)
    assert list(meta_of(p655).reduction) == steps
    assert len(p655) == 86813  # r_row 86283
    assert meta_of(p655).sha256 == "7268e3a01d57cce828bcb7e0ff82f9048ab3a70520c58516a1145b51f7032a1d"
    raw_time = data.read(P655)["time"].to_numpy()
    np.testing.assert_array_equal(p655["time"], np.delete(raw_time, 86283))


def test_p655_dcdt_resets_removed(p655):
    lp = p655["lp_disp"].to_numpy()
    # the raw load-point DCDT wraps at the 16-bit limits; reduced it never jumps back
    assert np.all(np.diff(lp[1460:86000]) > -200.0)  # noise only; the raw resets jump > 2 mm
    raw_lp = data.read(P655)["vert_disp"].to_numpy(dtype=float) * 0.076472
    assert np.diff(raw_lp[1460:86000]).min() < -2000.0
    assert lp[-1] == pytest.approx(10786, abs=50)


def test_a_written_recipe_reads_back_with_awkward_names_and_values(tmp_path):
    """``dump_recipe`` (tomli-w) writes keys and strings TOML must quote (spaces, dots,
    quotes, µ, backslashes) and nested tables; ``load_recipe`` gives the same steps back."""
    steps = [
        {
            "step": "relabel",
            "names": {"Displ (µm)": "lp.disp", 'say "hi"': "a\\b"},
            "units": {"lp.disp": "µm"},
            "drop": ["x y"],
        },
        {"step": "gain", "column": "lp.disp", "gain": 0.1},
        {"step": "rename", "columns": {"a\\b": "shear_stress"}},
    ]
    path = tmp_path / "r.toml"
    path.write_text(reduce.dump_recipe(steps, comments=["made by a test"], name='p "655"'), encoding="utf-8")
    assert path.read_text(encoding="utf-8").startswith("# made by a test\n")
    assert reduce.load_recipe(path) == steps


# ----------------------------------------------------------------------------- recipes
def table(n=10):
    t = pd.DataFrame(
        {"time": np.arange(1.0, n + 1), "counts": np.arange(n) * 2.0 + 100.0, "load": np.linspace(0.0, 9.0, n)}
    )
    t.attrs = {"units": {"time": "s", "counts": "bits", "load": "MPa"}}
    return t


@pytest.mark.parametrize(
    "step, says",
    [
        ({"step": "rename", "columns": {"counts": "time"}}, "two columns named ['time']"),
        ({"step": "gain", "column": "counts", "gain": 2.0, "to": "time"}, "to='time' is already a column"),
        ({"step": "math", "column": "counts", "op": "/", "value": 0.0}, "gives inf in 10 row(s)"),
        ({"step": "math", "column": "counts", "op": "*", "value": 1e308}, "overflow"),
        ({"step": "gain", "column": "counts", "gain": 1e307}, "gives inf in 10 row(s)"),
        ({"step": "running_slope", "x": "time", "y": "counts", "to": "s", "window": 1}, "single row"),
        ({"step": "smooth", "column": "counts", "window": 0}, "single row"),
        ({"step": "delete_rows", "start": 0, "stop": -1}, "nothing would be left"),
    ],
)
def test_recipe_steps_that_would_write_a_broken_table_are_refused(step, says):
    """Each of these made a table with two 'time' columns, a time that is not time, -inf,
    an all-NaN slope, no rows or an unsmoothed column, and the recipe exited 0."""
    with pytest.raises(StzlabError, match=r"step 1: ") as err:
        reduce.apply(table(), [step])
    assert says in str(err.value) and step["step"] in str(err.value)


def test_recipe_steps_next_to_the_refused_ones_still_work():
    """The legitimate neighbours of the refused cases: renaming onto a freed name, a
    division by a non-zero constant, a 3-row smooth."""
    out = reduce.apply(
        table(),
        [
            {"step": "rename", "columns": {"time": "t", "counts": "time"}},
            {"step": "math", "column": "load", "op": "/", "value": 2.0},
            {"step": "smooth", "column": "time", "window": 3},
        ],
    )
    np.testing.assert_allclose(out["load"], np.linspace(0.0, 9.0, 10) / 2)
    np.testing.assert_allclose(out["time"][1:-1], (np.arange(10) * 2.0 + 100.0)[1:-1])  # a line is its own mean
