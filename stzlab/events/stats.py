"""Statistics of event catalogues: the one implementation of every catalogue statistic.

Per-record summaries, the transient rule (which events count as "late"), recurrence and
its coefficient of variation (sample standard deviation, ddof = 1), drops, loading slopes,
stick phases and group statistics over records (the paper's Fig. 8).
"""

import math

import numpy as np
import pandas as pd

from ..errors import DataError
from ..units import COLUMNS
from .catalogue import CATALOG_COLUMNS, plain, records


#: Per-record summary statistics, in the order they are reported.
SUMMARY_KEYS = (
    "n_events",
    "recurrence_mean",
    "recurrence_std",
    "recurrence_cv",
    "stress_drop_mean",
    "stress_drop_std",
    "thickness_drop_mean",
    "mu_peak_mean",
    "mu_trough_mean",
    "aseismic_fraction",
)


def finite_mean(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else math.nan


def finite_std(values):
    """Sample standard deviation (ddof=1); NaN for fewer than two values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.std(v, ddof=1)) if v.size > 1 else math.nan


def summarize(catalogue):
    """Summary statistics of one record's catalogue, keys :data:`SUMMARY_KEYS`.

    Means and sample standard deviations (ddof=1) over the events where the value is
    defined; ``recurrence_cv`` = std/mean; ``mu_trough_mean`` = mean(mu_peak - mu_drop);
    ``aseismic_fraction`` comes from ``catalogue.attrs`` (set by :func:`detect`).
    """
    rec_mean, rec_std = finite_mean(catalogue["recurrence"]), finite_std(catalogue["recurrence"])
    return {
        "n_events": int(len(catalogue)),
        "recurrence_mean": rec_mean,
        "recurrence_std": rec_std,
        "recurrence_cv": rec_std / rec_mean if rec_mean else math.nan,
        "stress_drop_mean": finite_mean(catalogue["stress_drop"]),
        "stress_drop_std": finite_std(catalogue["stress_drop"]),
        "thickness_drop_mean": finite_mean(catalogue["thickness_drop"]),
        "mu_peak_mean": finite_mean(catalogue["mu_peak"]),
        "mu_trough_mean": finite_mean(catalogue["mu_peak"] - catalogue["mu_drop"]),
        "aseismic_fraction": float(catalogue.attrs.get("aseismic_fraction", math.nan)),
    }


def to_json_dict(catalogue):
    """``{"summary": {...}, "events": [{...}, ...]}`` with NaN rendered as None (null)."""
    return {"summary": {k: plain(v) for k, v in summarize(catalogue).items()},
            "events": records(catalogue[list(CATALOG_COLUMNS)])}


#: Columns of :func:`group_statistics` besides the grouping key.
GROUP_COLUMNS = ("n_records", "n_events", "recurrence_mean", "recurrence_std", "recurrence_cv",
                 "stress_drop_mean", "stress_drop_std")


def group_statistics(catalogues, by="normal_stress", resolution=0.1):
    """Recurrence and stress drop per value of a record property (the paper's Fig. 8).

    catalogues : iterable of catalogue DataFrames, each with ``attrs[by]`` (``detect``
        stores the record's median ``normal_stress`` [MPa]).
    resolution : records whose ``by`` values round to the same multiple of this are one
        group (0.1 MPa default); None = exact values.
    Events are pooled over the records of a group (each recurrence is measured within its
    own record). Returns a DataFrame with column ``by`` and :data:`GROUP_COLUMNS`.
    """
    groups = {}
    for i, cat in enumerate(catalogues):
        key = cat.attrs.get(by)
        if key is None or not np.isfinite(key):
            src = cat.attrs.get("source") or f"catalogue {i}"
            raise DataError(f"{src}: no {by!r} value to group by (the table needs a {by!r} column)")
        if resolution:
            key = round(round(float(key) / resolution) * resolution, 10)
        groups.setdefault(key, []).append(cat)
    rows = []
    for key in sorted(groups):
        cats = groups[key]
        rec = np.concatenate([c["recurrence"].to_numpy(float) for c in cats])
        drop = np.concatenate([c["stress_drop"].to_numpy(float) for c in cats])
        m, s = finite_mean(rec), finite_std(rec)
        rows.append({by: key, "n_records": len(cats), "n_events": int(sum(len(c) for c in cats)),
                     "recurrence_mean": m, "recurrence_std": s,
                     "recurrence_cv": s / m if m else math.nan,
                     "stress_drop_mean": finite_mean(drop), "stress_drop_std": finite_std(drop)})
    out = pd.DataFrame(rows, columns=[by, *GROUP_COLUMNS])
    out.attrs["units"] = {by: COLUMNS.get(by, ""), "recurrence_mean": "s", "recurrence_std": "s",
                          "stress_drop_mean": "MPa", "stress_drop_std": "MPa"}
    return out

