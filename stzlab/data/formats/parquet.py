"""Parquet tables written by stzlab (``stzlab read/reduce --out x.parquet``).

The RecordMeta (units, provenance, reduction record) travel in the schema metadata under
``stzlab``; they come back as the RecordMeta, with ``source``, ``sha256``, ``format`` and
``variant`` describing the Parquet file itself and the original provenance kept under
``origin``. Checks as for text tables: required columns, strictly increasing time,
numeric columns; NaN and infinite values are allowed (Parquet is typed) but counted in a warning.
"""

import json

import numpy as np

from ...errors import DataError
from ...recordmeta import Chunk, with_record_meta
from .. import meta
from .registry import Format

NAME = "parquet"
MAGIC = b"PAR1"


def sniff(head):
    """True when the first bytes ``head`` are a Parquet file's magic number."""
    return head[:4] == MAGIC


def _stored_attrs(handle, path):
    """The stored RecordMeta layout (a dict) of ParquetFile ``handle``: in the file's key-value metadata (written
    last by ``writers``), or in the Arrow schema's metadata (files of earlier versions)."""
    raw = (handle.metadata.metadata or {}).get(b"stzlab") or (handle.schema_arrow.metadata or {}).get(b"stzlab")
    if raw is None:
        return {}
    try:
        return json.loads(raw)
    except ValueError:
        raise DataError(f"{path}: Parquet metadata 'stzlab' is not valid JSON") from None


def _finish(table, stored, path, digest, require, before=None, first_row=0):
    import pandas as pd  # lazily: stzlab events reads a record's columns without pandas

    for col in table.columns:
        if not pd.api.types.is_numeric_dtype(table[col].dtype):
            raise DataError(f"{path}: column {col!r} has type {table[col].dtype}; expected numbers")
    meta.require(table, require, path)
    if "time" in table:
        meta.check_time(table["time"].to_numpy(), path, first_row=first_row, before=before)
    warnings = list(stored.get("warnings", []))
    bad = {c: int((~np.isfinite(table[c].to_numpy(dtype=float))).sum()) for c in table.columns}
    bad = {c: n for c, n in bad.items() if n}
    if bad:
        warnings.append(f"NaN or infinite values kept: {bad}")
    units = stored.get("units", {})
    extra = {
        k: v for k, v in stored.items() if k not in ("units", "warnings", "sampling_rates_hz", "sampling_segments")
    }
    extra["origin"] = {k: stored.get(k) for k in ("source", "sha256", "format", "variant")}
    for key in ("source", "sha256", "format", "variant"):
        extra.pop(key, None)
    return meta.finish(
        table, path=path, digest=digest, fmt=NAME, variant="parquet", units=units, warnings=warnings, extra=extra
    )


def _frame(arrow):
    """A pyarrow table or batch as a DataFrame whose named pandas index (``df.set_index("time")
    .to_parquet(...)`` stores time so) is a column again, as the column store reads it."""
    frame = arrow.to_pandas()
    names = [name for name in frame.index.names if name is not None]
    if names and not set(names) & set(frame.columns):  # an index named as a column too: the column
        frame = frame.reset_index()
    return frame


def _unreadable(path, exc):
    """The one DataError for a Parquet file pyarrow cannot open or decode (corrupt, truncated)."""
    return DataError(f"{path}: cannot read Parquet file: {' '.join(str(exc).split())}")


def open_file(path, **options):
    """``pyarrow.parquet.ParquetFile`` of ``path`` (``options`` passed on); DataError when
    the file is corrupt or truncated: what every Parquet reading goes through."""
    import pyarrow.parquet as pq

    try:
        return pq.ParquetFile(path, **options)
    except Exception as exc:  # pyarrow raises its own ArrowInvalid/OSError family
        raise _unreadable(path, exc) from None


def column_names(path):
    """The column names of a Parquet file's schema (DataError when it cannot be opened)."""
    return list(open_file(path).schema_arrow.names)


def read(path, require=("time",)):
    """Read a Parquet table (stzlab metadata restored as its RecordMeta)."""
    handle = open_file(path)
    digest = meta.Digest(path)
    try:
        arrow = handle.read()
    except Exception as exc:  # pyarrow raises its own ArrowInvalid/OSError family
        raise _unreadable(path, exc) from None
    stored = _stored_attrs(handle, path)
    return meta.require_rows(_finish(_frame(arrow), stored, path, digest, require), path)


def iter_chunks(path, rows, require=("time",), names=None):
    """Yield the table in record batches of at most ``rows`` rows (``record_meta(chunk).chunk``);
    ``names``: the columns to decode and return (None: all; names the file lacks are
    ignored)."""
    # no pre-buffering (it keeps every batch); column chunks streamed through 1 MiB
    # buffers, so a huge row group is never held whole (36 M rows in one: 594 -> 144 MB)
    handle = open_file(path, pre_buffer=False, buffer_size=1 << 20)
    digest = meta.Digest(path)
    stored = _stored_attrs(handle, path)
    first, before = 0, None
    present = None if names is None else [c for c in handle.schema_arrow.names if c in names]
    for batch in _batches(handle, path, int(rows), present):
        chunk = _finish(_frame(batch), stored, path, digest, require, before, first)
        with_record_meta(chunk, chunk=Chunk(first, len(chunk)))
        first += len(chunk)
        if len(chunk) and "time" in chunk:
            before = float(chunk["time"].iloc[-1])
        yield chunk


def _batches(handle, path, rows, columns):
    """Record batches of ``handle``; a batch pyarrow cannot decode is a DataError."""
    batches = handle.iter_batches(batch_size=rows, columns=columns)
    while True:
        try:
            batch = next(batches)
        except StopIteration:
            return
        except Exception as exc:  # noqa: BLE001 (pyarrow's own errors): a corrupt column chunk
            raise _unreadable(path, exc) from None
        yield batch


FORMAT = Format(
    NAME, "a Parquet table", read, iter_chunks, probe=lambda head: sniff(head.data), order=10, store="row_groups"
)
