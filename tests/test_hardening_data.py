"""Silently wrong results and unclear errors of issue 21, one test per defect: recipes that
wrote broken tables, loadings and stresses in SI given where lab units are expected, time
columns the detector could not read, raw Python errors from the API, a calibration log
mixed from two searches, invented velocity steps. Each test states the truth it checks
(what the table must hold, what the record contains) independently of stzlab's output."""

import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest

from stzlab import loading as L
from stzlab.data import reduce
from stzlab.errors import StzlabError


# ----------------------------------------------------------------------------- recipes
def table(n=10):
    t = pd.DataFrame({"time": np.arange(1.0, n + 1), "counts": np.arange(n) * 2.0 + 100.0,
                      "load": np.linspace(0.0, 9.0, n)})
    t.attrs = {"units": {"time": "s", "counts": "bits", "load": "MPa"}}
    return t


@pytest.mark.parametrize("step, says", [
    ({"step": "rename", "columns": {"counts": "time"}}, "two columns named ['time']"),
    ({"step": "gain", "column": "counts", "gain": 2.0, "to": "time"}, "to='time' is already a column"),
    ({"step": "math", "column": "counts", "op": "/", "value": 0.0}, "gives inf in 10 row(s)"),
    ({"step": "math", "column": "counts", "op": "*", "value": 1e308}, "overflow"),
    ({"step": "gain", "column": "counts", "gain": 1e307}, "gives inf in 10 row(s)"),
    ({"step": "running_slope", "x": "time", "y": "counts", "to": "s", "window": 1}, "single row"),
    ({"step": "smooth", "column": "counts", "window": 0}, "single row"),
    ({"step": "delete_rows", "start": 0, "stop": -1}, "nothing would be left"),
])
def test_recipe_steps_that_would_write_a_broken_table_are_refused(step, says):
    """Each of these made a table with two 'time' columns, a time that is not time, -inf,
    an all-NaN slope, no rows or an unsmoothed column, and the recipe exited 0."""
    with pytest.raises(StzlabError, match=r"step 1: ") as err:
        reduce.apply(table(), [step])
    assert says in str(err.value) and step["step"] in str(err.value)


def test_recipe_steps_next_to_the_refused_ones_still_work():
    """The legitimate neighbours of the refused cases: renaming onto a freed name, a
    division by a non-zero constant, a 3-row smooth."""
    out = reduce.apply(table(), [{"step": "rename", "columns": {"time": "t", "counts": "time"}},
                                 {"step": "math", "column": "load", "op": "/", "value": 2.0},
                                 {"step": "smooth", "column": "time", "window": 3}])
    np.testing.assert_allclose(out["load"], np.linspace(0.0, 9.0, 10) / 2)
    np.testing.assert_allclose(out["time"][1:-1], (np.arange(10) * 2.0 + 100.0)[1:-1])  # a line is its own mean


def test_rfile_division_by_constant_zero_is_refused_like_the_recipe(tmp_path):
    """The r-file route refuses the same constant division (a warning naming the line, the
    command not run), so replaying its recipe cannot differ."""
    from stzlab.data import xlook

    csv = tmp_path / "d.csv"
    table().to_csv(csv, index=False)
    rfile = tmp_path / "r"
    rfile.write_text("begin\nmath 1 / 0 = 4 bad .\nend\n")
    from stzlab import data

    r = xlook.run(data.read(csv), rfile)
    assert any("line 2" in w and "gives inf" in w for w in r.warnings), r.warnings
    assert not any(np.isinf(r.table[c]).any() for c in r.table.columns)


# ---------------------------------------------------------------------- loading, simulate
@pytest.mark.parametrize("kwargs, says", [
    (dict(velocity=5e-6, normal_stress=8e6, duration=10.0), "8e+06 MPa is outside the plausible"),
    (dict(velocity=5e-6, normal_stress=8.0, duration=10.0), "5e-06 µm/s is outside the plausible"),
    (dict(velocity=1e9, normal_stress=8.0, duration=10.0), "1e+09 µm/s is outside the plausible"),
])
def test_constant_rate_in_si_units_is_refused(kwargs, says):
    """5e-6 m/s and 8e6 Pa are a lab's 5 µm/s and 8 MPa given in SI: the constructor takes
    µm/s and MPa and must say so rather than run a 8-TPa experiment."""
    with pytest.raises(StzlabError, match="µm/s and MPa") as err:
        L.constant_rate(**kwargs)
    assert says in str(err.value)


def test_lab_loadings_and_holds_still_pass():
    load = L.slide_hold_slide(velocity=10.0, slide=5.0, holds=[3.0], normal_stress=25.0)
    assert [s.velocity for s in load.segments] == pytest.approx([10.0, 0.0, 10.0])  # µm/s


@pytest.mark.parametrize("args, says", [
    (["--normal-stress", "1e300"], "--normal-stress 1e+300 MPa is outside the plausible 0.01-2000 MPa"),
    (["--velocity", "1e9"], "--velocity 1e+09 µm/s is outside the plausible"),
])
def test_simulate_refuses_absurd_loadings_before_running(tmp_path, args, says):
    """--normal-stress 1e300 wrote shear stresses of 1e299 MPa with exit 0; --velocity 1e9
    ended in a bare 'step size became too small'."""
    out = tmp_path / "o.csv"
    r = subprocess.run([sys.executable, "-m", "stzlab", "simulate", *args, "--duration", "5", "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


# --------------------------------------------------------------------------- detect API
def sawtooth(n_events=5, period=10.0, drop=0.5, dt=1e-3):
    """Stick-slip saw-tooth with known onsets: load at drop/period MPa/s from 4.5 MPa, drop
    ``drop`` MPa in 3 ms at t = period, 2 period, ... (normal stress 8 MPa)."""
    t = np.arange(0.0, period * (n_events + 0.5), dt)
    phase = np.mod(t, period)
    tau = 4.5 + drop * phase / period
    falling = phase < 3e-3
    tau[falling & (t > 1)] = 4.5 + drop * (1 - phase[falling & (t > 1)] / 3e-3)
    rng = np.random.default_rng(0)
    return pd.DataFrame({"time": t, "shear_stress": tau + rng.normal(0, 1e-3, t.size),
                         "normal_stress": 8.0 + rng.normal(0, 1e-3, t.size)})


@pytest.mark.parametrize("kind", ["timedelta", "datetime"])
def test_detect_reads_timedelta_and_datetime_time_as_seconds(kind):
    """pandas turned both into nanoseconds, so no event passed the thresholds in seconds."""
    from stzlab.events import detect

    rec = sawtooth()
    delta = pd.to_timedelta(rec["time"], unit="s")
    rec["time"] = delta if kind == "timedelta" else pd.Timestamp("2021-03-04 05:06:07") + delta
    cat = detect(rec)
    np.testing.assert_allclose(cat["t_onset"], [10.0, 20.0, 30.0, 40.0, 50.0], atol=0.01)


def test_detect_warns_about_stresses_in_pa():
    """The same record in Pa: the drops are 'MPa' drops of 5e5; detect must say so, as
    ``stzlab read`` and ``stzlab events`` do above 2000 MPa."""
    from stzlab.events import detect

    rec = sawtooth()
    rec[["shear_stress", "normal_stress"]] *= 1e6
    with pytest.warns(UserWarning) as caught:
        cat = detect(rec)
    said = [str(w.message) for w in caught]
    for name in ("shear_stress", "normal_stress"):
        assert any(name in w and "outside the plausible" in w for w in said)
        assert any(name in w for w in cat.attrs["warnings"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        detect(sawtooth())  # in MPa: no warning


# ------------------------------------------------------------------------ calibration log
def test_calibration_log_resume_checks_every_record(tmp_path, capsys):
    """The header of one targets file's log followed by the records of another's resumed
    and reported their scores as this search's (1 of 1 claims met, truth 0 of 1)."""
    from stzlab.cli import main

    base = ["--vary", "r0", "--range", "r0=1e-3:5e-3:log", "--n-global", "1", "--n-local", "0", "--jobs", "1"]
    logs = {}
    for name, least in (("met", 0), ("unmet", 1000)):
        targets = tmp_path / f"{name}.toml"
        targets.write_text(f"[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin={least}\n")
        logs[name] = tmp_path / f"{name}.jsonl"
        assert main(["calibrate", str(targets), *base, "--log", str(logs[name])]) == 0
    met, unmet = (logs[k].read_text().splitlines(keepends=True) for k in ("met", "unmet"))
    mixed = tmp_path / "mixed.jsonl"
    mixed.write_text(unmet[0] + "".join(met[1:]))
    before = mixed.read_bytes()
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "unmet.toml"), *base, "--log", str(mixed)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(mixed) in err[0] and "line 2" in err[0] and "another search" in err[0]
    assert mixed.read_bytes() == before
    # the unmet search's own log still resumes, with nothing re-evaluated
    n = len(unmet)
    assert main(["calibrate", str(tmp_path / "unmet.toml"), *base, "--log", str(logs["unmet"])]) == 0
    assert sum('"kind": "eval"' in line for line in logs["unmet"].read_text().splitlines()) == \
        sum('"kind": "eval"' in line for line in unmet) and n <= len(logs["unmet"].read_text().splitlines())


# ------------------------------------------------------------------------ API errors
def _misuse(case, tmp_path):
    from stzlab import data, events

    rec = sawtooth(n_events=2)
    return {"summarize a record": lambda: events.summarize(rec),
            "write a list": lambda: data.write([1, 2], tmp_path / "x.csv"),
            "a string threshold": lambda: events.detect(rec, min_drop="0.1"),
            "a number as path": lambda: data.read(3)}[case]


@pytest.mark.parametrize("case, says", [
    ("summarize a record", "needs an event catalogue.*run stzlab.events.detect"),
    ("write a list", "needs a pandas DataFrame, got list"),
    ("a string threshold", "min_drop = '0.1': must be a number"),
    ("a number as path", "must be a file name"),
])
def test_api_misuse_raises_stzlab_errors_that_say_what_was_expected(tmp_path, case, says):
    """These raised raw KeyError, AttributeError and TypeError."""
    with pytest.raises(StzlabError, match=says):
        _misuse(case, tmp_path)()
    assert not (tmp_path / "x.csv").exists()


def test_read_takes_a_bytes_path(tmp_path):
    """read(b"path") raised pandas' TypeError; bytes are a path, as for open()."""
    from stzlab import data

    rec = sawtooth(n_events=2).iloc[:50]
    path = tmp_path / "r.csv"
    rec.to_csv(path, index=False)
    back = data.read(str(path).encode())
    np.testing.assert_allclose(back["shear_stress"], rec["shear_stress"], rtol=1e-9)


def test_a_failed_simulation_says_what_was_asked_and_what_to_try():
    """The solver's bare reason did not say which run failed or what to change."""
    from stzlab import simulate
    from stzlab.model.params import load_params

    res = simulate(load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0),
                   max_steps=50)
    with pytest.raises(StzlabError) as err:
        res.raise_for_status()
    said = str(err.value)
    assert "of the 100 s asked (velocity 5 µm/s, normal stress 8 MPa)" in said
    assert "maximum number of steps" in said and "shorten it or split it" in said


def test_calibrate_refuses_targets_whose_runs_are_in_si_units(tmp_path, capsys):
    """[runs] normal_stress = [8e6] (Pa) ran a search in which every run failed and reported
    '0 of 1 claims' as a result."""
    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8e6]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    assert main(["calibrate", str(targets), "--vary", "r0", "--n-global", "1", "--n-local", "0", "--jobs", "1",
                 "--log", str(log)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[runs] normal_stress 8e+06 MPa is outside the plausible" in err[0]
    assert not log.exists()


@pytest.mark.parametrize("vary, says", [("mu0_law", "--vary mu0_law: not numeric (a switch: eq3 or constant)"),
                                        ("r0,nosuch", "--vary nosuch: not an STZ parameter")])
def test_calibrate_refuses_non_numeric_or_unknown_vary_names_up_front(tmp_path, capsys, vary, says):
    """--vary mu0_law ran the whole search and then said 'no parameter set was valid'."""
    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    assert main(["calibrate", str(targets), "--vary", vary, "--n-global", "1", "--n-local", "0",
                 "--jobs", "1", "--log", str(log)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]
    assert not log.exists()  # refused before any evaluation


# ------------------------------------------------------------------------------ overflow
def test_a_huge_number_in_a_file_is_named_by_line_and_column(tmp_path):
    """A time of 1e308 in the last row ended `stzlab events` with 'a number in the input is
    too large to compute with', naming neither the column nor the row."""
    rec = sawtooth(n_events=2)
    path = tmp_path / "rec.csv"
    rec.to_csv(path, index=False)
    with open(path, "a") as fh:
        fh.write("1e308,4.6,8.0\n")
    r = subprocess.run([sys.executable, "-m", "stzlab", "events", str(path)], capture_output=True, text=True,
                       timeout=120)
    n = len(rec)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert f"line {n + 2} (data row {n}), column 1 ('time')" in r.stderr and "1e+308" in r.stderr


def test_detect_names_the_row_and_column_of_a_huge_number():
    from stzlab.events import detect

    rec = sawtooth(n_events=2)
    rec.loc[len(rec)] = [1e308, 4.6, 8.0]
    with pytest.raises(StzlabError, match=rf"row {len(rec) - 1}, column 'time': 1e\+308 is too large"):
        detect(rec)


# ------------------------------------------------------------------------------- fit rsf
def constant_rate_record(v=5.0, n=4000, dt=0.01):
    """A constant-rate window: lp_disp = v t exactly (no step), friction noise only."""
    t = np.arange(n) * dt
    return pd.DataFrame({"time": t, "lp_disp": v * t,
                         "mu": 0.6 + np.random.default_rng(2).normal(0, 2e-4, n)})


@pytest.mark.parametrize("given", [[1.0, 2.0, 3.0, 4.0, 5.0], [5.0, 50.0]])
def test_fit_rsf_refuses_velocities_the_record_does_not_show(tmp_path, given):
    """On a constant-rate window --velocities invented steps and fitted them, exit 0."""
    path = tmp_path / "flat.csv"
    constant_rate_record().to_csv(path, index=False)
    r = subprocess.run([sys.executable, "-m", "stzlab", "fit", "rsf", str(path), "--rows", "0:4000",
                        "--stiffness", "0.01", "--velocities", ",".join(map(str, given))],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "do not match the record" in r.stderr and "moves at 5 µm/s" in r.stderr
    assert "no velocity step" in r.stderr


def test_given_velocities_of_a_real_step_are_accepted_and_wrong_ones_refused():
    """The record steps 2 -> 20 µm/s at t = 10 s: nominal 2.2, 22 pass (10 %), 2, 200 do not."""
    from stzlab.errors import FitError
    from stzlab.fitting import steps

    t = np.arange(0.0, 30.0, 0.02)
    lp = np.where(t < 10.0, 2.0 * t, 20.0 + 20.0 * (t - 10.0))
    rec = pd.DataFrame({"time": t, "lp_disp": lp, "mu": 0.6 + 0 * t})
    w = steps.window_from_table(rec, rows=(0, len(t)), velocities=[2.2, 22.0])
    assert w.change_times[0] == pytest.approx(10.0, abs=0.05)
    with pytest.raises(FitError, match="piece 2 .* moves at 20 µm/s, not 200"):
        steps.window_from_table(rec, rows=(0, len(t)), velocities=[2.0, 200.0])


def test_a_fit_the_data_do_not_determine_is_flagged(tmp_path):
    """A step in lp_disp with no friction response at all: a, b and Dc are not determined
    (their errors exceed their values), and the fit must say so instead of passing quietly."""
    t = np.linspace(0.0, 30.0, 601)
    lp = np.where(t < 5.0, 2.0 * t, 10.0 + 20.0 * (t - 5.0))
    rec = pd.DataFrame({"time": t, "lp_disp": lp, "mu": 0.62 + np.random.default_rng(1).normal(0, 2e-4, t.size)})
    path = tmp_path / "noresponse.csv"
    rec.to_csv(path, index=False)
    r = subprocess.run([sys.executable, "-m", "stzlab", "fit", "rsf", str(path), "--rows", "0:601",
                        "--stiffness", "0.002"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "warning:" in r.stderr
    assert "the data do not determine it" in r.stderr or "uncertainties not available" in r.stderr
    assert "[[Doubts]]" in r.stdout or "[[Uncertainties]]" in r.stdout


def test_a_well_determined_fit_has_no_doubts():
    """Data of the aging law with known a, b, Dc (tests/test_fit.py's synthetic record):
    the recovered values have small errors, so nothing is flagged."""
    from tests.fitting.test_rsf_fit import synthetic

    from stzlab.fitting import rsf, steps

    df = synthetic("aging")
    res = rsf.fit_rsf([steps.window_from_table(df, rows=(0, len(df)))], law="aging", stiffness=2e-3)
    assert res.success and res.doubts() == [] and "[[Doubts]]" not in res.report()


def test_a_log_of_the_version_before_record_ids_still_resumes(tmp_path):
    """Logs written before records carried the header's id (version 2) resume as before."""
    import json

    from stzlab.cli import main

    targets = tmp_path / "t.toml"
    targets.write_text("[runs]\nnormal_stress=[8]\nduration=30\n[[target]]\nquantity='n_events'\nmin=1\n")
    log = tmp_path / "log.jsonl"
    argv = ["calibrate", str(targets), "--vary", "r0", "--range", "r0=1e-3:5e-3:log", "--n-global", "1",
            "--n-local", "0", "--jobs", "1", "--log", str(log)]
    assert main(argv) == 0
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    recs[0].update(version=2)
    recs[0].pop("id")
    legacy = [{k: v for k, v in r.items() if k != "log"} for r in recs]
    log.write_text("".join(json.dumps(r) + "\n" for r in legacy))
    n_eval = sum(r["kind"] == "eval" for r in legacy)
    assert main(argv) == 0
    assert sum(json.loads(line)["kind"] == "eval" for line in log.read_text().splitlines()) == n_eval


def test_a_step_size_failure_says_how_fine_float64_is_there():
    """'step size became too small' alone did not say that a long run outgrows float64's
    time resolution (10 ulp of t: 10 x 2**-33 = 1.2e-9 s at t = 1e6 s, in [2**19, 2**20))."""
    import dataclasses

    from stzlab import simulate
    from stzlab.model.params import load_params

    res = simulate(load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0))
    failed = dataclasses.replace(res, t=np.array([0.0, 1e6]), status=-2,
                                 message="segment 0 (t=0-1e+07 s): step size became too small (below 10 ulp of t)")
    with pytest.raises(StzlabError, match=r"at t=1e\+06 s float64 resolves steps of 1\.2e-09 s.*split the run"):
        failed.raise_for_status()
