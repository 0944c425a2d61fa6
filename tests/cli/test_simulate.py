"""`stzlab simulate` and `stzlab params`: output table, errors as one line + exit 2."""

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab.cli import main

COLUMNS = ["time", "mu", "chi", "gdot_pl", "shear_stress", "normal_stress", "lp_disp", "layer_thickness", "slip"]


def run_cli(*args):
    proc = subprocess.run([sys.executable, "-m", "stzlab", *args], capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


def test_simulate_writes_the_canonical_table(tmp_path):
    out = tmp_path / "sim.csv"
    assert (
        main(
            [
                "simulate",
                "--duration",
                "3",
                "--dt",
                "0.5",
                "--normal-stress",
                "4",
                "--velocity",
                "10",
                "--param",
                "r=2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    df = pd.read_csv(out)
    assert list(df.columns)[:8] == COLUMNS[:8]
    assert np.allclose(df.time, np.arange(7) * 0.5)
    assert np.allclose(df.lp_disp, 10 * df.time) and np.allclose(df.normal_stress, 4.0)
    assert np.allclose(df.shear_stress, df.mu * 4.0, rtol=1e-8)
    assert np.allclose(df.layer_thickness, 4790 + 1000 * df.chi)
    # elastic loading at the start: slope (G0 - G1 chi)/(1 + r) * v/h
    assert df.mu[1] - df.mu[0] == pytest.approx((21.6475 - 90 * 0.18) / 3 * 10e-6 / 500e-6 * 0.5, rel=1e-8)


def test_simulate_loading_file_and_parquet(tmp_path):
    f = tmp_path / "load.csv"
    f.write_text("duration,velocity,normal_stress\n2,5,8\n1,0,8\n2,50,6\n")
    out = tmp_path / "sim.parquet"
    assert main(["simulate", "--loading", str(f), "--dt", "0.5", "--out", str(out)]) == 0
    df = pd.read_parquet(out)
    assert df.time.iloc[-1] == pytest.approx(5.0)
    assert df.lp_disp.iloc[-1] == pytest.approx(2 * 5 + 2 * 50)
    assert set(df.normal_stress) == {8.0, 6.0}


@pytest.mark.parametrize(
    "args, match",
    [
        (["--param", "chi_init=-1"], "chi_init"),
        (["--param", "nonsense=1"], "unknown parameter"),
        (["--param", "r0"], "NAME=VALUE"),
        (["--normal-stress", "-3"], "--normal-stress -3 MPa: must be > 0 MPa"),
        (["--loading", "/no/such/file.csv"], "--loading /no/such/file.csv: no such file"),
        (["--params", "no-such-preset"], "no preset"),
        (["--dt", "-1"], "dt"),
        (["--method", "Euler"], "unknown method"),
        (["--param", "chi_init=0.01", "--duration", "2000", "--dt", "10"], "does not yield"),
    ],
)
def test_simulate_bad_input_is_one_line_exit_2(tmp_path, args, match):
    out = tmp_path / "out.csv"
    code, stdout, stderr = run_cli("simulate", *args, "--out", str(out))
    assert code == 2
    assert len(stderr.strip().splitlines()) == 1 and match in stderr and "Traceback" not in stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "content, match",
    [
        ("duration,speed\n1,5\n", "missing column"),
        ("duration,velocity\n1,abc\n", "line 2 (segment 1), velocity: 'abc' is not a number"),
        ("duration,velocity\n-1,5\n", "duration"),
        ("duration,velocity\n", "no segments"),
        ("duration,velocity,extra\n1,2,3\n", "unknown column"),
    ],
)
def test_malformed_loading_file(tmp_path, content, match):
    f = tmp_path / "load.csv"
    f.write_text(content)
    code, _, stderr = run_cli("simulate", "--loading", str(f), "--out", str(tmp_path / "o.csv"))
    assert code == 2 and match in stderr and len(stderr.strip().splitlines()) == 1


def test_params_json_round_trips(tmp_path):
    code, stdout, _ = run_cli("params", "--params", "table1-r0x10", "--param", "mu2=0.3", "--json")
    assert code == 0
    values = json.loads(stdout)
    assert values["r0"] == 1.55e-3 and values["mu2"] == 0.3
    f = tmp_path / "p.json"
    f.write_text(stdout)
    code, stdout2, _ = run_cli("params", "--params", str(f), "--json")
    assert json.loads(stdout2) == values
    code, table, _ = run_cli("params")
    assert code == 0 and "Table 1" in table and "r0" in table


@pytest.mark.parametrize(
    "args, says",
    [
        (["--normal-stress", "1e300"], "--normal-stress 1e+300 MPa is outside the plausible 0.01-2000 MPa"),
        (["--velocity", "1e9"], "--velocity 1e+09 µm/s is outside the plausible"),
    ],
)
def test_simulate_refuses_absurd_loadings_before_running(tmp_path, args, says):
    """--normal-stress 1e300 wrote shear stresses of 1e299 MPa with exit 0; --velocity 1e9
    ended in a bare 'step size became too small'."""
    out = tmp_path / "o.csv"
    r = subprocess.run(
        [sys.executable, "-m", "stzlab", "simulate", *args, "--duration", "5", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


def test_2_simulate_out_equal_to_the_loading_file_is_refused(tmp_path, capsys):
    """Issue 11: simulate out equal to the loading file is refused."""
    loading = tmp_path / "L.csv"
    loading.write_text("duration,velocity\n1,5\n")
    code, _, err = run(capsys, "simulate", "--loading", loading, "--out", loading)
    assert code == 2 and one_line(err) and "--out" in err and "--loading" in err
    assert loading.read_text() == "duration,velocity\n1,5\n"


# --- silently wrong results (defects 6, 8, 9, 10) -----------------------------------------------
def test_6_a_ragged_loading_row_is_an_error(tmp_path, capsys):
    """Issue 11: a ragged loading row is an error."""
    loading = tmp_path / "L.csv"
    loading.write_text("duration,velocity\n10,5,3\n")
    code, _, err = run(capsys, "simulate", "--loading", loading, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and "line 2 has 3 fields, the header has 2" in err
    assert not (tmp_path / "o.csv").exists()


# --- tracebacks ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv, says",
    [
        (["simulate", "--duration", "1e308"], "--duration 1e+308 s: too large"),
        (["simulate", "--duration", "1e12"], "fit in the available memory"),
        (["simulate", "--velocity", "-5"], "--velocity -5 µm/s: must be >= 0 µm/s"),
    ],
)
def test_huge_or_unphysical_runs_are_refused_before_work(tmp_path, capsys, argv, says):
    """Issue 11: huge or unphysical runs are refused before work."""
    code, _, err = run(capsys, *argv, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and says in err, err


@pytest.mark.parametrize(
    "row, says",
    [
        ("1e308,5", "duration 1e+308 s: too large"),
        ("10,-5", "velocity -5 µm/s: must be >= 0 µm/s"),
        ("10,nan", "line 2 (segment 1), velocity nan: must be a finite number of µm/s"),
    ],
)
def test_loading_file_values_in_lab_units(tmp_path, capsys, row, says):
    """Issue 11: loading file values in lab units."""
    loading = tmp_path / "L.csv"
    loading.write_text(f"duration,velocity\n{row}\n")
    code, _, err = run(capsys, "simulate", "--loading", loading)
    assert code == 2 and one_line(err) and says in err and "m/s " not in err and "np.float64" not in err


def test_piping_into_head_exits_quietly(tmp_path):
    """Issue 11: piping into head exits quietly."""
    cmd = f"set -o pipefail; {sys.executable} -m stzlab simulate --duration 100 --dt 0.001 | head -n 2"
    res = subprocess.run(
        ["bash", "-c", cmd], capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": ROOT}
    )
    assert res.returncode == 0 and res.stdout.startswith("time,") and res.stderr == ""


@pytest.mark.parametrize(
    "content",
    [
        "duration\tvelocity\tnormal_stress\n60\t5\t8\n30\t10\t6\n",
        "duration [s],velocity [um/s],normal_stress [MPa]\n60,5,8\n30,10,6\n",
        "duration (ms); velocity (mm/s); normal_stress (kPa)\n60000;0,005;8000\n30000;0,01;6000\n",
        "# a protocol\nduration,velocity,normal_stress\nms,m/s,Pa\n60000,5e-6,8e6\n30000,1e-5,6e6\n",
        "duration velocity normal_stress\n60 5 8\n30 10 6\n",
    ],
    ids=["tab", "units-in-names", "semicolon-decimal-comma", "units-row", "whitespace"],
)
def test_a_loading_file_reads_as_the_data_readers_read_tables(tmp_path, content):
    """Any separator and unit the data readers take: the segments in SI are 60 s at 5e-6 m/s
    and 8e6 Pa, then 30 s at 1e-5 m/s and 6e6 Pa, however the file writes them."""
    from stzlab.cli.simulate import read_loading_file

    f = tmp_path / "load.txt"
    f.write_text(content)
    segs = read_loading_file(f, 1.0).segments
    assert [s.duration for s in segs] == pytest.approx([60.0, 30.0])
    assert [s.velocity_si for s in segs] == pytest.approx([5e-6, 1e-5])
    assert [s.normal_stress_si for s in segs] == pytest.approx([8e6, 6e6])


@pytest.mark.parametrize(
    "content",
    [
        "duration [s],velocity [MPa]\n60,5\n",
        "duration,velocity\nµm,µm/s\n60,5\n",
        "duration,velocity,normal_stress\ns,um/s,mm\n60,5,8\n",
    ],
)
def test_a_loading_unit_of_the_wrong_kind_is_refused_in_one_line(tmp_path, content):
    f = tmp_path / "load.csv"
    f.write_text(content)
    code, _, stderr = run_cli("simulate", "--loading", str(f), "--out", str(tmp_path / "o.csv"))
    assert code == 2 and len(stderr.strip().splitlines()) == 1 and "expected a unit convertible to" in stderr, stderr
    assert not (tmp_path / "o.csv").exists() and f.read_text() == content
