"""The numeric body of a delimited table (text and xlook ASCII readers): parsed by pandas'
C engine into float64 columns, whole or in chunks, every refused cell (non-numeric, empty,
NaN, infinite, beyond ``units.HUGE``) named by file, line and column, and trailing all-zero
rows (a logger's padding) counted and dropped.
"""

import re

import numpy as np

from ...errors import DataError
from ...units import HUGE
from . import source


def _csv_kwargs(names, skiprows, sep, pad=0, decimal="."):
    """pandas' arguments for the data block; ``pad``: empty fields after the last column of
    every row (a separator ending each line), parsed and left out; ``decimal``: the decimal
    mark ("," in a European export, ``text.decimal_mark``)."""
    kwargs = {
        "sep": sep,
        "header": None,
        "names": list(range(len(names) + pad)),
        "skiprows": skiprows,
        "engine": "c",
        "encoding_errors": "replace",
        "skip_blank_lines": True,
        "decimal": decimal,
    }
    if pad:
        kwargs["usecols"] = list(range(len(names)))
    if sep != r"\s+":
        kwargs["skipinitialspace"] = True
    return kwargs


def _parse_error(path, names, kwargs, exc):
    """DataError for a pandas parsing failure, naming line and column when it can (a
    DataError raised while parsing already does, and names the file: as it is)."""
    if isinstance(exc, DataError):
        return exc
    import pandas as pd

    if isinstance(exc, pd.errors.ParserError):
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:  # pandas counts file lines, skipped header lines included
            return DataError(
                f"{path}, line {m.group(2)}: {m.group(3)} fields where the header has "
                f"{len(names)} ({names}); every row needs one field per column"
            )
        return DataError(f"{path}: {_one_line(exc)} (expected {len(names)} fields per row: {names})")
    _raise_non_numeric(path, names, kwargs)
    return DataError(f"{path}: cannot parse numbers: {_one_line(exc)}")


def _check_nan(table, names, skiprows, first_row, path):
    """Refuse empty, NaN, infinite and huge (beyond units.HUGE) cells alike, naming the first
    one's line and column; and a first data row with more fields than the header (pandas
    reads it as an index)."""
    import pandas as pd

    if not isinstance(table.index, pd.RangeIndex):
        raise DataError(
            f"{path}: line {skiprows + first_row + 1} (data row {first_row}) has more fields "
            f"than the header's {len(names)} ({names})"
        )
    bad = [
        (int(np.argmax(m)), col)
        for col, m in enumerate(~(np.abs(table[c].to_numpy()) <= HUGE) for c in table.columns)
        if m.any()
    ]
    if bad:
        row, col = min(bad)
        value = table.iloc[row, col]
        row += first_row
        what = (
            "empty or NaN"
            if np.isnan(value)
            else f"infinite ({value:g})"
            if np.isinf(value)
            else f"huge ({value:g}, beyond {HUGE:g}: too large to compute with)"
        )
        raise DataError(
            f"{path}: {what} cell at line {skiprows + row + 1} (data row {row}),"
            f" column {col + 1} ({names[col]!r}); every cell must hold a finite number"
        )


def parse_numeric(path, names, skiprows, sep, pad=0, decimal="."):
    """Parse the data block of a text table into float64 columns named ``names``.

    ``skiprows`` header lines are skipped. Raises DataError naming file, line and column
    for a non-numeric cell, a row with too many fields, or a NaN/empty cell. Returns
    (table, dropped) where ``dropped`` counts trailing all-zero rows removed.
    """
    import pandas as pd  # lazily: stzlab events reads a Parquet record's columns without pandas

    kwargs = _csv_kwargs(names, skiprows, sep, pad, decimal)
    try:
        with source.opened(path) as src:
            table = pd.read_csv(src, dtype=np.float64, **kwargs)
    except ValueError as exc:
        raise _parse_error(path, names, kwargs, exc) from None
    table.columns = list(names)
    dropped = _trailing_zero_rows(table)
    if dropped:
        table = table.iloc[: len(table) - dropped]
    _check_nan(table, names, skiprows, 0, path)
    return table, dropped


def iter_numeric(path, names, skiprows, sep, rows, pad=0, decimal="."):
    """Chunked ``parse_numeric``: yields (table, first_row, dropped) with at most ``rows``
    rows each; trailing all-zero rows are dropped from the end of the file (``dropped`` is
    non-zero on the last chunk only). All-zero chunks are held back until a non-zero row
    follows, so memory stays ~ one chunk unless the file ends in a long zero run."""
    import pandas as pd

    kwargs = _csv_kwargs(names, skiprows, sep, pad, decimal)
    held, first = [], 0
    try:
        with source.opened(path) as src, pd.read_csv(src, dtype=np.float64, chunksize=int(rows), **kwargs) as reader:
            for chunk in reader:
                chunk.columns = list(names)
                _check_nan(chunk, names, skiprows, first, path)
                held.append((chunk, first))
                first += len(chunk)
                if _trailing_zero_rows(chunk) < len(chunk):  # has a non-zero row
                    for table, start in held[:-1]:
                        yield table, start, 0
                    held = held[-1:]
    except ValueError as exc:
        raise _parse_error(path, names, kwargs, exc) from None
    if held:  # held[0] may hold non-zero rows; any later held chunk is all zeros
        table, start = held[0]
        tail = _trailing_zero_rows(table)
        dropped = tail + sum(len(t) for t, _ in held[1:])
        yield table.iloc[: len(table) - tail], start, dropped


def _raise_non_numeric(path, names, kwargs):
    import pandas as pd

    with source.opened(path) as src:
        text = pd.read_csv(src, dtype=str, keep_default_na=False, **kwargs)
    for col in text.columns:
        cells = text[col].str.strip()
        written = cells.str.replace(",", ".", regex=False) if kwargs["decimal"] == "," else cells
        numbers = pd.to_numeric(written.replace("", "nan"), errors="coerce")
        bad = numbers.isna() & ~cells.str.lower().isin(["", "nan", "na", "n/a", "null"])
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(
                f"{path}: non-numeric cell {cells.iloc[row]!r} at line "
                f"{kwargs['skiprows'] + row + 1} (data row {row}), column {col + 1} "
                f"({names[col]!r}); expected a number{_comma_hint(cells.iloc[row], kwargs)}"
            )


def _comma_hint(cell, kwargs):
    """A hint for a refused cell written with a decimal comma ("0,123")."""
    if kwargs["decimal"] == "," or not re.fullmatch(r"[+-]?\d*,\d+([eE][+-]?\d+)?", cell):
        return ""
    return (
        " (a decimal comma? stzlab reads them when fields are separated by ';' or tabs and the "
        "first data rows have them; else export with '.' as the decimal mark)"
    )


def _trailing_zero_rows(table):
    """Count trailing rows whose values (record numbers aside) are all zero."""
    columns = [table[c].to_numpy() for c in table.columns if c != "rec"]
    if not columns or len(table) == 0 or any(c[-1] != 0 for c in columns):
        return 0  # the usual case, decided by the last row alone
    last = -1
    for c in columns:
        nonzero = np.flatnonzero(c != 0)
        if nonzero.size:
            last = max(last, int(nonzero[-1]))
    return len(table) - 1 - last


def _one_line(exc):
    return " ".join(str(exc).split())
