"""The output policy and the table writers.

One place decides how stzlab writes a file (docs/io.md, "Outputs"):

* ``check_output(path, suffixes)``: before any work, refuse (``DataError``) an output whose
  name has a suffix the writer cannot produce, that is a directory or not a regular file,
  whose directory is missing, or whose directory this process may not write (``os.access``:
  mode bits, read-only mounts, immutable directories). ``same_file`` compares paths after
  resolving links and by device and inode, so a symlink or hard link to an input counts as
  that input.
* ``atomic_output(path)``: data go to a temporary file in the target's directory, renamed
  over the target only when complete; the temporary file is removed on any exit, including
  SIGTERM and SIGINT (handlers that remove it, then re-raise the signal). A replaced file
  keeps its permission bits; a new file gets 0666 minus the umask.
* Symbolic links are written through: an output path that is a link replaces the file the
  link points to, and the link stays.
* ``staged()``: inside the block every rename waits until the block ends, so a command with
  several outputs replaces all of them or, when it fails, none.

Units travel in ``table.attrs["units"]`` ({column: unit}); Parquet stores them in the schema
metadata; CSV relies on the canonical column names (see ``stzlab.units.COLUMNS``) and,
optionally, a second header row of units. Every writer in ``stzlab.data`` goes through
``atomic_output``.
"""

import contextlib
import json
import os
import pathlib
import signal
import stat
import tempfile
import threading

from ..errors import DataError

FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
#: suffixes the table writer produces
TABLE_SUFFIXES = tuple(FORMATS)
#: Parquet row groups of 64 Ki rows, so that a reader fetches a few rows cheaply
ROW_GROUP_ROWS = 1 << 16

_LIVE = {}  # temporary file -> pid of the process that owns it
_STAGED = []  # stack of pending-rename lists, one per open staged() block
_SIGNALS = (signal.SIGTERM, signal.SIGINT)
_PREVIOUS = {}  # signal -> handler in place before ours


def target_of(path):
    """The file a write to ``path`` replaces: ``path`` with every symbolic link resolved."""
    return pathlib.Path(os.path.realpath(os.fspath(path)))


def check_output(path, suffixes=None, label=None):
    """Raise DataError unless ``path`` can be written as an output; return its target.

    suffixes: allowed name endings (lower case, e.g. ('.csv', '.parquet')), None for any;
    label: how the message names the path (default the path itself, e.g. '--out x.csv').
    """
    path = pathlib.Path(path)
    label = label or str(path)
    target = target_of(path)
    if target.is_dir():
        raise DataError(f"{label}: is a directory, expected an output file name")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        shown = repr(path.suffix) if path.suffix else "no suffix"
        raise DataError(f"{label}: cannot write a file with {shown}; use {' or '.join(suffixes)}")
    if target.exists() and not target.is_file():
        raise DataError(f"{label}: is not a regular file; refusing to replace it")
    parent = target.parent
    if not parent.is_dir():
        raise DataError(f"{label}: output directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DataError(f"{label}: output directory {parent} is not writable")
    if target.exists() and not os.access(target, os.W_OK):
        raise DataError(f"{label}: is read-only; refusing to replace it")
    return target


def check_destination(path):
    """``check_output`` for a table (.csv, .parquet): fail fast, before long work."""
    return check_output(path, TABLE_SUFFIXES)


def same_file(a, b):
    """True when paths ``a`` and ``b`` name one file: same device and inode when both exist
    (hard links, symbolic links), else the same path after resolving links."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return target_of(a) == target_of(b)


def _mode_for(target):
    """Permission bits for the file that replaces ``target``: its own when it exists."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _discard(tmp):
    _LIVE.pop(tmp, None)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def _on_signal(signum, frame):
    """Remove this process's temporary files, then let the signal do what it did before."""
    for tmp, owner in list(_LIVE.items()):
        if owner == os.getpid():
            _discard(tmp)
    previous = _PREVIOUS.get(signum, signal.SIG_DFL)
    if callable(previous):
        previous(signum, frame)  # SIGINT's default raises KeyboardInterrupt
        return
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _guard_signals(on):
    """Install the cleanup handlers while temporary files are live (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if on and not _PREVIOUS:
        for sig in _SIGNALS:
            _PREVIOUS[sig] = signal.signal(sig, _on_signal)
    elif not on and _PREVIOUS and not _LIVE:
        for sig, previous in _PREVIOUS.items():
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        _PREVIOUS.clear()


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary file name beside the target of ``path``; rename it over the target
    when the block succeeds (at the end of an enclosing ``staged()`` block, if any), delete
    it on any failure or signal."""
    target = check_output(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    _LIVE[tmp] = os.getpid()
    _guard_signals(True)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target))
        if _STAGED:
            _STAGED[-1].append((tmp, target))
        else:
            os.replace(tmp, target)
            _LIVE.pop(tmp, None)
    except BaseException:
        _discard(tmp)
        raise
    finally:
        _guard_signals(False)


@contextlib.contextmanager
def staged():
    """Hold every ``atomic_output`` rename made inside the block until it ends: all outputs
    appear together on success; on any exception none of them does."""
    pending = []
    _STAGED.append(pending)
    try:
        yield
    except BaseException:
        for tmp, _ in pending:
            _discard(tmp)
        raise
    finally:
        _STAGED.remove(pending)
    if _STAGED:  # nested: the outer block decides
        _STAGED[-1].extend(pending)
        return
    try:
        for tmp, target in pending:
            os.replace(tmp, target)
            _LIVE.pop(tmp, None)
    finally:
        for tmp, _ in pending:
            _discard(tmp)
        _guard_signals(False)


def write(table, path, float_format="%.10g", units_row=False):
    """Write ``table`` (a pandas DataFrame) to ``path`` (.csv or .parquet), atomically.

    The file appears complete or not at all (``atomic_output``). No index column. CSV has one header
    row of names, plus a second row of units (from ``table.attrs["units"]``) when
    ``units_row`` is true; ``stzlab.data.read`` understands both. Parquet keeps every
    JSON-serialisable attr (units, provenance, reduction steps) in its schema metadata.
    """
    check_destination(path)
    kind = FORMATS[pathlib.Path(path).suffix.lower()]
    with atomic_output(path) as tmp:
        if kind == "csv":
            _write_csv(table, tmp, float_format, units_row)
        else:
            _write_parquet(table, tmp)
    return pathlib.Path(path)


def write_text(text, path):
    """Write text (UTF-8) to ``path`` atomically (a temporary file beside it, renamed)."""
    with atomic_output(path) as tmp:
        pathlib.Path(tmp).write_text(text, encoding="utf-8")
    return pathlib.Path(path)


def write_json(obj, path):
    """Write a JSON object to ``path`` atomically."""
    return write_text(json.dumps(obj, indent=2, default=float) + "\n", path)


def _write_csv(table, tmp, float_format, units_row):
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        if units_row:
            units = table.attrs.get("units", {})
            handle.write(",".join(str(c) for c in table.columns) + "\n")
            handle.write(",".join(units.get(c, "") or "-" for c in table.columns) + "\n")
            table.to_csv(handle, index=False, header=False, float_format=float_format)
        else:
            table.to_csv(handle, index=False, float_format=float_format)


def _write_parquet(table, tmp):
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow = pa.Table.from_pandas(table, preserve_index=False)
    meta = dict(arrow.schema.metadata or {})
    attrs = {k: v for k, v in table.attrs.items() if _jsonable(v)}
    meta[b"stzlab"] = json.dumps(attrs).encode()
    # dictionary encoding only pays for repeated values; measured numbers rarely repeat and
    # trying it costs more than the rest of the write
    floats = [f.name for f in arrow.schema if pa.types.is_floating(f.type)]
    dictionary = [f.name for f in arrow.schema if f.name not in floats]
    pq.write_table(arrow.replace_schema_metadata(meta), tmp, use_dictionary=dictionary or False,
                   row_group_size=ROW_GROUP_ROWS)


def _jsonable(value):
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True
