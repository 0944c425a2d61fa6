"""The ``stzlab`` command.

Each sub-command lives in its own module ``stzlab.cli.<name>`` exposing
``register(subparsers)``; it is imported only when needed so that ``stzlab --help`` is fast.
Bad input (the StzlabError family, OSError) becomes one line on stderr and exit status 2,
never a traceback; any other exception is a bug and shows its traceback. Ctrl-C and SIGTERM
end the process with status 130 / 143 and one line (:mod:`._interrupt`). Before a command
runs, every path it declared (``_common.add_input`` / ``add_output``) is checked against the
output policy; its writes are staged, so a failing command replaces no file.
"""

import argparse
import contextlib
import gc
import importlib
import os
import sys
import warnings

from ..errors import StzlabError
from . import _interrupt

#: sub-command name -> (module under stzlab.cli that registers it, the one line ``stzlab --help``
#: shows). The line lives here, not in the module, so ``stzlab --help`` and ``--version``
#: import no sub-command module (numba, pandas, scipy, lmfit: seconds).
COMMANDS = {
    "simulate": ("simulate", "simulate the STZ model (CSV/Parquet table out)"),
    "params": ("params", "list STZ parameters (symbol, value, unit, Table 1 class, source)"),
    "sweep": ("sweep", "run a grid of simulations and classify each point (stability map)"),
    "calibrate": ("calibrate", "staged search of STZ parameters against a TOML target file"),
    "info": ("info", "describe a data file (format, columns, sampling)"),
    "read": ("read", "convert a data file to a tidy CSV or Parquet table"),
    "reduce": ("reduce", "apply a reduction recipe or an xlook r-file to a data file"),
    "events": ("events", "detect slip events (stress drops) and write an event catalogue"),
    "fit": ("fit", "fit a friction model to a reduced table (velocity steps)"),
    "reproduce": ("reproduce", "rebuild the paper's figures: executed notebooks -> HTML reports + index"),
    "report": (
        "report",
        "report on one lab record: events, RSF fits of its steps, STZ fit (executed notebook -> HTML + JSON)",
    ),
}

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line and exit 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


class _Commands(argparse._SubParsersAction):
    """The sub-command action: each sub-command's one-line help comes from :data:`COMMANDS`."""

    def add_parser(self, name, **kwargs):
        kwargs["help"] = COMMANDS[name][1]
        return super().add_parser(name, **kwargs)


def build_parser(only=None, stubs=False):
    """The full argument parser (or only the sub-command ``only``). ``stubs``: every
    sub-command by name and help line only, none of their modules imported (what
    ``stzlab --help`` and ``--version`` need)."""
    parser = _Parser(prog="stzlab", description="Workbench for laboratory earthquakes (STZ theory).")
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"stzlab {__version__}")
    parser.register("action", "parsers", _Commands)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, _) in COMMANDS.items():
        if only is not None and name != only:
            continue
        if stubs:
            sub.add_parser(name, add_help=False)
        else:
            importlib.import_module(f"{__name__}.{module}").register(sub)
    return parser


def main(argv=None):
    """Entry point: parse, run, turn StzlabError and OSError into one line + exit 2.
    As the process's entry point (``argv`` None) it keeps freed memory for reuse
    (:func:`_keep_freed_memory`) and leaves every object to the exit: the garbage
    collector's last pass over numba's and pandas' objects took ~0.25 s. The collector also
    stays off while the sub-command's modules are imported, which are then frozen
    (:func:`_imports_frozen`)."""
    if argv is None:
        _closed_streams_to_devnull()
        _interrupt.install()  # Ctrl-C / SIGTERM: exit 130 / 143, no traceback (before the heavy imports)
        _keep_freed_memory()
        _blas_threads(sys.argv[1:])
        gc.disable()  # until the sub-command's modules are imported (_imports_frozen)
    status = _main(sys.argv[1:] if argv is None else list(argv))
    if argv is None:
        gc.freeze()  # the process exits next; outputs are closed and stdout flushed
        if _command(sys.argv[1:]) in QUICK_EXIT:
            _exit_now(status)
    return status


def _closed_streams_to_devnull():
    """A standard stream the caller closed (``stzlab ... >&-``: Python sees None) writes to
    the null device, so the command runs (its ``--out`` files are written) and what it would
    print is dropped, as for ``> /dev/null``, rather than failing on None."""
    for name in ("stdout", "stderr"):
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115 (the process's own)


#: commands whose own threads use every core (``stzlab events``: one chunk scan per core)
OWN_THREADS = ("events",)


#: commands whose process ends without the interpreter's teardown (:func:`_exit_now`)
QUICK_EXIT = ("events",)


def _command(argv):
    """The sub-command named in ``argv`` (its first word that is not an option), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def _exit_now(status):
    """End the process with ``status`` once stdout and stderr are flushed, without the
    interpreter's teardown: freeing numba's, pyarrow's and the chunks' objects one by one
    took 0.1-0.5 s of ``stzlab events``' wall time on a 36 M-row log, for memory the system
    takes back at once. Only for ``QUICK_EXIT`` commands, whose outputs are written, renamed
    and closed, temporary stores removed and threads joined before the command returns (no
    ``atexit`` work is left: stzlab registers none)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(status)


def _blas_threads(argv):
    """One OpenBLAS thread for a command that runs its own thread per core (``OWN_THREADS``),
    unless the user set ``OPENBLAS_NUM_THREADS``: the detector's small least-squares fits
    gain nothing from BLAS threads, whose busy-waiting after each call took ~3 % of
    ``stzlab events``' CPU on the cores its scan threads need. Set before numpy is imported
    (OpenBLAS reads it when it loads); the catalogue is the same."""
    if _command(argv) in OWN_THREADS and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _keep_freed_memory():
    """glibc only: serve arrays up to 32 MB (a streamed chunk's columns) from the heap and
    keep freed heap memory, so each chunk reuses the pages of the one before instead of
    mapping and zero-filling fresh ones (page faults were ~20 % of ``stzlab events``' CPU
    time on a 36 M-row log). No effect elsewhere. The C library is the process's own symbols
    (``CDLL(None)``), not ``ctypes.util.find_library``, which runs ``ldconfig -p`` in a
    subprocess (~0.01 s wall, up to 0.07 CPU-s with the child)."""
    import ctypes

    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return
    m_trim_threshold, m_mmap_threshold = -1, -3
    mallopt(m_mmap_threshold, 32 * 1024 * 1024)
    mallopt(m_trim_threshold, 1 << 30)


def _imports_frozen():
    """With the collector off (the process's entry point), the modules imported so far
    (numpy, pandas, numba, the sub-command's) are long-lived: freeze them out of every
    later collection and turn the collector back on. Collections during the imports, and
    later full ones over those objects, cost ``stzlab events`` about 0.2 CPU-s of serial
    start-up on a 36 M-row log. A no-op when the collector is on (``main(argv)`` called
    in-process)."""
    if not gc.isenabled():
        gc.freeze()
        gc.enable()


def _main(argv):
    first = next((a for a in argv if not a.startswith("-")), None)
    _interrupt.set_command(first if first in COMMANDS else "")
    parser = build_parser(only=first) if first in COMMANDS else build_parser(stubs=True)
    _imports_frozen()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        from ..data import writers
        from ._common import check_paths

        check_paths(args)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            with writers.staged() if getattr(args, "_staged", True) else contextlib.nullcontext():
                status = int(args.func(args) or 0)
        _report_warnings(args.command, caught)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:  # `stzlab ... | head`: the reader has all it wanted
        _silence_stdout()
        return 0
    except UnicodeDecodeError as exc:  # a binary file where a text file was expected
        print(
            f"stzlab {args.command}: error: an input is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at "
            f"position {exc.start}); expected a text file",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except StzlabError as exc:
        print(f"stzlab {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # missing files, permissions, a full disk
        print(f"stzlab {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OverflowError:  # an absurd magnitude that passed every check (e.g. 1e308 in a table)
        print(f"stzlab {args.command}: error: a number in the input is too large to compute with", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print(f"stzlab {args.command}: error: the input needs more memory than is available", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"stzlab {args.command}: interrupted", file=sys.stderr)
        return 130


def _report_warnings(command, caught):
    """Warnings of a command that succeeded, one line each, each message once; numpy's and scipy's floating-point
    RuntimeWarnings (overflow, invalid value) become a single line (a failed command reports
    only its error)."""
    numeric = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    said = dict.fromkeys(_one_line(w.message) for w in caught if w not in numeric)  # each said once
    for line in said:
        print(f"stzlab {command}: warning: {line}", file=sys.stderr)
    if numeric:
        print(
            f"stzlab {command}: warning: {len(numeric)} floating-point warning(s) during the computation "
            f"(first: {_one_line(numeric[0].message)}); check the input for absurd values",
            file=sys.stderr,
        )


def _silence_stdout():
    """Point stdout at /dev/null so that Python's final flush does not complain again."""
    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


MESSAGE_CHARS = 600  # an error line longer than this is cut (a parser quoting a whole binary file)


def _one_line(exc):
    text = " ".join((str(exc) or exc.__class__.__name__).split())
    return text if len(text) <= MESSAGE_CHARS else text[:MESSAGE_CHARS] + " … (message cut)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
