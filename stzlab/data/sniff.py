"""Which reader a file needs, decided from its content (never from its name).

A file starting with the Parquet magic ``PAR1`` is a Parquet table. Any other file
containing a NUL byte in its first 4 KiB is binary and is read as a look file (the look
reader then checks header and size and names the variant or the disagreement). A text
file whose first line is 'number of records = N' is an xlook ASCII export; any other text
file is a reduced CSV/TSV table.
"""

from ..errors import DataError
from . import parquet, xlook_ascii

SNIFF_BYTES = 4096


def sniff_format(path):
    """Reader name for ``path``: 'parquet', 'look', 'xlook_ascii' or 'text'."""
    with open(path, "rb") as handle:
        head = handle.read(SNIFF_BYTES)
    if not head:
        raise DataError(f"{path}: empty file (0 bytes); expected a look binary file, an xlook "
                        f"ASCII export, a CSV/TSV table or a Parquet table")
    if parquet.sniff(head):
        return "parquet"
    if b"\0" in head:
        return "look"
    first = head.split(b"\n", 1)[0].decode("latin-1")
    if xlook_ascii.sniff(first):
        return "xlook_ascii"
    return "text"
