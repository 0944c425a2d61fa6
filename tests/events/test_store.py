"""``events.store.check_rows``: an error's count of bad rows says which rows it counted (a
record is checked block by block and chunk by chunk, so the count is not the record's)."""

import re

import numpy as np
import pytest

from stzlab.cli import main
from stzlab.errors import DataError
from stzlab.events import store


def test_the_count_of_bad_rows_names_the_rows_it_counted():
    t = np.arange(2000) * 1e-3
    tau = np.ones(2000)
    tau[[50, 700, 1999]] = np.nan
    with pytest.raises(DataError, match=r"^row 5050, column 'shear_stress': .* \(3 such row\(s\) in rows 5000-6999\)$"):
        store.check_rows(None, t, tau, 5000)
    with pytest.raises(DataError, match=r"^row 5100, .*\(1 such row\(s\) in rows 5000-5399\)$"):
        store.check_rows(None, t, tau, 5000, core=(600, 1000))  # array row 600 is record row 5000


def test_a_record_with_nulls_everywhere_is_refused_with_an_honest_count(tmp_path, capsys):
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 400_000
    tau = pa.array(np.where(np.arange(n) % 5000 == 11, np.nan, 1.0 + 1e-3 * np.sin(np.arange(n))), from_pandas=True)
    path = tmp_path / "nulls.parquet"
    pq.write_table(pa.table({"time": np.arange(n) * 1e-4, "shear_stress": tau}), path, row_group_size=1 << 16)
    assert main(["events", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    row, count, lo, hi = map(int, re.search(r"row (\d+),.*\((\d+) such row\(s\) in rows (\d+)-(\d+)\)", err).groups())
    assert lo <= row <= hi and count == len(range(lo + (11 - lo) % 5000, hi + 1, 5000))
