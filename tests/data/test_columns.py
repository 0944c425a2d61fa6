"""``data.columns``: column maps and aliases (found trying the product as a new user on files written by hand with pandas: a map that differed from the file only in case)."""

import pandas as pd
import pytest

from stzlab import data
from stzlab.errors import DataError


def test_a_column_map_matches_names_that_differ_only_in_case(tmp_path):
    """Found trying the product as a new user: a column map matches names that differ only in case."""
    path = tmp_path / "es.csv"
    pd.DataFrame({"Tiempo": [0.0, 0.1, 0.2], "Esfuerzo": [4.0, 4.1, 4.2]}).to_csv(path)
    table = data.read(path, columns={"time": "tiempo", "shear_stress": "esfuerzo"})
    assert list(table["shear_stress"]) == [4.0, 4.1, 4.2] and list(table["time"]) == [0.0, 0.1, 0.2]
    with pytest.raises(DataError, match="has no such column"):
        data.read(path, columns={"time": "tiempo", "shear_stress": "stress"})


@pytest.mark.parametrize("header", ["Thick_um", "Thickness_um", "thick(um)", "Thick (mm)", "Gouge thickness (um)"])
def test_lab_spellings_of_the_layer_thickness_are_mapped(header):
    from stzlab.data.columns import header_names

    names, units, _ = header_names(["Time (s)", "Shear stress (MPa)", header])
    assert names == ["time", "shear_stress", "layer_thickness"]
    assert units[2] in ("um", "mm")


def test_a_thick_column_in_a_stress_unit_is_not_the_layer_thickness():
    from stzlab.data.columns import header_names

    names, _, notes = header_names(["Time (s)", "Thick (MPa)"])
    assert names[1] != "layer_thickness" and "not taken as 'layer_thickness'" in notes[0]
