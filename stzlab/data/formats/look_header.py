"""The header of a Penn State "look" binary file: its layout (``PREAMBLE``, ``DESCRIPTOR``,
the variants ``KNOWN``), ``inspect`` (header and variant from the header and the file size
together), the data byte order found from the values, and ``write`` (a look file from
columns, the layout in :mod:`.look`'s docstring). The reader is :mod:`.look`."""

import struct

import numpy as np

from ...errors import DataError

PREAMBLE = 36


DESCRIPTOR = 84


#: (slots, value bytes) -> variant stem; the byte order is added on reading
KNOWN = {(16, 4): "look16-f32", (32, 4): "look32-f32", (32, 8): "look32-f64"}


_PLAUSIBLE = (1e-30, 1e30)


def header_size(slots):
    """Bytes before the data for a header of ``slots`` column descriptors."""
    return PREAMBLE + DESCRIPTOR * slots


def _text(raw):
    return raw.split(b"\0", 1)[0].decode("latin-1").strip()


def _descriptor(buf, slot):
    d = buf[PREAMBLE + DESCRIPTOR * slot : PREAMBLE + DESCRIPTOR * (slot + 1)]
    return {
        "name": _text(d[:13]),
        "units": _text(d[13:26]),
        "gain": struct.unpack(">f", d[26:30])[0],
        "comment": _text(d[30:80]),
        "n": struct.unpack(">i", d[80:84])[0],
    }


def _looks_like_descriptor(buf, slot, records):
    """True when bytes of slot ``slot`` read as a plausible descriptor (name is printable,
    element count is 0 or the record count): tells a 32-slot header from 16-slot data."""
    d = buf[PREAMBLE + DESCRIPTOR * slot : PREAMBLE + DESCRIPTOR * (slot + 1)]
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
        raise DataError(f"{path}: truncated look file: {size} bytes, the fixed header alone needs {PREAMBLE}")
    records, ncols, sweep, date = struct.unpack(">4i", buf[20:36])
    if records < 0 or not 1 <= ncols <= 32:
        raise DataError(
            f"{path}: unknown look variant: header says {records} records and "
            f"{ncols} columns (expected >= 0 records and 1-32 columns)"
        )
    slots = 32 if size >= header_size(32) and _looks_like_descriptor(buf, 16, records) else 16
    if ncols > slots:
        raise DataError(
            f"{path}: header/size mismatch: {ncols} columns declared but only {slots} descriptor slots found"
        )
    start = header_size(slots)
    if size < start:
        raise DataError(f"{path}: truncated look file: {size} bytes, a {slots}-column header needs {start}")
    vbytes = _value_bytes(path, size, start, records, ncols, slots)
    stem = KNOWN.get((slots, vbytes))
    if stem is None:
        raise DataError(
            f"{path}: unknown look variant: {slots}-column header with {vbytes}-byte"
            f" values; known variants: {', '.join(KNOWN.values())}"
        )
    used = _used_descriptors(path, buf, slots, records, ncols)
    return {
        "title": _text(buf[:20]),
        "records": records,
        "columns": ncols,
        "sweep": sweep,
        "date": date,
        "slots": slots,
        "value_bytes": vbytes,
        "stem": stem,
        "offset": start,
        "descriptors": used,
    }


def _value_bytes(path, size, start, records, ncols, slots):
    """Bytes per value (4: float32, 8: float64) that make header and file size agree;
    raises DataError naming the mismatch (truncated, unknown value width, wrong size)."""
    payload, values = size - start, records * ncols
    if values == 0:
        vbytes = 4 if payload == 0 else None
    else:
        vbytes = payload // values if payload % values == 0 else None
    if vbytes is None or vbytes not in (4, 8):
        need = f"{start + 4 * values} (float32) or {start + 8 * values} (float64)"
        if vbytes in (1, 2, 16):  # int8/int16/quad data: a format we do not know
            raise DataError(
                f"{path}: unknown look variant: {vbytes}-byte values "
                f"({slots}-column header); known: 4-byte float, 8-byte double"
            )
        if payload < 4 * values:
            raise DataError(
                f"{path}: truncated look file: {size} bytes, but the header "
                f"({records} records x {ncols} columns, {slots}-column header) "
                f"needs {need} bytes"
            )
        raise DataError(
            f"{path}: header/size mismatch: {size} bytes, but {records} records x "
            f"{ncols} columns with a {slots}-column header need {need} bytes"
        )
    return vbytes


def _used_descriptors(path, buf, slots, records, ncols):
    """The descriptors of the used columns (``no_val`` slots skipped), checked against the
    header's column and record counts."""
    used = [d for d in (_descriptor(buf, s) for s in range(slots)) if not d["name"].startswith("no_val")]
    if len(used) != ncols:
        raise DataError(
            f"{path}: header/size mismatch: header says {ncols} columns but "
            f"{len(used)} descriptors are in use ({[d['name'] for d in used]})"
        )
    for position, d in enumerate(used, start=1):
        if d["n"] != records:
            raise DataError(
                f"{path}: header/size mismatch: column {position} ({d['name']!r}) "
                f"has {d['n']} elements but the header says {records} records"
            )
    return used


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
        raise DataError(
            f"unknown look variant {variant!r}; use one of "
            f"{[s + '-be' for s in KNOWN.values()] + [s + '-le' for s in KNOWN.values()]}"
        )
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
