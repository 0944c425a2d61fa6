"""Format detection looks at content, never at the file name."""

import os
import shutil

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.data.formats import xlook_ascii
from stzlab.errors import DataError
from stzlab.recordmeta import meta_of

P655 = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655", "p655intact100l")


def test_misleading_names_do_not_matter(tmp_path):
    shutil.copy(P655, tmp_path / "looks_like.csv")
    (tmp_path / "table.bin").write_text("Time,mu\n1,0.5\n")
    xlook_ascii.write(tmp_path / "export.parquet", {"Time": np.arange(1.0, 4.0)})
    frame = pd.DataFrame({"time": [1.0, 2.0]})
    frame.to_parquet(tmp_path / "data.txt")
    expected = {"looks_like.csv": "look", "table.bin": "text", "export.parquet": "xlook_ascii", "data.txt": "parquet"}
    for name, fmt in expected.items():
        assert data.format_of(tmp_path / name) == fmt
        assert meta_of(data.read(tmp_path / name)).format == fmt


def test_explicit_format_overrides_detection(tmp_path):
    (tmp_path / "t.csv").write_text("Time,mu\n1,0.5\n")
    with pytest.raises(DataError, match="an xlook ASCII file starts with"):
        data.read(tmp_path / "t.csv", format="xlook_ascii")
    with pytest.raises(DataError, match="format 'generic' needs a column map"):
        data.read(tmp_path / "t.csv", format="generic")
