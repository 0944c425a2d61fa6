"""Records as column stores: what the detector reads, by row range, and the checks it
makes on every range it reads.

The detector never needs a whole record at once (docs/events.md §Streaming). It reads
from a *store*: any object with

- ``n_rows`` (int) and ``names`` (the canonical columns present with at least one finite
  value, e.g. ``time``, ``shear_stress``, ``normal_stress``, ``layer_thickness``),
- ``read(names, start, stop)`` -> {name: float64 array of rows start..stop-1},
- ``attrs`` (dict: ``source`` and whatever provenance the reader recorded).

:class:`TableStore` wraps an in-memory DataFrame; ``stzlab.data.store`` spills a file of
any length into one. Lab units throughout: s, MPa, µm.
"""

import numpy as np
import pandas as pd

from ..errors import DataError
from .scan import absurd_rows

#: Canonical columns the detector may use (time and shear_stress are required).
DETECTOR_COLUMNS = ("time", "shear_stress", "mu", "normal_stress", "layer_thickness",
                    "slip", "ec_disp", "lp_disp")


class TableStore:
    """Column store over a pandas DataFrame (columns converted to float once; text that
    is not a number becomes NaN, as in ``signal.column``)."""

    def __init__(self, table):
        if not isinstance(table, pd.DataFrame):
            raise DataError(f"detect needs a pandas DataFrame, got {type(table).__name__}")
        self.table = table
        self.n_rows = len(table)
        self.attrs = {"source": str(table.attrs.get("source", ""))}
        self._raw = {}
        for name in DETECTOR_COLUMNS:
            if name in table.columns:
                values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
                if name in ("time", "shear_stress") or not np.all(np.isnan(values)):
                    self._raw[name] = values
        self.names = tuple(self._raw)

    def read(self, names, start, stop):
        return {name: self._raw[name][start:stop] for name in names if name in self._raw}

    def original(self, name, row):
        """The value of ``name`` at ``row`` as the table holds it (for messages)."""
        return self.table[name].iloc[row]


def require_columns(store):
    """DataError unless the store has time and shear_stress and at least 3 rows."""
    for name in ("time", "shear_stress"):
        if name not in store.names:
            raise DataError(f"table has no {name!r} column (columns: {list(store.names)}); "
                            f"slip-event detection needs 'time' [s] and 'shear_stress' [MPa]")
    if store.n_rows < 3:
        raise DataError(f"table has {store.n_rows} rows; slip-event detection needs at least 3")


def check_rows(store, t, tau, first, t_before=None, absurd=None):
    """DataError for the first bad row of rows ``first``.. (arrays t [s], tau [MPa]):
    a non-finite time or stress, a stress absurdly far outside the record (``absurd`` =
    (lo, hi, limit) from the sampled record, see scan.absurd_limits), or a time that does
    not increase strictly (``t_before``: the time of row first-1, if any)."""
    for name, values in (("time", t), ("shear_stress", tau)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            row = first + int(bad[0])
            shown = store.original(name, row) if hasattr(store, "original") else float(values[bad[0]])
            raise DataError(f"row {row}, column {name!r}: value {shown!r} "
                            f"is not a finite number ({bad.size} such row(s))")
    if absurd is not None:
        i, count = absurd_rows(tau, absurd)
        if count:
            raise DataError(f"row {first + i}, column 'shear_stress': {float(tau[i]):.6g} MPa is absurdly far "
                            f"outside the record ({absurd[0]:.6g} to {absurd[1]:.6g} MPa for 99.8 % of it; "
                            f"{count} such row(s)); remove or repair the row (a logging spike?)")
    step = np.diff(t) if t_before is None else np.diff(np.concatenate(([t_before], t)))
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + (1 if t_before is None else 0)
        prev = t[i - 1] if i > 0 else t_before
        raise DataError(f"row {first + i}, column 'time': {float(t[i]):g} s does not increase on row "
                        f"{first + i - 1} ({float(prev):g} s); time must increase strictly")
