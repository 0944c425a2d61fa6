"""Doubts about a record's time scale from its event catalogue: stick-slip that recurs every
1e4 s, or a record far longer than a lab run goes without an event, says that the time column
was read in the wrong unit (ms as s). Limits from ``units.LAB_LIMITS``; the reader's
counterpart (the time step) is ``stzlab.data.plausible.time_doubts``."""

import numpy as np

from ..units import LAB_LIMITS, implausible
from ..units import TIME_UNIT_HINT as _MS_HINT


def event_doubts(catalogue, duration):
    """Doubts about the time scale from an event catalogue of a record lasting ``duration``
    [s]: a median recurrence beyond ``LAB_LIMITS["recurrence"]`` (stick-slip every 1e4 s), or
    no event in a record longer than ``LAB_LIMITS["event_free_span"]``."""
    if len(catalogue) == 0:
        high = LAB_LIMITS["event_free_span"][1]
        if duration is not None and np.isfinite(duration) and duration > high:
            return [
                (
                    f"no event in {duration:.3g} s of record, longer than a lab run goes without "
                    f"one (> {high:g} s): {_MS_HINT}"
                )
            ]
        return []
    if "recurrence" not in catalogue.columns:
        return []
    rec = np.asarray(catalogue["recurrence"], dtype=float)
    rec = rec[np.isfinite(rec)]
    if not rec.size or implausible("recurrence", float(np.median(rec))) is None:
        return []
    low, high, unit = LAB_LIMITS["recurrence"]
    return [
        (
            f"events recur every {float(np.median(rec)):.3g} {unit} (median), outside the "
            f"{low:g}-{high:g} {unit} of lab stick-slip: {_MS_HINT}"
        )
    ]
