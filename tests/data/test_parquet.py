"""stzlab.data.parquet: a corrupt or truncated Parquet file is one line and exit 2 in every
reading command (info, read, events), whatever part of the file is damaged."""

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.errors import DataError


@pytest.fixture
def good(tmp_path):
    path = tmp_path / "good.parquet"
    t = np.arange(2000) / 100.0
    pd.DataFrame({"time": t, "shear_stress": 5 + np.sin(t)}).to_parquet(path)
    return path


def _damaged(good, how):
    raw = bytearray(good.read_bytes())
    if how == "truncated":
        raw = raw[: len(raw) // 2]
    elif how == "footer":  # the footer's length points before the file's start
        raw[-8:-4] = (len(raw) * 2).to_bytes(4, "little")
    elif how == "pages":  # the footer intact, the first column chunk's page header garbage
        raw[8:400] = b"\xab" * 392
    elif how == "magic only":
        raw = raw[:4] + b"garbage"
    path = good.with_name(f"damaged {how}.parquet")
    path.write_bytes(bytes(raw))
    return path


@pytest.mark.parametrize("how", ["truncated", "footer", "pages", "magic only"])
@pytest.mark.parametrize("command", ["info", "read", "events"])
def test_a_damaged_parquet_file_is_one_line(tmp_path, capsys, good, how, command):
    path = _damaged(good, how)
    out = tmp_path / "o.csv"
    try:
        code = main([command, str(path)] + (["--out", str(out)] if command == "read" else []))
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"{path}: cannot read Parquet file" in err
    assert not out.exists()


def test_the_python_api_raises_data_error_for_chunks_too(good):
    path = _damaged(good, "pages")
    with pytest.raises(DataError, match="cannot read Parquet file"):
        list(data.iter_chunks(path, rows=100))


def test_time_stored_as_the_pandas_index_is_a_column_for_every_reader(tmp_path, capsys):
    """``df.set_index("time").to_parquet(...)`` keeps time in the file as the pandas index: the
    table reader and the chunk reader give it back as the time column, as the column store
    (``stzlab events --json``) reads it, so --segment-by and --plot take the file too."""
    path = tmp_path / "indexed.parquet"
    t = np.arange(0, 60, 0.01)
    pd.DataFrame({"time": t, "shear_stress": 5 + 0.05 * (t % 10), "normal_stress": 8.0}).set_index("time").to_parquet(
        path
    )
    table = data.read(path)
    assert list(table.columns) == ["time", "shear_stress", "normal_stress"]
    np.testing.assert_array_equal(table["time"].to_numpy(), t)
    chunks = list(data.iter_chunks(path, 2000))
    assert len(chunks) == 3 and all("time" in c for c in chunks)
    assert main(["events", str(path), "--json", "--segment-by", "normal_stress"]) == 0
    capsys.readouterr()
    both = tmp_path / "both.parquet"  # an index named as a column too: the column is the time
    frame = pd.DataFrame({"time": t, "shear_stress": 5.0 + 0 * t})
    frame.index = pd.Index(2 * t, name="time")
    frame.to_parquet(both)
    np.testing.assert_array_equal(data.read(both)["time"].to_numpy(), t)
