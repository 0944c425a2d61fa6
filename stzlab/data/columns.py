"""Column names and units shared by every reader: aliases labs use, name sanitising,
unit synonyms and the few unit conversions applied on reading.

A column whose name is an alias of a canonical name (``stzlab.units.COLUMNS``) is renamed
to it; any other column keeps a sanitised version of its own name (lower case, ``_``
between words), because raw channels such as ``Vert_Load`` in bits have no canonical
meaning before calibration.
"""

import re

import numpy as np

from ..errors import DataError
from ..units import COLUMNS


def squash(name):
    """Lower-case ``name`` with everything but letters and digits removed (alias key)."""
    return re.sub(r"[^0-9a-z]", "", str(name).lower())


def sanitise(name):
    """A safe column name: lower case, runs of non-alphanumerics -> ``_``, no edge ``_``."""
    text = re.sub(r"[^0-9a-z]+", "_", str(name).strip().lower()).strip("_")
    return text or "unnamed"


#: squashed alias -> canonical column name (canonical names map to themselves)
ALIASES = {squash(c): c for c in COLUMNS}
ALIASES.update({
    # time
    "time": "time", "times": "time", "timesec": "time", "timeinsec": "time",
    # load-point displacement
    "lpdisp": "lp_disp", "lpdisplacement": "lp_disp",
    # stresses
    "shrstress": "shear_stress", "shearstress": "shear_stress", "tau": "shear_stress",
    "norstress": "normal_stress", "normstress": "normal_stress", "normalstress": "normal_stress",
    "sigman": "normal_stress",
    # displacements, thickness
    "nordisp": "nor_disp", "ecdisp": "ec_disp",
    "layerthick": "layer_thickness", "layerthickness": "layer_thickness",
    # friction, record number, slip rate
    "mu": "mu", "friction": "mu", "rec": "rec", "recnum": "rec", "rownum": "rec",
    "slipvelocity": "slip_rate", "sliprate": "slip_rate",
    "shearstressmpa": "shear_stress", "normalstressmpa": "normal_stress",
    "sheardisp": "lp_disp", "lpdispum": "lp_disp", "thickness": "layer_thickness",
    "layerthicknessum": "layer_thickness", "timesecs": "time",
})

#: unit suffixes a header may carry ("ShearStress_MPa", "Time (s)"): stripped for alias lookup
_SUFFIXES = ("mpa", "microns", "micron", "um", "sec", "s")

#: stored unit spelling (squashed, µ kept) -> (unit, factor to that unit)
_UNIT_SYNONYMS = {
    "": ("", 1.0), ".": ("", 1.0), "-": ("", 1.0), "none": ("", 1.0), "dimensionless": ("", 1.0),
    "s": ("s", 1.0), "sec": ("s", 1.0), "secs": ("s", 1.0), "second": ("s", 1.0),
    "seconds": ("s", 1.0), "ms": ("s", 1e-3), "msec": ("s", 1e-3),
    "µm": ("µm", 1.0), "μm": ("µm", 1.0), "um": ("µm", 1.0), "micron": ("µm", 1.0),
    "microns": ("µm", 1.0), "mic": ("µm", 1.0), "mm": ("µm", 1e3), "m": ("µm", 1e6),
    "mpa": ("MPa", 1.0), "kpa": ("MPa", 1e-3), "pa": ("MPa", 1e-6),
    "µm/s": ("µm/s", 1.0), "um/s": ("µm/s", 1.0), "micron/s": ("µm/s", 1.0), "1/s": ("1/s", 1.0),
}


def normalise_unit(unit):
    """(unit, factor) for a stored unit string; unknown spellings come back unchanged."""
    text = str(unit).strip()
    return _UNIT_SYNONYMS.get(text.lower().replace(" ", ""), (text, 1.0))


def canonical_names(names, aliases=True):
    """Map raw header names to table names: aliases -> canonical, others sanitised. When a
    header has a canonical name itself (``lp_disp``), a column that is only an alias of it
    (``LP_disp``) keeps its raw name (an xlook r-file's output carries both)."""
    out = []
    for name in names:
        key = squash(name)
        if aliases and key not in ALIASES:
            key = next((key[: -len(x)] for x in _SUFFIXES
                        if key.endswith(x) and key[: -len(x)] in ALIASES), key)
        out.append(ALIASES[key] if aliases and key in ALIASES else sanitise(name))
    if aliases:
        exact = {str(n).strip() for n in names} & set(COLUMNS)
        out = [str(raw).strip() if (new in exact and str(raw).strip() != new) else new
               for raw, new in zip(names, out)]
    return out


def check_duplicates(raw, names, path):
    """Raise DataError when two raw columns land on the same table name."""
    seen = {}
    for position, (r, n) in enumerate(zip(raw, names), start=1):
        if n in seen:
            first_pos, first_raw = seen[n]
            raise DataError(
                f"{path}: duplicate column {n!r}: header columns {first_pos} ({first_raw!r}) and "
                f"{position} ({r!r}) both mean {n!r}; keep one of them")
        seen[n] = (position, r)


def apply_units(table, stored_units, warnings):
    """Convert canonical columns stored in a known non-canonical unit (e.g. mm -> µm) and
    return {column: unit}. Unknown units on canonical columns are kept with a warning.
    ``table``: a DataFrame, or a dict of column name -> numpy array (a streamed chunk)."""
    units = {}
    for col in list(table):
        stored = stored_units.get(col)
        canonical = COLUMNS.get(col)
        if stored is None:
            units[col] = canonical if canonical is not None else ""
            continue
        unit, factor = normalise_unit(stored)
        if canonical is None:
            units[col] = unit
        elif unit == canonical:
            if factor != 1.0:
                values = table[col]
                values = (values.to_numpy(dtype=np.float64) if hasattr(values, "to_numpy")
                          else values.astype(np.float64))
                table[col] = values * factor
                warnings.append(f"column {col!r} converted from {stored!r} to {canonical!r}")
            units[col] = canonical
        else:
            warnings.append(f"column {col!r} has unit {stored!r}, expected {canonical!r}; "
                            f"values kept as stored")
            units[col] = str(stored).strip()
    return units
