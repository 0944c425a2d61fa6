"""CSV files as labs and pandas write them: the unnamed index column, Penn State names,
unit-suffixed names, --columns and --normal-stress, plausibility warnings."""

import json

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.data import meta, plausible
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of
from stzlab.testing import synthetic


@pytest.fixture(scope="module")
def glass(tmp_path_factory):
    rec = synthetic.generate("glass_beads")
    return rec, rec.to_csv(tmp_path_factory.mktemp("lab") / "glass.csv")


def test_pandas_index_column_is_dropped_and_noted(glass):
    rec, path = glass
    assert path.read_text().startswith(",LPDisp,ShearStress,NormStress,LayerThick,Time,")
    table = data.read(path)
    assert list(table.columns)[:5] == ["lp_disp", "shear_stress", "normal_stress", "layer_thickness", "time"]
    assert "ae1_var" in table.columns and "timetostartfailure" in table.columns  # extras kept
    np.testing.assert_allclose(table.shear_stress, rec.table.shear_stress, rtol=1e-12)
    assert any("unnamed first column" in w for w in meta_of(table).warnings)
    assert "unnamed index column" in meta_of(table).variant
    # the irregular steps (dropped and shifted samples) are jitter, not segments: seen in it
    assert len(meta_of(table).sampling_segments) == 1
    assert meta.step_jitter(table["time"].to_numpy(), meta_of(table).sampling_segments) > 0.01


def test_unnamed_first_column_that_is_not_an_index(tmp_path):
    (tmp_path / "x.csv").write_text(",Time,mu\n0.5,1,0.6\n1.5,2,0.6\n")
    with pytest.raises(DataError, match="first column has no name and is not an index"):
        data.read(tmp_path / "x.csv")


def test_unit_suffixed_and_psu_names(tmp_path):
    frame = pd.DataFrame(
        {
            "Time (s)": [0.0, 0.1, 0.2],
            "ShearStress_MPa": [1.0, 1.1, 1.2],
            "Nor_stress": [5.0, 5.0, 5.0],
            "ecDisp": [0.0, 1.0, 2.0],
            "slip_velocity": [1.0, 1.0, 1.0],
            "Rec": [1, 2, 3],
        }
    )
    frame.to_csv(tmp_path / "n.csv", index=False)
    assert list(data.read(tmp_path / "n.csv").columns) == [
        "time",
        "shear_stress",
        "normal_stress",
        "ec_disp",
        "slip_rate",
        "rec",
    ]


def test_plausibility_warnings():
    t = np.arange(10.0)
    ok = pd.DataFrame({"time": t, "shear_stress": 3.0 + 0 * t, "normal_stress": 8.0 + 0 * t})
    assert plausible.check(ok) == []
    junk = ok.assign(normal_stress=1e-4)
    lines = plausible.check(junk)
    assert any("'normal_stress' has median 0.0001" in w for w in lines)
    assert any("friction shear_stress/normal_stress has median 3e+04" in w for w in lines)
    assert any("<= 0" in w for w in plausible.check(ok.assign(normal_stress=0.0)))
    assert any(
        "'shear_stress' has median 3e+06" in w for w in plausible.check(ok.assign(shear_stress=3e6))
    )  # Pa, not MPa
    assert any("friction mu has median 7" in w for w in plausible.check(ok.assign(mu=7.0)))
    fixed = plausible.with_normal_stress(junk, 8)
    assert plausible.check(fixed) == [] and "normal_stress_file" in fixed.columns
    with pytest.raises(DataError, match="--normal-stress"):
        plausible.with_normal_stress(junk, -1)


def test_info_and_read_take_columns_and_normal_stress(glass, tmp_path, capsys):
    _, path = glass
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr()[0])
    assert any("outside 0-5" in w for w in info["warnings"])
    out = tmp_path / "tidy.csv"
    assert (
        main(["read", str(path), "--out", str(out), "--normal-stress", "8", "--columns", "layer_thickness=LayerThick"])
        == 0
    )
    assert "warning" not in capsys.readouterr().err
    table = data.read(out)
    assert (table.normal_stress == 8.0).all() and "normal_stress_file" in table.columns
    assert main(["info", str(path), "--normal-stress", "nan"]) == 2
