"""``stzlab events`` on record files of any length: each file is opened as a column store
(``stzlab.data.store``) and catalogued chunk by chunk, on local threads or on a
dask.distributed cluster (``--scheduler``); a progress bar on stderr when it is a terminal.
"""

import sys

import numpy as np

from ..data import plausible
from ..data.plausible import said_once
from ..data.store import open_store
from ..errors import DataError
from ..events.catalogue import catalogue_meta, with_catalogue_meta
from ..events.columns import Columns
from ..events.detect import catalogue_store
from ..events.store import DETECTOR_COLUMNS, column_names, read_sample, require_columns
from ..events.stream import DEFAULT_CHUNK_ROWS


def sampled_table(blocks):
    """The sampled blocks of every column (``events.store.read_sample``) as one table,
    :class:`~stzlab.events.columns.Columns` (the whole record when it has at most 64 x 4096
    rows), for plausibility checks and medians."""
    return Columns({name: np.concatenate([block[name] for block in blocks]) for name in blocks[0]})


def catalogue_file(path, options, settings, client=None, progress=None):
    """Catalogue of one record file (``options``: format, columns, normal_stress,
    chunk_rows, workers, group_by), as :class:`~stzlab.events.columns.Columns`
    (``.to_frame()``: the DataFrame); its ``plausibility`` holds the reader's doubts."""
    group_by = options.get("group_by")
    names = DETECTOR_COLUMNS + ((group_by,) if group_by and group_by not in DETECTOR_COLUMNS else ())
    chunk_rows = options.get("chunk_rows") or DEFAULT_CHUNK_ROWS
    try:
        return _catalogue_file(path, names, chunk_rows, options, settings, client, progress)
    except DataError as exc:
        text = str(exc)
        raise DataError(text if text.startswith(str(path)) else f"{path}: {text}") from None


def _catalogue_file(path, names, chunk_rows, options, settings, client, progress):
    group_by = options.get("group_by")
    with open_store(
        path,
        names,
        format=options.get("format"),
        columns=options.get("columns"),
        normal_stress=options.get("normal_stress"),
    ) as store:
        require_columns(store)
        if group_by is not None and group_by not in store.names:  # before the scan, not after it
            raise DataError(f"{path}: no column {group_by!r} to group by (columns: {column_names(store)})")
        blocks = read_sample(store)
        sample = sampled_table(blocks)
        cat = catalogue_store(
            store,
            chunk_rows=chunk_rows,
            workers=options.get("workers"),
            client=client,
            progress=progress,
            sample=blocks,
            settings=settings,
        )
        cat = with_catalogue_meta(cat, plausibility=tuple(plausible.check(sample)))
        if group_by is not None:
            group = {**catalogue_meta(cat).group, group_by: float(np.nanmedian(sample[group_by]))}
            cat = with_catalogue_meta(cat, group=group)
    return with_catalogue_meta(cat, source=str(path))


def _connect(address):
    try:
        from distributed import Client
    except ImportError:
        raise DataError('--scheduler needs dask.distributed: pip install -e ".[cluster]"') from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise DataError(f"--scheduler {address}: cannot connect ({' '.join(str(exc).split())})") from None


def catalogue_files(paths, args, settings):
    """Catalogues of ``paths`` in order, with every warning printed on stderr."""
    from ..explore.progress import progress as bar_of

    options = {
        "format": args.format,
        "columns": args.columns,
        "normal_stress": args.normal_stress,
        "chunk_rows": args.chunk_rows,
        "workers": args.workers,
        "group_by": args.group_by,
    }
    client = _connect(args.scheduler) if args.scheduler else None
    try:
        if client is not None and len(paths) > 1:
            futures = client.map(catalogue_file, paths, options=options, settings=settings, pure=False)
            catalogues = [f.result() for f in futures]
        else:
            catalogues = []
            for path in paths:
                with bar_of(None, f"events {path}", unit="chunk") as bar:

                    def tick(done, total, bar=bar):
                        bar.total = total
                        bar.update(done - bar.n)

                    catalogues.append(catalogue_file(path, options, settings, client, tick))
    finally:
        if client is not None:
            client.close()
    for path, cat in zip(paths, catalogues):
        meta = catalogue_meta(cat)
        for line in said_once(list(meta.plausibility), list(meta.warnings)):
            print(f"stzlab events: warning: {path}: {line}", file=sys.stderr)
    return catalogues
