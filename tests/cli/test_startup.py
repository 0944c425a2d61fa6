"""``stzlab --version`` and ``stzlab --help`` start fast: they import no sub-command module
and none of the heavy libraries (numba, pandas, scipy, lmfit, matplotlib) those need.

The module-set check is the robust one; the timing check compares with a bare interpreter's
start on the same machine (median of 3), with a margin for a loaded machine.
"""

import statistics
import subprocess
import sys
import time

import pytest

from stzlab.cli import COMMANDS, build_parser

HEAVY = ("numba", "pandas", "scipy", "lmfit", "matplotlib", "numpy")

PROBE = """
import sys
from stzlab.cli import main
try:
    main([{arg!r}])
except SystemExit:
    pass
heavy = sorted(m for m in sys.modules if m.split('.')[0] in {heavy!r})
cmds = sorted(m for m in sys.modules if m.startswith('stzlab.cli.')
              and m not in ('stzlab.cli.__main__', 'stzlab.cli._interrupt'))  # _interrupt: standard library only
print(heavy, cmds, file=sys.stderr)
"""


@pytest.mark.parametrize("arg", ["--version", "--help"])
def test_version_and_help_import_no_heavy_module(arg):
    run = subprocess.run(
        [sys.executable, "-c", PROBE.format(arg=arg, heavy=HEAVY)], capture_output=True, text=True, check=True
    )
    assert run.stderr.strip().splitlines()[-1] == "[] []", run.stderr


def _median_seconds(argv):
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(argv, capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def test_version_takes_at_most_half_a_second_over_the_interpreter_start():
    bare = _median_seconds([sys.executable, "-c", "pass"])
    version = _median_seconds([sys.executable, "-m", "stzlab", "--version"])
    assert version - bare < 0.5, f"stzlab --version {version:.2f} s, python -c pass {bare:.2f} s"


def test_help_lists_every_command_with_its_line():
    """The stub parser of ``--help`` and the full parser show the same command lines."""
    stub = build_parser(stubs=True).format_help()
    full = build_parser().format_help()
    assert stub == full
    for name, (_, line) in COMMANDS.items():
        assert name in stub and line.split()[0] in stub
