"""Which reader a file needs, decided from its content (never from its name).

A gzip file (magic bytes 1f 8b) holding text is read decompressed (``stzlab.data.source``);
one holding binary data must be decompressed first. A file starting with the Parquet magic
``PAR1`` is a Parquet table. Any other file containing a NUL byte in its first 4 KiB is
binary and is read as a look file (the look reader then checks header and size and names
the variant or the disagreement), unless it is lines of text followed by NUL bytes alone
to its end (a preallocated log: read as text, the padding ignored). A text
file whose first line is 'number of records = N' is an xlook ASCII export; any other text
file is a reduced CSV/TSV table.
"""

from ..errors import DataError
from . import parquet, source, xlook_ascii

SNIFF_BYTES = 4096


def sniff_format(path):
    """Reader name for ``path``: 'parquet', 'look', 'xlook_ascii' or 'text'."""
    with open(path, "rb") as handle:
        head = handle.read(SNIFF_BYTES)
    if not head:
        raise DataError(f"{path}: empty file (0 bytes); expected a look binary file, an xlook "
                        f"ASCII export, a CSV/TSV table or a Parquet table")
    if head[:2] == source.GZIP_MAGIC:
        head = _gunzipped(path)
    if parquet.sniff(head):
        return "parquet"
    if b"\0" in head and source.padded_text(path, head) is None:
        first = head.index(b"\0")
        if source.looks_like_text(head[:first]):
            raise DataError(f"{path}: lines of text with NUL bytes from byte {first}, followed by more "
                            f"text: not a table stzlab can read; remove the NUL bytes (tr -d '\\000')")
        return "look"
    first = head.split(b"\n", 1)[0].decode("latin-1")
    if xlook_ascii.sniff(first):
        return "xlook_ascii"
    return "text"


def _gunzipped(path):
    """The first decompressed bytes of a gzip file; DataError when it is corrupt or holds a
    binary (look or Parquet) file, which the readers cannot stream through gzip."""
    try:
        head = source.gunzipped_head(path, SNIFF_BYTES)
    except (OSError, EOFError) as exc:
        raise DataError(f"{path}: a gzip file that cannot be decompressed ({exc}); "
                        f"expected a gzip-compressed CSV/TSV table") from None
    if parquet.sniff(head) or b"\0" in head:
        what = "Parquet table" if parquet.sniff(head) else "binary (look?) file"
        raise DataError(f"{path}: a gzip-compressed {what}; decompress it first "
                        f"(gunzip -k FILE) and read the result")
    if not head:
        raise DataError(f"{path}: a gzip file holding nothing (0 bytes decompressed); expected a table")
    return head
