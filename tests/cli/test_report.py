"""``stzlab report``: outputs checked before any work (found trying the product as a new user)."""

import numpy as np
import pandas as pd


def _record(tmp_path, first_stress="4.3"):
    t = np.arange(0.0, 30.0, 0.1)
    df = pd.DataFrame({"Time": t, "LPDisp": 5.0 * t, "ShearStress": 4.0 + 0.01 * t, "NormStress": 8.0})
    path = tmp_path / "rec.csv"
    df.to_csv(path)
    if first_stress != "4.3":
        lines = path.read_text().splitlines()
        cells = lines[1].split(",")
        cells[3] = first_stress
        lines[1] = ",".join(cells)
        path.write_text("\n".join(lines) + "\n")
    return path


def _cli(*args, cwd=None):
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=root)
    return subprocess.run(
        [sys.executable, "-m", "stzlab", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd
    )


def test_report_refuses_an_output_directory_whose_parent_is_missing(tmp_path):
    """Found trying the product as a new user: report refuses an output directory whose parent is missing."""
    run = _cli("report", _record(tmp_path), "--no-fit", "--out", tmp_path / "missing" / "deeper" / "rep")
    assert run.returncode == 2 and "does not exist" in run.stderr
    assert not (tmp_path / "missing").exists()
