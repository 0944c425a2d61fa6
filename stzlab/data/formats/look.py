"""Penn State "look" binary files (xlook / LabView), all three variants.

Layout (header integers always big-endian)::

    0   char[20]   title, NUL-padded
    20  int32 x 4  records, columns, sweep, date
    36  16 or 32 column descriptors of 84 bytes:
            char[13] name, char[13] units, float32 gain, char[50] comment, int32 n_elements
        unused slots are named "no_val"
    ..  data, column after column (column-major), n_elements values each

Variants: ``look16-f32`` (16 descriptors, 4-byte floats), ``look32-f32`` (32 descriptors,
4-byte floats) and ``look32-f64`` (32 descriptors, 8-byte doubles), each with a byte-order
suffix ``-be``/``-le``. The variant is worked out from the header *and* the file size
together; the data byte order is detected from the values (old files are big-endian, new
ones usually little-endian). A disagreement between header and size is an error, never a
guess.

Time: LabView stores the **sample period** in the ``Time`` column, in ticks of 1e-4 s
(p655: 10, 100, 1000, 10000 = 1 kHz ... 1 Hz). When that column does not increase strictly
and is constant over at least half of its steps, it is read as ticks: kept raw as
``sample_period`` [1e-4 s] and ``time`` [s] = cumulative sum / 1e4, so the first row is
at one period after the start. Otherwise it is time, and must increase strictly.
"""

import contextlib
import mmap

import numpy as np

from ...errors import DataError
from ...recordmeta import Chunk, with_record_meta
from .. import columns as cols
from .. import meta
from . import source
from .look_header import (  # noqa: F401  (look.inspect, look.write, look.KNOWN ...)
    DESCRIPTOR,
    KNOWN,
    PREAMBLE,
    _byte_order,
    header_size,
    inspect,
    write,
)
from .registry import Format

NAME = "look"
TICKS_PER_S = 1.0e4


def _plan(path):
    """Everything about a look file except its values: header, byte order, variant, table
    names and units, and whether column 1 holds sample periods (see module docstring)."""
    head = inspect(path)
    order = _byte_order(path, head)
    dtype = np.dtype(f"{order}f{head['value_bytes']}")
    raw_names = [d["name"] for d in head["descriptors"]]
    names = cols.canonical_names(raw_names)
    raw_units = [d["units"] for d in head["descriptors"]]
    plan = {
        "head": head,
        "dtype": dtype,
        "raw_names": raw_names,
        "names": names,
        "variant": f"{head['stem']}-{'be' if order == '>' else 'le'}",
        "period": False,
        "warnings": [],
        "extra": {
            "header": {
                "title": head["title"],
                "sweep": head["sweep"],
                "date": head["date"],
                "columns": [{k: d[k] for k in ("name", "units", "gain", "comment")} for d in head["descriptors"]],
            }
        },
    }
    if names and names[0] == "time" and head["records"]:
        with _mapped(path, plan):
            plan["period"] = _is_period_column(path, plan)
    if plan["period"]:
        names[0] = "sample_period"
        raw_units[0] = "1e-4 s"
        plan["extra"]["time_convention"] = "sample period in 1e-4 s ticks; time = cumsum / 1e4"
        plan["warnings"].append(
            f"column {raw_names[0]!r} holds the sample period in 1e-4 s ticks; time [s] = cumulative sum / 1e4"
        )
    cols.check_duplicates(raw_names, names, path)
    plan["stored_units"] = dict(zip(names, raw_units), **({"time": "s"} if plan["period"] else {}))
    return plan


def _select(plan, names):
    """Columns of the file to read for the table columns ``names`` (None: all): indices,
    and whether to return the derived ``time`` of a period file. Names the file lacks
    are ignored; the sample periods are read whenever time is wanted (time derives from
    them)."""
    k = plan["head"]["columns"]
    if names is None:
        return list(range(k)), plan["period"]
    wanted = set(names)
    derive = plan["period"] and "time" in wanted
    keep = [c for c in range(k) if plan["names"][c] in wanted or (c == 0 and derive)]
    return keep, derive


def _chunks(path, plan, rows, names=None, require=("time",)):
    """Yield (first row, table, step): ``_columns`` as DataFrames (a chunk without columns
    keeps its rows)."""
    import pandas as pd  # lazily: stzlab events reads a record's columns without pandas

    for start, data, step, size in _columns(path, plan, rows, names, require):
        table = pd.DataFrame(data, copy=False) if data else pd.DataFrame(index=range(size))
        yield start, table, step


def _columns(path, plan, rows, names=None, require=("time",)):
    """Yield (first row, {table column: array}, step, rows) of the file in chunks of at
    most ``rows`` rows, with the reader's checks done, before units and metadata
    (``_finish``, or ``convert``, which needs no DataFrame). Only the columns for
    ``names`` are read from disk; ``step`` holds the chunk's sample periods [ticks] when
    known. Time (the running tick sum of period files, or the time column) continues
    across chunks and is checked for strict increase across them."""
    keep, derive = _select(plan, names)
    n, carry = plan["head"]["records"], 0.0
    with _mapped(path, plan):
        for start in range(0, max(n, 1), int(rows)):
            stop = min(start + int(rows), n)
            arrays = {c: _column(path, plan, c, start, stop) for c in keep}
            data, step = {}, None
            if plan["period"] and 0 in arrays:
                step = arrays[0]
                _check_ticks(path, plan, step, start)
                if derive:
                    data["time"], carry = _time_of_ticks(step, carry)
                if names is not None and "sample_period" not in names:
                    del arrays[0]
            data.update((plan["names"][c], a) for c, a in arrays.items())
            meta.require(data, require, path, _have(plan))
            if "time" in data and not plan["period"]:
                t = data["time"]
                meta.check_time(t, path, first_row=start, before=carry if start else None)
                carry = float(t[-1]) if t.size else carry
            yield start, data, step, stop - start


def _have(plan):
    """Every column of the look file for a missing-column message: the table names, with
    the raw unit of a channel not yet in a lab unit (``vert_load [bits]``)."""
    out = ["time"] if plan["period"] else []
    for name in plan["names"]:
        unit = plan["stored_units"].get(name, "")
        out.append(name if name in ("time", "sample_period") or not unit else f"{name} [{unit}]")
    return out


def _release(mapped, first, length):
    """Drop the mapped pages of bytes first..first+length-1 from this process (they stay in
    the page cache; a later access maps them again), so resident memory stays ~ a chunk."""
    if hasattr(mapped, "madvise") and hasattr(mmap, "MADV_DONTNEED") and length > 0:
        begin = first - first % mmap.PAGESIZE
        mapped.madvise(mmap.MADV_DONTNEED, begin, first + length - begin)


def _check_ticks(path, plan, ticks, start):
    if not ticks.size or ticks.min() > 0:  # one pass in the usual case (NaN fails too)
        return
    bad = np.flatnonzero(~(ticks > 0))
    if bad.size:
        raise DataError(
            f"{path}: sample period (column 1 {plan['raw_names'][0]!r}, ticks of "
            f"1e-4 s) is {float(ticks[bad[0]])!r} at row {start + bad[0]}; "
            f"periods must be > 0"
        )


def _time_of_ticks(ticks, carry):
    """(time [s], new carry): the running tick sum continued from ``carry`` (the sum before
    this chunk), with the same additions in order as over the whole file, / 1e4.

    A chunk of one whole-number period (the usual case) skips the serial sum: the sums of
    whole numbers below 2^53 are exact in float64, so ``carry + period * (1, 2, ...)``
    equals the running sum bit for bit, in under half its time."""
    lo, hi = (float(ticks.min()), float(ticks.max())) if ticks.size else (0.0, -1.0)
    if lo == hi and lo.is_integer() and float(carry).is_integer() and (carry + lo * ticks.size < 2.0**53):
        total = np.arange(1, ticks.size + 1, dtype=np.float64)
        total *= lo
        total += carry
    else:
        total = ticks.astype(np.float64)
        if total.size:
            total[0] += carry
            np.cumsum(total, out=total)
    if total.size:
        carry = float(total[-1])
    total /= TICKS_PER_S
    return total, carry


def _finish(path, plan, table, step, digest):
    """The metadata convention on a chunk or a whole table (units converted first)."""
    warnings = list(plan["warnings"])
    units = cols.apply_units(table, plan["stored_units"], warnings)
    return meta.finish(
        table,
        path=path,
        digest=digest,
        fmt=NAME,
        variant=plan["variant"],
        units=units,
        warnings=warnings,
        extra=dict(plan["extra"]),
        step=step if "time" in table else None,
        step_scale=1.0 / TICKS_PER_S,
    )


def _column(path, plan, c, start, stop):
    """Rows start..stop-1 of column ``c``, a new array in native byte order: one copy from
    the file's memory map when ``_mapped`` opened one (swapped while copied), else one
    ``numpy.fromfile`` read swapped in place."""
    head, dtype = plan["head"], plan["dtype"]
    native = dtype.newbyteorder("=")
    offset = head["offset"] + (c * head["records"] + start) * dtype.itemsize
    mapped = plan.get("map")
    if mapped is not None:
        a = np.frombuffer(mapped, dtype=dtype, count=stop - start, offset=offset).astype(native)
        _release(mapped, offset, (stop - start) * dtype.itemsize)
        return a
    a = np.fromfile(path, dtype=native, count=stop - start, offset=offset)
    if dtype != native:
        a.byteswap(inplace=True)
    return a


@contextlib.contextmanager
def _mapped(path, plan):
    """Map the file read-only while the block runs (``_column`` copies from the map: a
    quarter of the time of read + swap). The header was checked against the file size;
    a file truncated by another process while mapped would end the process (SIGBUS)."""
    if plan["head"]["records"] == 0 or "map" in plan:
        yield
        return
    with open(path, "rb") as handle:
        mapped = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
    plan["map"] = mapped
    try:
        yield
    finally:
        del plan["map"]
        mapped.close()


def read(path, require=("time",)):
    """Read a look binary file into a tidy DataFrame (metadata: ``record_meta(table)``).

    Values keep their stored precision (float32 stays float32, converted to native byte
    order); ``time`` is float64. Raw channels keep their sanitised names (``Vert_Load`` ->
    ``vert_load``), aliases of canonical names are renamed (``LP_disp`` -> ``lp_disp``).
    Each column is read with one ``numpy.fromfile`` call (read-only) and byte-swapped in
    place when the file's byte order is not the machine's.
    """
    digest = meta.Digest(path)  # hashes while the header is checked and the data read
    plan = _plan(path)
    _, table, step = next(_chunks(path, plan, max(plan["head"]["records"], 1), require=require))
    return meta.require_rows(_finish(path, plan, table, step, digest), path)


def iter_chunks(path, rows, require=("time",), names=None):
    """Yield the file as tables of at most ``rows`` rows (``record_meta(chunk).chunk`` gives the
    first row), with time continued across chunks; memory stays ~ one chunk. ``names``:
    the table columns to return (None: all); only their channels are read from disk."""
    digest = meta.Digest(path)  # hashes while the header is checked and the data read
    plan = _plan(path)
    for start, table, step in _chunks(path, plan, rows, names, require):
        chunk = _finish(path, plan, table, step, digest)
        with_record_meta(chunk, chunk=Chunk(start, len(chunk)))
        yield chunk


def _is_period_column(path, plan, block=1 << 20):
    """True when a 'Time' column holds sample periods: it does not increase strictly and
    it is constant over at least half of its steps (the rate changes rarely). A time
    column with a glitch (repeats, a step back) changes at nearly every row, so it stays
    time and the time check reports the glitch instead of it being summed silently.
    Read in blocks from the file, stopping as soon as the answer is certain."""
    n = plan["head"]["records"]
    steps = n - 1
    if steps < 1:
        return False
    equal, prev = 0, None
    for start in range(0, n, block):
        stop = min(start + block, n)
        x = _column(path, plan, 0, start, stop)
        if prev is not None:
            x = np.concatenate(([prev], x))
        prev = x[-1]
        equal += int(np.count_nonzero(x[1:] == x[:-1]))  # a zero step is also not a rise
        if equal * 2 >= steps:
            return True
        if (equal + n - stop) * 2 < steps:  # even all remaining steps equal would not do
            return False
    return False


def probe(head):
    """True for binary content: a NUL byte in the first bytes that is not the NUL padding
    of a text file (the look reader then checks header and size and names the variant).
    Lines of text, NUL bytes and more text are no table: DataError."""
    if b"\0" not in head.data or source.padded_text(head.path, head.data) is not None:
        return False
    first = head.data.index(b"\0")
    if source.looks_like_text(head.data[:first]):
        raise DataError(
            f"{head.path}: lines of text with NUL bytes from byte {first}, followed by more "
            f"text: not a table stzlab can read; remove the NUL bytes (tr -d '\\000')"
        )
    return True


FORMAT = Format(NAME, "a look binary file", read, iter_chunks, probe=probe, order=20)
