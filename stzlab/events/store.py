"""Records as column stores: what the detector reads, by row range, and the checks it
makes on every range it reads.

The detector never needs a whole record at once (docs/events.md §Streaming). It reads
from a *store*: any object with

- ``n_rows`` (int) and ``names`` (the canonical columns present with at least one finite
  value, e.g. ``time``, ``shear_stress``, ``normal_stress``, ``layer_thickness``),
- ``read(names, start, stop)`` -> {name: float64 array of rows start..stop-1},
- ``source`` (str: the record the rows come from, "" when unknown).

:class:`TableStore` wraps an in-memory DataFrame; ``stzlab.data.store`` spills a file of
any length into one. Lab units throughout: s, MPa, µm.
"""

import math
import typing

import numpy as np

from ..errors import DataError
from ..recordmeta import source_of
from ..units import HUGE
from . import _kernels
from .scan import absurd_bounds, sample_blocks

#: Canonical columns the detector may use (time and shear_stress are required).
DETECTOR_COLUMNS = ("time", "shear_stress", "mu", "normal_stress", "layer_thickness", "slip", "ec_disp", "lp_disp")


class TableStore:
    """Column store over a pandas DataFrame (columns converted to float once; text that
    is not a number becomes NaN, as in ``signal.column``)."""

    def __init__(self, table):
        import pandas as pd  # the Python API's path (stzlab events reads a file store)

        if not isinstance(table, pd.DataFrame):
            raise DataError(f"detect needs a pandas DataFrame, got {type(table).__name__}")
        self.table = table
        self.n_rows = len(table)
        self.source = source_of(table)
        self._raw = {}
        self.notes = []
        for name in DETECTOR_COLUMNS:
            if name in table.columns:
                values = (
                    self._seconds(table[name])
                    if name == "time"
                    else pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
                )
                huge = np.flatnonzero(np.abs(values) > HUGE) if name != "shear_stress" else ()
                if len(huge):  # shear stress has its own rule (absurd samples, check_rows)
                    raise DataError(
                        f"row {huge[0]}, column {name!r}: {values[huge[0]]:g} is too large to "
                        f"compute with (beyond {HUGE:g}; {huge.size} such row(s))"
                    )
                if name in ("time", "shear_stress") or not np.all(np.isnan(values)):
                    self._raw[name] = values
        self.names = tuple(self._raw)

    def _seconds(self, column):
        """A time column in seconds: timedeltas converted, datetimes as seconds since the
        first row (noted), numbers as they are (their unit is s). pandas would turn both
        kinds into nanoseconds, which no threshold in seconds fits."""
        import pandas as pd

        if pd.api.types.is_timedelta64_dtype(column):
            return column.dt.total_seconds().to_numpy(dtype=float)
        if pd.api.types.is_datetime64_any_dtype(column):
            self.notes.append(f"time holds dates: event times are seconds since the first row, {column.iloc[0]}")
            return (column - column.iloc[0]).dt.total_seconds().to_numpy(dtype=float)
        return pd.to_numeric(column, errors="coerce").to_numpy(dtype=float)

    def read(self, names, start, stop):
        return {name: self._raw[name][start:stop] for name in names if name in self._raw}

    def original(self, name, row):
        """The value of ``name`` at ``row`` as the table holds it (for messages)."""
        return self.table[name].iloc[row]


def read_sample(store, names=None):
    """The sampled blocks of a store (``scan.sample_blocks``): a list of {name: array} for
    the columns ``names`` (default: all the store has). Read once and handed to
    ``detect_store(sample=...)`` they serve the caller's own checks too."""
    names = store.names if names is None else tuple(n for n in names if n in store.names)
    return [store.read(names, a, b) for a, b in sample_blocks(store.n_rows)]


def column_names(store):
    """The columns a message about a missing column names: every column of a Parquet file
    (``file_columns``), else those the store holds."""
    return list(getattr(store, "file_columns", store.names))


def require_columns(store):
    """DataError unless the store has time and shear_stress and at least 3 rows."""
    for name in ("time", "shear_stress"):
        if name not in store.names:
            raise DataError(
                f"table has no {name!r} column (columns: {column_names(store)}); "
                f"slip-event detection needs 'time' [s] and 'shear_stress' [MPa]"
            )
    if store.n_rows < 3:
        raise DataError(f"table has {store.n_rows} rows; slip-event detection needs at least 3")


class RowScan(typing.NamedTuple):
    """The pass of :func:`check_rows` over an array's rows (indices are array rows, -1
    when the count is 0): lo, hi (the widest rows lo..hi-1 around the core that are finite
    with strictly rising time); gap_count, gap_first (the intervals t[j+1] - t[j] longer
    than ``gap`` from the row before the core, or lo, to the core's end); sn_first,
    sn_count (core rows with normal stress not > 0)."""

    lo: int
    hi: int
    gap_count: int
    gap_first: int
    sn_first: int
    sn_count: int


_NO_COLUMN = _kernels.readonly(np.empty(0))


def check_rows(store, t, tau, first, core=None, absurd=None, gap=math.inf, sn=None):
    """DataError for the first bad row of the ``core`` rows (a, b) of arrays t [s], tau
    [MPa] (default all; array row a is record row ``first``): a non-finite time or stress,
    a stress absurdly far outside the record (``absurd`` = (lo, hi, limit) from the
    sampled record, see scan.absurd_limits), or a time that does not increase strictly
    (row a on row a-1 too, when there is one). One compiled pass, which also finds the
    :class:`RowScan` it returns (gaps longer than ``gap`` [s], normal stresses ``sn``
    [MPa] not > 0)."""
    a, b = (0, len(t)) if core is None else core
    low, high = (-math.inf, math.inf) if absurd is None else absurd_bounds(absurd)
    w = _kernels.window_rows(
        _kernels.readonly(t),
        _kernels.readonly(tau),
        _NO_COLUMN if sn is None else _kernels.readonly(sn),
        int(a),
        int(b),
        float(low),
        float(high),
        float(gap),
    )
    checked = f"rows {first}-{first + b - a - 1}"  # the count is of these rows, not of the record
    for name, values, bad, count in (("time", t, w.t_first, w.t_count), ("shear_stress", tau, w.y_first, w.y_count)):
        if count:
            row = first + bad - a
            shown = store.original(name, row) if hasattr(store, "original") else float(values[bad])
            raise DataError(
                f"row {row}, column {name!r}: value {shown!r} is not a finite number ({count} such row(s) in {checked})"
            )
    if w.o_count:
        raise DataError(
            f"row {first + w.o_first - a}, column 'shear_stress': {float(tau[w.o_first]):.6g} MPa is "
            f"absurdly far outside the record ({absurd[0]:.6g} to {absurd[1]:.6g} MPa for 99.8 % "
            f"of it; {w.o_count} such row(s) in {checked}); remove or repair the row (a logging spike?)"
        )
    if w.step_first >= 0:
        step = w.step_first
        row = first + step - a
        raise DataError(
            f"row {row}, column 'time': {float(t[step]):g} s does not increase on row "
            f"{row - 1} ({float(t[step - 1]):g} s); time must increase strictly"
        )
    return RowScan(w.lo, w.hi, w.gap_count, w.gap_first, w.sn_first, w.sn_count)
