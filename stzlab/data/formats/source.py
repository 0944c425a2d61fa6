"""The bytes a text reader parses: gzip-compressed files and files padded with NUL bytes.

Labs hand over ``run.csv.gz`` (or the same bytes renamed ``run.csv``), and some loggers
preallocate their file and leave it padded with NUL bytes after the last line. A gzip file
is recognised by its magic bytes (1f 8b, as pandas does for a ``.gz`` name) and read
through ``gzip``; a text file whose every byte from some offset to the end is NUL is read
up to that offset (the padding is reported in the table's warnings). Nothing is written:
the file is opened read-only, and its sha256 is that of the file as it is on disk.
"""

import contextlib
import errno
import functools
import gzip
import io
import os
import re

GZIP_MAGIC = b"\x1f\x8b"
_BLOCK = 1 << 23
_TEXT_CONTROL = set(b"\t\n\r\f\v")


def is_gzip(path):
    """True when the file at ``path`` starts with the gzip magic bytes."""
    with open(path, "rb") as handle:
        return handle.read(2) == GZIP_MAGIC


def gunzipped_head(path, size):
    """The first ``size`` decompressed bytes of a gzip file (fewer if it is shorter);
    raises OSError/EOFError for a corrupt stream."""
    with gzip.open(path, "rb") as handle:
        return handle.read(size)


def nul_padding_start(path):
    """Offset of the trailing run of NUL bytes that ends the file, or None when the last byte
    is not NUL. Only the end of the file is read: a sparse file's trailing hole (found with
    ``SEEK_DATA``/``SEEK_HOLE``, no bytes read) is padding outright, and the rest is read
    backwards in 8 MiB blocks compared whole against zeros, so a 2 GB preallocated log costs
    milliseconds. Cached per file state (path, inode, size, mtime): the sniffer, the header
    reader and the parser ask for it in one read."""
    st = os.stat(path)
    return _padding_start(os.fspath(path), st.st_ino, st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=32)
def _padding_start(path, _inode, size, _mtime):
    with open(path, "rb") as handle:
        if not size:
            return None
        handle.seek(size - 1)
        if handle.read(1) != b"\0":  # the usual case, from the last byte alone
            return None
        end = _last_data_end(handle.fileno(), size)
        zeros = bytes(_BLOCK)
        while end > 0:
            start = max(0, end - _BLOCK)
            handle.seek(start)
            block = handle.read(end - start)
            if block != zeros[: len(block)]:  # memcmp: the one block holding text is stripped
                end = start + len(block.rstrip(b"\0"))
                break
            end = start
    return None if end == size else end


def _last_data_end(fd, size):
    """End of the file's last data extent (``size`` when the system cannot say): what lies
    beyond it is a hole, read as NUL bytes without being stored."""
    if not hasattr(os, "SEEK_DATA"):
        return size
    end = 0
    try:
        pos = 0
        for _ in range(1 << 16):  # a fragmented file's extents, bounded
            pos = os.lseek(fd, pos, os.SEEK_DATA)
            end = pos = os.lseek(fd, pos, os.SEEK_HOLE)
            if pos >= size:
                return size
        return size
    except OSError as exc:  # ENXIO: no data after pos, the file ends in a hole at ``end``
        return end if exc.errno == errno.ENXIO else size


MAX_LINE_BYTES = 1 << 20  # a header line of a record: 1000 columns of 1 KiB names at most
_LINE_END = re.compile(rb"\r\n|\r|\n")


def lines(handle, path):
    """The lines (bytes, line ends removed) of a binary ``handle``, read in 64 KiB blocks:
    lines end at LF, CR LF or a lone CR, as pandas' C parser splits the data. DataError
    naming ``path`` and the line for a line longer than MAX_LINE_BYTES (a one-line file of
    millions of fields), so the cost is bounded whatever the file."""
    from ...errors import DataError

    buf, number = b"", 0
    while True:
        block = handle.read(1 << 16)
        buf += block
        pos = 0
        for m in _LINE_END.finditer(buf):
            if m.group() == b"\r" and m.end() == len(buf) and block:
                break  # a CR ending the block may be the first half of CR LF
            number += 1
            yield buf[pos : m.start()]
            pos = m.end()
        buf = buf[pos:]
        if len(buf) > MAX_LINE_BYTES:
            raise DataError(
                f"{path}, line {number + 1}: longer than {MAX_LINE_BYTES} bytes with no "
                f"line end; not a table's header (a one-line file?)"
            )
        if not block:
            if buf:
                yield buf
            return


_BOMS = (
    (b"\xff\xfe\0\0", "UTF-32LE"),
    (b"\0\0\xfe\xff", "UTF-32BE"),
    (b"\xff\xfe", "UTF-16LE"),
    (b"\xfe\xff", "UTF-16BE"),
)


def wide_encoding(head):
    """ "UTF-16LE" (or -BE, UTF-32LE/BE) when the first bytes ``head`` are text in a wide
    encoding: a byte-order mark, or (UTF-16 without one) a NUL in every other byte of the
    first 256 and none between; else None. Such text would pass for a binary file."""
    for bom, name in _BOMS:
        if head.startswith(bom):
            return name
    sample = head[:256]
    if len(sample) < 8:
        return None
    even, odd = sample[0::2], sample[1::2]
    for zeros, text, name in ((odd, even, "UTF-16LE"), (even, odd, "UTF-16BE")):
        if zeros.count(0) >= 0.9 * len(zeros) and 0 not in text:
            return name
    return None


def refuse_wide(path, head):
    """DataError (one line, with the conversion command) when ``head`` is wide-encoded text."""
    from ...errors import DataError

    name = wide_encoding(head)
    if name is not None:
        raise DataError(
            f"{path}: {name} text; stzlab reads UTF-8 or Latin-1 text, convert it first "
            f"(iconv -f {name} -t UTF-8 FILE > FILE.utf8.csv)"
        )


def looks_like_text(head):
    """True when the bytes ``head`` (before any NUL) are lines of text: at least one newline
    and no control byte other than tab, CR, LF, FF, VT."""
    return b"\n" in head and not any(b < 32 and b not in _TEXT_CONTROL for b in head)


def padded_text(path, head):
    """Offset where NUL padding starts when ``path`` is a text file padded with NUL bytes to
    its end (``head``: its first bytes, holding the first NUL), else None."""
    first = head.find(b"\0")
    if first < 0 or not looks_like_text(head[:first]):
        return None
    return first if nul_padding_start(path) == first else None


class _Limited(io.RawIOBase):
    """A read-only raw stream over the first ``end`` bytes of a file."""

    def __init__(self, path, end):
        self._handle = open(path, "rb")
        self._left = end

    def readable(self):
        return True

    def readinto(self, buffer):
        n = min(len(buffer), self._left)
        if n <= 0:
            return 0
        got = self._handle.readinto(memoryview(buffer)[:n])
        self._left -= got
        return got

    def close(self):
        self._handle.close()
        super().close()


def describe(path):
    """{"gzip": bool, "end": offset of NUL padding or None} of a text file."""
    if is_gzip(path):
        return {"gzip": True, "end": None}
    return {"gzip": False, "end": nul_padding_start(path)}


@contextlib.contextmanager
def opened(path, info=None):
    """What pandas should read for ``path``: the path itself for a plain file, else a
    binary stream of the text (gunzipped, or cut before the NUL padding). ``info``: the
    ``describe`` of the file (computed when None)."""
    info = describe(path) if info is None else info
    if info["gzip"]:
        with gzip.open(path, "rb") as handle:
            yield handle
    elif info["end"] is not None:
        with io.BufferedReader(_Limited(path, info["end"]), _BLOCK) as handle:
            yield handle
    else:
        yield path


def notes(info):
    """Warning lines for what ``opened`` did to the bytes."""
    out = []
    if info.get("gzip"):
        out.append("gzip-compressed file, read decompressed")
    if info.get("end") is not None:
        out.append(
            f"NUL bytes from byte {info['end']} to the end of the file ignored (a preallocated or truncated export?)"
        )
    return out
