"""``data.reading`` (``read``, ``resolve``): the paths and numbers a reader is handed (issue 21: a bytes path, a huge number not named by line and column)."""

import subprocess
import sys

import numpy as np

from tests.helpers import sawtooth

# --------------------------------------------------------------------------- detect API


def test_read_takes_a_bytes_path(tmp_path):
    """read(b"path") raised pandas' TypeError; bytes are a path, as for open()."""
    from stzlab import data

    rec = sawtooth(n_events=2).iloc[:50]
    path = tmp_path / "r.csv"
    rec.to_csv(path, index=False)
    back = data.read(str(path).encode())
    np.testing.assert_allclose(back["shear_stress"], rec["shear_stress"], rtol=1e-9)


# ------------------------------------------------------------------------------ overflow
def test_a_huge_number_in_a_file_is_named_by_line_and_column(tmp_path):
    """A time of 1e308 in the last row ended `stzlab events` with 'a number in the input is
    too large to compute with', naming neither the column nor the row."""
    rec = sawtooth(n_events=2)
    path = tmp_path / "rec.csv"
    rec.to_csv(path, index=False)
    with open(path, "a") as fh:
        fh.write("1e308,4.6,8.0\n")
    r = subprocess.run(
        [sys.executable, "-m", "stzlab", "events", str(path)], capture_output=True, text=True, timeout=120
    )
    n = len(rec)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert f"line {n + 2} (data row {n}), column 1 ('time')" in r.stderr and "1e+308" in r.stderr
