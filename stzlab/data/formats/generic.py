"""Generic CSV/TSV with a user column map: ``time=t_s,shear_stress=tau_MPa,...``, each
entry optionally with the column's unit after a last ``:`` (``lp_disp=Displ:mm``; brackets
would clash with names such as ``Time [ms]``).

The map names, for each table column, the file's column that holds it; everything else
about the file (separators, optional units row, checks) is as for reduced tables
(``stzlab.data.text``). Unmapped columns go through the aliases (``stzlab.data.columns``).
"""

from ...errors import DataError
from ...units import COLUMNS
from .. import columns as cols
from ..unit_names import normalise_unit
from . import text
from .registry import Format

NAME = "generic"


class ColumnMap(dict):
    """{role: file column}, with ``units`` {role: unit written in the map} for the entries
    that gave one (``ROLE=NAME:UNIT``): that unit overrides the one the column's name carries."""

    def __init__(self, mapping=(), units=None):
        super().__init__(mapping)
        self.units = dict(units or {})


def split_map_unit(role, source):
    """(column, unit) of a map entry's ``NAME[:UNIT]`` for ``role``: the text after the last
    ``:`` is a unit, which must be one stzlab converts (``unit_names``) of the role's kind.
    Raises DataError naming the entry otherwise (a column name holding ``:`` is written with
    its unit after one more ``:``, ``time=a:b:s``)."""
    name, colon, unit = source.rpartition(":")
    if not colon:
        return source, ""
    name, unit = name.strip(), unit.strip()
    lab, _ = normalise_unit(unit)
    if not name:
        raise DataError(f"column map entry {role}={source}: no column name before ':'; write ROLE=NAME:UNIT")
    if lab != COLUMNS[role]:
        raise DataError(
            f"column map entry {role}={source}: {unit!r} is not a unit of {role!r} stzlab knows "
            f"(lab unit {COLUMNS[role] or '-'!r}); write ROLE=NAME:UNIT, e.g. lp_disp=Displ:mm"
        )
    return name, unit


def parse_map(spec):
    """{role: file column} (a ``ColumnMap``, with the units the map gives) from
    'role=column,role=column:unit' (or a dict). Raises DataError for an entry without '=',
    a role given twice, a name that is not a role (``stzlab.units.COLUMNS``; the message
    lists them and suggests the nearest), a unit that is not one of the role's
    (``split_map_unit``) and one file column given for two roles."""
    if isinstance(spec, dict):
        items = [(str(k).strip(), str(v).strip()) for k, v in spec.items()]
    else:
        items = []
        for item in filter(None, (s.strip() for s in str(spec).split(","))):
            target, eq, source = item.partition("=")
            if not eq or not target.strip() or not source.strip():
                raise DataError(f"column map entry {item!r} is not NAME=COLUMN (e.g. time=t_s,shear_stress=tau_MPa)")
            items.append((target.strip(), source.strip()))
    mapping = ColumnMap()
    for target, source in items:
        check_role(target)
        source, unit = split_map_unit(target, source)
        if target in mapping:
            raise DataError(
                f"column map gives {target!r} twice ({mapping[target]!r} and {source!r}); give each name once"
            )
        twice = [t for t, s in mapping.items() if s.casefold() == source.casefold()]
        if twice:
            raise DataError(
                f"column map gives the file column {source!r} for two roles "
                f"({twice[0]!r} and {target!r}); one column holds one role"
            )
        mapping[target] = source
        if unit:
            mapping.units[target] = unit
    if not mapping:
        raise DataError(f"column map {spec!r} is empty; expected NAME=COLUMN,...")
    return mapping


def check_role(name):
    """Raise DataError unless ``name`` is a role (a canonical column, ``units.COLUMNS``):
    the message lists the roles and names the nearest (an alias's role, else the closest
    spelling), so a typo never becomes a new column."""
    import difflib

    if name in COLUMNS:
        return
    alias = cols.ALIASES.get(cols.squash(name))
    near = [alias] if alias else difflib.get_close_matches(cols.sanitise(name), list(COLUMNS), n=1, cutoff=0.6)
    hint = f"did you mean {near[0]!r}? " if near else ""
    raise DataError(f"column map: {name!r} is not a role; {hint}roles: {', '.join(COLUMNS)}")


def read(path, columns, require=("time",)):
    """Read a CSV/TSV table renaming its columns through ``columns`` (a map or its text)."""
    return text.read(path, require=require, columns=parse_map(columns), fmt=NAME)


def iter_chunks(path, rows, columns, require=("time",), names=None):
    """Chunked ``read`` (see ``stzlab.data.text.iter_chunks``; ``names``: columns to return)."""
    return text.iter_chunks(path, rows, require=require, columns=parse_map(columns), fmt=NAME, names=names)


#: never detected: chosen by name, or by a column map on a text table
FORMAT = Format(NAME, "a CSV/TSV table with a column map", read, iter_chunks, column_map="reader")
