"""``stzlab report``: outputs checked before any work (found trying the product as a new user)."""

from tests.helpers import lab_record as _record
from tests.helpers import run_cli as _cli


def test_report_refuses_an_output_directory_whose_parent_is_missing(tmp_path):
    """Found trying the product as a new user: report refuses an output directory whose parent is missing."""
    run = _cli("report", _record(tmp_path), "--no-fit", "--out", tmp_path / "missing" / "deeper" / "rep")
    assert run.returncode == 2 and "does not exist" in run.stderr
    assert not (tmp_path / "missing").exists()
