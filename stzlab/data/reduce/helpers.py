"""Column and row-range helpers of the recipe steps (:mod:`stzlab.data.reduce` and the
xlook-semantics steps of :mod:`stzlab.data.reduce.xlook_steps`): a column as a float64 copy, row
numbers and ranges checked against the table (0-based, ``-1`` the last row, both ends
included), and a table copy with one column set and its unit recorded in ``attrs``.
"""

import numpy as np

from ...errors import DataError, ParameterError
from ...recordmeta import record_meta, with_record_meta
from ...units import COLUMNS


def _column(table, column, step):
    if column not in table.columns:
        raise DataError(f"{step}: no column {column!r}; the table has {list(table.columns)}")
    return np.array(table[column].to_numpy(dtype=np.float64), copy=True)


def _row(table, row, step, name="row"):
    n = len(table)
    if not isinstance(row, (int, np.integer)) or isinstance(row, bool):
        raise ParameterError(f"{step}: {name} must be an integer row number, got {row!r}")
    index = n + row if row < 0 else row
    if not 0 <= index < n:
        raise DataError(f"{step}: {name} {row} is outside the table's rows 0..{n - 1}")
    return int(index)


def _span(table, start, stop, step):
    first, last = _row(table, start, step, "start"), _row(table, stop, step, "stop")
    if last < first:
        raise ParameterError(f"{step}: stop row {stop} comes before start row {start}")
    return first, last


def _row_at_time(table, time, step):
    t = _column(table, "time", step)
    return int(np.argmin(np.abs(t - float(time))))


def _finite_made(step, x, y, how, first=0):
    """ParameterError when the constant operation ``how`` turned finite values of ``x`` into
    inf or NaN in ``y`` (a division by 0, an overflow): never what a reduction wants."""
    with np.errstate(invalid="ignore"):
        made = np.flatnonzero(np.isfinite(x) & ~np.isfinite(y))
    if made.size:
        raise ParameterError(
            f"{step}: {how} gives {y[made[0]]:g} in {made.size} row(s), first row "
            f"{first + made[0]}; a constant cannot make a finite value infinite or NaN "
            f"(division by 0 or overflow)"
        )
    return y


def _units(table):
    return dict(record_meta(table).units)


def _with(table, name, values, unit, replace=None):
    """Copy of ``table`` with column ``name`` set to ``values``; when ``replace`` names an
    existing column it is dropped and ``name`` takes its place."""
    out = table.copy(deep=False)  # copy-on-write: the input keeps its columns
    units = _units(table)
    if replace is not None and replace != name:
        position = list(out.columns).index(replace)
        out = out.drop(columns=[replace])
        units.pop(replace, None)
        if name in out.columns:
            out = out.drop(columns=[name])
        out.insert(min(position, len(out.columns)), name, values)
    else:
        out[name] = values
    units[name] = unit if unit is not None else units.get(name, COLUMNS.get(name, ""))
    return with_record_meta(out, record_meta(table), units={c: units.get(c, "") for c in out.columns})
