"""Streamed conversion of a look binary to Parquet (``stzlab read FILE.look --out x.parquet``).

The file is read chunk by chunk (``look._columns``: the reader's checks, units converted;
numpy arrays, no DataFrame), each chunk goes to the Parquet writer as arrow arrays over the
chunk's own memory (made in the writer's read-ahead thread), and the
metadata ``read`` would attach (sampling of the whole record, sha256, units, warnings) is
accumulated on the way and written last, in the file's key-value metadata. The sha256 is
computed in a background thread from the start and waited for only then. Memory stays
~ one chunk (plus the columns ``keep`` asks for); the output is atomic (writers). Read
back with ``stzlab.data.read``, the output equals ``read(path)``, values and attrs.
"""

import pandas as pd

from . import columns as cols
from . import meta
from .formats import look
from .writers import write_parquet_chunks

#: rows per chunk: 2^18 rows of 4-6 float32 channels (+ float64 time) ~ 7 MB, ~ 4 chunks in
#: flight; as fast as 2^20 (measured: same CPU, 100 MB less peak RSS), 2^16 costs 25 % more CPU
ROWS = 1 << 18


def look_to_parquet(path, out, rows=ROWS, require=("time",), keep=(), annotate=None):
    """Convert look binary ``path`` to Parquet ``out`` chunk by chunk; returns (rows, columns).

    ``keep``: table columns held whole (e.g. for plausibility checks) and handed, as one
    table, to ``annotate(table) -> dict``, whose entries are added to the metadata.
    Raises DataError as ``read`` does (the output then stays as it was).
    """
    digest = meta.Digest(path)  # from the start, in a background thread
    plan = look._plan(path)
    sampling = meta.Sampling(step_scale=1.0 / look.TICKS_PER_S)
    seen = {"rows": 0, "columns": None, "units": None, "warnings": None, "kept": []}

    def chunks():  # dicts of numpy arrays: no DataFrame per chunk (arrow_table takes them)
        for _, columns, step, size in look._columns(path, plan, rows, require=require):
            warnings = list(plan["warnings"])
            units = cols.apply_units(columns, plan["stored_units"], warnings)
            if seen["units"] is None:
                seen.update(units=units, warnings=warnings, columns=list(columns))
            if "time" in columns:
                sampling.add(columns["time"], step)
            wanted = {c: a for c, a in columns.items() if c in keep}
            if wanted:
                seen["kept"].append(pd.DataFrame(wanted))
            seen["rows"] += size
            yield columns if columns else pd.DataFrame(index=range(size))

    def again():  # irregular sampling without exact steps: the summary needs every step
        return (c["time"] for _, c, _, _ in look._columns(path, plan, rows, names=("time",)))

    def attrs():
        meta.require_rows(pd.DataFrame(index=range(seen["rows"])), path)
        rates, segments = sampling.result(again)
        out_attrs = meta.attributes(
            seen["columns"],
            path=path,
            digest=digest,
            fmt=look.NAME,
            variant=plan["variant"],
            units=seen["units"],
            warnings=seen["warnings"],
            extra=dict(plan["extra"]),
            rates=rates,
            segments=segments,
        )
        if annotate is not None:
            kept = pd.concat(seen["kept"], ignore_index=True) if seen["kept"] else pd.DataFrame()
            out_attrs.update(annotate(kept))
        return out_attrs

    write_parquet_chunks(chunks(), out, attrs)
    return seen["rows"], len(seen["columns"] or ())
