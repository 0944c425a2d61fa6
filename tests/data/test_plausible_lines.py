"""Every warning a user sees about a record is one line, said once: the reader's doubts about
the normal-stress column are one line (``plausible.normal_stress_doubt``), and the detector's
notes about a column already doubted are folded into that line (``plausible.said_once``),
at the CLI (``stzlab events``, also with --segment-by) as in the report."""

import numpy as np
import pandas as pd
import pytest

from stzlab.cli import main
from stzlab.data import plausible


def _table(normal_stress, shear_stress=4.0, n=200):
    t = np.arange(n) * 0.1
    return pd.DataFrame(
        {"time": t, "shear_stress": shear_stress + 0.5 * np.sin(t), "normal_stress": normal_stress + 0 * t}
    )


@pytest.mark.parametrize(
    "normal_stress, parts",
    [
        (5e-5, ("median 5e-05 MPa", "friction shear_stress/normal_stress")),  # a raw channel in volts
        (-1.0, ("<= 0 (or not a number) in 200 row(s)",)),  # negative: every row <= 0
        (8e6, ("median 8e+06 MPa",)),  # Pa as MPa with shear stress in MPa: friction 5e-7 too
    ],
)
def test_every_normal_stress_doubt_is_one_line(normal_stress, parts):
    lines = plausible.check(_table(normal_stress))
    about = [line for line in lines if "normal_stress" in line or "normal-stress" in line]
    assert len(about) == 1 and "\n" not in about[0], lines
    assert all(p in about[0] for p in parts), about


def test_a_good_record_has_no_doubt():
    assert plausible.check(_table(8.0)) == [] and plausible.normal_stress_doubt(_table(8.0)) is None


def test_notes_about_a_doubted_column_fold_into_its_line():
    doubts = ["column 'normal_stress' has median 5e-05 MPa, outside ...: the normal-stress column does not look right"]
    notes = [
        (
            "friction shear_stress/normal_stress has median 8e+04: the normal-stress column is not the applied "
            "stress in MPa; mu omitted (CLI: give --normal-stress MPA)"
        ),
        "column 'normal_stress': median 5e-05 MPa is outside the plausible 0.01-2000 MPa",
        "3 time gaps longer than 1 s",
    ]
    lines = plausible.said_once(doubts, notes + notes[-1:])
    assert lines == [doubts[0] + "; mu omitted", "3 time gaps longer than 1 s"]
    assert plausible.said_once([], notes[:1]) == notes[:1]  # no doubt: the note is said as it is


@pytest.mark.parametrize("extra", [[], ["--segment-by", "normal_stress"], ["--json"]])
def test_events_says_each_normal_stress_problem_once(tmp_path, capsys, extra):
    path = tmp_path / "volts.csv"
    _table(5e-5, n=3000).to_csv(path, index=False)
    assert main(["events", str(path), *extra]) == 0
    err = capsys.readouterr().err.splitlines()
    about = [line for line in err if "normal_stress" in line or "normal-stress" in line]
    assert len(about) == 1 and "mu omitted" in about[0], err


def test_stresses_in_pa_are_said_once_per_column(tmp_path, capsys):
    path = tmp_path / "pascal.csv"
    _table(8e6, shear_stress=4e6, n=3000).to_csv(path, index=False)
    assert main(["events", str(path)]) == 0
    err = capsys.readouterr().err.splitlines()
    for mark in ("'shear_stress'", "normal"):
        assert len([line for line in err if mark in line]) == 1, err


def test_a_repeated_python_warning_is_said_once(capsys):
    """The command's own warnings (``stzlab.cli._report_warnings``) are said once per message."""
    import warnings

    from stzlab import cli

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(3):
            warnings.warn("rec.csv: the same doubt", UserWarning, stacklevel=1)
        warnings.warn("rec.csv: another doubt", UserWarning, stacklevel=1)
    cli._report_warnings("report", caught)
    assert capsys.readouterr().err.splitlines() == [
        "stzlab report: warning: rec.csv: the same doubt",
        "stzlab report: warning: rec.csv: another doubt",
    ]
