"""Column stores over record files: read any row range of a few columns, at any length.

The event detector reads records through stores (``stzlab.events.store``): ``n_rows``,
``names``, ``read(names, start, stop)`` and ``attrs``. :class:`ParquetStore` reads a
Parquet file's row groups directly (only the columns asked for); :class:`SpilledStore`
reads any other format once, chunk by chunk through ``data.iter_chunks`` (all its names,
units and checks), into one float64 file per column in a private temporary directory, and
reads ranges back with ``numpy.fromfile``, so memory holds one range, never the record.
Both pickle as paths, so dask workers on the same machine read them too.
"""

import contextlib
import dataclasses
import os

import numpy as np
from pyarrow import ArrowException as ArrowError
from pyarrow import types as arrow_types

from .. import reuse
from ..errors import DataError
from ..recordmeta import RecordMeta, record_meta
from . import plausible, writers
from .formats import generic
from .reading import iter_chunks


def as_numpy(column):
    """A pyarrow column's values as a numpy array: a float64 column of one chunk without
    nulls as a read-only view of its buffer (what ``to_numpy`` returns, the same bytes),
    anything else through ``to_numpy``. The view does not import pandas, which pyarrow's
    ``to_numpy`` does at its first call (0.3 CPU-s of ``stzlab events``' serial start-up)."""
    if column.num_chunks == 1 and column.null_count == 0 and arrow_types.is_float64(column.type):
        chunk = column.chunk(0)
        values = np.frombuffer(chunk.buffers()[1], dtype=np.float64, count=len(chunk), offset=8 * chunk.offset)
        values.flags.writeable = False
        return values
    return column.to_numpy()


GROUPS_PER_READ = 8  # row groups decoded at a time into a reused buffer


class ParquetStore:
    """Random access to the row groups of a Parquet file (stzlab's or pandas'). ``columns``
    (a column map, ``generic.parse_map``'s form) names the file's column behind a
    canonical name; its values are taken in the canonical units (s, MPa, µm)."""

    def __init__(self, path, names, columns=None):
        import pyarrow as pa

        from .formats.parquet import _stored_attrs, open_file

        self.path = os.fspath(path)
        handle = open_file(self.path, pre_buffer=False)
        meta = handle.metadata
        sizes = [meta.row_group(i).num_rows for i in range(meta.num_row_groups)]
        self.starts = np.concatenate(([0], np.cumsum(sizes))).astype(np.int64)
        self.n_rows = int(self.starts[-1])
        schema = handle.schema_arrow
        self.file_columns = list(schema.names)
        mapping = generic.parse_map(columns) if columns else {}
        for target, source in mapping.items():
            if source not in self.file_columns:
                raise DataError(
                    f"{path}: column map names {source!r} for {target!r}, but the file has no "
                    f"such column; its columns are {self.file_columns}"
                )
        self._source = {n: mapping.get(n, n) for n in names}
        self.names = tuple(n for n in names if self._source[n] in self.file_columns)
        for name in self.names:  # a datetime or text column would become numbers silently
            kind = schema.field(self._source[name]).type
            if not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
                raise DataError(f"{path}: column {name!r} has type {kind}; expected numbers")
        stored = _stored_attrs(handle, self.path)
        self.meta = RecordMeta(source=self.path, units=dict(stored.get("units", {})), format="parquet")
        given = getattr(mapping, "units", {})  # ROLE=NAME:UNIT wins over the stored unit
        self._factor = {n: _factor(n, self._source[n], self.meta.units, given.get(n)) for n in self.names}
        self._handle = None

    @property
    def source(self):
        """The record the rows come from (the detector's store protocol)."""
        return self.meta.source if self.meta is not None else ""

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_handle"] = None
        return state

    def read(self, names, start, stop):
        """{name: float64 rows start..stop-1 (clipped to the record) in the lab unit} of the
        columns ``names`` the file has: a short range from arrow's buffers (a view of them, or a
        copy of a few rows), a long one (``reuse.kept``) in this thread's reused array."""
        from .formats.parquet import open_file

        start, stop = max(int(start), 0), min(int(stop), self.n_rows)
        if self._handle is None:
            self._handle = open_file(self.path, pre_buffer=False)
        names = [n for n in names if n in self.names]
        first = int(np.searchsorted(self.starts, start, side="right")) - 1
        last = int(np.searchsorted(self.starts, stop, side="left"))
        out = {}
        pooled = reuse.kept(stop - start)
        for name in names:  # one column at a time: arrow's buffers and the copy of one only
            if not pooled:
                values = self._column(name, list(range(first, last)))
                rows = values[start - int(self.starts[first]) : stop - int(self.starts[first])]
                # a few rows of a large row group: copy them, or the view keeps the whole group alive
                rows = rows.copy() if 2 * rows.size < values.size else rows
            else:  # a long range: row groups a few at a time into this thread's reused array
                rows = reuse.take(f"column {name}", stop - start)
                for a in range(first, last, GROUPS_PER_READ):
                    groups = list(range(a, min(a + GROUPS_PER_READ, last)))
                    lo, hi = max(int(self.starts[a]), start), min(int(self.starts[groups[-1] + 1]), stop)
                    skip = lo - int(self.starts[a])
                    rows[lo - start : hi - start] = self._column(name, groups)[skip : skip + hi - lo]
            if self._factor.get(name, 1.0) != 1.0:  # e.g. time=Time(ms): to the lab unit
                rows = np.multiply(rows, self._factor[name], out=rows if pooled else None)
            out[name] = rows
        return out

    def _column(self, name, groups):
        """Column ``name`` of row groups ``groups`` as float64 (its file unit)."""
        from .formats.parquet import _unreadable

        try:  # on the calling thread: the detector's threads read; arrow's pool would only hand over
            column = self._handle.read_row_groups(groups, columns=[self._source[name]], use_threads=False).column(0)
        except Exception as exc:  # noqa: BLE001 (pyarrow's own errors): a corrupt column chunk
            raise _unreadable(self.path, exc) from None
        try:
            return as_numpy(column).astype(float, copy=False)
        except (TypeError, ValueError, ArrowError):
            raise DataError(f"{self.path}: column {name!r} has type {column.type}; expected numbers") from None

    def group_ranges(self, name):
        """(n_groups, 2) array of each row group's (min, max) of column ``name`` in its lab
        unit, from the file's column statistics (no data read); None when a group has none.
        The detector rules out loading steps from them before reading a column whole."""
        from .formats.parquet import open_file

        if name not in self.names:
            return None
        meta = (self._handle or open_file(self.path, pre_buffer=False)).metadata
        index = self.file_columns.index(self._source[name])
        out = np.empty((meta.num_row_groups, 2))
        for g in range(meta.num_row_groups):
            stats = meta.row_group(g).column(index).statistics
            if stats is None or not stats.has_min_max:
                return None
            out[g] = float(stats.min), float(stats.max)
        return out * self._factor.get(name, 1.0)

    def close(self):
        self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _factor(name, source, units, given=None):
    """Factor taking the Parquet column ``source`` to ``name``'s lab unit: from the unit the
    column map ``given``, else its stored unit, else the unit in its name (``Time(ms)``); 1
    when unknown or another kind."""
    from ..units import COLUMNS
    from .columns import split_unit
    from .unit_names import normalise_unit

    stored = given or units.get(source) or split_unit(source)[1]
    unit, factor = normalise_unit(stored) if stored else ("", 1.0)
    return factor if unit == COLUMNS.get(name) else 1.0


def _append(values, handle):
    """Append float64 ``values`` to the open spill file ``handle``."""
    values.tofile(handle)


SPILL_ROWS = 1_000_000  # rows per chunk while a file is read into a SpilledStore


class SpilledStore:
    """A record's columns spilled once to float64 files (one per column) in a private
    temporary directory; ``close()`` (or a ``with`` block) removes them."""

    def __init__(
        self,
        path,
        names,
        *,
        rows=SPILL_ROWS,
        format=None,
        columns=None,
        normal_stress=None,
        require=("time", "shear_stress"),
    ):
        self.dir = writers.scratch_directory("stzlab-spill-")
        self.meta, self.n_rows, finite = None, 0, {}
        handles = {}
        try:
            # with a constant normal stress, a friction-only record gets its shear stress from it
            need = require if normal_stress is None else tuple(r for r in require if r != "shear_stress")
            for chunk in iter_chunks(path, rows, format=format, columns=columns, require=need, names=names):
                if normal_stress is not None:
                    chunk = plausible.with_normal_stress(chunk, normal_stress)
                if self.meta is None:
                    self.meta = record_meta(chunk)
                for name in names:
                    if name not in chunk.columns:
                        continue
                    values = np.ascontiguousarray(chunk[name].to_numpy(dtype=float))
                    if name not in handles:
                        handles[name] = open(os.path.join(self.dir, name + ".f64"), "wb")
                    _append(values, handles[name])
                    finite[name] = finite.get(name, False) or bool(np.isfinite(values).any())
                self.n_rows += len(chunk)
        except BaseException as exc:
            self._fail(path, exc, handles)
            raise
        finally:
            for handle in handles.values():
                with contextlib.suppress(OSError):  # a full disk already reported
                    handle.close()
        # a column that is NaN throughout is absent (as in a table), except the required ones
        self.names = tuple(n for n in names if n in finite and (finite[n] or n in ("time", "shear_stress")))
        self.meta = dataclasses.replace(self.meta or RecordMeta(), source=str(path), chunk=None)

    @property
    def source(self):
        """The record the rows come from (the detector's store protocol)."""
        return self.meta.source if self.meta is not None else ""

    def _fail(self, path, exc, handles):
        """Clean up after a failed spill; a full disk becomes one DataError naming it (and
        the room that was left)."""
        error = None
        if writers.disk_full(exc):
            error = writers.disk_full_error(
                path,
                os.path.dirname(self.dir),
                f"spilling the record's columns to temporary files there ({self.n_rows} rows done)",
                "set TMPDIR to a directory with more room",
            )
        for handle in handles.values():
            with contextlib.suppress(OSError):
                handle.close()
        self.close()
        if error is not None:
            raise error from None

    def read(self, names, start, stop):
        out = {}
        for name in names:
            if name in self.names:
                out[name] = np.fromfile(
                    os.path.join(self.dir, name + ".f64"), dtype=np.float64, count=stop - start, offset=8 * start
                )
        return out

    def close(self):
        writers.release_directory(self.dir)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


#: a Parquet file with a row group of more rows is spilled: every read decodes whole row
#: groups, so the detector's sampled blocks and windows would decode a huge group (some
#: writers put a whole file in one) many times over; pandas writes 1 Mi rows per group,
#: stzlab 64 Ki
ROW_GROUP_LIMIT = 1 << 20


def open_store(path, names, *, rows=SPILL_ROWS, format=None, columns=None, normal_stress=None):
    """The column store for a record file, as its format declares (``registry.Format.store``):
    "row_groups" (Parquet) directly when its row groups hold up to ROW_GROUP_LIMIT rows,
    anything else spilled."""
    from .reading import resolve

    fmt = resolve(path, format, columns)[1]
    if fmt.store == "row_groups":
        store = ParquetStore(path, names, columns=columns)
        if normal_stress is None and int(np.max(np.diff(store.starts), initial=0)) <= ROW_GROUP_LIMIT:
            return store
        if columns is not None:
            raise DataError(
                f"{path}: a column map on a Parquet file works only with row groups of up to "
                f"{ROW_GROUP_LIMIT:,} rows and without --normal-stress; rename the columns "
                f"and rewrite it (pandas: read_parquet, rename, to_parquet(row_group_size=65536))"
            )
    return SpilledStore(
        path,
        names,
        rows=rows,
        format=fmt,
        columns=columns,  # resolved: not sniffed again
        normal_stress=normal_stress,
    )
