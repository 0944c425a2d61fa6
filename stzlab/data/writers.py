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
import errno
import json
import os
import pathlib
import shutil
import signal
import stat
import tempfile
import threading

import numpy as np

from ..errors import DataError
from ..jitcache import signals_deferred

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


def as_path(path, what="path"):
    """``path`` (str, bytes or os.PathLike) as a pathlib.Path; DataError for anything else."""
    try:
        return pathlib.Path(os.fsdecode(path))
    except TypeError:
        raise DataError(f"{what} must be a file name (str, bytes or os.PathLike), got "
                        f"{type(path).__name__} {path!r:.60}") from None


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
    if os.path.isdir(tmp):
        shutil.rmtree(tmp, ignore_errors=True)
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def scratch_directory(prefix, dir=None):
    """A private temporary directory (work files, or outputs staged under ``dir`` to be
    renamed into place) that SIGTERM and SIGINT remove like temporary outputs;
    :func:`release_directory` removes it when done."""
    tmp = tempfile.mkdtemp(prefix=prefix, dir=None if dir is None else os.path.abspath(dir))  # absolute: cwd may change
    _LIVE[tmp] = os.getpid()
    _guard_signals(True)
    return tmp


def release_directory(tmp):
    """Remove a :func:`scratch_directory` and its contents."""
    _discard(tmp)
    _guard_signals(False)


def remove_temporaries():
    """Remove every temporary file and scratch directory this process still holds (the
    signal handlers' cleanup; ``stzlab.cli`` calls it before it exits on a signal)."""
    for tmp, owner in list(_LIVE.items()):
        if owner == os.getpid():
            _discard(tmp)


def signals_held():
    """A block in which SIGINT and SIGTERM wait (renames of outputs that belong together:
    a signal sees all of them replaced or none); they are delivered when it ends."""
    return signals_deferred(_SIGNALS)


def _on_signal(signum, frame):
    """Remove this process's temporary files, then let the signal do what it did before. A
    previous handler that says it cleans up itself (``stzlab.cli``'s, which first stops the
    children, such as a notebook kernel still writing into a scratch directory, then removes
    the temporaries) is handed the signal at once."""
    previous = _PREVIOUS.get(signum, signal.SIG_DFL)
    if getattr(previous, "removes_temporaries", False):
        previous(signum, frame)
        return
    remove_temporaries()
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


def disk_full(exc):
    """True when the OSError ``exc`` says the disk (or the quota) is full: ENOSPC or EDQUOT,
    arrow's wording of them, or numpy's short write ("N requested and M written")."""
    text = str(exc)
    return isinstance(exc, OSError) and (
        exc.errno in (errno.ENOSPC, errno.EDQUOT) or "No space left" in text
        or "quota exceeded" in text.lower() or ("requested and" in text and "written" in text))


def _free(directory):
    try:
        free = shutil.disk_usage(directory).free
    except OSError:
        return "unknown"
    return f"{free / 1e6:.3g} MB" if free >= 1e5 else f"{free} bytes"


def disk_full_error(path, directory, doing, advice):
    """The one message of a write that ran out of room: the file, where, how much room is
    left, what was being done and what to do."""
    return DataError(f"{path}: disk full in {directory} ({_free(directory)} free) while {doing}; {advice}")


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
    except BaseException as exc:
        _discard(tmp)
        if disk_full(exc):
            raise disk_full_error(path, target.parent, "writing it",
                                  "nothing was written (free some space or write elsewhere)") from None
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
        with signals_held():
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
    import pandas as pd

    path = as_path(path)
    if not isinstance(table, pd.DataFrame):
        raise DataError(f"{path}: write needs a pandas DataFrame, got {type(table).__name__} "
                        f"(e.g. pandas.DataFrame({{'time': [...], 'shear_stress': [...]}}))")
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


#: first characters that make a spreadsheet read a cell as a formula (OWASP, "CSV Injection")
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def neutralised(cell):
    """``cell`` as text safe to open in a spreadsheet: one beginning with = + - @, a tab or a
    CR gets a leading ``'`` (OWASP's advice), so ``=1+2`` or ``@SUM(A1)`` stays text. A
    number (``-1.5``) and the lone ``-`` of "no unit" are left as they are."""
    text = str(cell)
    if not text.startswith(FORMULA_START) or text == "-":
        return text
    try:
        float(text)
    except ValueError:
        return "'" + text
    return text


def _write_csv(table, tmp, float_format, units_row):
    """Names row (and units row) through ``csv`` (quoted where needed), every text cell
    neutralised (:func:`neutralised`), numbers as ``float_format``."""
    import csv

    units = table.attrs.get("units", {})
    import pandas as pd

    text = [c for c in table.columns if pd.api.types.is_object_dtype(table[c].dtype)
            or pd.api.types.is_string_dtype(table[c].dtype) or isinstance(table[c].dtype, pd.CategoricalDtype)]
    if text:
        table = table.assign(**{c: table[c].map(lambda v: v if pd.isna(v) else neutralised(v))
                                for c in text})
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        rows = csv.writer(handle, lineterminator="\n")
        rows.writerow([neutralised(c) for c in table.columns])
        if units_row:
            rows.writerow([neutralised(units.get(c, "") or "-") for c in table.columns])
        table.to_csv(handle, index=False, header=False, float_format=float_format)


def _write_parquet(table, tmp):
    _parquet_chunks([table], tmp, table.attrs)


#: Parquet compression and float encoding of every table stzlab writes, chosen by measure
#: (reports/io_benchmark.md): byte-stream-split floats compress well with lz4 (a look
#: file's counts and periods: ~7x) for about the CPU time of writing them plain, which
#: puts 7x more bytes through the page cache; snappy costs a little more, lz4 on plain
#: floats half as much again
PARQUET_COMPRESSION = "lz4"
PARQUET_SPLIT_FLOATS = True


def arrow_table(table):
    """pyarrow Table of ``table``: a DataFrame (index dropped) or a dict of column name ->
    1-D numpy array (a streamed chunk; an arrow Table passes through). Numeric numpy
    columns become arrow arrays over the same memory, declared non-nullable (numpy holds
    no nulls, and a required column writes no definition levels); any other column, or a
    table whose names are not unique strings, goes through pyarrow's pandas conversion."""
    import pyarrow as pa

    if isinstance(table, pa.Table):
        return table
    names = list(table)
    values = [table[c] for c in names] if len(set(names)) == len(names) else []
    if values and all(isinstance(n, str) for n in names) and all(
            isinstance(v.dtype, np.dtype) and v.dtype.kind in "biuf" for v in values):
        arrays = [pa.array(np.asarray(v)) for v in values]
        schema = pa.schema([pa.field(c, a.type, nullable=False) for c, a in zip(names, arrays)])
        return pa.Table.from_arrays(arrays, schema=schema)
    if isinstance(table, dict):
        import pandas as pd

        table = pd.DataFrame(table)
    return pa.Table.from_pandas(table, preserve_index=False)


def _parquet_options(schema):
    """ParquetWriter settings for ``schema``: no dictionary for floats (measured numbers
    rarely repeat and trying it costs more than the rest of the write), statistics for
    ``time`` only (row groups can be skipped by time; the rest cost ~30 % of a write),
    values handed to the encoder 64 Ki at a time (pyarrow's 1 Ki costs ~10 % more)."""
    import pyarrow as pa

    floats = [f.name for f in schema if pa.types.is_floating(f.type)]
    others = [f.name for f in schema if f.name not in floats]
    return {"compression": PARQUET_COMPRESSION, "use_dictionary": others or False,
            "write_statistics": ["time"] if "time" in schema.names else False,
            "write_batch_size": 1 << 16,
            "use_byte_stream_split": (floats or False) if PARQUET_SPLIT_FLOATS else False}


#: the Parquet writer's output buffer: the file gets a few large writes, not one per page
SINK_BYTES = 8 << 20


def _sink(tmp):
    """Buffered arrow output stream over ``tmp``, the empty file ``atomic_output`` made.
    Opened for appending, not truncated: ext4 writes a file truncated on opening back to
    disk when it is closed (auto_da_alloc), ~0.1 s of the writer's time per 100 MB."""
    import pyarrow as pa

    mode = "a" if os.path.exists(tmp) and os.path.getsize(tmp) == 0 else "wb"
    return pa.BufferedOutputStream(pa.OSFile(os.fspath(tmp), mode), SINK_BYTES)


def _parquet_chunks(tables, tmp, attrs):
    """Write the tables ``tables`` (DataFrames or what ``arrow_table`` takes; same columns
    and dtypes, in row order) to the Parquet file ``tmp`` in row groups of ROW_GROUP_ROWS
    rows, with the JSON-ready ``attrs`` under ``stzlab``: a dict goes into the Arrow
    schema's metadata (a whole table: ``pq.read_table(f).schema.metadata`` shows it); a
    callable is called after the last table and its dict goes into the file's key-value
    metadata, written last (a stream: work that ends late, such as the file digest, is not
    waited for before the data are written; the next chunk is made and turned into arrow
    by a background thread while this one is written). Returns the number of rows
    written."""
    import pyarrow.parquet as pq

    def stored(values):
        return json.dumps({k: v for k, v in values.items() if _jsonable(v)})

    arrows = map(arrow_table, tables)  # lazy: in the read-ahead thread for a stream
    writer, rows, sink = None, 0, _sink(tmp)
    try:
        for arrow in _ahead(arrows) if callable(attrs) else arrows:
            if writer is None:
                if not callable(attrs):
                    arrow = arrow.replace_schema_metadata(
                        dict(arrow.schema.metadata or {}, stzlab=stored(attrs)))
                writer = pq.ParquetWriter(sink, arrow.schema, **_parquet_options(arrow.schema))
            writer.write_table(arrow, row_group_size=ROW_GROUP_ROWS)
            rows += arrow.num_rows
        if writer is None:
            raise DataError(f"{tmp}: no table to write")
        if callable(attrs):
            writer.add_key_value_metadata({"stzlab": stored(attrs())})
    finally:
        try:
            if writer is not None:
                writer.close()
        finally:
            sink.close()
    return rows


def _ahead(iterable, depth=2):
    """Yield the items of ``iterable``, produced by a background thread up to ``depth``
    items ahead, so that producing the next chunk (reading, numpy: the GIL is released)
    overlaps with writing this one. An exception in the producer is raised here; when
    the consumer stops early, the producer stops at its next item."""
    import queue

    items, stop, done = queue.Queue(maxsize=depth), threading.Event(), object()

    def produce():
        try:
            for item in iterable:
                while not stop.is_set():
                    try:
                        items.put((item, None), timeout=0.1)
                        break
                    except queue.Full:
                        continue
                if stop.is_set():
                    return
            items.put((done, None))
        except BaseException as exc:  # handed to the consumer
            items.put((done, exc))

    worker = threading.Thread(target=produce, daemon=True)
    worker.start()
    try:
        while True:
            item, exc = items.get()
            if item is done:
                if exc is not None:
                    raise exc
                return
            yield item
    finally:
        stop.set()
        while worker.is_alive():  # unblock a producer waiting on a full queue
            with contextlib.suppress(queue.Empty):
                items.get(timeout=0.1)
        worker.join()


def write_parquet_chunks(tables, path, attrs):
    """Write the DataFrames ``tables`` (an iterable, consumed once: chunks of one table
    in row order) to one Parquet file at ``path``, atomically, with the metadata
    ``attrs()`` gives after the last chunk; memory stays ~ one chunk. Returns the rows."""
    check_destination(path)
    if FORMATS[pathlib.Path(path).suffix.lower()] != "parquet":
        raise DataError(f"{path}: chunked writing makes Parquet files (.parquet, .pq) only")
    with atomic_output(path) as tmp:
        return _parquet_chunks(tables, tmp, attrs)


def _jsonable(value):
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True
