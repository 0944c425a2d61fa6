"""The event catalogue schema (one row per slip event, lab units) and JSON-ready rows.

One schema serves lab records, simulations and published catalogues, so a model-data
comparison compares like with like.
"""

import math

import numpy as np
import pandas as pd

from ..errors import DataError
from .definitions import stress_drop


#: Catalogue columns (one row per event) and their units ("" = dimensionless).
CATALOG_COLUMNS = {
    "t_onset": "s",
    "t_end": "s",
    "duration": "s",
    "shear_stress_peak": "MPa",
    "shear_stress_trough": "MPa",
    "stress_drop": "MPa",
    "mu_peak": "",
    "mu_drop": "",
    "thickness_drop": "µm",
    "dilation_before": "µm",
    "slip": "µm",
    "peak_slip_rate": "µm/s",
    "loading_slope": "MPa/s",
    "recurrence": "s",
    "fall_rate": "MPa/s",
    "event_class": "",
}

#: Catalogue columns holding text, not numbers.
TEXT_COLUMNS = ("event_class",)


def make_catalogue(t_onset, **columns):
    """A catalogue DataFrame from event onsets [s] and any of the other catalogue columns.

    Columns not given are NaN (None for text columns), except the derivable ones:
    ``duration`` = t_end - t_onset, ``stress_drop`` = shear_stress_peak -
    shear_stress_trough, ``recurrence`` = time since the previous onset (NaN for the first
    event), ``fall_rate`` = stress_drop / duration [MPa/s] (mean rate of fall). Rows are sorted by onset. Use it to put
    a published catalogue into the same schema (see tests/test_events.py, NIED FB03-087).
    """
    unknown = sorted(set(columns) - set(CATALOG_COLUMNS))
    if unknown:
        raise DataError(f"unknown catalogue column(s) {unknown}; known: {list(CATALOG_COLUMNS)}")
    onset = np.asarray(t_onset, dtype=float).ravel()
    n = onset.size
    data = {"t_onset": onset}
    for name in CATALOG_COLUMNS:
        if name in columns and name != "t_onset":
            kind = object if name in TEXT_COLUMNS else float
            values = np.asarray(columns[name], dtype=kind).ravel()
            if values.size != n:
                raise DataError(f"catalogue column {name!r} has {values.size} values for {n} events")
            data[name] = values
    order = np.argsort(onset, kind="stable")
    data = {k: v[order] for k, v in data.items()}
    nan = np.full(n, np.nan)
    if "duration" not in data:
        data["duration"] = data.get("t_end", nan) - data["t_onset"]
    if "stress_drop" not in data:
        data["stress_drop"] = stress_drop(data.get("shear_stress_peak", nan), data.get("shear_stress_trough", nan))
    if "recurrence" not in data:
        data["recurrence"] = np.concatenate(([np.nan], np.diff(data["t_onset"]))) if n else nan
    if "fall_rate" not in data:
        with np.errstate(divide="ignore", invalid="ignore"):
            data["fall_rate"] = np.where(data["duration"] > 0, data["stress_drop"] / data["duration"], np.nan)
    for name in TEXT_COLUMNS:
        data.setdefault(name, np.full(n, None, dtype=object))
    cat = pd.DataFrame({name: data.get(name, nan) for name in CATALOG_COLUMNS})
    cat.attrs["units"] = dict(CATALOG_COLUMNS)
    return cat


def plain(value):
    """JSON-ready scalar: numpy -> python, NaN/inf -> None."""
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def records(table):
    """Rows of a DataFrame as JSON-ready dicts (python scalars, NaN -> None)."""
    return [{k: plain(v) for k, v in row.items()} for row in table.to_dict(orient="records")]

