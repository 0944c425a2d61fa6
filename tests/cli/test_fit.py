"""`stzlab fit rsf`: JSON schema, recovered values, bad input as one line + exit 2."""

import json
import subprocess
import sys

import pytest

from stzlab.cli import main
from tests.fitting.test_rsf_fit import TRUE, synthetic


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    path = tmp_path_factory.mktemp("fit") / "step.csv"
    synthetic("slip", n=301).to_csv(path, index=False)
    return path


def test_json_output_schema_and_values(table, capsys, tmp_path):
    report = tmp_path / "fit.txt"
    assert main(["fit", "rsf", str(table), "--law", "slip", "--stiffness", "2e-3", "--rows", "0:301", "--json",
                 "--report", str(report)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"law", "params", "chisqr", "redchi", "success"} <= set(doc)
    assert {"a_minus_b", "a_minus_b_stderr", "sign_determined", "detrend", "window", "steady_state"} <= set(doc)
    assert doc["detrend"] == "none"  # a window the user chose is fitted as given
    assert doc["law"] == "slip" and doc["success"] is True
    assert set(doc["params"]) == {"mu0", "a", "b", "Dc", "k"}
    assert doc["params"]["k"] == {"value": 2e-3, "stderr": None}  # fixed, in 1/µm
    for name in ("a", "b", "Dc"):  # Dc in µm
        p = doc["params"][name]
        assert abs(p["value"] - TRUE[name]) < 2 * p["stderr"]
    assert "[[Variables]]" in report.read_text()


def test_time_window_and_fitted_stiffness_text_report(table, capsys):
    assert main(["fit", "rsf", str(table), "--law", "aging", "--stiffness", "fit", "--time", "101:130"]) == 0
    out = capsys.readouterr().out
    assert "law = aging" in out and "velocities 2, 20 µm/s" in out and "k:" in out and "(fixed)" not in out.split("k:")[1].split("\n")[0]


def run_cli(*args):
    proc = subprocess.run([sys.executable, "-m", "stzlab", *args], capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("args, message", [
    (["--law", "dieterich", "--stiffness", "fit", "--rows", "0:300"], r"unknown law 'dieterich'; use one of aging, slip, prz"),
    (["--stiffness", "fit", "--rows", "0:40"], r"rows 0:40: no velocity change in the window"),
    (["--stiffness", "1e-3", "--rows", "0:301", "--max-nfev", "2"], r"fit did not converge after \d+ evaluations"),
    (["--stiffness", "soft", "--rows", "0:301"], r"--stiffness 'soft': expected a stiffness in 1/µm"),
    (["--stiffness", "fit", "--rows", "a:b"], r"--rows 'a:b': START and END must be integers"),
    (["--stiffness", "fit", "--rows", "0:301", "--velocities", "2,x"], r"--velocities '2,x': expected comma-separated"),
])
def test_bad_input_is_one_line_and_exit_2(table, capsys, args, message):
    assert main(["fit", "rsf", str(table), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab fit: error:")
    assert __import__("re").search(message, err), err


def test_missing_columns_and_missing_file(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,mu\n0,0.6\n1,0.6\n")
    assert main(["fit", "rsf", str(bad), "--stiffness", "fit", "--rows", "0:2"]) == 2
    assert "missing required column(s) ['lp_disp']" in capsys.readouterr().err
    assert main(["fit", "rsf", str(tmp_path / "none.csv"), "--stiffness", "fit", "--rows", "0:2"]) == 2
    assert "none.csv: no such file" in capsys.readouterr().err


def test_report_never_overwrites_the_input(table, capsys):
    before = table.read_text()
    assert main(["fit", "rsf", str(table), "--stiffness", "fit", "--rows", "0:301", "--report", str(table)]) == 2
    assert "is the same file as the input FILE" in capsys.readouterr().err
    assert table.read_text() == before


def test_usage_errors_exit_2_without_traceback(table):
    code, out, err = run_cli("fit", "rsf", str(table), "--steps", "--rows", "0:301")  # list or one window
    assert code == 2 and "Traceback" not in err and "not allowed with argument" in err


def test_fit_without_a_model_says_which_exist(capsys):
    assert main(["fit"]) == 2
    assert "choose the model to fit: stzlab fit rsf" in capsys.readouterr().err
