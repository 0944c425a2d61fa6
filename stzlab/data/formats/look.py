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
import struct

import numpy as np
import pandas as pd

from ...errors import DataError
from .. import columns as cols
from .. import meta
from . import source
from .registry import Format

NAME = "look"
PREAMBLE = 36
DESCRIPTOR = 84
#: (slots, value bytes) -> variant stem; the byte order is added on reading
KNOWN = {(16, 4): "look16-f32", (32, 4): "look32-f32", (32, 8): "look32-f64"}
TICKS_PER_S = 1.0e4
_PLAUSIBLE = (1e-30, 1e30)


def header_size(slots):
    """Bytes before the data for a header of ``slots`` column descriptors."""
    return PREAMBLE + DESCRIPTOR * slots


def _text(raw):
    return raw.split(b"\0", 1)[0].decode("latin-1").strip()


def _descriptor(buf, slot):
    d = buf[PREAMBLE + DESCRIPTOR * slot: PREAMBLE + DESCRIPTOR * (slot + 1)]
    return {"name": _text(d[:13]), "units": _text(d[13:26]),
            "gain": struct.unpack(">f", d[26:30])[0], "comment": _text(d[30:80]),
            "n": struct.unpack(">i", d[80:84])[0]}


def _looks_like_descriptor(buf, slot, records):
    """True when bytes of slot ``slot`` read as a plausible descriptor (name is printable,
    element count is 0 or the record count): tells a 32-slot header from 16-slot data."""
    d = buf[PREAMBLE + DESCRIPTOR * slot: PREAMBLE + DESCRIPTOR * (slot + 1)]
    if len(d) < DESCRIPTOR:
        return False
    name = d[:13].split(b"\0", 1)[0]
    printable = bool(name) and all(32 <= c < 127 for c in name)
    return printable and struct.unpack(">i", d[80:84])[0] in (0, records)


def inspect(path):
    """Parse and check the header of a look file against its size.

    Returns a dict: title, records, columns, sweep, date, slots, value_bytes, variant stem,
    data offset and the descriptors of the used columns. Raises DataError when the file is
    empty, truncated, of an unknown variant, or when header and size disagree.
    """
    with open(path, "rb") as handle:
        buf = handle.read(header_size(32))
        handle.seek(0, 2)
        size = handle.tell()
    if size == 0:
        raise DataError(f"{path}: empty file (0 bytes); expected a look binary file")
    if size < PREAMBLE:
        raise DataError(f"{path}: truncated look file: {size} bytes, the fixed header alone "
                        f"needs {PREAMBLE}")
    records, ncols, sweep, date = struct.unpack(">4i", buf[20:36])
    if records < 0 or not 1 <= ncols <= 32:
        raise DataError(f"{path}: unknown look variant: header says {records} records and "
                        f"{ncols} columns (expected >= 0 records and 1-32 columns)")
    slots = 32 if size >= header_size(32) and _looks_like_descriptor(buf, 16, records) else 16
    if ncols > slots:
        raise DataError(f"{path}: header/size mismatch: {ncols} columns declared but only "
                        f"{slots} descriptor slots found")
    start = header_size(slots)
    if size < start:
        raise DataError(f"{path}: truncated look file: {size} bytes, a {slots}-column header "
                        f"needs {start}")
    payload, values = size - start, records * ncols
    if values == 0:
        vbytes = 4 if payload == 0 else None
    else:
        vbytes = payload // values if payload % values == 0 else None
    if vbytes is None or vbytes not in (4, 8):
        need = f"{start + 4 * values} (float32) or {start + 8 * values} (float64)"
        if vbytes in (1, 2, 16):  # int8/int16/quad data: a format we do not know
            raise DataError(f"{path}: unknown look variant: {vbytes}-byte values "
                            f"({slots}-column header); known: 4-byte float, 8-byte double")
        if payload < 4 * values:
            raise DataError(f"{path}: truncated look file: {size} bytes, but the header "
                            f"({records} records x {ncols} columns, {slots}-column header) "
                            f"needs {need} bytes")
        raise DataError(f"{path}: header/size mismatch: {size} bytes, but {records} records x "
                        f"{ncols} columns with a {slots}-column header need {need} bytes")
    stem = KNOWN.get((slots, vbytes))
    if stem is None:
        raise DataError(f"{path}: unknown look variant: {slots}-column header with {vbytes}-byte"
                        f" values; known variants: {', '.join(KNOWN.values())}")
    used = [d for d in (_descriptor(buf, s) for s in range(slots))
            if not d["name"].startswith("no_val")]
    if len(used) != ncols:
        raise DataError(f"{path}: header/size mismatch: header says {ncols} columns but "
                        f"{len(used)} descriptors are in use ({[d['name'] for d in used]})")
    for position, d in enumerate(used, start=1):
        if d["n"] != records:
            raise DataError(f"{path}: header/size mismatch: column {position} ({d['name']!r}) "
                            f"has {d['n']} elements but the header says {records} records")
    return {"title": _text(buf[:20]), "records": records, "columns": ncols, "sweep": sweep,
            "date": date, "slots": slots, "value_bytes": vbytes, "stem": stem,
            "offset": start, "descriptors": used}


def _byte_order(path, head):
    """'>' or '<': the data byte order whose values look like numbers (finite, not absurd).

    Counts plausible values in a sample of each column under both orders; ties keep the
    historical default (big-endian for float32, little-endian for float64).
    """
    n, k, vb = head["records"], head["columns"], head["value_bytes"]
    default = ">" if vb == 4 else "<"
    if n == 0:
        return default
    take = min(n, 4096)
    scores = {}
    with open(path, "rb") as handle:
        blocks = []
        for c in range(k):
            handle.seek(head["offset"] + c * n * vb)
            blocks.append(handle.read(take * vb))
    raw = b"".join(blocks)
    for order in (">", "<"):
        with np.errstate(all="ignore"):
            x = np.abs(np.frombuffer(raw, dtype=f"{order}f{vb}").astype(np.float64))
        ok = np.isfinite(x) & ((x == 0) | ((x > _PLAUSIBLE[0]) & (x < _PLAUSIBLE[1])))
        scores[order] = int(ok.sum())
    other = "<" if default == ">" else ">"
    return other if scores[other] > scores[default] else default


def _plan(path):
    """Everything about a look file except its values: header, byte order, variant, table
    names and units, and whether column 1 holds sample periods (see module docstring)."""
    head = inspect(path)
    order = _byte_order(path, head)
    dtype = np.dtype(f"{order}f{head['value_bytes']}")
    raw_names = [d["name"] for d in head["descriptors"]]
    names = cols.canonical_names(raw_names)
    raw_units = [d["units"] for d in head["descriptors"]]
    plan = {"head": head, "dtype": dtype, "raw_names": raw_names, "names": names,
            "variant": f"{head['stem']}-{'be' if order == '>' else 'le'}", "period": False,
            "warnings": [],
            "extra": {"header": {"title": head["title"], "sweep": head["sweep"],
                                 "date": head["date"],
                                 "columns": [{k: d[k] for k in ("name", "units", "gain", "comment")}
                                             for d in head["descriptors"]]}}}
    if names and names[0] == "time" and head["records"]:
        with _mapped(path, plan):
            plan["period"] = _is_period_column(path, plan)
    if plan["period"]:
        names[0] = "sample_period"
        raw_units[0] = "1e-4 s"
        plan["extra"]["time_convention"] = "sample period in 1e-4 s ticks; time = cumsum / 1e4"
        plan["warnings"].append(f"column {raw_names[0]!r} holds the sample period in 1e-4 s "
                                "ticks; time [s] = cumulative sum / 1e4")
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
        raise DataError(f"{path}: sample period (column 1 {plan['raw_names'][0]!r}, ticks of "
                        f"1e-4 s) is {float(ticks[bad[0]])!r} at row {start + bad[0]}; "
                        f"periods must be > 0")


def _time_of_ticks(ticks, carry):
    """(time [s], new carry): the running tick sum continued from ``carry`` (the sum before
    this chunk), with the same additions in order as over the whole file, / 1e4.

    A chunk of one whole-number period (the usual case) skips the serial sum: the sums of
    whole numbers below 2^53 are exact in float64, so ``carry + period * (1, 2, ...)``
    equals the running sum bit for bit, in under half its time."""
    lo, hi = (float(ticks.min()), float(ticks.max())) if ticks.size else (0.0, -1.0)
    if lo == hi and lo.is_integer() and float(carry).is_integer() and (
            carry + lo * ticks.size < 2.0 ** 53):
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
    return meta.finish(table, path=path, digest=digest, fmt=NAME, variant=plan["variant"],
                       units=units, warnings=warnings, extra=dict(plan["extra"]),
                       step=step if "time" in table else None, step_scale=1.0 / TICKS_PER_S)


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
    """Read a look binary file into a tidy DataFrame (metadata in ``.attrs``).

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
    """Yield the file as tables of at most ``rows`` rows (``attrs["chunk"]`` gives the
    first row), with time continued across chunks; memory stays ~ one chunk. ``names``:
    the table columns to return (None: all); only their channels are read from disk."""
    digest = meta.Digest(path)  # hashes while the header is checked and the data read
    plan = _plan(path)
    for start, table, step in _chunks(path, plan, rows, names, require):
        chunk = _finish(path, plan, table, step, digest)
        chunk.attrs["chunk"] = {"first_row": start, "rows": len(chunk)}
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


def write(path, data, units=None, variant="look32-f32-be", title="", gains=None):
    """Write columns ``data`` ({name: 1-D array}, all the same length) as a look file.

    ``variant`` is one of ``look16-f32-be``, ``look32-f32-be``, ``look32-f64-le`` (or any
    stem from KNOWN with ``-be``/``-le``). Names and units are cut to 12 characters. The
    file is written to a temporary name beside ``path`` and renamed. Used by tests and the
    benchmark; the lab's own software writes these files in practice.
    """
    from ..writers import atomic_output

    stem, _, order_tag = variant.rpartition("-")
    layout = {v: k for k, v in KNOWN.items()}.get(stem)
    if layout is None or order_tag not in ("be", "le"):
        raise DataError(f"unknown look variant {variant!r}; use one of "
                        f"{[s + '-be' for s in KNOWN.values()] + [s + '-le' for s in KNOWN.values()]}")
    slots, vbytes = layout
    names = list(data)
    if not 1 <= len(names) <= slots:
        raise DataError(f"{path}: a {stem} file holds 1-{slots} columns, got {len(names)}")
    arrays = [np.asarray(data[c]) for c in names]
    n = arrays[0].size
    if any(a.size != n for a in arrays):
        raise DataError(f"{path}: all columns of a look file must have the same length")
    units = units or {}
    gains = gains or {}
    head = bytearray(title.encode("latin-1")[:19].ljust(20, b"\0"))
    head += struct.pack(">4i", n, len(names), 0, 0)
    for slot in range(slots):
        if slot < len(names):
            name, unit, count = names[slot], units.get(names[slot], ""), n
            gain, comment = float(gains.get(name, 1.0)), ""
        else:
            name, unit, count, gain, comment = "no_val", "no_val", 0, 0.0, "none"
        head += _field(name, 13) + _field(unit, 13) + struct.pack(">f", gain)
        head += _field(comment, 50) + struct.pack(">i", count)
    dtype = np.dtype(f"{'>' if order_tag == 'be' else '<'}f{vbytes}")
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(bytes(head))
            for a in arrays:
                handle.write(np.ascontiguousarray(a, dtype=dtype).tobytes())
    return path


def _field(text, width):
    return str(text).encode("latin-1")[: width - 1].ljust(width, b"\0")


def probe(head):
    """True for binary content: a NUL byte in the first bytes that is not the NUL padding
    of a text file (the look reader then checks header and size and names the variant).
    Lines of text, NUL bytes and more text are no table: DataError."""
    if b"\0" not in head.data or source.padded_text(head.path, head.data) is not None:
        return False
    first = head.data.index(b"\0")
    if source.looks_like_text(head.data[:first]):
        raise DataError(f"{head.path}: lines of text with NUL bytes from byte {first}, followed by more "
                        f"text: not a table stzlab can read; remove the NUL bytes (tr -d '\\000')")
    return True


FORMAT = Format(NAME, "a look binary file", read, iter_chunks, probe=probe, order=20)
