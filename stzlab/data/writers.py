"""The table writers: ``write`` (CSV or Parquet), ``write_text``, ``write_json`` and
Parquet chunk by chunk (``write_parquet_chunks``), each through the output policy's
``atomic_output`` (``stzlab.data.output``, whose names this module re-exports for its
callers: ``check_output``, ``staged``, ``same_file`` ...).

Units travel in the table's typed metadata (``stzlab.recordmeta``, {column: unit}); Parquet stores them in the schema
metadata; CSV relies on the canonical column names (see ``stzlab.units.COLUMNS``) and,
optionally, a second header row of units.
"""

import contextlib
import json
import os
import pathlib
import threading

import numpy as np

from ..errors import DataError
from ..recordmeta import json_layout, meta_of, units_of
from .output import (  # noqa: F401  (the policy, re-exported: writers.check_output, writers.staged, ...)
    FORMATS,
    ROW_GROUP_ROWS,
    TABLE_SUFFIXES,
    as_path,
    atomic_output,
    check_destination,
    check_output,
    disk_full,
    disk_full_error,
    release_directory,
    remove_temporaries,
    same_file,
    scratch_directory,
    signals_held,
    staged,
    target_of,
)


def write(table, path, float_format="%.10g", units_row=False):
    """Write ``table`` (a pandas DataFrame) to ``path`` (.csv or .parquet), atomically.

    The file appears complete or not at all (``atomic_output``). No index column. CSV has one header
    row of names, plus a second row of units (from the table's metadata) when
    ``units_row`` is true; ``stzlab.data.read`` understands both. Parquet keeps every
    JSON-serialisable attr (units, provenance, reduction steps) in its schema metadata.

    Parameters
    ----------
    table : pandas.DataFrame
        The table, canonical column names and lab units.
    path : str or Path
        Output file, .csv or .parquet (.pq); checked by the output policy first.
    float_format : str
        CSV number format.
    units_row : bool
        Write a second CSV header row of units.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import pandas as pd

    path = as_path(path)
    if not isinstance(table, pd.DataFrame):
        raise DataError(
            f"{path}: write needs a pandas DataFrame, got {type(table).__name__} "
            f"(e.g. pandas.DataFrame({{'time': [...], 'shear_stress': [...]}}))"
        )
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

    import pandas as pd

    units = units_of(table)

    text = [
        c
        for c in table.columns
        if pd.api.types.is_object_dtype(table[c].dtype)
        or pd.api.types.is_string_dtype(table[c].dtype)
        or isinstance(table[c].dtype, pd.CategoricalDtype)
    ]
    if text:
        table = table.assign(**{c: table[c].map(lambda v: v if pd.isna(v) else neutralised(v)) for c in text})
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        rows = csv.writer(handle, lineterminator="\n")
        rows.writerow([neutralised(c) for c in table.columns])
        if units_row:
            rows.writerow([neutralised(units.get(c, "") or "-") for c in table.columns])
        table.to_csv(handle, index=False, header=False, float_format=float_format)


def _write_parquet(table, tmp):
    _parquet_chunks([table], tmp, json_layout(meta_of(table)))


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
    if (
        values
        and all(isinstance(n, str) for n in names)
        and all(isinstance(v.dtype, np.dtype) and v.dtype.kind in "biuf" for v in values)
    ):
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
    return {
        "compression": PARQUET_COMPRESSION,
        "use_dictionary": others or False,
        "write_statistics": ["time"] if "time" in schema.names else False,
        "write_batch_size": 1 << 16,
        "use_byte_stream_split": (floats or False) if PARQUET_SPLIT_FLOATS else False,
    }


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
                    arrow = arrow.replace_schema_metadata(dict(arrow.schema.metadata or {}, stzlab=stored(attrs)))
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
