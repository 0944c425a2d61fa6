"""``stzlab sweep``: a failed run keeps the existing output; axis errors name the axis (issue 11)."""

import pytest

from stzlab.cli import main


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("fig", ["m.xyz", "missing/m.png"])
def test_4_failing_sweep_keeps_the_existing_out(tmp_path, capsys, fig):
    """Issue 11: failing sweep keeps the existing out."""
    out = tmp_path / "S.csv"
    out.write_text("precious\n")
    code, _, err = run(
        capsys,
        "sweep",
        "--axis",
        "normal_stress=8",
        "--duration",
        "2",
        "--jobs",
        "1",
        "--out",
        out,
        "--map",
        tmp_path / fig,
    )
    assert code == 2 and one_line(err) and "--map" in err and out.read_text() == "precious\n"


def test_axis_messages_name_axis(tmp_path, capsys):
    """Issue 11: axis messages name axis."""
    code, _, err = run(capsys, "sweep", "--axis", "normal_stress", "--out", tmp_path / "s.csv")
    assert code == 2 and "--axis 'normal_stress': expected NAME=VALUE" in err and "--param" not in err
    code, _, err = run(
        capsys, "sweep", "--axis", "normal_stress=4", "--axis", "normal_stress=8", "--out", tmp_path / "s.csv"
    )
    assert code == 2 and "--axis normal_stress is given twice" in err
