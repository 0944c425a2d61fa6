"""`stzlab fit rsf`: JSON schema, recovered values, bad input as one line + exit 2."""

import hashlib
import json
import os
import subprocess
import sys

import pandas as pd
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
    assert (
        main(
            [
                "fit",
                "rsf",
                str(table),
                "--law",
                "slip",
                "--stiffness",
                "2e-3",
                "--rows",
                "0:301",
                "--json",
                "--report",
                str(report),
            ]
        )
        == 0
    )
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
    assert (
        "law = aging" in out
        and "velocities 2, 20 µm/s" in out
        and "k:" in out
        and "(fixed)" not in out.split("k:")[1].split("\n")[0]
    )


def run_cli(*args):
    proc = subprocess.run([sys.executable, "-m", "stzlab", *args], capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--law", "dieterich", "--stiffness", "fit", "--rows", "0:300"],
            r"unknown law 'dieterich'; use one of aging, slip, prz",
        ),
        (["--stiffness", "fit", "--rows", "0:40"], r"rows 0:40: no velocity change in the window"),
        (["--stiffness", "1e-3", "--rows", "0:301", "--max-nfev", "2"], r"fit did not converge after \d+ evaluations"),
        (["--stiffness", "soft", "--rows", "0:301"], r"--stiffness 'soft': expected a stiffness in 1/µm"),
        (["--stiffness", "fit", "--rows", "a:b"], r"--rows 'a:b': START and END must be integers"),
        (
            ["--stiffness", "fit", "--rows", "0:301", "--velocities", "2,x"],
            r"--velocities '2,x': expected comma-separated",
        ),
    ],
)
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


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    """One error line and no traceback; a long fit's progress lines (``[fit stz] ...``, printed
    when stderr is not a terminal) go before it and are not the error."""
    lines = [line for line in err.splitlines() if not line.startswith("[fit stz] ")]
    return len(lines) == 1 and err.endswith("\n") and "Traceback" not in err


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A stick-slip record (5 events), as `stzlab simulate` writes it."""
    path = tmp_path_factory.mktemp("rec") / "rec.csv"
    assert main(["simulate", "--params", "table1-r0x10", "--duration", "120", "--dt", "0.1", "--out", str(path)]) == 0
    return path


# --- data loss (defects 1-4) ----------------------------------------------------------------
def test_1_fit_stz_out_equal_to_the_record_is_refused(record, capsys):
    """Issue 11: fit stz out equal to the record is refused."""
    before = digest(record)
    code, _, err = run(
        capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1-r0x10", "--max-nfev", "1", "--out", record
    )
    assert code == 2 and one_line(err) and "is the same file as the input FILE" in err
    assert digest(record) == before


def test_1_a_hard_link_to_the_input_counts_as_the_input(record, tmp_path, capsys):
    """Issue 11: a hard link to the input counts as the input."""
    link = tmp_path / "link.json"
    os.link(record, link)
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--out", link)
    assert code == 2 and "is the same file as the input" in err and digest(link) == digest(record)


def test_9_fit_stz_with_parameters_that_never_stick_slip_is_an_error(record, capsys):
    """Issue 11: fit stz with parameters that never stick slip is an error."""
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1", "--max-nfev", "5")
    assert code == 2 and one_line(err) and "stick-slip" in err and "5 µm/s" in err


def test_9_unconverged_fits_exit_2_in_both_models(record, tmp_path, capsys):
    """Issue 11: unconverged fits exit 2 in both models."""
    out = tmp_path / "best.json"
    code, _, err = run(
        capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1-r0x10", "--max-nfev", "1", "--out", out
    )
    assert code == 2 and one_line(err) and "did not converge after" in err and "--max-nfev" in err
    assert not out.exists()
    step = tmp_path / "step.csv"
    t = [0.1 * i for i in range(200)]
    v = [1.0 if ti < 10 else 10.0 for ti in t]
    lp = [sum(v[1 : i + 1]) * 0.1 for i in range(200)]
    mu = [0.6 + (0.003 if ti >= 10 else 0.0) for ti in t]
    pd.DataFrame({"time": t, "lp_disp": lp, "mu": mu}).to_csv(step, index=False)
    code, _, err = run(capsys, "fit", "rsf", step, "--stiffness", "1e-3", "--rows", "0:200", "--max-nfev", "1")
    assert code == 2 and "did not converge after" in err and "--max-nfev" in err


@pytest.mark.parametrize("model", [["stz", "--vary", "mu2"], ["rsf", "--stiffness", "1e-3", "--rows", "0:10"]])
@pytest.mark.parametrize("budget", ["0", "-1"])
def test_9_max_nfev_below_one_is_refused(record, capsys, model, budget):
    """Issue 11: max nfev below one is refused."""
    code, _, err = run(capsys, "fit", model[0], record, *model[1:], "--max-nfev", budget)
    assert code == 2 and one_line(err) and f"--max-nfev {budget}" in err


@pytest.mark.parametrize("window", [["--rows", "500:100"], ["--time", "50:10"]])
def test_reversed_window_is_named_reversed(record, capsys, window):
    """Issue 11: reversed window is named reversed."""
    code, _, err = run(capsys, "fit", "rsf", record, "--stiffness", "1e-3", *window)
    assert code == 2 and f"{window[0]} {window[1]}: the range is reversed" in err
