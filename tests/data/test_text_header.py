"""stzlab.data.text and columns: the header of a text table, whatever the file.

Bounded cost (a one-line file of millions of fields, duplicate names), line ends (LF, CR LF,
CR alone), wide encodings (UTF-16/32 is no look binary), pandas' tokenizer errors as
"FILE, line N: ...", a header unit that disagrees with the units row, and the
missing-column message that shows the file's own columns. Every refusal is one line, exit 2.
"""

import os
import time

import numpy as np
import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.data import columns as cols
from stzlab.data import text
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
P655 = os.path.join(ROOT, "data", "p655", "p655intact100l")
ROWS = "".join(f"{0.1 * i:.1f},{5 + np.sin(i / 7):.4f}\n" for i in range(200))


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(capsys, *argv):
    """The stderr line of a command that must refuse in one line with exit 2."""
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    return err


# -- cost bounded whatever the header ---------------------------------------------------------


@pytest.mark.parametrize("command", ["info", "read", "events"])
def test_a_one_line_file_of_many_fields_is_refused_at_once(tmp_path, capsys, command):
    path = tmp_path / "one line.csv"
    path.write_text(",".join(["a"] * 700_000))  # 1.4 MB, no line end
    extra = ["--out", tmp_path / "o.csv"] if command == "read" else []
    start = time.process_time()
    err = refused(capsys, command, path, *extra)
    assert time.process_time() - start < 2.0
    assert f"{path}, line 1: longer than {text.MAX_LINE_BYTES} bytes" in err


def test_a_header_of_more_columns_than_a_record_has_is_refused(tmp_path, capsys):
    path = tmp_path / "wide.tsv"  # another shape: tab-separated, under the line limit
    n = text.MAX_COLUMNS + 1
    path.write_text("\t".join(f"c{i}" for i in range(n)) + "\n" + "\t".join(["1"] * n) + "\n")
    err = refused(capsys, "info", path)
    assert f"the header row has {n} fields; a record has at most {text.MAX_COLUMNS} columns" in err


def _header_seconds(n):
    raw = ["Shear stress"] * (n // 2) + [f"x {i}" for i in range(n // 2)]
    best = []
    for _ in range(3):
        start = time.process_time()
        cols.header_names(raw)
        best.append(time.process_time() - start)
    return min(best)


def test_duplicate_header_names_cost_linear_time():
    # quadratic dedup: 4x the names costs 16x; linear: 4x (allow 8x for a shared machine)
    small, large = _header_seconds(4_000), _header_seconds(16_000)
    assert large / max(small, 1e-4) < 8.0, (small, large)


# -- line ends, encodings, tokenizer messages -------------------------------------------------


@pytest.mark.parametrize("end", ["\r", "\r\n", "\n"])
def test_every_line_end_reads_the_same_table(tmp_path, end):
    path = tmp_path / f"ends_{len(end)}_{ord(end[0])}.csv"
    path.write_bytes(("Time,Shr_stress\ns,MPa\n" + ROWS).replace("\n", end).encode())
    table = data.read(path)
    assert len(table) == 200 and list(table.columns) == ["time", "shear_stress"]
    np.testing.assert_allclose(table["shear_stress"], [5 + np.sin(i / 7) for i in range(200)], atol=1e-4)


@pytest.mark.parametrize(
    "encoding, name",
    [("utf-16", "UTF-16LE"), ("utf-16-le", "UTF-16LE"), ("utf-16-be", "UTF-16BE"), ("utf-32", "UTF-32LE")],
)
def test_wide_encoded_text_is_refused_not_read_as_a_look_file(tmp_path, capsys, encoding, name):
    path = tmp_path / f"export.{encoding}.txt"
    path.write_bytes(("time,shear_stress\n" + ROWS).encode(encoding))
    err = refused(capsys, "info", path)
    assert f"{path}: {name} text" in err and "iconv" in err and "look" not in err
    err = refused(capsys, "read", path, "--format", "text", "--out", tmp_path / "o.csv")
    assert f"{name} text" in err
    assert not (tmp_path / "o.csv").exists()


def test_a_proc_like_file_gets_a_file_and_line_message(tmp_path, capsys):
    path = tmp_path / "status"  # a /proc/self/status copy: 'Key:\tvalue' lines, one wider
    path.write_text("Name:\tpython3\nUmask:\t0022\nState:\tR (running)\nUid:\t0\t0\t0\t0\n")
    err = refused(capsys, "info", path)
    assert f"{path}, line 4: 5 fields where the header has 2" in err and "C error" not in err
    if os.path.exists("/proc/self/status"):
        err = refused(capsys, "events", "/proc/self/status")
        assert "/proc/self/status, line" in err and "tokenizing" not in err


# -- a header unit against the units row ------------------------------------------------------


@pytest.mark.parametrize(
    "name, row, other", [("Time [ms]", "s", "MPa"), ("Time [s]", "ms", "MPa"), ("time", "s", None)]
)
def test_a_unit_in_the_name_must_agree_with_the_units_row(tmp_path, capsys, name, row, other):
    path = tmp_path / "units.csv"
    if other is None:  # another column: the stress names kPa, the row says MPa
        path.write_text(f"{name},Shr_stress_kPa\n{row},MPa\n" + ROWS)
        shown, named, given = "Shr_stress_kPa", "kPa", "MPa"
    else:
        path.write_text(f"{name},shear_stress\n{row},{other}\n" + ROWS)
        shown, named, given = name, name.split("[")[1].rstrip("]"), row
    err = refused(capsys, "info", path)
    assert f"column {shown!r} names the unit {named!r} but the units row gives {given!r}" in err


def test_agreeing_spellings_of_one_unit_are_read(tmp_path):
    path = tmp_path / "agree.csv"
    path.write_text("Time(sec),Shr_stress_MPa\ns,mpa\n" + ROWS)
    assert meta_of(data.read(path)).units == {"time": "s", "shear_stress": "MPa"}


# -- the missing-column message shows the file's columns -------------------------------------


def test_missing_columns_list_the_raw_names_and_units_not_understood(tmp_path, capsys):
    path = tmp_path / "psi.csv"
    path.write_text("Time(h),Shear_stress_atm,LP_Disp_in\n" + "".join(f"{i},{i},{i}\n" for i in range(5)))
    err = refused(capsys, "events", path)
    for shown in (
        "Time(h) (unit 'h' not understood)",
        "Shear_stress_atm (unit 'atm' not understood)",
        "LP_Disp_in (unit 'in' not understood)",
    ):
        assert shown in err


def test_missing_columns_of_a_look_file_list_its_raw_channels(capsys):
    with pytest.raises(DataError) as info:
        list(data.iter_chunks(P655, rows=10_000, names=("time", "shear_stress"), require=("time", "shear_stress")))
    for channel in ("vert_disp [bits]", "vert_load [bits]", "hor_disp [bits]", "hor_load [bits]"):
        assert channel in str(info.value)
    err = refused(capsys, "events", P655)
    assert "hor_load [bits]" in err
