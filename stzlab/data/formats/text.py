"""Reduced CSV/TSV tables: what labs export after reduction, and stzlab's own outputs.

Leading ``#`` comment lines (kept in ``RecordMeta.comments``), one header row of names,
optionally a second row of units; fields separated by a comma
(with or without a following space), a tab, a semicolon or any whitespace, decided from
the header row. Names are matched to canonical columns through the aliases labs use
(``LP_Disp``, ``Shr_stress``, ``layer_thick.``, ``Time`` ... see ``columns.ALIASES``);
a unit in a name (``Displ(microns)``, ``Time [ms]``, ``Shr_stress_kPa``) is read as the
column's unit (``columns.header_names``). Gzip files and NUL padding: ``stzlab.data.formats.source``.
Trailing all-zero rows (truncated exports pad with zeros) are dropped with a warning.
Data are parsed by pandas' C engine into float64.
"""

import contextlib
import os
import re
from typing import NamedTuple

import numpy as np

from ...errors import DataError
from ...recordmeta import Chunk, with_record_meta
from .. import columns as cols
from .. import meta
from . import source
from .numeric_block import iter_numeric, parse_numeric
from .registry import Format

NAME = "text"
INDEX = "__index__"  # placeholder name of an unnamed first column (pandas' index)
_MAX_COMMENTS = 100  # leading '#' (or blank) lines skipped before the header row
_SEPARATORS = {"\t": ("tab", "\t"), ",": ("comma", ","), ";": ("semicolon", ";")}


def read_head(path, lines):
    """The first ``lines`` lines of a text file (decoded, a leading UTF-8 byte-order mark
    stripped; a gzip file decompressed, NUL padding ignored: ``stzlab.data.formats.source``). Lines
    end at LF, CR LF or a lone CR (pandas' C parser splits the data the same way). A line
    longer than ``MAX_LINE_BYTES`` is refused (a one-line file of millions of fields is no
    record's header), so the cost is bounded whatever the file."""
    out = []
    with source.opened(path) as src, _binary(src) as handle:
        source.refuse_wide(path, handle.peek(256)[:256] if hasattr(handle, "peek") else b"")
        for raw in source.lines(handle, path):
            out.append(_decode(raw).rstrip("\0"))
            if len(out) == lines:
                break
    if out:
        out[0] = out[0].removeprefix("\ufeff")
    return out


MAX_LINE_BYTES = source.MAX_LINE_BYTES  # a header line of a record (source.lines)
MAX_COLUMNS = 1000  # columns of a record's header row (a lab log has tens)


def _binary(src):
    """A context manager giving a binary handle on ``src`` (a path or an open stream)."""
    return open(src, "rb") if isinstance(src, (str, os.PathLike)) else contextlib.nullcontext(src)


def _decode(raw):
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def separator(header):
    """(label, pandas sep) chosen from the header line."""
    for char, found in _SEPARATORS.items():
        if char in header:
            return found
    return ("whitespace", r"\s+")


def split(line, sep):
    """Fields of one header line with separator ``sep`` (as from ``separator``). With
    whitespace, a bracketed unit standing alone joins the name before it (``Time (s)``)."""
    if sep != r"\s+":
        fields = line.split(sep)
    else:
        fields = []
        for token in line.split():
            bracket = token[:1] + token[-1:] in ("()", "[]")
            if bracket and fields:
                fields[-1] += " " + token
            else:
                fields.append(token)
    return [f.strip().strip('"').strip("'").strip() for f in fields]


#: a number written with a decimal comma ("0,123", "-1,5e-3"), as a European locale exports
_DECIMAL_COMMA = re.compile(r"[+-]?\d*,\d+([eE][+-]?\d+)?")
_DECIMAL_ROWS = 5  # data rows looked at for the decimal mark
#: a comma number that reads as well with a thousands separator ("1,000", "-12,345")
_THOUSANDS = re.compile(r"[+-]?\d{1,3}(,\d{3})+")


def decimal_mark(lines, sep, path):
    """The decimal mark of the data ``lines`` (the rows after the header): "," when they
    hold numbers written with a decimal comma in fields separated by ';' or tabs (the
    only separators that leave a comma free), else ".". Raises DataError when the same rows
    also write '.' in numbers (a thousands separator, "1.234,5", or mixed marks): which one
    is the decimal mark is not guessed."""
    fields = [f for line in lines[:_DECIMAL_ROWS] for f in split(line, sep)]
    if sep not in (";", "\t") or not any(_DECIMAL_COMMA.fullmatch(f) for f in fields):
        return "."
    dotted = next((f for f in fields if "." in f and any(c.isdigit() for c in f)), None)
    if dotted is not None:
        raise DataError(
            f"{path}: numbers are written with decimal commas and with '.' ({dotted!r}); "
            f"export with one decimal mark and no thousands separator"
        )
    commas = [f for f in fields if _DECIMAL_COMMA.fullmatch(f)]
    if all(_THOUSANDS.fullmatch(f) for f in commas):
        raise DataError(
            f"{path}: every number with a comma has three digits after it ({commas[0]!r}): a thousands "
            "separator and a decimal comma cannot be told apart; export with '.' as the decimal mark "
            "and no thousands separator"
        )
    return ","


def _is_number(token, decimal="."):
    if decimal == ",":
        token = token.replace(",", ".")
    try:
        float(token)
    except ValueError:
        return False
    return True


def resolve_names(raw, mapping, path):
    """(names, units, notes) of raw header names: ``columns.header_names`` (aliases, units
    in the names, weak roles, the column map {role: raw name}), naming ``path`` in errors."""
    try:
        return cols.header_names(raw, mapping)
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None


def layout(path, columns=None):
    """Header of a text table: separator, raw names, table names, units row, header lines.

    Raises DataError for an empty file, an empty or duplicate column name, or a column map
    naming a column the file lacks."""
    head = read_head(path, 2 + _MAX_COMMENTS)
    comments = []
    while head and (not head[0].strip() or head[0].lstrip().startswith("#")):
        comments.append(head.pop(0).strip().lstrip("#").strip())
    if not head:
        raise DataError(f"{path}: empty file; expected a header row of column names")
    label, sep = separator(head[0])
    raw = split(head[0], sep)
    if len(raw) > MAX_COLUMNS:
        raise DataError(
            f"{path}, line {len(comments) + 1}: the header row has {len(raw)} fields; a "
            f"record has at most {MAX_COLUMNS} columns (a one-line file, or the wrong "
            f"separator?)"
        )
    while len(raw) > 1 and raw[-1] == "" and raw[-2] != "":  # a separator ending the header line
        raw.pop()
    data_fields = split(head[1], sep) if len(head) > 1 else []
    if sep == r"\s+" and data_fields and len(raw) != len(data_fields):  # names with spaces,
        wide = [f.strip() for f in re.split(r"\s{2,}", head[0].strip())]  # two or more apart
        raw = wide if len(wide) == len(data_fields) else raw
    pad = len(data_fields) - len(raw)  # ... and each data line: empty fields, left out
    pad = pad if 0 < pad <= 2 and not any(data_fields[len(raw) :]) else 0
    index = len(raw) > 1 and raw[0] == "" and all(raw[1:])  # pandas' df.to_csv() index
    if any(not r for r in raw[index:]):
        raise DataError(
            f"{path}: empty column name at position {raw.index('', index) + 1} of the header row {head[0]!r}"
        )
    # a units row holds unit names and no number; a data row with one mistyped cell is data
    second = split(head[1], sep)[index:] if len(head) > 1 else []
    decimal = decimal_mark(head[1:], sep, path)
    number = lambda t: _is_number(t, decimal)  # noqa: E731
    units_row = any(t and not number(t) for t in second) and not any(t and number(t) for t in second)
    names, named_units, notes = resolve_names(raw[index:], columns, path)
    cols.check_duplicates(raw[index:], names, path)
    if index:
        names, named_units = [INDEX] + names, [""] + named_units
    nheader = 2 if units_row else 1
    row = split(head[1], sep) if units_row else []
    row += [""] * (len(names) - len(row))
    cols.check_unit_agreement(raw, row if units_row else [], named_units, path)
    # a units row wins over the unit in a name; an empty cell takes the name's
    stored = {n: (r if units_row and r else u) for n, r, u in zip(names, row, named_units) if (units_row and r) or u}
    return {
        "label": label,
        "sep": sep,
        "raw": raw,
        "names": names,
        "nheader": nheader,
        "skip": len(comments) + nheader,
        "comments": [c for c in comments if c],
        "stored": stored,
        "notes": notes,
        "units_row": units_row,
        "pad": pad,
        "variant": f"{label}, {nheader} header line{'s' if nheader > 1 else ''}"
        + (", unnamed index column" if index else "")
        + (", decimal comma" if decimal == "," else ""),
        "index": index,
        "decimal": decimal,
    }


class Origin(NamedTuple):
    """Where a text reader's table came from, as the reader found it (:func:`finish_table`)."""

    path: object  # the file read
    digest: str  # its content digest (meta.digest)
    fmt: str  # the format's name
    variant: str  # the layout found ("csv, 2 header lines", ...)
    stored: dict  # {column: unit as written in the file}
    dropped: int = 0  # trailing all-zero rows dropped
    notes: tuple = ()  # the reader's own warnings
    extra: dict = None  # further RecordMeta fields (comments, the file's header)
    have: tuple = None  # the file's columns as a missing-column message lists them


def finish_table(table, origin, require, t_before=None, first_row=0, names=None):
    """Shared tail of the text readers for a table read from ``origin`` (an :class:`Origin`):
    warnings, unit conversion, a required shear stress derived from friction and normal
    stress (``meta.derive_shear_stress``), the columns ``names`` kept (None: all), required
    columns, time check (continued from ``t_before``, row numbers from ``first_row``, for
    chunks) and the metadata convention."""
    path, dropped = origin.path, origin.dropped
    if names is not None:
        table = table[[c for c in table.columns if c in names or c in meta.DERIVED_FROM]]
    warnings = source.notes(source.describe(path)) + list(origin.notes)
    if dropped:
        warnings.append(f"dropped {dropped} trailing all-zero row(s) (truncated export?)")
    units = cols.apply_units(table, origin.stored, warnings)
    derived = meta.derive_shear_stress(table, units, require, warnings)
    if names is not None:
        table = table[[c for c in table.columns if c in names]]
    meta.require(table, require, path, origin.have)
    if "time" in table:
        meta.check_time(table["time"].to_numpy(), path, first_row=first_row, before=t_before)
    extra = {"rows_dropped": dropped, **(origin.extra or {}), **derived}
    return meta.finish(
        table,
        path=path,
        digest=origin.digest,
        fmt=origin.fmt,
        variant=origin.variant,
        units=units,
        warnings=warnings,
        extra=extra,
    )


def _drop_index(table, lay, path, first_row=0):
    """Drop the unnamed first column when it holds integers (a pandas index); else refuse."""
    if not lay["index"]:
        return table, []
    idx = table[INDEX].to_numpy()
    bad = np.flatnonzero(idx != np.round(idx))
    if bad.size:
        raise DataError(
            f"{path}: the first column has no name and is not an index (data row "
            f"{bad[0] + first_row}: {idx[bad[0]]!r} is not an integer); name it in "
            f"the header row"
        )
    lay["stored"].pop(INDEX, None)
    return table.drop(columns=[INDEX]), ["dropped the unnamed first column (a pandas index: integer row labels)"]


def _finish(table, lay, path, digest, fmt, dropped, require, t_before=None, first_row=0, names=None):
    table, notes = _drop_index(table, lay, path, first_row)
    notes += lay["notes"]
    if lay["decimal"] == ",":
        notes.append("numbers read with a decimal comma (0,5 = 0.5)")
    unitless = [n for n in lay["names"] if n in cols.COLUMNS and n not in lay["stored"]]
    if not lay["units_row"] and unitless:
        notes.append(
            "no units row: canonical columns assumed in canonical units"
            + (f" ({', '.join(unitless)})" if len(unitless) < len(lay["names"]) else "")
        )
    have = tuple(cols.describe_header(lay["raw"][lay["index"] :], lay["names"][lay["index"] :]))
    origin = Origin(
        path,
        digest,
        fmt,
        lay["variant"],
        lay["stored"],
        dropped,
        tuple(notes),
        extra={"comments": lay["comments"]} if lay["comments"] else None,
        have=have,
    )
    return finish_table(table, origin, require, t_before, first_row, names)


def read(path, require=("time",), columns=None, fmt=NAME):
    """Read a reduced CSV/TSV table (or, with ``columns``, a generic one) into a tidy
    DataFrame with metadata: ``record_meta(table)`` (see ``stzlab.data.meta``).

    ``columns`` maps table names to the file's column names ({"time": "t_s"}); unmapped
    columns keep sanitised names. Without a units row, mapped and aliased canonical
    columns are assumed to be in canonical units (noted in the warnings).
    """
    lay = layout(path, columns)
    digest = meta.Digest(path)  # hashes while pandas parses
    table, dropped = parse_numeric(path, lay["names"], lay["skip"], lay["sep"], lay["pad"], lay["decimal"])
    meta.require_rows(table, path, dropped)
    return _finish(table, lay, path, digest, fmt, dropped, require)


def iter_chunks(path, rows, require=("time",), columns=None, fmt=NAME, names=None):
    """Yield the table in chunks of at most ``rows`` rows (``record_meta(chunk).chunk``), with the
    same checks as ``read`` (time is checked across chunk boundaries). ``names``: the
    columns to return (None: all); every column is parsed and checked (NaN cells, trailing
    all-zero rows are decided on all of them, as in ``read``), the others are dropped."""
    lay = layout(path, columns)
    digest = meta.Digest(path)
    t_before = None
    for table, first, dropped in iter_numeric(
        path, lay["names"], lay["skip"], lay["sep"], rows, lay["pad"], lay["decimal"]
    ):
        chunk = _finish(
            table, lay, path, digest, fmt, dropped, require, t_before=t_before, first_row=first, names=names
        )
        with_record_meta(chunk, chunk=Chunk(first, len(chunk)))
        if len(chunk) and "time" in chunk:
            t_before = float(chunk["time"].iloc[-1])
        yield chunk


#: the fallback: any other text file is a CSV/TSV table (asked last); with a column map it
#: is read as "generic"
FORMAT = Format(NAME, "a CSV/TSV table", read, iter_chunks, probe=lambda head: True, order=1000, column_map="generic")
