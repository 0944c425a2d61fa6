"""stzlab.data.generic: a column map names roles, and each file column holds one role.

A name that is not a role (a typo, an accented letter, a lab's alias) is refused with the
list of roles and the nearest one, so it never becomes a new column; one file column given
for two roles is refused. On the command line: one line, exit 2, nothing written.
"""

import pytest

from stzlab.cli import main
from stzlab.data import generic
from stzlab.errors import DataError
from stzlab.units import COLUMNS


@pytest.mark.parametrize(
    "spec, near",
    [
        ("bogus_role=tau", None),
        ("tíme=t", "time"),
        ("shear_stres=tau", "shear_stress"),
        ("friction=f", "mu"),
        ("time=t,Normal-Stress=sn", "normal_stress"),
    ],
)
def test_a_name_that_is_not_a_role_is_refused_with_the_roles(spec, near):
    with pytest.raises(DataError) as info:
        generic.parse_map(spec)
    message = str(info.value)
    assert "is not a role" in message and ", ".join(COLUMNS) in message
    assert (f"did you mean {near!r}?" in message) if near else "did you mean" not in message


@pytest.mark.parametrize("spec", ["time=t,shear_stress=t", "time=T2, lp_disp=t2", {"time": "Col", "mu": "col "}])
def test_one_file_column_for_two_roles_is_refused(spec):
    with pytest.raises(DataError, match="for two roles"):
        generic.parse_map(spec)


def test_every_role_is_accepted():
    mapping = {role: f"c{i}" for i, role in enumerate(COLUMNS)}
    assert generic.parse_map(",".join(f"{k}={v}" for k, v in mapping.items())) == mapping


@pytest.mark.parametrize("spec", ["bogus_role=tau", "tíme=t", "time=t,shear_stress=t"])
def test_the_command_refuses_in_one_line_and_writes_nothing(tmp_path, capsys, spec):
    src = tmp_path / "m.csv"
    src.write_text("t,tau\ns,MPa\n0,1\n1,2\n2,3\n")
    out = tmp_path / "o.csv"
    try:
        code = main(["read", str(src), "--columns", spec, "--out", str(out)])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


# -- ROLE=NAME:UNIT: the unit of a mapped column, given in the map --------------------------

MM_ROWS = "".join(f"{0.1 * i:.1f},{0.001 * i:.4f},{5 + 0.01 * i:.3f}\n" for i in range(50))


def test_a_unit_in_the_map_converts_the_column_to_the_lab_unit(tmp_path):
    """Displacements in mm named as mm: 1 mm = 1000 µm (the name carries no unit)."""
    from stzlab import data

    src = tmp_path / "mm.csv"
    src.write_text("t,d,tau\n" + MM_ROWS)
    got = data.read(src, columns="time=t,lp_disp=d:mm,shear_stress=tau:kPa")
    assert got["lp_disp"].iloc[10] == pytest.approx(0.010 * 1000.0, rel=1e-12)
    assert got["shear_stress"].iloc[0] == pytest.approx(5e-3, rel=1e-12)


def test_a_unit_in_the_map_wins_over_the_unit_in_the_name(tmp_path):
    from stzlab import data

    src = tmp_path / "named.csv"
    src.write_text("t,Displ(microns),tau\n" + MM_ROWS)
    got = data.read(src, columns="time=t,lp_disp=Displ(microns):mm")
    assert got["lp_disp"].iloc[10] == pytest.approx(10.0, rel=1e-12)


def test_a_unit_in_the_map_converts_a_parquet_column(tmp_path):
    import pandas as pd

    from stzlab import data

    src = tmp_path / "raw.parquet"
    pd.DataFrame({"t": [0.0, 1.0, 2.0], "d": [0.0, 1.0, 2.0]}).to_parquet(src)
    got = data.read(src, columns="time=t,lp_disp=d:in")
    assert got["lp_disp"].tolist() == pytest.approx([0.0, 25400.0, 50800.0], rel=1e-12)


def test_a_colon_in_a_column_name_is_written_with_its_unit_after_one_more_colon():
    assert generic.parse_map("time=clock:a:s") == {"time": "clock:a"}
    assert generic.parse_map("time=clock:a:s").units == {"time": "s"}


@pytest.mark.parametrize("spec", ["lp_disp=d:furlong", "time=t:MPa", "lp_disp=d:bits"])
def test_a_unit_that_is_not_one_of_the_roles_is_refused(spec):
    with pytest.raises(DataError, match="is not a unit of"):
        generic.parse_map(spec)


def test_a_unit_without_a_column_name_is_refused():
    with pytest.raises(DataError, match="no column name before ':'"):
        generic.parse_map("time=:s")


@pytest.mark.parametrize("spec", ["time=t,lp_disp=d:furlong", "time=t:MPa"])
def test_the_command_refuses_an_unknown_unit_in_one_line(tmp_path, capsys, spec):
    src = tmp_path / "m.csv"
    src.write_text("t,d,tau\n" + MM_ROWS)
    try:
        code = main(["info", str(src), "--columns", spec])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "is not a unit of" in err and "Traceback" not in err
