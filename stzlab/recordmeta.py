"""Typed table metadata: what a record table carries beside its columns, as one frozen record.

A record (a lab table read from a file, a simulation's output, a synthetic record) carries a
:class:`RecordMeta` under the single ``DataFrame.attrs`` key :data:`KEY`; an event catalogue
carries ``stzlab.events.catalogue.CatalogueMeta`` under the same key (a ``kind`` tag tells
them apart). This module is the only code that touches ``.attrs`` (the architecture test
holds this): everything else calls :func:`record_meta` / :func:`with_record_meta` (or the
catalogue's pair) and reads attributes. A record is frozen: it is changed with
:func:`dataclasses.replace` (``with_record_meta(table, warnings=...)``), never in place.
``attrs`` itself holds the record's JSON layout, not the object, because pandas JSON-encodes
``attrs`` in ``DataFrame.to_parquet``; the accessors rebuild the record on every read.

Why not string keys: pandas documents ``attrs`` as experimental, ``pd.concat`` of tables whose
attrs differ returns ``{}`` (a missing record reads as the empty one here, never a KeyError;
flat string-keyed attrs set by a reader of the old convention read as their record),
and sixteen loose keys had their shapes described in prose only.

On disk (the Parquet schema metadata under ``stzlab``) the record is the flat JSON layout the
files have always had, one key per field (:meth:`RecordMeta.to_dict` /
:meth:`RecordMeta.from_dict`), so files written before this record existed stay readable.
"""

import copy
import dataclasses
import json
from dataclasses import dataclass, field

#: the one ``DataFrame.attrs`` key the typed metadata lives under (record or catalogue)
KEY = "stzlab"


#: kind tag -> record class of what may sit under :data:`KEY` (``events.catalogue`` adds its own)
KINDS = {}


def register(kind):
    """Class decorator: the record class stored under :data:`KEY` with ``{"kind": kind}``."""

    def add(cls):
        KINDS[kind] = cls
        cls.KIND = kind
        return cls

    return add


def as_dict(meta, extra_field="extra"):
    """The flat JSON layout of the dataclass ``meta``: its fields (tuples as lists, empty
    optional fields left out) with the ``extra`` mapping merged in."""
    out = {}
    for f in dataclasses.fields(meta):
        value = getattr(meta, f.name)
        if f.name == extra_field:
            continue
        if value is None:
            continue
        out[f.name] = _plain(value)
    out.update({k: _plain(v) for k, v in getattr(meta, extra_field, {}).items() if k not in out})
    return out


def from_mapping(cls, values):
    """An instance of the dataclass ``cls`` from the flat layout ``values``: known keys fill
    fields (lists become tuples where the field is a tuple), the rest go into ``extra``."""
    names = {f.name: f for f in dataclasses.fields(cls)}
    kwargs, extra = {}, {}
    for key, value in dict(values or {}).items():
        if key in names and key != "extra":
            default = names[key].default
            kwargs[key] = tuple(value) if isinstance(default, tuple) and isinstance(value, list | tuple) else value
        else:
            extra[key] = value
    if "extra" in names:
        kwargs["extra"] = extra
    return cls(**kwargs)


def _plain(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value))
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def json_layout(meta):
    """``meta.to_dict()`` restricted to what JSON can hold (a value it cannot is left out)."""
    out = {}
    for key, value in ({} if meta is None else meta.to_dict()).items():
        try:
            json.dumps(value)
        except (TypeError, ValueError):
            continue
        out[key] = value
    return out


@dataclass(frozen=True)
class Chunk:
    """Where a chunk of a chunked read sits in the whole table: its first row and row count."""

    first_row: int
    rows: int


@register("record")
@dataclass(frozen=True)
class RecordMeta:
    """The metadata of a record table (units lab-side: MPa, µm, µm/s, s).

    units               {column: unit}
    source, sha256      the file read (str(path)) and the hex digest of its bytes
    format, variant     reader name and the file variant it found
    sampling_rates_hz   distinct sampling rates [Hz], in order of first appearance
    sampling_segments   ((first_row, last_row, rate_hz), ...) runs of constant rate
    warnings            notes about what the reader (or a step) changed or assumed
    plausibility        notes on values outside the lab limits (``data.plausible.check``)
    chunk               position of a chunk of a chunked read (None for a whole table)
    time_convention     how a look file's time column was made (None: read as stored)
    header              the file's own header (raw column names and units)
    comments            comment lines of a text file
    rows_dropped        all-zero rows a text reader removed
    derived             {column: formula} of columns computed from companions
    origin              provenance of a Parquet file's own source (source, sha256, ...)
    reduction           the reduction steps applied, replayable by ``data.reduce.apply``
    rfile, recipe       the xlook r-file or recipe file a reduction ran from
    extra               anything else a reader found (kept, written back to Parquet)
    """

    units: dict = field(default_factory=dict)
    source: str = ""
    sha256: str = ""
    format: str = ""
    variant: str = ""
    sampling_rates_hz: tuple = ()
    sampling_segments: tuple = ()
    warnings: tuple = ()
    plausibility: tuple = ()
    chunk: Chunk | None = None
    time_convention: str | None = None
    header: dict | None = None
    comments: tuple = ()
    rows_dropped: int | None = None
    derived: dict = field(default_factory=dict)
    origin: dict | None = None
    reduction: tuple = ()
    rfile: str | None = None
    recipe: str | None = None
    extra: dict = field(default_factory=dict)

    def to_dict(self):
        """The flat JSON layout (the Parquet ``stzlab`` metadata); the chunk is not stored."""
        out = as_dict(dataclasses.replace(self, chunk=None))
        return out

    @classmethod
    def from_dict(cls, values):
        """A record from the flat layout (a Parquet file's ``stzlab`` metadata, old or new)."""
        values = dict(values or {})
        chunk = values.pop("chunk", None)
        meta = from_mapping(cls, values)
        return dataclasses.replace(meta, chunk=Chunk(**chunk)) if isinstance(chunk, dict) else meta

    def with_warnings(self, *notes):
        """A copy with ``notes`` appended to the warnings."""
        return dataclasses.replace(self, warnings=tuple(self.warnings) + tuple(notes))

    def unit(self, column):
        """The unit of ``column`` ("" when none is recorded)."""
        return self.units.get(column, "")


def attached(table):
    """The typed metadata attached to ``table`` (a RecordMeta, a CatalogueMeta, or None)."""
    raw = table.attrs.get(KEY)
    cls = KINDS.get(raw.get("kind")) if isinstance(raw, dict) else None
    return None if cls is None else cls.from_dict(copy.deepcopy({k: v for k, v in raw.items() if k != "kind"}))


def attach(table, meta):
    """Attach ``meta`` (either record) to ``table`` under :data:`KEY`, replacing any other
    attrs; returns ``table`` (changed in place, as pandas' own ``attrs`` is). What is stored
    is the record's JSON layout with its kind, so pandas can deep-copy it, compare it in
    ``pd.concat`` and write it in ``DataFrame.to_parquet`` (which JSON-encodes ``attrs``)."""
    table.attrs = {KEY: {"kind": meta.KIND, **as_dict(meta)}}
    return table


def flat_attrs(table):
    """The flat layout a table's ``attrs`` hold when no typed record is attached: a reader
    written against the string-keyed convention, or a user's own table ({} when none)."""
    return {k: v for k, v in table.attrs.items() if k != KEY}


def meta_as(table, cls):
    """The ``cls`` record (RecordMeta or CatalogueMeta) of ``table``: the attached one; else one
    made from another attached record's layout (a catalogue read as a record, or the reverse)
    or from flat attrs (a reader of the string-keyed convention); the empty record when there
    is nothing (e.g. after a ``pd.concat`` of tables whose metadata differ)."""
    meta = attached(table)
    if isinstance(meta, cls):
        return meta
    return cls.from_dict(flat_attrs(table) if meta is None else meta.to_dict())


def with_meta_as(table, cls, meta=None, **changes):
    """Attach ``meta`` (default: the table's own ``cls`` record, :func:`meta_as`) with
    ``changes`` applied (``dataclasses.replace``) to ``table``; returns ``table``."""
    meta = meta_as(table, cls) if meta is None else meta
    return attach(table, dataclasses.replace(meta, **changes) if changes else meta)


def record_meta(table):
    """The :class:`RecordMeta` of ``table`` (:func:`meta_as`)."""
    return meta_as(table, RecordMeta)


def with_record_meta(table, meta=None, **changes):
    """Attach ``meta`` (default: the table's own record) with ``changes`` applied to ``table``
    (:func:`with_meta_as`); returns ``table``."""
    return with_meta_as(table, RecordMeta, meta, **changes)


def meta_of(table):
    """Whichever typed record ``table`` carries (a RecordMeta or a CatalogueMeta; the
    record made from flat attrs when none is attached)."""
    meta = attached(table)
    return record_meta(table) if meta is None else meta


def units_of(table):
    """{column: unit} of ``table``, whichever record it carries ({} when none)."""
    return dict(meta_of(table).units or {})


def source_of(table):
    """The source (str) of ``table``, whichever record it carries ("" when none)."""
    return str(meta_of(table).source or "")
