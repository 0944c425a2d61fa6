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
print(gc.isenabled(), gc.get_freeze_count(), "pandas" in sys.modules)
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
    enabled, frozen, pandas = _last_line(ENTRY)
    assert enabled == "True"
    assert pandas == "True"  # the events sub-command's modules were imported before the freeze ...
    assert int(frozen) > 100_000  # ... and their objects (pandas, numba: hundreds of thousands) frozen


def test_in_process_call_leaves_the_collector_alone():
    enabled, frozen = _last_line(IN_PROCESS)
    assert (enabled, frozen) == ("True", "0")
