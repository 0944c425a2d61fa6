"""``stzlab report``'s outputs (DIR/<stem>.html, DIR/<stem>.json) under the output policy of
every command (``cli._common.check_paths``): an output that is, or links to, an input (the
record, the --params file) is refused in one line with exit 2 before any work, and the
input is left as it was."""

import hashlib
import os

import pytest

from stzlab.cli import main
from stzlab.paper import record
from stzlab.testing import synthetic


@pytest.fixture()
def rec(tmp_path):
    """A short constant-normal-stress record (CSV) and a parameter file."""
    path = tmp_path / "rec.csv"
    synthetic.generate(synthetic.Shape(duration=30.0, rate_hz=10.0)).table.to_csv(path, index=False)
    params = tmp_path / "start.json"
    params.write_text('{"r0": 0.002}')
    return path, params


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _refused(argv, capsys, monkeypatch, *kept):
    """Run ``stzlab report argv``: exit 2, one error line, no work (build never called),
    every file in ``kept`` byte for byte as before."""
    before = {p: _digest(p) for p in kept}
    monkeypatch.setattr(record, "build", lambda *a, **k: pytest.fail("the report started"))
    monkeypatch.setattr(record, "read_stick_slip", lambda *a, **k: pytest.fail("the record was read"))
    assert main(["report", *map(str, argv)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab report: error: --out "), err
    assert "is the same file as the input" in err
    assert {p: _digest(p) for p in kept} == before
    return err


def test_record_named_like_its_own_report_is_refused(rec, tmp_path, capsys, monkeypatch):
    src, _ = rec
    d = tmp_path / "d"
    d.mkdir()
    copy = d / "r.html"  # a record whose name is the report's HTML name
    copy.write_bytes(src.read_bytes())
    err = _refused([copy, "--no-fit", "--out", d], capsys, monkeypatch, copy)
    assert "r.html" in err and "RECORD" in err


@pytest.mark.parametrize("out_shape", ["dot", "absolute", "trailing_slash"])
def test_params_file_named_like_the_json_is_refused(rec, tmp_path, capsys, monkeypatch, out_shape):
    src, params = rec
    monkeypatch.chdir(tmp_path)
    record_copy = tmp_path / "start.csv"  # stem 'start': its JSON would be start.json, the --params file
    record_copy.write_bytes(src.read_bytes())
    out = {"dot": ".", "absolute": str(tmp_path), "trailing_slash": f"{tmp_path}/"}[out_shape]
    err = _refused(["start.csv", "--params", "start.json", "--out", out], capsys, monkeypatch, params, record_copy)
    assert "--params start.json" in err


@pytest.mark.parametrize("link", ["symlink", "hardlink", "relative_symlink"])
def test_an_output_linked_to_an_input_is_refused(rec, tmp_path, capsys, monkeypatch, link):
    src, params = rec
    d = tmp_path / "reports"
    d.mkdir()
    html, js = record.output_names(src)
    if link == "symlink":
        (d / html).symlink_to(src)
    elif link == "relative_symlink":
        (d / js).symlink_to(os.path.relpath(params, d))
    else:
        os.link(src, d / js)
    argv = [src, "--out", d] + (["--params", params] if link == "relative_symlink" else ["--no-fit"])
    _refused(argv, capsys, monkeypatch, src, params)


def test_an_unrelated_existing_report_is_not_refused(rec, tmp_path, capsys, monkeypatch):
    """The policy refuses inputs only: an old report in DIR is replaced (by a successful run)."""
    src, _ = rec
    d = tmp_path / "d"
    d.mkdir()
    for name in record.output_names(src):
        (d / name).write_text("an old report")
    called = []
    monkeypatch.setattr(record, "build", lambda *a, **k: called.append(a) or pytest.skip("reached the run"))
    with pytest.raises(pytest.skip.Exception):
        main(["report", str(src), "--no-fit", "--out", str(d)])
    assert called
