"""stzlab.data.writers: CSV output cells cannot become spreadsheet formulas (OWASP CSV injection).

A units cell or any text cell that a spreadsheet would evaluate (= + - @, tab, CR first) is
written with a leading ``'``; numbers, the lone ``-`` of "no unit" and plain text are as they
were. ``stzlab read`` copies the units row of its input, so the attack goes through it.
"""

import csv

import pandas as pd
import pytest

from stzlab.cli import main
from stzlab.data import writers

CELLS = ["=1+2", "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1:A2)", "=HYPERLINK(A1)"]


def _rows(path):
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.reader(handle))


@pytest.mark.parametrize("cell", CELLS)
def test_a_formula_in_the_units_row_is_written_as_text(tmp_path, capsys, cell):
    src = tmp_path / "run.csv"
    with open(src, "w", newline="", encoding="utf-8") as handle:
        csv.writer(handle).writerows(
            [["time", "shear_stress", "aux"], ["s", "MPa", cell], *[[i, 5 + i, 1] for i in range(5)]]
        )
    out = tmp_path / "tidy.csv"
    assert main(["read", str(src), "--out", str(out)]) == 0
    names, units = _rows(out)[:2]
    assert units[names.index("aux")] == "'" + cell
    assert units[:2] == ["s", "MPa"]


def test_text_cells_and_names_are_neutralised_numbers_are_not(tmp_path):
    table = pd.DataFrame({"t": [0.0, 1.0, 2.0], "note": ["@x", "plain", "-1.5"], "v": [-1.5, 2.0, -3.0]})
    table.attrs["units"] = {"t": "s", "note": "-", "v": "+MPa"}
    path = writers.write(table, tmp_path / "out.csv", units_row=True)
    rows = _rows(path)
    assert rows[1] == ["s", "-", "'+MPa"]  # the lone '-' (no unit) stays
    assert [r[1] for r in rows[2:]] == ["'@x", "plain", "-1.5"]  # a number as text stays a number
    assert [float(r[2]) for r in rows[2:]] == [-1.5, 2.0, -3.0]


@pytest.mark.parametrize(
    "cell, safe",
    [
        ("=1", "'=1"),
        ("-", "-"),
        ("-7", "-7"),
        ("1e-3", "1e-3"),
        ("a=b", "a=b"),
        ("", ""),
        ("\tx", "'\tx"),
        ("\r=1", "'\r=1"),
        ("-x", "'-x"),
        ("+", "'+"),
    ],
)
def test_neutralised(cell, safe):
    assert writers.neutralised(cell) == safe
