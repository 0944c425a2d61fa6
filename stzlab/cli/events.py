"""``stzlab events``: detect slip events in a lab or simulated record and report them.

    stzlab events FILE [--min-drop MPa] [--smooth s] [...] [--out catalog.csv] [--json]
    stzlab events --group-by normal_stress FILE FILE ... [--out groups.csv] [--json]

FILE is anything ``stzlab.data.read`` accepts (or a ``stzlab simulate`` output). ``--json``
prints ``{"summary": {...}, "events": [...]}`` (``{"groups": [...]}`` with --group-by),
NaN as null. A record without events is a valid answer (``n_events: 0``).
"""

import json
import sys
import warnings

from .. import events
from ..data.plausible import said_once
from ..errors import DataError
from ..events import settings as event_settings
from ..events.catalogue import catalogue_meta
from ..recordmeta import record_meta, with_record_meta
from . import _events_files as streamed
from ._common import TABLE, add_input, add_output
from ._plots import add_plot_option, events_plot
from .read import add_record_arguments, read_for_command


def register(subparsers):
    """Add the ``events`` sub-command."""
    p = subparsers.add_parser(
        "events",
        description="Detect slip events (stress drops) in a table with time [s] and "
        "shear_stress [MPa]; all settings in physical units, defaults derived "
        "from the record's noise (docs/events.md).",
    )
    add_input(p, "files", nargs="+", metavar="FILE", help="lab or simulated table")
    add_record_arguments(p, file=False)
    event_settings.add_arguments(p)  # --min-drop MPA, --smooth S, ...: one per DetectorSettings field
    p.add_argument(
        "--group-by",
        metavar="COLUMN",
        help="statistics across FILES grouped by this column's median per record (e.g. normal_stress)",
    )
    p.add_argument(
        "--segment-by",
        metavar="COLUMN",
        help="one record with steps in COLUMN (e.g. normal_stress): statistics per "
        "plateau; events at a step are left out, those just after it are its "
        "transient (reported separately)",
    )
    p.add_argument(
        "--chunk-rows",
        type=int,
        default=None,
        metavar="ROWS",
        help="read and scan the record in chunks of this many rows (at least 10000; default "
        "2000000: memory stays under 1 GB at any length; the events do not depend on it)",
    )
    p.add_argument(
        "--workers", type=int, default=None, metavar="N", help="threads scanning chunks (default: every core)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="dask.distributed scheduler address: catalogue the records there, a long "
        "record's chunks as separate tasks (the workers must share this disk)",
    )
    add_output(p, "--out", suffixes=TABLE, metavar="CSV", help="write the catalogue (or group table) here")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    add_plot_option(p, "the record with each event marked and the recurrence and drop histograms")
    p.set_defaults(func=run)


def read_table(path, args):
    """Record from ``path`` (``stzlab.data.read`` with --format, --columns, --normal-stress;
    plausibility warnings on stderr)."""
    table = read_for_command(path, args, require=("time", "shear_stress"), command="events", quiet=True)
    return with_record_meta(table, source=str(path))


def _settings(args):
    """The DetectorSettings of the command line (options not given keep their defaults)."""
    return event_settings.from_args(args)


def _write(table, out):
    from ..data import write

    write(table, out)


MIN_CHUNK_ROWS = 10_000


def _check_options(args):
    if args.chunk_rows is not None and args.chunk_rows < MIN_CHUNK_ROWS:
        raise DataError(
            f"--chunk-rows {args.chunk_rows}: must be at least {MIN_CHUNK_ROWS} rows "
            f"(each chunk also reads about a minute of record around it)"
        )
    if args.workers is not None and args.workers < 1:
        raise DataError(f"--workers {args.workers}: must be a whole number >= 1")
    if args.group_by is not None and args.segment_by is not None:
        raise DataError("give --group-by (several records) or --segment-by (one stepped record), not both")
    if args.group_by is not None and args.plot is not None:
        raise DataError("--plot draws one record's events; it does not go with --group-by")
    if args.group_by is None and len(args.files) != 1:
        raise DataError(f"{len(args.files)} files given; give one FILE, or several with --group-by COLUMN")


def run(args):
    """Detect, summarise and print/write; returns the exit status."""
    out = args.out  # checked by the output policy (cli._common.check_paths)
    _check_options(args)
    if args.segment_by is not None:  # plateaus need the whole record's column
        table = read_table(args.files[0], args)
        with warnings.catch_warnings():  # detect's warnings are its notes, said below with the doubts
            warnings.simplefilter("ignore", UserWarning)
            cat = events.detect(table, _settings(args))
        _warn(args.files[0], table, cat)
        if args.plot:
            events_plot(args, cat, table)
        return _segments(cat, table, args, out)
    catalogues = streamed.catalogue_files(args.files, args, _settings(args))  # Columns: no pandas for --json
    if args.group_by is not None:
        result = events.group_statistics([c.to_frame() for c in catalogues], by=args.group_by)
        if out:
            _write(result, out)
        if args.json:
            print(json.dumps({"groups": events.records(result)}, indent=2, allow_nan=False))
        else:
            print(result.to_string(index=False))
        return 0
    cat = catalogues[0]
    if out or args.plot or not args.json:  # a DataFrame only where a table is written, drawn or shown
        cat = cat.to_frame()
    if out:
        _write(cat, out)
    if args.plot:
        events_plot(args, cat)
    if args.json:
        print(json.dumps(events.to_json_dict(cat), indent=2, allow_nan=False))
    else:
        _print_text(cat, args.files[0], out)
    return 0


def _warn(path, table, cat):
    """The record's doubts and the detector's notes, each problem one line (``said_once``)."""
    for line in said_once(list(record_meta(table).plausibility), list(catalogue_meta(cat).warnings)):
        print(f"stzlab events: warning: {path}: {line}", file=sys.stderr)


def _segments(cat, table, args, out):
    """Per-plateau statistics of one stepped record (``--segment-by COLUMN``)."""
    from ..events import segments

    col = args.segment_by
    if col not in table.columns:
        raise DataError(f"{args.files[0]}: no column {col!r} to segment by (columns: {list(table.columns)})")
    plats, transients, at_steps = segments.by_plateau(cat, table["time"], table[col], column=col)
    if out:
        _write(plats, out)
    if args.json:
        print(
            json.dumps(
                {
                    "plateaus": events.records(plats),
                    "steps": [{"t_start": a, "t_end": b} for a, b in catalogue_meta(plats).steps],
                    "transients": events.records(transients),
                    "at_steps": events.records(at_steps),
                },
                indent=2,
                allow_nan=False,
            )
        )
        return 0
    print(f"{args.files[0]}: {len(plats)} plateau(s) of {col}, {len(catalogue_meta(plats).steps)} step(s)")
    print(plats.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    if len(transients):
        print(
            f"transients after steps: {len(transients)} event(s) at t = "
            + ", ".join(f"{v:g}" for v in transients["t_onset"])
            + " s"
        )
    if len(at_steps):
        print(f"events at steps (not counted): {len(at_steps)}")
    return 0


def _print_text(cat, path, out):
    summary = events.summarize(cat)
    print(f"{path}: {summary['n_events']} slip event(s); slip from {catalogue_meta(cat).slip_source}")
    for key, value in summary.items():
        unit = {
            "recurrence_mean": "s",
            "recurrence_std": "s",
            "stress_drop_mean": "MPa",
            "stress_drop_std": "MPa",
            "thickness_drop_mean": "µm",
        }.get(key, "")
        print(f"  {key:20s} {value:.6g} {unit}".rstrip())
    if len(cat):
        shown = ["t_onset", "duration", "stress_drop", "mu_drop", "thickness_drop", "recurrence"]
        print(cat[shown].to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    if out:
        print(f"catalogue written to {out}")
