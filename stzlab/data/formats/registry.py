"""The format registry: every record format stzlab reads, declared once.

Each reader module declares its :class:`Format` (``FORMAT``: name, content probe, ``read``,
``iter_chunks``, how a column map applies, how the streaming detector stores it) and
``stzlab.data`` registers them in one place (``data/__init__.py``). ``sniff`` asks the
probes in ``order``; ``read``, ``iter_chunks``, ``format_of`` and ``store.open_store`` look
formats up here, so adding a format is one module and one :func:`register` call
(docs/architecture.md, "Adding a file format"). ObsPy's reader registry is the model.
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from ...errors import DataError


class Head(NamedTuple):
    """What a probe sees of a file: its path, its first bytes (decompressed when the file
    is gzip-compressed text) and whether it was compressed."""

    path: str
    data: bytes
    gzipped: bool = False

    @property
    def first_line(self):
        """The first line, decoded as latin-1 (never fails)."""
        return self.data.split(b"\n", 1)[0].decode("latin-1")


@dataclass(frozen=True)
class Format:
    """One record format: how to recognise a file of it and how to read it.

    Each reader module declares one (``FORMAT = Format(...)``) and ``data.reading``
    registers it; ``data.resolve`` finds a file's ``Format`` once and passes it on.

    Attributes
    ----------
    name : str
        The ``format=`` / ``--format`` name.
    description : str
        What the file is, for messages ("a Parquet table").
    read : callable
        ``read(path, require=...)`` -> tidy DataFrame (``columns=`` too when
        ``column_map == "reader"``).
    iter_chunks : callable
        ``iter_chunks(path, rows, require=..., names=...)`` -> chunks.
    probe : callable or None
        ``probe(head: Head) -> bool``, True when the content is this format; it may raise
        DataError when the content is recognisably damaged. None: never detected (chosen
        by name or through ``column_map`` of another format).
    order : int
        Probes are asked in increasing order; the first True wins.
    column_map : str
        How a column map (``columns=``) applies: "apply" (the table read, then renamed by
        ``columns.apply_map``), "reader" (``read``/``iter_chunks`` take ``columns=``
        themselves) or the name of the format that reads this one with a map (a text
        table with a map is read by "generic").
    store : str
        How the streaming detector reads it (``data.store.open_store``): "row_groups"
        (random access to Parquet row groups) or "spill" (read once through
        ``iter_chunks`` into per-column files).
    """

    name: str
    description: str
    read: Callable
    iter_chunks: Callable
    probe: Callable | None = None
    order: int = 50
    column_map: str = "apply"
    store: str = "spill"


_FORMATS: dict[str, Format] = {}


def register(fmt):
    """Add ``fmt`` to the registry (replacing a format of the same name); returns it."""
    if fmt.store not in ("row_groups", "spill"):
        raise ValueError(f"format {fmt.name!r}: store must be 'row_groups' or 'spill', not {fmt.store!r}")
    _FORMATS[fmt.name] = fmt
    return fmt


def unregister(name):
    """Remove the format ``name`` (for tests and plug-ins)."""
    _FORMATS.pop(name, None)


def names():
    """Registered format names, in registration order."""
    return tuple(_FORMATS)


def probing():
    """The formats with a probe, in the order ``sniff`` asks them."""
    return sorted((f for f in _FORMATS.values() if f.probe is not None), key=lambda f: f.order)


def detectable():
    """ "a look binary file, ... or a Parquet table": the formats ``sniff`` can detect."""
    found = [f.description for f in _FORMATS.values() if f.probe is not None]
    return found[0] if len(found) == 1 else ", ".join(found[:-1]) + " or " + found[-1]


def get(name, path, columns=None):
    """The format ``name`` for reading ``path`` (with the column map ``columns``, the
    format the map redirects to); DataError naming the registered ones when unknown.
    ``name`` may be a :class:`Format` already resolved (by ``data.resolve``): it is passed
    on, so a file is sniffed once however many readers open it."""
    fmt = name if isinstance(name, Format) else _FORMATS.get(name)
    if fmt is None:
        extra = ""
        if columns is not None:
            takes = [f.description for f in _FORMATS.values() if f.column_map != "reader"]
            extra = f" (a column map works with {', '.join(takes)})"
        raise DataError(f"{path}: unknown format {name!r}; use one of {list(_FORMATS)}{extra}")
    if columns is not None and fmt.column_map not in ("apply", "reader"):
        return get(fmt.column_map, path, columns)
    if columns is None and fmt.column_map == "reader":
        raise DataError(f"{path}: format {name!r} needs a column map (columns=...)")
    return fmt
