"""Reading and writing tables (lab logs, simulations, catalogues).

``read(path, format=None, columns=None)`` returns a tidy DataFrame with canonical column
names and typed metadata (``stzlab.recordmeta.RecordMeta``: units, source, sha256, format, variant,
sampling_rates_hz, warnings; see ``stzlab.data.meta``). The format is detected from the
file's content. ``write(table, path)`` writes CSV or Parquet atomically.

Readers (one module each, each declaring its ``FORMAT``, registered in
``stzlab.data.reading`` with ``stzlab.data.formats.registry``): ``look`` (Penn State binary, three variants), ``xlook_ascii``,
``text`` (reduced CSV/TSV with lab aliases, and stzlab's own CSV outputs), ``generic``
(CSV/TSV with a user column map) and ``parquet`` (stzlab's own Parquet outputs, metadata
restored). Format and decisions: docs/io.md.
"""

from . import meta, writers  # noqa: F401  (data.meta, data.writers)
from .formats import generic, look, parquet, registry, text, xlook_ascii  # noqa: F401
from .reading import FORMATS, check_input_file, format_of, iter_chunks, read, read_record, resolve
from .writers import write

__all__ = [
    "read",
    "read_record",
    "iter_chunks",
    "write",
    "format_of",
    "resolve",
    "check_input_file",
    "FORMATS",
    "registry",
]
