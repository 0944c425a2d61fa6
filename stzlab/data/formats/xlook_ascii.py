"""xlook ASCII exports: five header lines, then one row per record.

Layout (fields 12 characters wide after a 5-character line prefix)::

    number of records = 86814
         col 1       col 2       col 3 ...
    name Time        LP_disp     Shear_stress ...
    unit sec         micron      MPa ...
         86814 recs  86814 recs  86814 recs ...
           0  1.0000e+00  ...                   <- record number, then one value per column

Names and units are read as whitespace-separated tokens when there are as many tokens as
columns (``no_val``-free exports), else as fixed-width 12-character fields. The leading
record number becomes ``rec``. Fewer data rows than the header's record count is an error
(truncated export), except trailing all-zero rows which are dropped with a warning.
"""

import re

import numpy as np

from ...errors import DataError
from ...recordmeta import Chunk, with_record_meta
from .. import columns as cols
from .. import meta
from . import numeric_block, text
from .registry import Format

NAME = "xlook_ascii"
FIELD = 12
PREFIX = 5
HEADER_LINES = 5
_RECORDS = re.compile(r"^\s*number\s+of\s+records\s*=\s*(\d+)\s*$", re.IGNORECASE)


def sniff(first_line):
    """True when ``first_line`` is an xlook ASCII first line ('number of records = N')."""
    return bool(_RECORDS.match(first_line))


def _fields(line, n, what, path):
    tokens = line.split()
    if len(tokens) == n + 1 and len(line) - len(line.lstrip()) < PREFIX:
        tokens = tokens[1:]  # a label such as 'name'/'unit' in the 5-character prefix
    if len(tokens) == n:
        return tokens
    body = line[PREFIX:].ljust(FIELD * n)
    fields = [body[FIELD * i : FIELD * (i + 1)].strip() for i in range(n)]
    if body[FIELD * n :].strip():
        raise DataError(f"{path}: xlook ASCII {what} line has more than {n} fields of {FIELD} characters: {line!r}")
    return fields


def layout(path):
    """Header of an xlook ASCII export: record count, raw and table names, units."""
    head = text.read_head(path, HEADER_LINES)
    if not head or not head[0].strip():
        raise DataError(f"{path}: empty file; expected 'number of records = N' on line 1")
    match = _RECORDS.match(head[0])
    if not match:
        raise DataError(f"{path}: line 1 is {head[0]!r}; an xlook ASCII file starts with 'number of records = N'")
    if len(head) < HEADER_LINES:
        raise DataError(f"{path}: truncated xlook ASCII header: {len(head)} of {HEADER_LINES} header lines")
    records = int(match.group(1))
    n = len(re.findall(r"\bcol\s*\d+", head[1], re.IGNORECASE))
    counts = [int(c) for c in re.findall(r"(\d+)\s*recs", head[4])]
    if n == 0 or len(counts) != n:
        raise DataError(
            f"{path}: xlook ASCII header lines 2 and 5 disagree: {n} 'col' fields but {len(counts)} 'recs' fields"
        )
    if any(c != records for c in counts):
        raise DataError(
            f"{path}: xlook ASCII column record counts {counts} differ from the "
            f"header's {records} records; columns must have equal length"
        )
    raw = _fields(head[2], n, "name", path)
    stored = _fields(head[3], n, "unit", path)
    names = ["rec"] + cols.canonical_names(raw)
    cols.check_duplicates(["rec"] + raw, names, path)
    return {
        "records": records,
        "raw": raw,
        "stored": stored,
        "names": names,
        "units": dict(zip(names, [""] + stored)),
        "variant": f"xlook-ascii, {n} columns",
    }


def _check_count(path, rows, records):
    if rows < records:
        raise DataError(f"{path}: truncated xlook ASCII file: {rows} data rows, the header says {records} records")
    if rows > records:
        raise DataError(f"{path}: xlook ASCII file has {rows} data rows, the header says {records} records")


def _finish(table, lay, path, digest, dropped, require, t_before=None, first_row=0, names=None):
    origin = text.Origin(
        path,
        digest,
        NAME,
        lay["variant"],
        lay["units"],
        dropped,
        extra={"header": {"columns": lay["raw"], "units": lay["stored"]}},
    )
    return text.finish_table(table, origin, require, t_before, first_row, names)


def read(path, require=("time",)):
    """Read an xlook ASCII export into a tidy DataFrame (metadata: ``record_meta(table)``)."""
    lay = layout(path)
    digest = meta.Digest(path)  # hashes while pandas parses
    table, dropped = numeric_block.parse_numeric(path, lay["names"], HEADER_LINES, r"\s+")
    _check_count(path, len(table) + dropped, lay["records"])
    meta.require_rows(table, path, dropped)
    return _finish(table, lay, path, digest, dropped, require)


def iter_chunks(path, rows, require=("time",), names=None):
    """Yield the export in chunks of at most ``rows`` rows (``record_meta(chunk).chunk``); the record
    count is checked when the last chunk has been read. ``names``: columns to return (None:
    all; the others are parsed, checked and dropped, see ``text.iter_chunks``)."""
    lay = layout(path)
    digest = meta.Digest(path)
    t_before, seen = None, 0
    for table, first, dropped in numeric_block.iter_numeric(path, lay["names"], HEADER_LINES, r"\s+", rows):
        seen = first + len(table) + dropped
        if seen > lay["records"]:
            _check_count(path, seen, lay["records"])
        chunk = _finish(table, lay, path, digest, dropped, require, t_before, first, names)
        with_record_meta(chunk, chunk=Chunk(first, len(chunk)))
        if len(chunk) and "time" in chunk:
            t_before = float(chunk["time"].iloc[-1])
        yield chunk
    _check_count(path, seen, lay["records"])


def write(path, data, units=None, fmt="%12.7g"):
    """Write columns ``data`` ({name: 1-D array}) as an xlook ASCII export (atomically).

    Values are printed with ``fmt`` (one printf format, or {name: format}; 12 characters
    wide). Seven significant digits do not resolve 1e-4 s steps beyond t = 1000 s: give
    time more digits (``{"Time": "%12.9g"}``) or the reader will report repeated time.
    Names and units are cut to 11 characters so fields stay separated. Used by tests and
    the benchmark.
    """
    from ..writers import atomic_output

    names = list(data)
    units = units or {}
    arrays = [np.asarray(data[c], dtype=np.float64) for c in names]
    records = arrays[0].size if arrays else 0
    pad = " " * PREFIX
    lines = [
        f"number of records = {records}",
        pad + "".join(f"{'col ' + str(i + 1):>{FIELD}}" for i in range(len(names))),
        "name " + "".join(f"{str(c)[: FIELD - 1]:<{FIELD}}" for c in names),
        "unit " + "".join(f"{str(units.get(c, '.'))[: FIELD - 1] or '.':<{FIELD}}" for c in names),
        pad + "".join(f"{str(records) + ' recs':>{FIELD}}" for _ in names),
    ]
    block = np.column_stack([np.arange(records, dtype=np.float64)] + arrays)
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write("\n".join(lines) + "\n")
            formats = [fmt.get(c, "%12.7g") for c in names] if isinstance(fmt, dict) else [fmt] * len(names)
            np.savetxt(handle, block, fmt=["%8d"] + formats)
    return path


FORMAT = Format(NAME, "an xlook ASCII export", read, iter_chunks, probe=lambda head: sniff(head.first_line), order=30)
