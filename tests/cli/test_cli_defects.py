"""Regression tests of the defects of issue 11 (data loss, silently wrong results, tracebacks,
confusing messages), each through the command a user types, and of the output policy itself
(stzlab.data.writers): modes, links, signals, staged writes."""

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest

from stzlab.explore import sweep
from stzlab.cli import main
from stzlab.data import writers

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
P655 = os.path.join(ROOT, "data", "p655", "p655intact100l")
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


# --- data loss (defects 1-4) ----------------------------------------------------------------
def test_1_fit_stz_out_equal_to_the_record_is_refused(record, capsys):
    before = digest(record)
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1-r0x10", "--max-nfev", "1",
                       "--out", record)
    assert code == 2 and one_line(err) and "is the same file as the input FILE" in err
    assert digest(record) == before


def test_1_a_hard_link_to_the_input_counts_as_the_input(record, tmp_path, capsys):
    link = tmp_path / "link.json"
    os.link(record, link)
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--out", link)
    assert code == 2 and "is the same file as the input" in err and digest(link) == digest(record)


def test_2_simulate_out_equal_to_the_loading_file_is_refused(tmp_path, capsys):
    loading = tmp_path / "L.csv"
    loading.write_text("duration,velocity\n1,5\n")
    code, _, err = run(capsys, "simulate", "--loading", loading, "--out", loading)
    assert code == 2 and one_line(err) and "--out" in err and "--loading" in err
    assert loading.read_text() == "duration,velocity\n1,5\n"


@pytest.mark.parametrize("log, out", [("{t}", None), ("calib.jsonl", "calib.jsonl"), ("{rec}", None),
                                      ("calib.jsonl", "{t}")])
def test_3_calibrate_never_writes_over_its_inputs_or_its_log(tmp_path, record, capsys, log, out):
    targets = tmp_path / "T.toml"
    targets.write_text(TARGETS)
    fill = {"{t}": str(targets), "{rec}": str(record)}
    log = fill.get(log, str(tmp_path / log))
    args = ["calibrate", targets, "--vary", "mu2", "--n-global", "1", "--n-local", "1", "--starts", "1",
            "--jobs", "1", "--log", log]
    if out:
        args += ["--out", fill.get(out, str(tmp_path / out))]
    before = digest(targets), digest(record)
    code, _, err = run(capsys, *args)
    assert code == 2 and one_line(err)
    assert (digest(targets), digest(record)) == before
    assert not os.path.exists(tmp_path / "calib.jsonl")


@pytest.mark.parametrize("steps", ["missing_dir/s.json", "R.csv", "{input}", "s.txt"])
def test_4_failing_reduce_keeps_the_existing_out(tmp_path, capsys, steps):
    recipe = tmp_path / "r.toml"
    recipe.write_text('[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n')
    out = tmp_path / "R.csv"
    out.write_text("precious\n")
    source = tmp_path / "p655"
    os.symlink(P655, source)
    steps = str(source) if steps == "{input}" else str(tmp_path / steps)
    code, _, err = run(capsys, "reduce", source, "--recipe", recipe, "--out", out, "--steps-json", steps)
    assert code == 2 and one_line(err)
    assert out.read_text() == "precious\n" and digest(P655) == digest(source)


def test_4_reduce_with_an_immutable_steps_json_keeps_the_existing_out(tmp_path, capsys):
    recipe = tmp_path / "r.toml"
    recipe.write_text('[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n')
    out, steps = tmp_path / "R.csv", tmp_path / "s.json"
    out.write_text("precious\n")
    steps.write_text("{}\n")
    steps.chmod(0o444)
    locked = not os.access(steps, os.W_OK) or subprocess.run(["chattr", "+i", steps]).returncode == 0
    if not locked:
        pytest.skip("cannot make a file read-only for this user")
    try:
        code, _, err = run(capsys, "reduce", P655, "--recipe", recipe, "--out", out, "--steps-json", steps)
    finally:
        subprocess.run(["chattr", "-i", steps], capture_output=True)
    assert code == 2 and "read-only" in err and out.read_text() == "precious\n"


@pytest.mark.parametrize("fig", ["m.xyz", "missing/m.png"])
def test_4_failing_sweep_keeps_the_existing_out(tmp_path, capsys, fig):
    out = tmp_path / "S.csv"
    out.write_text("precious\n")
    code, _, err = run(capsys, "sweep", "--axis", "normal_stress=8", "--duration", "2", "--jobs", "1",
                       "--out", out, "--map", tmp_path / fig)
    assert code == 2 and one_line(err) and "--map" in err and out.read_text() == "precious\n"


# --- silently wrong results (defects 6, 8, 9, 10) -----------------------------------------------
def test_6_a_ragged_loading_row_is_an_error(tmp_path, capsys):
    loading = tmp_path / "L.csv"
    loading.write_text("duration,velocity\n10,5,3\n")
    code, _, err = run(capsys, "simulate", "--loading", loading, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and "line 2 has 3 fields, the header has 2" in err
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("cell", ["inf", "-inf", "nan"])
def test_8_inf_is_refused_like_nan_naming_row_and_column(tmp_path, capsys, cell):
    table = tmp_path / "t.csv"
    table.write_text(f"time,lp_disp,mu\n0,0,0.6\n1,1,{cell}\n2,2,0.6\n")
    for argv in (["info", table], ["read", table, "--out", tmp_path / "o.csv"],
                 ["fit", "rsf", table, "--stiffness", "1e-3", "--rows", "0:3"]):
        code, _, err = run(capsys, *argv)
        assert code == 2 and one_line(err), err
        assert "line 3 (data row 1), column 3 ('mu')" in err and "t.csv" in err
    assert not (tmp_path / "o.csv").exists()


def test_9_fit_stz_with_parameters_that_never_stick_slip_is_an_error(record, capsys):
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1", "--max-nfev", "5")
    assert code == 2 and one_line(err) and "stick-slip" in err and "5 µm/s" in err


def test_9_unconverged_fits_exit_2_in_both_models(record, tmp_path, capsys):
    out = tmp_path / "best.json"
    code, _, err = run(capsys, "fit", "stz", record, "--vary", "mu2", "--params", "table1-r0x10", "--max-nfev", "1",
                       "--out", out)
    assert code == 2 and one_line(err) and "did not converge after" in err and "--max-nfev" in err
    assert not out.exists()
    step = tmp_path / "step.csv"
    t = [0.1 * i for i in range(200)]
    v = [1.0 if ti < 10 else 10.0 for ti in t]
    lp = [sum(v[1:i + 1]) * 0.1 for i in range(200)]
    mu = [0.6 + (0.003 if ti >= 10 else 0.0) for ti in t]
    pd.DataFrame({"time": t, "lp_disp": lp, "mu": mu}).to_csv(step, index=False)
    code, _, err = run(capsys, "fit", "rsf", step, "--stiffness", "1e-3", "--rows", "0:200", "--max-nfev", "1")
    assert code == 2 and "did not converge after" in err and "--max-nfev" in err


@pytest.mark.parametrize("model", [["stz", "--vary", "mu2"], ["rsf", "--stiffness", "1e-3", "--rows", "0:10"]])
@pytest.mark.parametrize("budget", ["0", "-1"])
def test_9_max_nfev_below_one_is_refused(record, capsys, model, budget):
    code, _, err = run(capsys, "fit", model[0], record, *model[1:], "--max-nfev", budget)
    assert code == 2 and one_line(err) and f"--max-nfev {budget}" in err


def test_10_a_run_that_never_yielded_is_not_steady_sliding():
    """2 s at 5 µm/s: the plastic rate is still 0 (friction loading elastically); 200 s slides steadily."""
    short = sweep.run_point(sweep.SweepPoint("table1", (), 8.0, 5.0, 2.0))
    long = sweep.run_point(sweep.SweepPoint("table1", (), 8.0, 5.0, 200.0))
    assert short["regime"] == "not-yielded" and short["rate_ratio_end"] < 1e-3
    assert long["regime"] == "steady" and long["rate_ratio_end"] == pytest.approx(1.0, rel=1e-3)


# --- tracebacks ----------------------------------------------------------------------------
@pytest.mark.parametrize("argv, says", [
    (["simulate", "--duration", "1e308"], "--duration 1e+308 s: too large"),
    (["simulate", "--duration", "1e12"], "fit in the available memory"),
    (["simulate", "--velocity", "-5"], "--velocity -5 µm/s: must be >= 0 µm/s"),
])
def test_huge_or_unphysical_runs_are_refused_before_work(tmp_path, capsys, argv, says):
    code, _, err = run(capsys, *argv, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and says in err, err


@pytest.mark.parametrize("row, says", [("1e308,5", "duration 1e+308 s: too large"),
                                       ("10,-5", "velocity -5 µm/s: must be >= 0 µm/s"),
                                       ("10,nan", "line 2 (segment 1), velocity nan: must be a finite number of µm/s")])
def test_loading_file_values_in_lab_units(tmp_path, capsys, row, says):
    loading = tmp_path / "L.csv"
    loading.write_text(f"duration,velocity\n{row}\n")
    code, _, err = run(capsys, "simulate", "--loading", loading)
    assert code == 2 and one_line(err) and says in err and "m/s " not in err and "np.float64" not in err


# --- confusing messages ---------------------------------------------------------------------------
def test_a_directory_input_is_named_a_directory(tmp_path, capsys):
    for argv in (["info", tmp_path], ["simulate", "--loading", tmp_path], ["reduce", P655, "--recipe", tmp_path,
                                                                         "--out", tmp_path / "o.csv"]):
        code, _, err = run(capsys, *argv)
        assert code == 2 and "is a directory, expected a file" in err and "no such file" not in err


@pytest.mark.parametrize("window", [["--rows", "500:100"], ["--time", "50:10"]])
def test_reversed_window_is_named_reversed(record, capsys, window):
    code, _, err = run(capsys, "fit", "rsf", record, "--stiffness", "1e-3", *window)
    assert code == 2 and f"{window[0]} {window[1]}: the range is reversed" in err


def test_axis_messages_name_axis(tmp_path, capsys):
    code, _, err = run(capsys, "sweep", "--axis", "normal_stress", "--out", tmp_path / "s.csv")
    assert code == 2 and "--axis 'normal_stress': expected NAME=VALUE" in err and "--param" not in err
    code, _, err = run(capsys, "sweep", "--axis", "normal_stress=4", "--axis", "normal_stress=8",
                       "--out", tmp_path / "s.csv")
    assert code == 2 and "--axis normal_stress is given twice" in err


def test_bad_recipe_number_names_recipe_step_and_parameter(tmp_path, capsys):
    recipe = tmp_path / "r.toml"
    recipe.write_text('[[steps]]\nstep = "friction"\nshear = "vert_load"\nnormal = "hor_load"\n'
                      '[[steps]]\nstep = "gain"\ncolumn = "vert_load"\ngain = [1, 2]\n')
    code, _, err = run(capsys, "reduce", P655, "--recipe", recipe, "--out", tmp_path / "o.csv")
    assert code == 2 and one_line(err) and f"{recipe}: step 2" in err and "gain = [1, 2] must be a finite number" in err


def test_piping_into_head_exits_quietly(tmp_path):
    cmd = f"set -o pipefail; {sys.executable} -m stzlab simulate --duration 100 --dt 0.001 | head -n 2"
    res = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": ROOT})
    assert res.returncode == 0 and res.stdout.startswith("time,") and res.stderr == ""


# --- the output policy ---------------------------------------------------------------------------
def test_a_replaced_file_keeps_its_mode(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    out.chmod(0o640)
    writers.write(pd.DataFrame({"time": [0.0, 1.0]}), out)
    assert out.stat().st_mode & 0o777 == 0o640 and out.read_text().startswith("time")


def test_a_symlinked_output_is_written_through(tmp_path):
    target, link = tmp_path / "data.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target)
    writers.write(pd.DataFrame({"time": [0.0]}), link)
    assert link.is_symlink() and target.read_text().startswith("time")


def test_staged_writes_appear_together_or_not_at_all(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    with pytest.raises(RuntimeError):
        with writers.staged():
            writers.write_text("new a", a)
            writers.write_text("new b", b)
            assert a.read_text() == "old a" and not b.exists()  # held until the block ends
            raise RuntimeError("late failure")
    assert a.read_text() == "old a" and not b.exists() and sorted(os.listdir(tmp_path)) == ["a.txt"]
    with writers.staged():
        writers.write_text("new a", a)
        writers.write_text("new b", b)
    assert a.read_text() == "new a" and b.read_text() == "new b" and sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, -signal.SIGTERM), (signal.SIGINT, -signal.SIGINT)])
def test_a_signal_during_a_write_removes_the_temporary_file(tmp_path, sig, status):
    out = tmp_path / "out.csv"
    out.write_text("precious\n")
    script = textwrap.dedent(f"""
        import time
        from stzlab.data import writers
        with writers.atomic_output({str(out)!r}) as tmp:
            open(tmp, "w").write("partial")
            print("ready", flush=True)
            time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert proc.stdout.readline().strip() == "ready"
    assert len(os.listdir(tmp_path)) == 2  # the target and the temporary file
    proc.send_signal(sig)
    deadline = time.time() + 20
    while proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.wait(5) == status
    assert os.listdir(tmp_path) == ["out.csv"] and out.read_text() == "precious\n"
