"""Ctrl-C and SIGTERM into every long command (issue 21): the command exits 130 (SIGINT) or
143 (SIGTERM), prints no traceback, does not crash (no negative status: no signal 11),
leaves no process behind (pool workers, notebook kernels) and leaves every file that
existed as it was, with no partial output or temporary file beside it.

Each run is a real ``python -m stzlab`` process in its own session, tagged by an
environment variable so that its descendants can be found in /proc whoever their parent
is now (an orphan is re-parented to PID 1). Signals go in at several moments: during the
imports, and mid-run (after a delay, or once the pool's workers or the notebook kernel
exist). Also here: the tests of the other defects of the same part of issue 21 (reproduce
on bad input and after a failed notebook, internal errors shown as bugs)."""

import hashlib
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time
import uuid

import numpy as np
import pandas as pd
import pytest

from stzlab.cli import main
from stzlab.paper import reproduce

ROOT = str(pathlib.Path(__file__).resolve().parents[2])
TAG = "STZLAB_SIGNAL_TEST"
#: seconds a command may take to exit after the signal (a compiled call finishes first)
EXIT_WITHIN = 45
pytestmark = pytest.mark.skipif(not os.path.isdir("/proc"), reason="finds processes through /proc")


def tagged(tag):
    """PIDs of live processes whose environment carries ``tag`` (zombies excluded)."""
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/environ", "rb") as fh:
                if f"{TAG}={tag}".encode() not in fh.read():
                    continue
            with open(f"/proc/{pid}/stat", "rb") as fh:
                if fh.read().rsplit(b")", 1)[1].split()[0] == b"Z":
                    continue
        except OSError:
            continue
        found.append(int(pid))
    return found


def snapshot(directory):
    """{relative path: sha256} of every file under ``directory``."""
    d = pathlib.Path(directory)
    return {
        str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.rglob("*")) if p.is_file()
    }


def interrupt(args, sig, cwd, when, group=False):
    """Run ``stzlab args`` in ``cwd``, send ``sig`` when ``when(tag)`` is true (a number:
    after that many seconds), to the process or its whole group (``group``: a Ctrl-C at a
    terminal). Returns (status, stderr, processes of the run still alive 3 s later)."""
    tag = uuid.uuid4().hex
    env = {**os.environ, "PYTHONPATH": ROOT, TAG: tag}
    proc = subprocess.Popen(
        [sys.executable, "-m", "stzlab", *map(str, args)],
        cwd=cwd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        _wait(when, tag, proc)
        os.killpg(proc.pid, sig) if group else proc.send_signal(sig)
        _, err = proc.communicate(timeout=EXIT_WITHIN)
        deadline = time.time() + 3
        while tagged(tag) and time.time() < deadline:
            time.sleep(0.1)
        return proc.returncode, err.decode(errors="replace"), tagged(tag)
    finally:
        for pid in [proc.pid, *tagged(tag)]:  # never leave a run behind, even on failure
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        proc.wait()


def _wait(when, tag, proc):
    if not callable(when):
        time.sleep(when)
        return
    deadline = time.time() + 60
    while not when(tag) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the command ended before the signal could be sent"


def processes(n):
    """``when``: once the run has ``n`` processes (the command and its workers or kernel)."""
    return lambda tag: len(tagged(tag)) >= n


def check(result, sig, before, after, new=()):
    status, err, left = result
    assert status == 128 + sig, f"exit status {status}, expected {128 + sig}; stderr:\n{err}"
    assert "Traceback" not in err and "Fatal Python error" not in err, err
    assert len(err.strip().splitlines()) <= 2, err
    assert not left, f"processes left behind: {left}"
    assert {k: v for k, v in after.items() if k not in new} == before, "a file changed, appeared or went"


@pytest.fixture
def work(tmp_path):
    """A directory holding an earlier output and a loading file, as a user's would."""
    (tmp_path / "out.csv").write_text("precious earlier result\n")
    return tmp_path


#: one loading segment whose compiled integration takes a few seconds (a signal waits for it)
SIMULATE = ["simulate", "--params", "table1-r0x10", "--duration", "4000", "--out", "out.csv"]
SWEEP = [
    "sweep",
    "--axis",
    "normal_stress=4,6,8,10",
    "--duration",
    "30000",
    "--params",
    "table1-r0x10",
    "--jobs",
    "2",
    "--out",
    "out.csv",
]


# ---------------------------------------------------------------- fast: the default run
@pytest.mark.parametrize(
    "sig, when",
    [(signal.SIGINT, 0.4), (signal.SIGINT, 3.0), (signal.SIGTERM, 2.0)],
    ids=["int-import", "int-run", "term-run"],
)
def test_simulate(work, sig, when):
    before = snapshot(work)
    check(interrupt(SIMULATE, sig, work, when), sig, before, snapshot(work))


def test_sweep_workers_die_with_the_parent(work):
    """SIGTERM to the parent of a 2-worker pool: the workers go too (they were orphaned)."""
    before = snapshot(work)
    check(interrupt(SWEEP, signal.SIGTERM, work, processes(3)), signal.SIGTERM, before, snapshot(work))


def test_a_ctrl_c_pending_while_compiled_code_runs_does_not_crash(tmp_path):
    """Through the Python API: SIGINT arrives while the compiled integrator runs; it used to
    be raised inside numba's conversion of the result and end the process with signal 11.
    Now it is a KeyboardInterrupt once the call has returned."""
    script = textwrap.dedent("""
        import sys
        import stzlab
        p = stzlab.load_params("table1-r0x10")
        stzlab.simulate(p, stzlab.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0))  # compiled
        print("ready", flush=True)
        try:
            stzlab.simulate(p, stzlab.constant_rate(velocity=5.0, normal_stress=8.0, duration=4000.0))
        except KeyboardInterrupt:
            print("interrupted", flush=True)
    """)
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": ROOT},
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.1)  # inside the one long compiled call (~1 s)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=EXIT_WITHIN)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0 and out.strip() == "interrupted", (proc.returncode, err)


# ------------------------------------------- every command (one case each in the default run), more moments
@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A 4-million-row stick-slip record (7 s cycles, 0.5 MPa drops): events takes seconds."""
    path = tmp_path_factory.mktemp("record") / "record.parquet"
    n = 4_000_000
    t = np.arange(n) * 1e-3
    tau = 5 + 0.5 * (t % 7.0) / 7.0 + np.random.default_rng(1).normal(0, 0.002, n)
    pd.DataFrame({"time": t, "shear_stress": tau, "normal_stress": np.full(n, 8.0)}).to_parquet(path)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("when", [1.2, 4.0])
def test_simulate_at_more_moments(work, sig, when):
    before = snapshot(work)
    check(interrupt(SIMULATE, sig, work, when), sig, before, snapshot(work))


@pytest.mark.parametrize("sig", [pytest.param(signal.SIGINT, marks=pytest.mark.slow), signal.SIGTERM])
def test_events(work, record, sig):
    # small chunks: the run streams for ~10 s, so a signal at 3 s lands mid-run on a quiet machine too
    args = ["events", record, "--out", "out.csv", "--chunk-rows", "10000", "--workers", "1"]
    for when in (0.5, 3.0):
        before = snapshot(work)
        check(interrupt(args, sig, work, when), sig, before, snapshot(work))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sweep_at_import_and_with_workers(work, sig):
    for when in (0.5, processes(3)):
        before = snapshot(work)
        check(interrupt(SWEEP, sig, work, when), sig, before, snapshot(work))


@pytest.mark.slow
def test_ctrl_c_at_a_terminal_reaches_the_workers_too(work):
    """A terminal's Ctrl-C goes to the whole process group: the workers ignore it (no
    traceback from each of them) and the parent stops them."""
    before = snapshot(work)
    check(interrupt(SWEEP, signal.SIGINT, work, processes(3), group=True), signal.SIGINT, before, snapshot(work))


@pytest.mark.slow
def test_workers_die_even_when_the_parent_is_killed(work):
    """SIGKILL cannot be handled: the workers notice their parent's death themselves."""
    status, _, left = interrupt(SWEEP, signal.SIGKILL, work, processes(3))
    assert status == -signal.SIGKILL and not left, left


TARGETS = '[runs]\nnormal_stress = [4.0, 8.0]\nduration = 20000.0\n[[target]]\nquantity = "n_events"\nmin = 1\n'


@pytest.mark.parametrize(
    "jobs, sig",
    [
        (2, signal.SIGTERM),
        pytest.param(1, signal.SIGINT, marks=pytest.mark.slow),
        pytest.param(1, signal.SIGTERM, marks=pytest.mark.slow),
        pytest.param(2, signal.SIGINT, marks=pytest.mark.slow),
    ],
)
def test_calibrate(work, jobs, sig):
    (work / "targets.toml").write_text(TARGETS)
    args = [
        "calibrate",
        "targets.toml",
        "--params",
        "table1-r0x10",
        "--vary",
        "mu2",
        "--n-global",
        "64",
        "--n-local",
        "0",
        "--starts",
        "1",
        "--jobs",
        jobs,
        "--no-screen",
        "--log",
        "calib.jsonl",
        "--out",
        "out.json",
    ]
    (work / "out.json").write_text('{"precious": 1}\n')
    when = processes(3) if jobs > 1 else 4.0
    before = snapshot(work)
    # the log is the run's own resumable record, appended as sets are evaluated
    check(interrupt(args, sig, work, when), sig, before, snapshot(work), new={"calib.jsonl"})


@pytest.fixture
def reports(tmp_path):
    """An output directory with an earlier good fig2 report and index."""
    out = tmp_path / "reports"
    (out / "figures").mkdir(parents=True)
    (out / "logs").mkdir()
    for name in (
        "fig2_velocity_step.html",
        "index.html",
        "index.json",
        "figures/fig2_a.png",
        "logs/fig2_velocity_step.ipynb",
    ):
        (out / name).write_text(f"earlier good {name}\n")
    return out


@pytest.mark.parametrize("sig", [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)])
def test_reproduce(tmp_path, reports, sig):
    args = ["reproduce", "--quick", "--only", "fig2", "--out", reports]
    for when in (0.5, processes(2)):  # during the imports; with the notebook's kernel running
        before = snapshot(tmp_path)
        check(interrupt(args, sig, tmp_path, when), sig, before, snapshot(tmp_path))


# ---------------------------------------------------------------- the other defects of this part
def _run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--set", "nosuch=1"], "unknown notebook parameter(s) nosuch"),
        (["--set", "preset=nosuchpreset"], "--set preset=nosuchpreset: no preset or file 'nosuchpreset'"),
        (["--notebooks", "{empty}"], "no notebook fig2_velocity_step.py"),
        (["--only", ","], "--only names no report"),
        (["--only", ""], "--only names no report"),
        (["--only", "nosuchfig"], "unknown report 'nosuchfig'"),
    ],
    ids=["set-unknown", "set-preset", "empty-notebooks", "only-comma", "only-empty", "only-unknown"],
)
def test_reproduce_bad_input_is_one_line_before_any_work(capsys, tmp_path, extra, message):
    (tmp_path / "empty").mkdir()
    out = tmp_path / "reports"
    extra = [e.replace("{empty}", str(tmp_path / "empty")) for e in extra]
    code, err = _run(capsys, "reproduce", "--quick", "--only", "fig2", *extra, "--out", out)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not out.exists()  # no work, no output


def _notebook(path, source):
    path.write_text(
        f'# %% tags=["parameters"]\nquick = False\nfigures_dir = None\n\n# %%\n{source}\n', encoding="utf-8"
    )


def test_a_failed_reproduce_replaces_no_earlier_report(reports, tmp_path, monkeypatch):
    """fig2 fails inside its kernel after work has started; fig3 runs. The earlier fig2
    report and both index files stay as they were; the failed run is kept beside them."""
    nb = tmp_path / "nb"
    nb.mkdir()
    _notebook(nb / "fig2_velocity_step.py", "raise RuntimeError('deliberate failure')")
    _notebook(nb / "fig3_slide_hold_slide.py", "print('fine')")
    monkeypatch.setattr(reproduce, "NOTEBOOKS", {"fig2": "fig2_velocity_step", "fig3": "fig3_slide_hold_slide"})
    before = snapshot(reports)
    outcomes = reproduce.build(reports, nb_dir=nb)
    assert [o.status for o in outcomes] == ["error", "ok"]
    after = snapshot(reports)
    assert {k: after[k] for k in before} == before
    (failed,) = [p for p in reports.iterdir() if p.name.startswith("failed-")]
    index = json.loads((failed / "index.json").read_text())
    assert [r["status"] for r in index["reports"]] == ["error", "ok"]
    assert "deliberate failure" in (failed / "index.html").read_text()
    assert set(after) - set(before) == {f"{failed.name}/{f}" for f in snapshot(failed)}


def test_a_successful_reproduce_replaces_the_earlier_reports(reports, tmp_path, monkeypatch):
    nb = tmp_path / "nb"
    nb.mkdir()
    _notebook(nb / "fig2_velocity_step.py", "print('fine')")
    monkeypatch.setattr(reproduce, "NOTEBOOKS", {"fig2": "fig2_velocity_step"})
    (o,) = reproduce.build(reports, nb_dir=nb)
    assert o.status == "ok"
    assert "earlier good" not in (reports / "fig2_velocity_step.html").read_text()
    assert json.loads((reports / "index.json").read_text())["reports"][0]["status"] == "ok"
    assert (reports / "figures" / "fig2_a.png").read_text() == "earlier good figures/fig2_a.png\n"  # not this run's
    assert not [p for p in reports.iterdir() if p.name.startswith((".stzlab", "failed-"))]


def test_an_internal_error_is_a_bug_with_its_traceback_not_bad_input(monkeypatch, capsys):
    """A plain ValueError from inside a command is a bug: it propagates (the process shows
    the traceback and exits 1) instead of becoming a one-line 'error' and exit 2."""
    from stzlab.cli import params as params_cmd

    def broken(args):
        raise ValueError("internal inconsistency")

    monkeypatch.setattr(params_cmd, "run", broken)
    with pytest.raises(ValueError, match="internal inconsistency"):
        main(["params", "--list"])
