"""``stzlab calibrate``: targets and --vary names checked before any run (issue 21: runs in SI units, non-numeric or unknown names found late)."""

import hashlib
import os

import pytest

from stzlab.cli import main


def test_calibrate_refuses_targets_whose_runs_are_in_si_units(tmp_path, capsys):
    """[runs] normal_stress = [8e6] (Pa) ran a search in which every run failed and reported
    '0 of 1 claims' as a result."""
    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8e6]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    assert (
        main(
            [
                "calibrate",
                str(targets),
                "--vary",
                "r0",
                "--n-global",
                "1",
                "--n-local",
                "0",
                "--jobs",
                "1",
                "--log",
                str(log),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[runs] normal_stress 8e+06 MPa is outside the plausible" in err[0]
    assert not log.exists()


@pytest.mark.parametrize(
    "vary, says",
    [
        ("mu0_law", "--vary mu0_law: not numeric (a switch: eq3 or constant)"),
        ("r0,nosuch", "--vary nosuch: not an STZ parameter"),
    ],
)
def test_calibrate_refuses_non_numeric_or_unknown_vary_names_up_front(tmp_path, capsys, vary, says):
    """--vary mu0_law ran the whole search and then said 'no parameter set was valid'."""
    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    assert (
        main(
            [
                "calibrate",
                str(targets),
                "--vary",
                vary,
                "--n-global",
                "1",
                "--n-local",
                "0",
                "--jobs",
                "1",
                "--log",
                str(log),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]
    assert not log.exists()  # refused before any evaluation


TARGETS = '[runs]\nnormal_stress = [8.0]\nduration = 2.0\ntransient = 0.5\n[[target]]\nquantity = "n_events"\nmin = 0\n'


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


def digest(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A stick-slip record (5 events), as `stzlab simulate` writes it."""
    path = tmp_path_factory.mktemp("rec") / "rec.csv"
    assert main(["simulate", "--params", "table1-r0x10", "--duration", "120", "--dt", "0.1", "--out", str(path)]) == 0
    return path


@pytest.mark.parametrize(
    "log, out", [("{t}", None), ("calib.jsonl", "calib.jsonl"), ("{rec}", None), ("calib.jsonl", "{t}")]
)
def test_3_calibrate_never_writes_over_its_inputs_or_its_log(tmp_path, record, capsys, log, out):
    """Issue 11: calibrate never writes over its inputs or its log."""
    targets = tmp_path / "T.toml"
    targets.write_text(TARGETS)
    fill = {"{t}": str(targets), "{rec}": str(record)}
    log = fill.get(log, str(tmp_path / log))
    args = [
        "calibrate",
        targets,
        "--vary",
        "mu2",
        "--n-global",
        "1",
        "--n-local",
        "1",
        "--starts",
        "1",
        "--jobs",
        "1",
        "--log",
        log,
    ]
    if out:
        args += ["--out", fill.get(out, str(tmp_path / out))]
    before = digest(targets), digest(record)
    code, _, err = run(capsys, *args)
    assert code == 2 and one_line(err)
    assert (digest(targets), digest(record)) == before
    assert not os.path.exists(tmp_path / "calib.jsonl")
