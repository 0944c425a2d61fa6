"""``stzlab events FILE --json`` never imports pandas (nor matplotlib, lmfit, scipy's
numerical packages): the catalogue it prints is :class:`stzlab.events.columns.Columns`,
and pyarrow's ``to_numpy``, which imports pandas, is not called on the float columns
(``data.store.as_numpy``). pandas' import was 0.3 CPU-s of the command's serial start-up.

The JSON is that of the Python API's DataFrame (``events.to_json_dict(events.detect(...))``),
byte for byte.
"""

import json
import subprocess
import sys

import pytest

from stzlab import data, events
from stzlab.testing import synthetic

PROBE = """
import io, contextlib, json, sys
from stzlab.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    status = main(["events", sys.argv[1], "--json"])
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("pandas", "matplotlib", "lmfit")
               or m.startswith(("scipy.linalg", "scipy.optimize", "scipy.signal", "scipy.stats", "scipy.interpolate")))
print(json.dumps({"status": status, "heavy": heavy, "out": out.getvalue()}))
"""


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    rec = synthetic.generate("glass_beads")
    path = tmp_path_factory.mktemp("events") / "record.parquet"
    data.write(rec.table, path)
    return path


def _probe(path):
    run = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_events_json_imports_no_pandas(record):
    got = _probe(record)
    assert got["status"] == 0
    assert got["heavy"] == [], got["heavy"]


def test_events_json_is_the_python_apis_dataframe_catalogue(record):
    got = _probe(record)
    cat = events.detect(data.read(record))
    assert len(cat) > 5  # a record with events
    want = json.dumps(events.to_json_dict(cat), indent=2, allow_nan=False) + "\n"
    assert got["out"] == want


def test_an_unknown_group_column_is_refused_before_the_scan_naming_the_files_columns(
    record, tmp_path, monkeypatch, capsys
):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from stzlab.cli import _events_files, main

    table = pq.read_table(record)
    path = tmp_path / "labelled.parquet"
    pq.write_table(table.append_column("run_label", pa.array([3.0] * table.num_rows)), path)

    def no_scan(*args, **kwargs):
        raise AssertionError("the record was scanned before its group column was checked")

    monkeypatch.setattr(_events_files, "catalogue_store", no_scan)
    assert main(["events", str(path), "--group-by", "temperature", "--json"]) == 2
    err = capsys.readouterr().err
    assert "no column 'temperature' to group by" in err and "'run_label'" in err
