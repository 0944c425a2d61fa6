"""Column names and units shared by every reader: aliases labs use, name sanitising,
with the unit spellings of ``unit_names``.

A column whose name is an alias of a canonical name (``stzlab.units.COLUMNS``) is renamed
to it; any other column keeps a sanitised version of its own name (lower case, ``_``
between words), because raw channels such as ``Vert_Load`` in bits have no canonical
meaning before calibration. Text headers may carry units in their names
(``Displ(microns)``, ``Time [ms]``, ``Shr_stress_kPa``): ``header_names`` reads them and
gives a role to a name that only suggests it (``Displ`` in µm) when no other column could
hold it. ``apply_map`` applies a user's column map to a table already read.
"""

import re
from collections import Counter

import numpy as np

from ..errors import DataError
from ..recordmeta import record_meta, with_record_meta
from ..units import COLUMNS
from .unit_names import is_unit, normalise_unit


def squash(name):
    """Lower-case ``name`` with everything but letters and digits removed (alias key)."""
    return re.sub(r"[^0-9a-z]", "", str(name).lower())


def sanitise(name):
    """A safe column name: lower case, runs of non-alphanumerics -> ``_``, no edge ``_``."""
    text = re.sub(r"[^0-9a-z]+", "_", str(name).strip().lower()).strip("_")
    return text or "unnamed"


#: squashed alias -> canonical column name (canonical names map to themselves)
ALIASES = {squash(c): c for c in COLUMNS}
ALIASES.update(
    {
        # time
        "time": "time",
        "times": "time",
        "timesec": "time",
        "timeinsec": "time",
        # load-point displacement
        "lpdisp": "lp_disp",
        "lpdisplacement": "lp_disp",
        "loadpointdisplacement": "lp_disp",
        "loadpointdisp": "lp_disp",
        "lpdispl": "lp_disp",
        # stresses
        "shrstress": "shear_stress",
        "shearstress": "shear_stress",
        "tau": "shear_stress",
        "norstress": "normal_stress",
        "normstress": "normal_stress",
        "normalstress": "normal_stress",
        "sigman": "normal_stress",
        # displacements, thickness
        "nordisp": "nor_disp",
        "ecdisp": "ec_disp",
        "layerthick": "layer_thickness",
        "layerthickness": "layer_thickness",
        "thick": "layer_thickness",  # lab spellings: Thick_um, thick(um), Thickness_um
        "gougethickness": "layer_thickness",
        "gougethick": "layer_thickness",
        # friction, record number, slip rate
        "mu": "mu",
        "friction": "mu",
        "frictioncoefficient": "mu",
        "coefficientoffriction": "mu",
        "frictioncoeff": "mu",
        "rec": "rec",
        "recnum": "rec",
        "rownum": "rec",
        "slipvelocity": "slip_rate",
        "sliprate": "slip_rate",
        "shearstressmpa": "shear_stress",
        "normalstressmpa": "normal_stress",
        "sheardisp": "lp_disp",
        "lpdispum": "lp_disp",
        "thickness": "layer_thickness",
        "layerthicknessum": "layer_thickness",
        "timesecs": "time",
    }
)

#: unit suffixes a header may carry ("ShearStress_MPa", "Time (s)"): stripped for alias lookup
_SUFFIXES = ("mpa", "microns", "micron", "um", "sec", "s")


def canonical_names(names, aliases=True):
    """Map raw header names to table names: aliases -> canonical, others sanitised. When a
    header has a canonical name itself (``lp_disp``), a column that is only an alias of it
    (``LP_disp``) keeps its raw name (an xlook r-file's output carries both)."""
    out = []
    for name in names:
        key = squash(name)
        if aliases and key not in ALIASES:
            key = next((key[: -len(x)] for x in _SUFFIXES if key.endswith(x) and key[: -len(x)] in ALIASES), key)
        out.append(ALIASES[key] if aliases and key in ALIASES else sanitise(name))
    if aliases:
        exact = {str(n).strip() for n in names} & set(COLUMNS)
        out = [str(raw).strip() if (new in exact and str(raw).strip() != new) else new for raw, new in zip(names, out)]
    return out


def check_duplicates(raw, names, path):
    """Raise DataError when two raw columns land on the same table name."""
    seen = {}
    for position, (r, n) in enumerate(zip(raw, names), start=1):
        if n in seen:
            first_pos, first_raw = seen[n]
            raise DataError(
                f"{path}: duplicate column {n!r}: header columns {first_pos} ({first_raw!r}) and "
                f"{position} ({r!r}) both mean {n!r}; keep one of them"
            )
        seen[n] = (position, r)


def check_unit_agreement(raw, row, named, path):
    """Refuse (DataError naming ``path``) a column whose name carries one unit (``Time [ms]``)
    over a units row naming another (``s``): either could be right and they differ by a
    factor, so nothing is guessed. A units cell stzlab does not know, or ``-``, ``.`` or empty, claims nothing."""
    for name, written, in_name in zip(raw, row, named):
        written = written.strip()
        if not in_name or written in ("", "-", ".") or not is_unit(written):
            continue
        if normalise_unit(written) != normalise_unit(in_name):
            raise DataError(
                f"{path}: column {name.strip()!r} names the unit {in_name!r} but the units "
                f"row gives {written!r}; make them agree (rename the column or fix the row)"
            )


def apply_units(table, stored_units, warnings):
    """Convert columns stored in a known unit other than the lab unit (e.g. mm -> µm, kPa ->
    MPa, ms -> s) and return {column: unit}. Unknown units on canonical columns are kept
    with a warning.
    ``table``: a DataFrame, or a dict of column name -> numpy array (a streamed chunk)."""
    units = {}
    for col in list(table):
        stored = stored_units.get(col)
        canonical = COLUMNS.get(col)
        if stored is None:
            units[col] = canonical if canonical is not None else ""
            continue
        unit, factor = normalise_unit(stored)
        if canonical is None or unit == canonical:
            if factor != 1.0:  # other columns too: lab units (µm, MPa, s) at every edge
                values = table[col]
                values = values.to_numpy(dtype=np.float64) if hasattr(values, "to_numpy") else values.astype(np.float64)
                table[col] = values * factor
                warnings.append(f"column {col!r} converted from {stored!r} to {unit!r}")
            units[col] = unit
        else:
            warnings.append(f"column {col!r} has unit {stored!r}, expected {canonical!r}; values kept as stored")
            units[col] = str(stored).strip()
    return units


def find_column(columns, name):
    """The column of ``columns`` called ``name``: the exact name, else the only one equal but
    for case and edge spaces, else the one named as ``name`` sanitised; None when there is
    none (or several)."""
    columns = [str(c) for c in columns]
    if name in columns:
        return name
    folded = [c.strip().casefold() for c in columns]
    key = str(name).strip().casefold()
    if folded.count(key) != 1:  # a raw name whose table name is sanitised (Hor_Load. -> hor_load)
        key = sanitise(name)
    return columns[folded.index(key)] if folded.count(key) == 1 else None


def apply_map(table, mapping, path):
    """``table`` (a DataFrame read with its own names) with the column map ``mapping``
    ({role: the table's column}) applied: each named column takes its role, converted to the
    role's unit when its stored unit (the map's ``ROLE=NAME:UNIT``, else attrs, else its name:
    ``Time(ms)``) is a known other one; a
    column already holding the role keeps its values as ``<role>_file``. Raises DataError for
    a mapped column the table lacks."""
    meta = record_meta(table)
    units, warnings = dict(meta.units), list(meta.warnings)
    renames, stored, given = {}, {}, getattr(mapping, "units", {})
    for target, source in mapping.items():
        found = find_column(table.columns, source)
        if found is None:
            raise DataError(
                f"{path}: column map names {source!r} for {target!r}, but the file "
                f"has no such column; its columns are {[str(c) for c in table.columns]}"
            )
        renames[found] = target
        stored[target] = given.get(target) or units.get(found) or split_unit(found)[1] or None
    for target in mapping:
        if target in table.columns and target not in renames:
            renames[target] = f"{target}_file"
            units[f"{target}_file"] = units.get(target, "")
    out = table.rename(columns=renames)
    units = {renames.get(c, c): u for c, u in units.items()}
    found_units = apply_units(out, {k: v for k, v in stored.items() if v}, warnings)
    units.update({k: found_units[k] for k in stored})
    units = {c: units.get(c, "") for c in out.columns}
    return with_record_meta(out, meta, units=units, warnings=tuple(warnings))


# -- units and roles read from header names: "Displ(microns)", "Time [s]", "LP_Disp_mm" -----

_BRACKETED = re.compile(r"^(?P<base>.*?\S)\s*(?:\((?P<p>[^()]*)\)|\[(?P<b>[^\[\]]*)\])\s*$")
#: units recognised after a final ``_`` (``Time_s``, ``Shr_stress_kPa``): case-sensitive, and
#: no single letter but ``s``, so that ``sigma_n``, ``Cycle_N`` and ``sigma_m`` keep their names;
#: nor ``in`` or ``mil``, which end ordinary names (``log_in``): write those ``Name(in)``
_SUFFIX_UNITS = {
    "s",
    "ms",
    "sec",
    "secs",
    "um",
    "µm",
    "μm",
    "mm",
    "microns",
    "micron",
    "MPa",
    "mpa",
    "kPa",
    "kpa",
    "Pa",
    "GPa",
    "kN",
    "um_s",
    "mm_s",
    "psi",
    "ksi",
    "inch",
    "inches",
}
#: base names (squashed) that hold a role only when their unit says so and no other column
#: could hold it: "Displ" in a length unit is the load-point displacement when it is the
#: only displacement; "Effective_Normal_stress" is the normal stress when it is the only one
_WEAK = {
    "displ": "lp_disp",
    "disp": "lp_disp",
    "displacement": "lp_disp",
    "sheardispl": "lp_disp",
    "sheardisplacement": "lp_disp",
    "effectivenormalstress": "normal_stress",
    "effnormalstress": "normal_stress",
    "sigmaeff": "normal_stress",
    "effectivestress": "normal_stress",
    "normal": "normal_stress",
    "shear": "shear_stress",
    "layer": "layer_thickness",
}
#: a role's competitors: other columns whose base contains this text in a unit of the same kind
_KIN = {"lp_disp": "disp", "normal_stress": "normal", "shear_stress": "shear", "layer_thickness": "thick"}


def split_unit(name):
    """(base, unit) of a header name that carries its unit: ``Name(unit)``, ``Name [unit]``
    or ``Name_unit``, with a unit stzlab knows (``is_unit``); (name, "") otherwise, so that
    ``Shear (corrected)`` and ``sigma_n`` keep their whole names."""
    text = str(name).strip()
    m = _BRACKETED.match(text)
    if m:
        unit = (m.group("p") if m.group("p") is not None else m.group("b")).strip()
        return (m.group("base").strip(), unit) if is_unit(unit) else (text, "")
    if squash(text) in ALIASES:  # a whole alias (Time_s, Sigma_N) is not split
        return text, ""
    for tail in sorted(_SUFFIX_UNITS, key=len, reverse=True):
        base = text[: -len(tail) - 1]
        if text.endswith("_" + tail) and base.strip("_ "):
            return base, tail.replace("_", "/")
    return text, ""


def _kind(unit):
    """The canonical unit a stored unit converts to ("µm", "MPa", "s", "", ...), or None."""
    unit, _ = normalise_unit(unit)
    return unit if unit in set(COLUMNS.values()) else None


def header_names(raw, mapping=None):
    """Table names and stored units of a text header's names (``raw``), with notes.

    Returns (names, units, notes), ``units[i]`` the unit text column i's name carries ("" if
    none). A name is an alias of a canonical column (``Friction`` -> mu, ``Time(s)`` -> time)
    when its unit, if any, is of that column's kind; a weak name (``Displ`` in a length unit)
    takes its role only when no other column holds or could hold it. ``mapping`` ({role: raw
    name}, its ``units`` given for some roles) names columns outright (``find_column``); a column that would have held a mapped
    role keeps its own name. Other columns keep their base name sanitised (``Temp(°C)`` ->
    temp), or their whole name when two bases collide. Raises DataError (without the file's
    name) for a mapped column the header lacks."""
    mapping = mapping or {}
    split = [split_unit(r) for r in raw]
    names, notes = [], []
    for (base, unit), r in zip(split, raw):
        target = _alias(base)
        if target in mapping:
            target = None
        elif target is not None and unit and _kind(unit) != COLUMNS[target]:
            notes.append(
                f"column {str(r).strip()!r} is in {unit!r}, not a unit of {target!r} "
                f"[{COLUMNS[target] or '-'}]: not taken as {target!r}"
            )
            target = None
        names.append(target)
    mapped = _mapped_positions(raw, mapping)
    for role in sorted(set(_WEAK.values()) - set(names) - set(mapping)):
        notes += _weak_role(role, raw, split, names, mapped)
    plain = [sanitise(base) if unit else sanitise(r) for (base, unit), r in zip(split, raw)]
    counts = Counter(plain)  # linear: a header of many repeated names costs what a plain one does
    clash = {p for p, n in counts.items() if n > 1}
    names = [n if n is not None else (sanitise(r) if p in clash else p) for n, p, r in zip(names, plain, raw)]
    exact = {str(n).strip() for n in raw} & set(COLUMNS)  # as canonical_names: lp_disp beats LP_disp
    names = [str(r).strip() if (n in exact and str(r).strip() != n) else n for r, n in zip(raw, names)]
    units = [unit for _, unit in split]
    for i, role in mapped.items():
        names[i] = role
        units[i] = getattr(mapping, "units", {}).get(role, units[i])  # ROLE=NAME:UNIT wins
    return names, units, notes


def _mapped_positions(raw, mapping):
    """{header position: role} of a column map ({role: raw name})."""
    stripped = [str(r).strip() for r in raw]
    out = {}
    for role, source in mapping.items():
        found = find_column(stripped, str(source).strip())
        if found is None:
            raise DataError(
                f"column map names {source!r} for {role!r}, but the file has no such column; its columns are {stripped}"
            )
        out[stripped.index(found)] = role
    return out


def _weak_role(role, raw, split, names, mapped):
    """Give ``role`` to the one weak candidate column (see header_names); returns notes."""
    free = [i for i in range(len(raw)) if names[i] is None and i not in mapped]
    weak = [
        i
        for i in free
        if _WEAK.get(squash(split[i][0])) == role and split[i][1] and _kind(split[i][1]) == COLUMNS[role]
    ]
    if not weak:
        return []
    kin = sorted(
        set(weak)
        | {i for i in free if _KIN[role] in squash(split[i][0]) and split[i][1] and _kind(split[i][1]) == COLUMNS[role]}
    )
    if len(kin) == 1:
        names[weak[0]] = role
        return [f"column {str(raw[weak[0]]).strip()!r} taken as {role!r} (the only one of its kind)"]
    return [
        f"columns {[str(raw[i]).strip() for i in kin]} could each be {role!r}: none taken "
        f"(name one: --columns {role}=NAME)"
    ]


def unread_unit(name):
    """The unit text of a header name that reads as a role with a unit stzlab does not
    understand (``Time(h)`` -> "h", ``Shear_stress_psi`` -> "psi"), else None."""
    text = str(name).strip()
    if split_unit(text)[1]:
        return None  # a unit stzlab knows
    m = _BRACKETED.match(text)
    if m:
        unit = m.group("p") if m.group("p") is not None else m.group("b")
        return unit.strip() if unit.strip() and _alias(m.group("base")) else None
    base, sep, tail = text.rpartition("_")
    return tail if sep and tail and base.strip("_ ") and _alias(base) and squash(text) not in ALIASES else None


def describe_header(raw, names):
    """How a missing-column message shows a text header's columns: the raw names, a name
    whose unit was not understood said so, a renamed one with its table name."""
    out = []
    for r, n in zip(raw, names):
        r = str(r).strip()
        unit = unread_unit(r) if n not in COLUMNS else None
        out.append(
            f"{r} (unit {unit!r} not understood)" if unit else r if sanitise(r) == n or r == n else f"{r} (read as {n})"
        )
    return out


def _alias(base):
    """Canonical column of a base name through the aliases (and unit suffixes), or None."""
    key = squash(base)
    if key not in ALIASES:
        key = next((key[: -len(x)] for x in _SUFFIXES if key.endswith(x) and key[: -len(x)] in ALIASES), key)
    return ALIASES.get(key)
