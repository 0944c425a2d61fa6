"""``stzlab info / read / reduce``: output content, exit status 2 and one stderr line on bad input."""

import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.recordmeta import meta_of

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655")
P655 = os.path.join(DATA, "p655intact100l")
RECIPE = os.path.join(DATA, "p655_recipe.toml")


def test_info_json(capsys):
    assert main(["info", P655, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["variant"] == "look32-f32-be" and info["rows"] == 86814
    assert info["duration_s"] == pytest.approx(4500.0)  # clock starts at 0, first sample at 1 s
    assert info["time_range_s"][1] == pytest.approx(4500.0)
    assert info["sampling_rates_hz"] == [1.0, 10.0, 100.0, 1000.0]
    assert {"name": "vert_load", "unit": "bits"} in info["columns"]


def test_info_duration_of_a_table_starting_at_zero(tmp_path, capsys):
    (tmp_path / "s.csv").write_text("time,mu\n0,0.1\n0.5,0.2\n1.0,0.3\n")
    assert main(["info", str(tmp_path / "s.csv"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["duration_s"] == 1.0


def test_info_text(capsys):
    assert main(["info", P655]) == 0
    out = capsys.readouterr().out
    assert "look (look32-f32-be)" in out and "rows 30394-64393: 1000 Hz" in out


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_read_writes_a_tidy_table(tmp_path, suffix, capsys):
    out = tmp_path / f"tidy{suffix}"
    assert main(["read", P655, "--out", str(out)]) == 0
    back = data.read(out) if suffix == ".csv" else pd.read_parquet(out)
    ref = data.read(P655)
    assert list(back.columns) == list(ref.columns)
    np.testing.assert_array_equal(back["vert_load"].to_numpy(), ref["vert_load"].to_numpy())
    np.testing.assert_allclose(back["time"], ref["time"], rtol=1e-12)
    if suffix == ".csv":
        assert meta_of(back).units == meta_of(ref).units


def test_reduce_writes_steps_and_replayable_record(tmp_path, capsys):
    out, steps = tmp_path / "red.csv", tmp_path / "steps.json"
    assert main(["reduce", P655, "--recipe", RECIPE, "--out", str(out), "--steps-json", str(steps)]) == 0
    assert "19 steps" in capsys.readouterr().out
    table = data.read(out)
    assert {"shear_stress", "normal_stress", "layer_thickness", "mu", "ec_disp"} <= set(table.columns)
    record = json.loads(steps.read_text())
    assert record["sha256"] == meta_of(data.read(P655)).sha256
    assert [s["step"] for s in record["steps"]][:2] == ["gain", "gain"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["info", "{tmp}/missing.bin"], "no such file"),
        (["info", "{tmp}/empty"], "empty file (0 bytes)"),
        (["info", "{tmp}/cut"], "truncated look file"),
        (["read", "{tmp}/cut", "--out", "{tmp}/x.csv"], "truncated look file"),
        (["read", "{tmp}/copy", "--out", "{tmp}/copy"], "is the same file as the input FILE"),
        (["read", "{tmp}/copy", "--out", "{tmp}/x.xlsx"], "cannot write a file with '.xlsx'"),
        (["info", "{tmp}/g.csv", "--columns", "time=t,shear_stress=nope"], "column map names 'nope'"),
        (["reduce", "{tmp}/copy", "--recipe", "{tmp}/bad.toml", "--out", "{tmp}/r.csv"], "unknown step 'blur'"),
        (
            ["reduce", "{tmp}/copy", "--recipe", "{tmp}/norow.toml", "--out", "{tmp}/r.csv"],
            "step 1: zero: row 999999 is outside the table's rows 0..86813",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    (tmp_path / "empty").write_bytes(b"")
    shutil.copy(P655, tmp_path / "copy")
    (tmp_path / "cut").write_bytes(open(P655, "rb").read()[:100000])
    (tmp_path / "g.csv").write_text("t,tau\n1,2\n")
    (tmp_path / "bad.toml").write_text('[[steps]]\nstep = "blur"\n')
    (tmp_path / "norow.toml").write_text('[[steps]]\nstep = "zero"\ncolumn = "vert_load"\nrow = 999999\n')
    before = open(tmp_path / "copy", "rb").read()
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert open(tmp_path / "copy", "rb").read() == before


ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("cell", ["inf", "-inf", "nan"])
def test_8_inf_is_refused_like_nan_naming_row_and_column(tmp_path, capsys, cell):
    """Issue 11: inf is refused like nan naming row and column."""
    table = tmp_path / "t.csv"
    table.write_text(f"time,lp_disp,mu\n0,0,0.6\n1,1,{cell}\n2,2,0.6\n")
    for argv in (
        ["info", table],
        ["read", table, "--out", tmp_path / "o.csv"],
        ["fit", "rsf", table, "--stiffness", "1e-3", "--rows", "0:3"],
    ):
        code, _, err = run(capsys, *argv)
        assert code == 2 and one_line(err), err
        assert "line 3 (data row 1), column 3 ('mu')" in err and "t.csv" in err
    assert not (tmp_path / "o.csv").exists()


# --- confusing messages ---------------------------------------------------------------------------
def test_a_directory_input_is_named_a_directory(tmp_path, capsys):
    """Issue 11: a directory input is named a directory."""
    for argv in (
        ["info", tmp_path],
        ["simulate", "--loading", tmp_path],
        ["reduce", P655, "--recipe", tmp_path, "--out", tmp_path / "o.csv"],
    ):
        code, _, err = run(capsys, *argv)
        assert code == 2 and "is a directory, expected a file" in err and "no such file" not in err


@pytest.mark.parametrize(
    "argv", [["info", "{rec}"], ["read", "{rec}", "--out", "{tmp}/o.csv"], ["read", P655, "--out", "{tmp}/o.parquet"]]
)
def test_info_and_read_sniff_their_file_once(argv, tmp_path, monkeypatch, capsys):
    """The format is resolved once and the ``Format`` passed on (issue 31: ``info`` and
    ``read`` sniffed a file, then read it and sniffed it again)."""
    from stzlab.data import reading
    from stzlab.testing import synthetic

    calls, sniff = [], reading.sniff_format
    monkeypatch.setattr(reading, "sniff_format", lambda path: calls.append(path) or sniff(path))
    rec = synthetic.generate("fast_10hz").to_csv(tmp_path / "rec.csv")
    argv = [a.format(rec=rec, tmp=tmp_path) for a in argv]
    assert main(argv) == 0
    assert calls == [argv[1]]
