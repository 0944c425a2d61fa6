"""Reading tables: the formats registered once, ``resolve`` (a path checked and its
``Format`` found once), ``read``, ``read_record`` (the one reading path of the commands and
the report), ``iter_chunks`` and ``format_of``. ``stzlab.data`` re-exports them."""

import os

from ..errors import DataError
from ..recordmeta import record_meta, with_record_meta
from . import columns as cols
from . import meta, writers
from .formats import generic, look, parquet, registry, text, xlook_ascii
from .formats.sniff import sniff_format

# the one place formats are registered (sniffing order: each FORMAT's ``order``)
for _reader in (look, xlook_ascii, text, generic, parquet):
    registry.register(_reader.FORMAT)
del _reader

#: the built-in format names (``registry.names()`` includes any registered later)
FORMATS = registry.names()


def check_input_file(path, where=None):
    """Raise DataError unless ``path`` is an existing regular file. A directory, a device
    (``/dev/null`` is an empty file to a reader, ``/dev/zero`` an endless one), a FIFO or a
    socket is named as such; nothing is opened, so a FIFO never blocks. ``where``: the name
    used in the message (default ``path``)."""
    import stat

    where = path if where is None else where
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise DataError(f"{where}: no such file") from None
    except OSError as exc:
        raise DataError(f"{where}: cannot access ({exc.strerror})") from None
    if stat.S_ISREG(mode):
        return
    if stat.S_ISDIR(mode):
        raise DataError(f"{where}: is a directory, expected a file")
    if os.path.realpath(path) == os.devnull:
        raise DataError(f"{where}: empty file ({os.devnull}); expected a data file")
    kind = (
        "a FIFO (named pipe)"
        if stat.S_ISFIFO(mode)
        else "a character device"
        if stat.S_ISCHR(mode)
        else "a block device"
        if stat.S_ISBLK(mode)
        else "a socket"
        if stat.S_ISSOCK(mode)
        else "special"
    )
    raise DataError(f"{where}: not a regular file ({kind}); expected a data file on disk")


def resolve(path, format=None, columns=None):
    """Check the arguments of read/iter_chunks (an existing regular file, a known format);
    return (path as str, its ``registry.Format``): ``format`` by name (or a ``Format``
    already resolved, passed on), else detected from the content (once), redirected when a
    column map needs another reader (text -> generic)."""
    path = str(writers.as_path(path))
    check_input_file(path)
    if format is None:
        format = sniff_format(path)
    return path, registry.get(format, path, columns)


def _mapped(table, mapping, path, require):
    """``table`` (read by a look, xlook ASCII or Parquet reader) with the column map applied
    (``columns.apply_map``), then its required columns and time checked."""
    table = cols.apply_map(table, mapping, path)
    meta.require(table, require, path)
    if "time" in mapping and "time" in table:
        meta.check_time(table["time"].to_numpy(), path)
        rates, segments = meta.sampling(table["time"].to_numpy())
        table = with_record_meta(table, sampling_rates_hz=tuple(rates), sampling_segments=tuple(segments))
    return table


def read(path, format=None, columns=None, require=("time",)):
    """Read a lab or stzlab table file into a tidy DataFrame.

    Parameters
    ----------
    path : str or Path
        File to read; it is opened read-only and never modified.
    format : {'look', 'xlook_ascii', 'text', 'generic', 'parquet'} or None
        Reader to use (a name in ``registry.names()``); None detects it from the content
        (``columns`` on a text table implies 'generic').
    columns : dict or str, optional
        Column map {table name: file column} or 'time=t_s,shear_stress=tau_MPa' for a
        generic CSV/TSV.
    require : tuple of str
        Table columns that must be present (default: ``time``).

    Returns
    -------
    pandas.DataFrame
        Canonical column names, lab units, metadata in ``attrs`` (units, source, sha256,
        format, sampling rates, warnings; ``data.meta``).
    """
    path, fmt = resolve(path, format, columns)
    if fmt.column_map == "reader":
        return fmt.read(path, columns=columns, require=require)
    if columns is not None:
        mapping = generic.parse_map(columns)
        return _mapped(fmt.read(path, require=()), mapping, path, require)
    return fmt.read(path, require=require)


def read_record(path, format=None, columns=None, require=("time",), normal_stress=None):
    """:func:`read` with a constant applied normal stress [MPa] when ``normal_stress`` is
    given (``plausible.with_normal_stress``: the file's column, if any, is kept as
    ``normal_stress_file``). A required shear stress that only the constant can give (a
    friction-only record) is formed from it before the requirement is checked.
    ``attrs["plausibility"]`` holds the plausibility doubts (``plausible.check``); what every
    reading command and ``stzlab report`` read."""
    from . import plausible

    need = tuple(require) if normal_stress is None else tuple(r for r in require if r != "shear_stress")
    table = read(path, format=format, columns=columns, require=need)
    if normal_stress is not None:
        table = plausible.with_normal_stress(table, normal_stress)
        meta.require(table, require, path)
    return with_record_meta(table, plausibility=tuple(plausible.check(table)))


def iter_chunks(path, rows=1_000_000, format=None, columns=None, require=("time",), names=None):
    """Read ``path`` as a sequence of tables of at most ``rows`` rows each, for files too
    big to hold at once (a 1-hour 10 kHz log is 36 M rows). Same formats, names, checks
    and metadata as ``read``; each chunk's ``attrs["chunk"]`` = {"first_row", "rows"},
    and time continues across chunks. Concatenated, the chunks equal ``read(path)``.

    ``names``: the table (canonical) column names to return, None for all. Names the file
    lacks are simply absent from the chunks; ``require`` still applies to what is returned;
    columns keep the file's order. Parquet decodes and look binaries read from disk only
    the columns asked for (plus the sample periods a look file's time derives from); text
    tables are parsed whole and the other columns dropped after the checks, so a chunk
    equals ``read(path)[names present]`` row for row."""
    path, fmt = resolve(path, format, columns)
    if int(rows) < 1:
        raise DataError(f"{path}: chunk size must be >= 1 row, got {rows!r}")
    if names is not None:
        names = (names,) if isinstance(names, str) else tuple(names)
        if not all(isinstance(n, str) for n in names):
            raise DataError(f"{path}: names must be column names (strings), got {names!r}")
    if fmt.column_map == "reader":
        return fmt.iter_chunks(path, rows, columns=columns, require=require, names=names)
    if columns is not None:
        return _mapped_chunks(path, rows, fmt, generic.parse_map(columns), require, names)
    return fmt.iter_chunks(path, rows, require=require, names=names)


def _mapped_chunks(path, rows, fmt, mapping, require, names):
    """``iter_chunks`` of a look, xlook ASCII or Parquet file with a column map."""
    wanted = None if names is None else tuple(dict.fromkeys([mapping.get(n, n) for n in names] + list(names)))
    before = None
    for chunk in fmt.iter_chunks(path, rows, require=(), names=wanted):
        first_row = record_meta(chunk).chunk.first_row
        chunk = cols.apply_map(chunk, mapping, path)
        if names is not None:
            chunk = chunk[[c for c in chunk.columns if c in names]]
        units = record_meta(chunk).units
        chunk = with_record_meta(chunk, units={c: units.get(c, "") for c in chunk.columns})
        meta.require(chunk, require, path)
        if "time" in mapping and "time" in chunk and len(chunk):
            meta.check_time(chunk["time"].to_numpy(), path, first_row=first_row, before=before)
            before = float(chunk["time"].iloc[-1])
        yield chunk


def format_of(path):
    """Name of the reader ``read`` would use for ``path`` (from its content)."""
    return sniff_format(os.fspath(path))
