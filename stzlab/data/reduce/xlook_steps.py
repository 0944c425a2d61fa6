"""Reduction steps with the semantics of xlook's commands (docs/xlook.md).

They are ordinary recipe steps (``stzlab.data.reduce.STEPS`` holds them): the r-file
interpreter (:mod:`stzlab.data.xlook`) runs every xlook command through one of them, so a
recipe written by ``stzlab reduce --rfile R --to-recipe R.toml`` replays to the same table.

Rows are 0-based; ``stop = -1`` is the last row; ranges include both ends. Rows outside a
range keep the values the output column already had (0 in a new column: xlook allocates
its columns zeroed). Arithmetic is
float64 (xlook computes in float32; docs/xlook.md gives the size of the difference).
"""

import numpy as np

from ...errors import ParameterError
from ...recordmeta import record_meta, with_record_meta
from .helpers import _column, _finite_made, _span, _units, _with

OPS = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}


def target(table, to):
    """Current values of column ``to`` (a copy), or zeros when it does not exist yet."""
    if to in table.columns:
        return np.array(table[to].to_numpy(dtype=np.float64), copy=True)
    return np.zeros(len(table))


def math(table, column, op, value=None, other=None, to=None, start=0, stop=-1, unit=None):
    """xlook ``math``/``math_int``: ``to = column op value`` (``=`` form) or
    ``to = column op other`` (``:`` form, ``other`` a column) over rows start..stop.

    With a column divisor, division by zero gives inf or NaN, as in xlook (IEEE arithmetic);
    labs avoid it by adding a tiny constant to the divisor first (p655_r adds 1e-7 MPa to
    normal stress). A constant that turns finite values into inf or NaN (``/ 0``, overflow)
    is refused: it never means what was wanted.
    """
    if op not in OPS:
        raise ParameterError(f"math: op must be one of {list(OPS)}, got {op!r}")
    if (value is None) == (other is None):
        raise ParameterError("math: give exactly one of value= (a number) or other= (a column)")
    x = _column(table, column, "math")
    y = float(value) if other is None else _column(table, other, "math")
    first, last = _span(table, start, stop, "math")
    to = to or column
    out = target(table, to)
    rows = slice(first, last + 1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out[rows] = OPS[op](x[rows], y if np.isscalar(y) else y[rows])
    if other is None:
        _finite_made("math", x[rows], out[rows], f"{column} {op} {value:g}", first)
    return _with(table, to, out, unit)


def summation(table, column, to=None, unit=None):
    """xlook ``summation``: running sum, ``to[i] = column[i] + to[i-1]`` for i >= 1; row 0
    keeps the value ``to`` had (the column's own value when to == column, 0 in a new column)."""
    x = _column(table, column, "summation")
    to = to or column
    out = np.cumsum(x)
    start = table[to].to_numpy(dtype=np.float64)[0] if (to in table.columns and len(x)) else 0.0
    if len(x):
        out += start - x[0]
    return _with(table, to, out, unit)


def order(table, column, start=0, stop=-1, descending=False):
    """xlook ``order``/``sort``: within rows start..stop keep only rows where ``column``
    exceeds every earlier value of the range (strictly; below, with ``descending``), so the
    kept values increase strictly. All columns lose the same rows.

    As in xlook, when ``stop`` is not the last row, row ``stop`` is always kept (twice when
    it was kept already) and the table's final row is dropped (xlook's row bookkeeping;
    docs/xlook.md).
    """
    x = _column(table, column, "order")
    first, last = _span(table, start, stop, "order")
    seg = -x[first : last + 1] if descending else x[first : last + 1]
    keep = np.ones(seg.size, dtype=bool)
    if seg.size > 1:
        keep[1:] = seg[1:] > np.maximum.accumulate(seg)[:-1]
    n = len(table)
    rows = np.concatenate([np.arange(first), first + np.flatnonzero(keep), np.arange(last, n)])
    removed = (last - first + 1) - int(keep.sum())
    rows = rows[: n - removed]
    return with_record_meta(table.iloc[rows].reset_index(drop=True), record_meta(table))


def relabel(table, names=None, units=None, drop=()):
    """Drop columns ``drop``, rename ``names`` ({old: new}) and set ``units`` ({column:
    unit}, after renaming): how the interpreter numbers a file's columns and, at the end,
    gives them xlook's names (xlook ``r_col``, ``name``)."""
    names, units = dict(names or {}), dict(units or {})
    for c in list(drop) + list(names):
        _column(table, c, "relabel")
    old_units = _units(table)
    out = table.drop(columns=list(drop)).rename(columns=names)
    if out.columns.duplicated().any():
        dup = sorted(set(out.columns[out.columns.duplicated()]))
        raise ParameterError(f"relabel: the result would have duplicate columns {dup}")
    new_units = {names.get(c, c): old_units.get(c, "") for c in table.columns if c not in drop}
    new_units.update(units)
    return with_record_meta(out, record_meta(table), units={c: new_units.get(c, "") for c in out.columns})


def copy(table, column, to, unit=None):
    """Column ``to`` = a copy of ``column`` (e.g. a canonical name beside xlook's name)."""
    return _with(table, to, _column(table, column, "copy"), unit)


def shear_strain(table, column, thickness, to, start=0, stop=-1, unit=None):
    """xlook ``strain``/``cs``: incremental shear strain over rows start..stop,
    ``to[start] = column/thickness`` and then ``+= d(column) / mean(thickness of the two rows)``."""
    d = _column(table, column, "shear_strain")
    h = _column(table, thickness, "shear_strain")
    first, last = _span(table, start, stop, "shear_strain")
    out = target(table, to)
    seg = slice(first, last + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inc = np.diff(d[seg]) / (0.5 * (h[seg][1:] + h[seg][:-1]))
        out[seg] = d[first] / h[first] + np.concatenate([[0.0], np.cumsum(inc)])
    return _with(table, to, out, unit)


def _odd(window, step, span):
    if int(window) < 2:  # forced odd it is 1: a mean of one row, a slope of one point
        raise ParameterError(
            f"{step}: window {window} is a single row, where {step} "
            f"{'does nothing' if step == 'smooth' else 'is undefined'}; give window >= 2 "
            f"(forced odd: 3 rows or more)"
        )
    window = 2 * (int(window) // 2) + 1
    if window > span:
        raise ParameterError(f"{step}: window {window} is longer than the {span} rows of the range")
    return window, window // 2


def running_slope(table, x, y, to, start=0, stop=-1, window=3, unit=None):
    """xlook ``ras``/``slope``: least-squares slope dy/dx in a running window (forced odd)
    centred on each row of start..stop; the first half-window rows take the first slope,
    the last half-window rows the slope one row before the last computed one (xlook)."""
    xs, ys = _column(table, x, "running_slope"), _column(table, y, "running_slope")
    first, last = _span(table, start, stop, "running_slope")
    w, h = _odd(window, "running_slope", last - first + 1)
    out = target(table, to)
    wx = np.lib.stride_tricks.sliding_window_view(xs[first : last + 1], w)
    wy = np.lib.stride_tricks.sliding_window_view(ys[first : last + 1], w)
    dx = wx - wx.mean(axis=1, keepdims=True)
    dy = wy - wy.mean(axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[first + h : last - h + 1] = (dx * dy).sum(axis=1) / (dx * dx).sum(axis=1)
    if h:
        out[first : first + h] = out[first + h]
        out[last - h + 1 : last + 1] = out[last - h - 1] if last - h - 1 >= first else out[first + h]
    return _with(table, to, out, unit)


def smooth(table, column, to=None, start=0, stop=-1, window=3, unit=None):
    """xlook ``smooth``: running mean over a window (forced odd) on rows start..stop. Near
    the start the window is padded with the first value; near the end xlook's running sum
    subtracts the value ``window`` rows before the last row instead of the one leaving the
    window, and that is reproduced (docs/xlook.md)."""
    x = _column(table, column, "smooth")
    first, last = _span(table, start, stop, "smooth")
    w, h = _odd(window, "smooth", last - first + 1)
    to = to or column
    out = target(table, to)
    seg = x[first : last + 1]
    padded = np.concatenate([np.full(h, seg[0]), seg])
    csum = np.concatenate([[0.0], np.cumsum(padded)])
    centres = np.arange(0, seg.size - h)  # rows first .. last-h
    out[first : last - h + 1] = (csum[centres + w] - csum[centres]) / w
    if h:
        base = seg[seg.size - 2 * h :].sum()  # the last 2h values of the range
        gone = x[last - w] if last - w >= 0 else 0.0
        i = np.arange(1, h + 1)
        out[last - h + 1 : last + 1] = (base + i * seg[-1] - (i - 1) * gone) / w
    return _with(table, to, out, unit)


STEPS = {f.__name__: f for f in (math, summation, order, relabel, copy, shear_strain, running_slope, smooth)}
