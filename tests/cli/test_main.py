"""``stzlab.cli.main`` as the process's entry point: the garbage collector is off while the
sub-command's modules are imported, and back on, with those modules' objects frozen out
of later collections, before the sub-command runs. Called in-process (``main(argv)``)
it leaves the collector alone. Fresh interpreters: the collector's state is per process.
"""

import subprocess
import sys

ENTRY = r"""
import gc, sys
from stzlab.cli import main
sys.argv = ["stzlab", "events", "--help"]
try:
    main()
except SystemExit:
    pass
print(gc.isenabled(), gc.get_freeze_count(), "numba" in sys.modules)
"""

IN_PROCESS = r"""
import gc
from stzlab.cli import main
try:
    main(["events", "--help"])
except SystemExit:
    pass
print(gc.isenabled(), gc.get_freeze_count())
"""


def _last_line(code):
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return run.stdout.strip().splitlines()[-1].split()


def test_entry_point_freezes_the_imports_and_turns_the_collector_back_on():
    enabled, frozen, numba = _last_line(ENTRY)
    assert enabled == "True"
    assert numba == "True"  # the events sub-command's modules were imported before the freeze ...
    assert int(frozen) > 50_000  # ... and their objects (numba's, numpy's: tens of thousands) frozen


def test_in_process_call_leaves_the_collector_alone():
    enabled, frozen = _last_line(IN_PROCESS)
    assert (enabled, frozen) == ("True", "0")


BLAS = r"""
import os, sys
from stzlab.cli import main
sys.argv = ["stzlab", sys.argv[1], "--help"]
try:
    main()
except SystemExit:
    pass
print(os.environ.get("OPENBLAS_NUM_THREADS", "unset"))
"""


def _blas_threads(command, env=None):
    run = subprocess.run([sys.executable, "-c", BLAS, command], capture_output=True, text=True, check=True, env=env)
    return run.stdout.strip().splitlines()[-1]


def test_events_runs_one_blas_thread_unless_the_user_says_otherwise():
    """``stzlab events`` runs a scan thread per core; OpenBLAS gets one thread (its
    busy-waiting threads took ~3 % of the command's CPU). Other commands keep OpenBLAS's
    default, and a user's ``OPENBLAS_NUM_THREADS`` is kept."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert _blas_threads("events", env) == "1"
    assert _blas_threads("simulate", env) == "unset"
    assert _blas_threads("events", {**env, "OPENBLAS_NUM_THREADS": "4"}) == "4"


TEARDOWN = r"""
import atexit, os, sys
atexit.register(lambda: os.write(2, b"teardown ran\n"))
from stzlab.cli import main
sys.argv = ["stzlab", *sys.argv[1:]]
sys.exit(main())
"""


def _entry(*argv):
    return subprocess.run([sys.executable, "-c", TEARDOWN, *map(str, argv)], capture_output=True, text=True)


def test_events_ends_without_the_interpreters_teardown_with_its_output_whole(tmp_path):
    """``stzlab events`` (QUICK_EXIT) ends with its status once stdout is flushed; the
    interpreter's teardown (atexit handlers, freeing every object) does not run. Its
    outputs are whole: the JSON parses, the --out file is there. Other commands tear down."""
    import json

    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as papq

    t = np.arange(0, 60, 0.01)
    tau = 5 + 0.05 * (t % 10)  # saw-tooth at 100 Hz: 0.5 MPa drops every 10 s
    record = tmp_path / "r.parquet"
    papq.write_table(pa.table({"time": t, "shear_stress": tau}), record)
    run = _entry("events", record, "--json", "--out", tmp_path / "cat.csv")
    assert run.returncode == 0, run.stderr
    assert "teardown ran" not in run.stderr
    assert json.loads(run.stdout)["summary"]["n_events"] == 5  # drops at 10, 20, ..., 50 s
    assert (tmp_path / "cat.csv").exists()
    bad = _entry("events", tmp_path / "missing.parquet", "--json")
    assert bad.returncode == 2 and "no such file" in bad.stderr and "teardown ran" not in bad.stderr
    other = _entry("params")
    assert other.returncode == 0 and "teardown ran" in other.stderr


def test_a_closed_stdout_drops_the_output_and_the_command_still_runs(tmp_path):
    """``stzlab ... >&-`` (Python sees sys.stdout None): what the command prints is dropped, as
    for ``> /dev/null``; its --out file is written, it exits 0, and no traceback appears."""
    import numpy as np
    import pandas as pd

    t = np.arange(0, 60, 0.01)
    pd.DataFrame({"time": t, "shear_stress": 5 + 0.05 * (t % 10)}).to_csv(tmp_path / "r.csv", index=False)
    code = "import sys; from stzlab.cli import main; sys.exit(main())"
    for args in (["params", "--json"], ["events", str(tmp_path / "r.csv"), "--json", "--out", str(tmp_path / "c.csv")]):
        run = subprocess.run(
            ["sh", "-c", f'"{sys.executable}" -c "{code}" "$@" >&-', "sh", *args], capture_output=True, text=True
        )
        assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr
    assert (tmp_path / "c.csv").read_text().count("\n") == 6  # header and the 5 drops
