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
