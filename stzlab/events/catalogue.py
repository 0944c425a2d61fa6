"""The event catalogue schema (one row per slip event, lab units) and JSON-ready rows.

One schema serves lab records, simulations and published catalogues, so a model-data
comparison compares like with like.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import DataError
from ..recordmeta import as_dict, from_mapping, meta_as, register, with_meta_as
from .columns import Columns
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
    "gap_in_drop": "s",
}

#: Catalogue columns a catalogue file may lack (written before they existed): read as NaN.
OPTIONAL_COLUMNS = ("gap_in_drop",)

#: Catalogue columns holding text, not numbers.
TEXT_COLUMNS = ("event_class",)


def make_catalogue(t_onset, **columns):
    """A catalogue DataFrame from event onsets [s] and any of the other catalogue columns
    (:func:`catalogue_columns` as a DataFrame).

    Columns not given are NaN (None for text columns), except the derivable ones:
    ``duration`` = t_end - t_onset, ``stress_drop`` = shear_stress_peak -
    shear_stress_trough, ``recurrence`` = time since the previous onset (NaN for the first
    event), ``fall_rate`` = stress_drop / duration [MPa/s] (mean rate of fall). Rows are sorted by onset. Use it to put
    a published catalogue into the same schema (see tests/events/test_events.py, NIED FB03-087).
    """
    return catalogue_columns(t_onset, **columns).to_frame()


def catalogue_columns(t_onset, **columns):
    """:func:`make_catalogue` as :class:`~stzlab.events.columns.Columns` (no pandas: what
    ``stzlab events`` prints as JSON)."""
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
    cat = Columns({name: data.get(name, nan) for name in CATALOG_COLUMNS})
    return with_catalogue_meta(cat, CatalogueMeta(units=dict(CATALOG_COLUMNS)))


@register("catalogue")
@dataclass(frozen=True)
class CatalogueMeta:
    """The metadata of an event table (a catalogue, a plateau table or per-group statistics).

    units               {column: unit}
    source              the record the events were found in (or the catalogue file read)
    format              "catalogue" when read from a catalogue file
    record_duration     time span of the record [s]
    warnings            notes from the detector (time scale, friction, gaps, stresses)
    plausibility        notes on the record's values outside the lab limits
    settings            the detector's effective settings (``DetectorSettings`` as a dict)
    slip_source         which column the slip came from
    normal_stress       median normal stress of the record [MPa]
    aseismic_fraction   share of the load-point displacement not released in events
    group               {column: median value} of the record, for grouping catalogues
    steps               ((t_start, t_end), ...) velocity steps between plateaus [s]
    extra               anything else (kept)
    """

    units: dict = field(default_factory=dict)
    source: str = ""
    format: str = ""
    record_duration: float | None = None
    warnings: tuple = ()
    plausibility: tuple = ()
    settings: dict = field(default_factory=dict)
    slip_source: str | None = None
    normal_stress: float | None = None
    aseismic_fraction: float = math.nan
    group: dict = field(default_factory=dict)
    steps: tuple = ()
    extra: dict = field(default_factory=dict)

    def to_dict(self):
        """The flat JSON layout (for a Parquet file's ``stzlab`` metadata)."""
        return as_dict(self)

    def value_of(self, name):
        """The record property ``name`` to group by: ``group[name]``, else the median
        ``normal_stress`` [MPa] for that name; None when the catalogue has none."""
        if name in self.group:
            return self.group[name]
        return self.normal_stress if name == "normal_stress" else None

    @classmethod
    def from_dict(cls, values):
        """A catalogue record from the flat layout."""
        return from_mapping(cls, values)


def catalogue_meta(table):
    """The :class:`CatalogueMeta` of ``table`` (``recordmeta.meta_as``: the attached one, else
    one made from another record's layout or flat attrs, else the empty one)."""
    return meta_as(table, CatalogueMeta)


def with_catalogue_meta(table, meta=None, **changes):
    """Attach ``meta`` (default: the table's own) with ``changes`` applied
    (``dataclasses.replace``) to ``table``; returns ``table``."""
    return with_meta_as(table, CatalogueMeta, meta, **changes)


def plain(value):
    """JSON-ready scalar: numpy -> python, NaN/inf -> None."""
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def records(table):
    """Rows of a DataFrame (or :class:`~stzlab.events.columns.Columns`) as JSON-ready dicts
    (python scalars, NaN -> None)."""
    rows = table.rows() if isinstance(table, Columns) else table.to_dict(orient="records")
    return [{k: plain(v) for k, v in row.items()} for row in rows]


def is_catalogue(names):
    """True when the column ``names`` of a table are those of an event catalogue (every
    catalogue column present: what ``stzlab events --out`` writes)."""
    return set(CATALOG_COLUMNS) - set(OPTIONAL_COLUMNS) <= {str(n).strip() for n in names}


def read_catalogue(path):
    """An event catalogue written by ``stzlab events --out`` (CSV, gzip-compressed or not,
    or Parquet, by its content): numbers as floats (empty cells NaN), the text
    columns as text; a second row of units is skipped. Raises DataError when a numeric
    column holds text."""
    import pandas as pd
    import pyarrow.parquet as pq

    try:
        with open(path, "rb") as handle:
            magic = handle.read(4)
        parquet = magic == b"PAR1"
        if parquet:
            table = pq.read_table(path).to_pandas()
        else:
            table = pd.read_csv(
                path,
                dtype=str,
                keep_default_na=False,
                skipinitialspace=True,
                compression="gzip" if magic[:2] == b"\x1f\x8b" else None,
            )
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: cannot read the catalogue: {' '.join(str(exc).split())}") from None
    if not parquet and len(table) and not _number(table["t_onset"].iloc[0]):
        table = table.iloc[1:].reset_index(drop=True)  # a units row
    for name in table.columns:
        if name in TEXT_COLUMNS or pd.api.types.is_numeric_dtype(table[name]):
            continue
        cells = table[name].astype(str).str.strip()
        values = pd.to_numeric(cells.replace({"": "nan", "None": "nan"}), errors="coerce")
        bad = values.isna() & ~cells.str.lower().isin(["", "nan", "none", "null"])
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(f"{path}: catalogue column {name!r}, data row {row}: {cells.iloc[row]!r} is not a number")
        table[name] = values.astype(float)
    for name in OPTIONAL_COLUMNS:
        if name not in table.columns and "t_onset" in table.columns:
            table[name] = np.nan
    units = {c: CATALOG_COLUMNS.get(c, "") for c in table.columns}
    return with_catalogue_meta(table, CatalogueMeta(source=str(path), format="catalogue", units=units))


def _number(text):
    try:
        float(text)
    except (TypeError, ValueError):
        return str(text).strip() == ""
    return True
