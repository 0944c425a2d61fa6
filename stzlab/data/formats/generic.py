"""Generic CSV/TSV with a user column map: ``time=t_s,shear_stress=tau_MPa,...``.

The map names, for each table column, the file's column that holds it; everything else
about the file (separators, optional units row, checks) is as for reduced tables
(``stzlab.data.text``). Unmapped columns go through the aliases (``stzlab.data.columns``).
"""

from ...errors import DataError
from . import text
from .registry import Format

NAME = "generic"


def parse_map(spec):
    """{table name: file column} from 'name=column,name=column' (or a dict, returned as
    a dict). Raises DataError for an entry without '=' or a name given twice."""
    if isinstance(spec, dict):
        return dict(spec)
    mapping = {}
    for item in filter(None, (s.strip() for s in str(spec).split(","))):
        target, eq, source = item.partition("=")
        target, source = target.strip(), source.strip()
        if not eq or not target or not source:
            raise DataError(f"column map entry {item!r} is not NAME=COLUMN "
                            f"(e.g. time=t_s,shear_stress=tau_MPa)")
        if target in mapping:
            raise DataError(f"column map gives {target!r} twice ({mapping[target]!r} and "
                            f"{source!r}); give each name once")
        mapping[target] = source
    if not mapping:
        raise DataError(f"column map {spec!r} is empty; expected NAME=COLUMN,...")
    return mapping


def read(path, columns, require=("time",)):
    """Read a CSV/TSV table renaming its columns through ``columns`` (a map or its text)."""
    return text.read(path, require=require, columns=parse_map(columns), fmt=NAME)


def iter_chunks(path, rows, columns, require=("time",), names=None):
    """Chunked ``read`` (see ``stzlab.data.text.iter_chunks``; ``names``: columns to return)."""
    return text.iter_chunks(path, rows, require=require, columns=parse_map(columns), fmt=NAME,
                            names=names)


#: never detected: chosen by name, or by a column map on a text table
FORMAT = Format(NAME, "a CSV/TSV table with a column map", read, iter_chunks, column_map="reader")
