"""Table writers: CSV and Parquet, written to a temporary name and renamed.

Units travel in ``table.attrs["units"]`` ({column: unit}); Parquet stores them in the
schema metadata; CSV relies on the canonical column names (see ``stzlab.units.COLUMNS``)
and, optionally, a second header row of units. ``atomic_output`` is the temp-and-rename
helper every writer in ``stzlab.data`` uses.
"""

import contextlib
import json
import os
import pathlib
import tempfile

from ..errors import DataError

FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}


def check_destination(path):
    """Raise DataError unless ``path`` is a writable .csv/.parquet destination (checked
    before long work so that a bad --out fails fast)."""
    path = pathlib.Path(path)
    if FORMATS.get(path.suffix.lower()) is None:
        raise DataError(f"{path}: unknown output format {path.suffix!r}; use .csv or .parquet")
    if not path.parent.exists():
        raise DataError(f"{path}: output directory {path.parent} does not exist")
    if path.is_dir():
        raise DataError(f"{path}: is a directory, expected an output file name")
    return path


def write(table, path, float_format="%.10g", units_row=False):
    """Write ``table`` (a pandas DataFrame) to ``path`` (.csv or .parquet), atomically.

    The file appears complete or not at all: data go to a temporary file in the same
    directory which is then renamed over ``path``. No index column. CSV has one header
    row of names, plus a second row of units (from ``table.attrs["units"]``) when
    ``units_row`` is true; ``stzlab.data.read`` understands both. Parquet keeps every
    JSON-serialisable attr (units, provenance, reduction steps) in its schema metadata.
    """
    path = check_destination(path)
    kind = FORMATS[path.suffix.lower()]
    with atomic_output(path) as tmp:
        if kind == "csv":
            _write_csv(table, tmp, float_format, units_row)
        else:
            _write_parquet(table, tmp)
    return path


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary file name beside ``path``; rename it to ``path`` on success,
    delete it on any failure."""
    path = pathlib.Path(path)
    if not path.parent.exists():
        raise DataError(f"{path}: output directory {path.parent} does not exist")
    if path.is_dir():
        raise DataError(f"{path}: is a directory, expected an output file name")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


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
    pq.write_table(arrow.replace_schema_metadata(meta), tmp)


def _jsonable(value):
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True
