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
