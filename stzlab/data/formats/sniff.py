"""Which reader a file needs, decided from its content (never from its name).

Text in UTF-16 or UTF-32 (a byte-order mark, or a NUL in every other byte) is refused
with the conversion command: its NUL bytes would make it pass for a binary file.
A gzip file (magic bytes 1f 8b) holding text is read decompressed (``stzlab.data.formats.source``);
one holding binary data must be decompressed first. The first 4 KiB (decompressed) then go
to each registered format's probe in its order (``stzlab.data.formats.registry``); the first that
answers True names the reader. The built-in order: a file starting with the Parquet magic
``PAR1`` is a Parquet table; any other file containing a NUL byte is binary and is read as
a look file (the look reader then checks header and size and names the variant or the
disagreement), unless it is lines of text followed by NUL bytes alone to its end (a
preallocated log: read as text, the padding ignored); a text file whose first line is
'number of records = N' is an xlook ASCII export; any other text file is a reduced CSV/TSV
table.
"""

from ...errors import DataError
from . import registry, source
from .parquet import MAGIC as PARQUET_MAGIC  # named in a message only

SNIFF_BYTES = 4096


def sniff_format(path):
    """Reader name for ``path`` (built in: 'parquet', 'look', 'xlook_ascii' or 'text')."""
    with open(path, "rb") as handle:
        data = handle.read(SNIFF_BYTES)
    if not data:
        raise DataError(f"{path}: empty file (0 bytes); expected {registry.detectable()}")
    gzipped = data[:2] == source.GZIP_MAGIC
    head = registry.Head(str(path), _gunzipped(path) if gzipped else data, gzipped)
    source.refuse_wide(path, head.data)  # UTF-16 text is no look binary
    for fmt in registry.probing():
        if fmt.probe(head):
            return fmt.name
    raise DataError(f"{path}: not a format stzlab reads; expected {registry.detectable()}")


def _gunzipped(path):
    """The first decompressed bytes of a gzip file; DataError when it is corrupt or holds a
    binary (look or Parquet) file, which the readers cannot stream through gzip."""
    try:
        head = source.gunzipped_head(path, SNIFF_BYTES)
    except (OSError, EOFError) as exc:
        raise DataError(
            f"{path}: a gzip file that cannot be decompressed ({exc}); expected a gzip-compressed CSV/TSV table"
        ) from None
    parquet = head[: len(PARQUET_MAGIC)] == PARQUET_MAGIC
    if parquet or b"\0" in head:  # the text readers stream gzip, the binary ones cannot
        what = "Parquet table" if parquet else "binary (look?) file"
        raise DataError(f"{path}: a gzip-compressed {what}; decompress it first (gunzip -k FILE) and read the result")
    if not head:
        raise DataError(f"{path}: a gzip file holding nothing (0 bytes decompressed); expected a table")
    return head
