"""Regressions from trying the product as a new user on files written by hand (pandas)."""

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.errors import DataError, FitError
from stzlab.fitting import steps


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


def test_a_mistyped_cell_in_the_first_data_row_is_an_error_not_a_units_row(tmp_path):
    assert len(data.read(_record(tmp_path))) == 300  # every data row is data
    with pytest.raises(DataError, match=r"non-numeric cell '4\.3x' at line 2 \(data row 0\)"):
        data.read(_record(tmp_path, "4.3x"))


def _step_table(bad=None):
    t = np.arange(0.0, 40.0, 0.01)
    lp = np.where(t < 20.0, 1.0 * t, 20.0 + 10.0 * (t - 20.0))
    mu = 0.6 + 0.005 * np.log(np.where(t < 20.0, 1.0, 10.0))
    table = pd.DataFrame({"time": t, "lp_disp": lp, "mu": mu})
    if bad is not None:
        table.loc[1500, "mu"] = bad
    return table


@pytest.mark.parametrize("bad, message", [(1e30, r"row 1500, column 'mu': 1e\+30 is not a friction coefficient"),
                                          (np.inf, r"row 1500, column 'mu': inf is not a finite number"),
                                          (np.nan, r"row 1500, column 'mu': nan is not a finite number")])
def test_a_fit_window_with_one_absurd_or_missing_sample_is_refused_with_its_row(bad, message):
    assert steps.window_from_table(_step_table(), rows=(None, None)).velocities == pytest.approx((1.0, 10.0), rel=0.01)
    with pytest.raises(FitError, match=message):
        steps.window_from_table(_step_table(bad), rows=(None, None))


def test_a_column_map_matches_names_that_differ_only_in_case(tmp_path):
    path = tmp_path / "es.csv"
    pd.DataFrame({"Tiempo": [0.0, 0.1, 0.2], "Esfuerzo": [4.0, 4.1, 4.2]}).to_csv(path)
    table = data.read(path, columns={"time": "tiempo", "shear_stress": "esfuerzo"})
    assert list(table["shear_stress"]) == [4.0, 4.1, 4.2] and list(table["time"]) == [0.0, 0.1, 0.2]
    with pytest.raises(DataError, match="has no such column"):
        data.read(path, columns={"time": "tiempo", "shear_stress": "stress"})


def _cli(*args, cwd=None):
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=root)
    return subprocess.run([sys.executable, "-m", "stzlab", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd)


def test_a_normal_stress_option_in_pa_is_refused(tmp_path):
    """`--normal-stress 8e6` (Pa typed for MPa): refused in one line, as simulate refuses it."""
    run = _cli("events", _record(tmp_path), "--normal-stress", "8e6")
    assert run.returncode == 2 and "give it in MPa" in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_a_velocity_step_with_displacement_in_metres_is_refused(tmp_path):
    """lp_disp written in metres in an unlabelled column: the measured 1 -> 3 µm/s step reads
    as 1e-6 -> 3e-6 µm/s, below any lab velocity; fitting it gave a - b four times the truth."""
    t = np.arange(0.0, 200.0, 0.1)
    v = np.where(t < 100.0, 1e-6, 3e-6)  # m/s
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.diff(t))])
    mu = 0.6 - 0.004 * np.log(v / 1e-6) * (1 - np.exp(-np.maximum(t - 100.0, 0.0) / 5.0))
    path = tmp_path / "vstep_m.csv"
    pd.DataFrame({"time": t, "lp_disp": x, "mu": mu}).to_csv(path, index=False)
    run = _cli("fit", "rsf", path, "--stiffness", "1e-3", "--time", "50:190")
    assert run.returncode == 2 and "is lp_disp in µm?" in run.stderr and "Traceback" not in run.stderr


def test_report_refuses_an_output_directory_whose_parent_is_missing(tmp_path):
    run = _cli("report", _record(tmp_path), "--no-fit", "--out", tmp_path / "missing" / "deeper" / "rep")
    assert run.returncode == 2 and "does not exist" in run.stderr
    assert not (tmp_path / "missing").exists()
